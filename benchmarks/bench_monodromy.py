"""The dense monodromy of a gait: CVODE's Newton systems block by block against one dense LU.

``PeriodMap.monodromy`` integrates the variational equation for all ``N`` shape directions
at once: ``(N + 2)(N + 1)`` unknowns whose Newton matrix is ``diag(I - gamma J, ...)``. The
baseline factorises that whole matrix densely (``linear_solver = "dense"``, as before
2026-12-21); the default (``"auto"``) hands it to ``shooting.BlockNewton`` from
``BANDED_FROM_SIZE`` unknowns: one ``(N + 2)^2`` LU for every block. Both in one process,
on the same converged orbit, best of ``--repeats``; numba compilation excluded (a warm-up
first). Also printed: one plain period (the unit the orbit code counts its work in) and the
largest difference of the two monodromies.

Run: ``python benchmarks/bench_monodromy.py [--links 10,14,20,30] [--repeats 3]`` (~1 minute).
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import platform  # noqa: E402

import numpy as np  # noqa: E402

from bench_orbit import best  # noqa: E402  (benchmarks/ is the script's own folder)
from magfil import FilamentParams  # noqa: E402
from magfil.integrate import BANDED_FROM_SIZE  # noqa: E402
from magfil.orbit import find_orbit  # noqa: E402
from magfil.orbit.gait import ORBIT_OPTIONS, filament_system  # noqa: E402
from magfil.orbit.shooting import PeriodMap  # noqa: E402


def row(n_links: int, repeats: int) -> str:
    """One table row: the two monodromies of the gait at ``n_links``, timed."""
    params = FilamentParams(sperm_number=5.0, n_links=n_links)
    theta = find_orbit(params).theta
    system = filament_system(params)
    maps = {s: PeriodMap(system, ORBIT_OPTIONS.replace(linear_solver=s)) for s in ("dense", "auto")}
    for pmap in maps.values():  # warm-up: numba and the first CVODE of each path
        pmap.monodromy(theta)
    period, _ = best(lambda: maps["dense"](theta), repeats)
    dense, (_, Md) = best(lambda: maps["dense"].monodromy(theta), repeats)
    block, (_, Mb) = best(lambda: maps["auto"].monodromy(theta), repeats)
    size = (n_links + 2) * (n_links + 1)
    used = "block" if size >= BANDED_FROM_SIZE else "dense (below BANDED_FROM_SIZE)"
    return (
        f"| {n_links} | {size} | {used} | {period:.4f} | {dense:.3f} | {block:.3f} | "
        f"{dense / block:.1f} | {np.max(np.abs(Md - Mb)):.1e} |"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--links", default="10,14,20,30", help="comma-separated N (default 10,14,20,30)")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    print(
        f"# dense monodromy, {platform.processor() or platform.machine()}, python {platform.python_version()}"
    )
    print(f"# same polarity, Sp = 5, M0 = 0 (leading multiplier ~0.6), rtol = {ORBIT_OPTIONS.rtol:g}")
    print(
        "| N | unknowns | default solver | one period, s | dense LU, s | block LU, s | dense / block | max diff |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for n_links in (int(x) for x in args.links.split(",")):
        print(row(n_links, args.repeats), flush=True)


if __name__ == "__main__":
    main()
