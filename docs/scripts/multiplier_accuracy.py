"""How good the matrix-free multipliers are: Arnoldi on difference products against exact ones.

For each gait (found by ``find_orbit(method="krylov")``, on ``G`` where it is
mirror-symmetric, as ``find_orbit`` does), the leading multipliers of the map it was shot on
are computed three ways at the same state:

* Arnoldi on forward difference products (``shooting.NEAR_UNIT = 0``: what every multiplier
  farther than ``NEAR_UNIT`` from the unit circle is taken from);
* the same Krylov basis re-projected with centred products (``NEAR_UNIT`` made infinite:
  what a multiplier near the unit circle is taken from);
* Arnoldi on exact products of the variational equation (``jvp="variational"``), the
  reference.

It also measures the period map's noise at the orbit: ``max |P(u + 2 h w) - 2 P(u + h w) +
P(u)|`` for a random unit ``w`` and ``h = 1e-6``, which a smooth map keeps at ``~h^2``; the
difference products inherit it divided by their step (``shooting.FD_STEP``).

Run: ``python docs/scripts/multiplier_accuracy.py`` (about a minute); prints Markdown.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from magfil import FilamentParams  # noqa: E402
from magfil.orbit import find_orbit, shooting  # noqa: E402
from magfil.orbit.gait import filament_system  # noqa: E402
from magfil.orbit.shooting import MirroredMap, PeriodMap, floquet_multipliers  # noqa: E402

CASES = [
    dict(n_links=100, sperm_number=5.0, m0_fraction=0.0, polarity="same"),
    dict(n_links=100, sperm_number=2.30, m0_fraction=0.05, polarity="opposite"),
    dict(n_links=100, sperm_number=3.0, m0_fraction=0.05, polarity="opposite"),
    dict(n_links=100, sperm_number=4.0, m0_fraction=0.3, polarity="opposite"),
    dict(n_links=20, sperm_number=2.382, m0_fraction=0.05, polarity="opposite"),
]
COUNT = 4


def leading(pmap, u, Pu, near_unit: float):
    saved = shooting.NEAR_UNIT
    shooting.NEAR_UNIT = near_unit
    try:
        mu, _ = floquet_multipliers(pmap, u, COUNT, Pu)
    finally:
        shooting.NEAR_UNIT = saved
    return np.asarray(mu)


def error(mu, exact, k: int) -> float:
    """Largest difference of the ``k`` leading multipliers from the exact ones."""
    return float(np.max(np.abs(mu[:k] - exact[:k])))


def noise(pmap, u, Pu) -> float:
    w = np.random.default_rng(1).standard_normal(u.size)
    w /= np.linalg.norm(w)
    h = 1e-6
    return float(np.max(np.abs(pmap(u + 2 * h * w) - 2 * pmap(u + h * w) + Pu)))


def main() -> None:
    print(
        "| N | gait | map | leading multiplier (exact) | forward: error | centred: error | period map's noise |"
    )
    print("|---|---|---|---|---|---|---|")
    for case in CASES:
        params = FilamentParams(**case)
        orbit = find_orbit(params, method="krylov")
        system = filament_system(params)
        pmap = (
            MirroredMap(system, orbit.options) if orbit.mirror_symmetric else PeriodMap(system, orbit.options)
        )
        u = orbit.theta
        Pu = pmap(u)
        exact = np.asarray(floquet_multipliers(pmap, u, COUNT, jvp="variational")[0])
        k = max(1, int(np.sum(np.abs(exact) >= shooting.ARNOLDI_FLOOR)))  # the ones that matter
        forward, centred = leading(pmap, u, Pu, 0.0), leading(pmap, u, Pu, np.inf)
        gait = f"{case['polarity']} M0 = {case['m0_fraction']:g}, Sp = {case['sperm_number']:g}"
        print(
            f"| {params.n_links} | {gait} | {'G' if orbit.mirror_symmetric else 'P'} | {exact[0].real:+.6f} "
            f"| {error(forward, exact, k):.1e} | {error(centred, exact, k):.1e} | {noise(pmap, u, Pu):.1e} |"
        )


if __name__ == "__main__":
    main()
