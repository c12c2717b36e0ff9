"""Where could a gait period-double or lose stability to a torus? A scan of Floquet spectra.

A period doubling needs a real multiplier through -1 and a torus a complex pair through the
unit circle. This shoots the gait from the straight start (``find_orbit``, dense at N = 10:
every multiplier from the exact monodromy) over a grid of the seed's field and the square
wave, four magnetisations, Mason numbers 0.3-10 and sperm numbers 1.5-7, and prints, for
each, the leading multiplier, the most negative real one and the largest complex modulus.

Run: ``python docs/scripts/multiplier_scan.py`` (about 2 minutes); prints Markdown and a
summary line. Output of a run: ``docs/scripts/output/multiplier_scan.md``.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from magfil import FilamentParams  # noqa: E402
from magfil.orbit import find_orbit  # noqa: E402

FIELDS = {"seed's": None, "square": {"kind": "square"}}
MAGNETS = (("same", 0.0), ("opposite", 0.05), ("opposite", 0.3), ("same", 0.5))
MASON = (0.3, 1.0, 3.0, 10.0)
SPERM = (1.5, 2.5, 3.5, 5.0, 7.0)
COMPLEX = 1e-9  # |imag| above which a multiplier counts as complex


def main() -> None:
    print("| field | polarity | M0 | Mn | Sp | stable | leading | most negative real | largest complex |")
    print("|---|---|---|---|---|---|---|---|---|")
    negative, complex_modulus, unstable, count = 0.0, 0.0, 0, 0
    for name, field in FIELDS.items():
        for polarity, m0 in MAGNETS:
            for mn in MASON:
                for sp in SPERM:
                    p = FilamentParams(
                        sperm_number=sp,
                        mason_number=mn,
                        m0_fraction=m0,
                        polarity=polarity,
                        n_links=10,
                        field=field,
                    )
                    orbit = find_orbit(p)
                    mu = orbit.multipliers
                    real = np.abs(mu.imag) <= COMPLEX
                    low = float(mu[real].real.min()) if real.any() else 0.0
                    ring = float(np.abs(mu[~real]).max()) if (~real).any() else 0.0
                    negative, complex_modulus = min(negative, low), max(complex_modulus, ring)
                    unstable += not orbit.stable
                    count += 1
                    print(
                        f"| {name} | {polarity} | {m0:g} | {mn:g} | {sp:g} | {orbit.stable} | "
                        f"{np.max(np.abs(mu)):.3g} | {low:.3g} | {ring:.3g} |",
                        flush=True,
                    )
    print(
        f"\n{count} gaits, {unstable} unstable; most negative real multiplier {negative:.3g}, "
        f"largest complex modulus {complex_modulus:.3g}."
    )


if __name__ == "__main__":
    main()
