"""The dense monodromy of a gait: CVODE's Newton systems block by block against one dense LU,
and compiled callbacks against Python ones.

``PeriodMap.monodromy`` integrates the variational equation for all ``N`` shape directions
at once: ``(N + 2)(N + 1)`` unknowns whose Newton matrix is ``diag(I - gamma J, ...)``. The
baselines run the Python callbacks (the system without its compiled ``variational``, as
before 2026-12-22): first factorising that whole matrix densely (``linear_solver =
"dense"``, as before 2026-12-21), then with the default (``"auto"``), which hands it to
``shooting.BlockNewton`` from ``BANDED_FROM_SIZE`` unknowns: one ``(N + 2)^2`` LU for every
block. The default now runs the same integration with compiled callbacks
(``native.integrate_variational``). All in one process, on the same converged orbit, best of
``--repeats``; numba compilation excluded (a warm-up first). Also printed: one plain period
(the unit the orbit code counts its work in), the largest differences of the monodromies,
and ``find_orbit`` from the straight start (opposite polarity, M0 = 0.05, Sp = 3, the
bench_orbit case) with each callback path, against the 25-period ``simulate``.

With ``--branch SP_RANGE`` (e.g. ``1.5:6``), also a whole ``magfil continue --m0 0.05
--polarity opposite --links 20`` over that range with each path, in this process: wall
time, points, the bifurcations found, and D of the two branches compared at the same Sp
(a spline through the Python branch; the points themselves sit at other Sp).

Run: ``python benchmarks/bench_monodromy.py [--links 10,14,20,30] [--repeats 3] [--branch
1.5:6]`` (~1 minute; ~3 more with ``--branch 1.5:6``).
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import contextlib  # noqa: E402
import dataclasses  # noqa: E402
import platform  # noqa: E402

import numpy as np  # noqa: E402

from bench_orbit import best  # noqa: E402  (benchmarks/ is the script's own folder)
from magfil import FilamentParams, simulate  # noqa: E402
from magfil.integrate import BANDED_FROM_SIZE  # noqa: E402
from magfil.orbit import find_orbit, gait  # noqa: E402
from magfil.orbit.gait import ORBIT_OPTIONS, filament_system  # noqa: E402
from magfil.orbit.shooting import PeriodMap  # noqa: E402


def row(n_links: int, repeats: int) -> str:
    """One table row: the three monodromies of the gait at ``n_links``, timed."""
    params = FilamentParams(sperm_number=5.0, n_links=n_links)
    theta = find_orbit(params).theta
    system = filament_system(params)
    python = dataclasses.replace(system, variational=None)
    maps = {
        "dense": PeriodMap(python, ORBIT_OPTIONS.replace(linear_solver="dense")),
        "block": PeriodMap(python, ORBIT_OPTIONS),
        "compiled": PeriodMap(system, ORBIT_OPTIONS),
    }
    for pmap in maps.values():  # warm-up: numba and the first CVODE of each path
        pmap.monodromy(theta)
    period, _ = best(lambda: maps["dense"](theta), repeats)
    dense, (_, Md) = best(lambda: maps["dense"].monodromy(theta), repeats)
    block, (_, Mb) = best(lambda: maps["block"].monodromy(theta), repeats)
    compiled, (_, Mc) = best(lambda: maps["compiled"].monodromy(theta), repeats)
    size = (n_links + 2) * (n_links + 1)
    used = "block" if size >= BANDED_FROM_SIZE else "dense (below BANDED_FROM_SIZE)"
    return (
        f"| {n_links} | {size} | {used} | {period:.4f} | {dense:.3f} | {block:.3f} | {compiled:.3f} | "
        f"{dense / block:.1f} | {block / compiled:.2f} | {np.max(np.abs(Md - Mb)):.1e} | "
        f"{np.max(np.abs(Mc - Mb)):.1e} |"
    )


@contextlib.contextmanager
def variational_callbacks(compiled: bool):
    """The filament's variational equation with compiled callbacks (the default) or, for the
    baseline, with the Python ones (``gait._filament_variational`` declining every run)."""
    default = gait._filament_variational
    if not compiled:
        gait._filament_variational = lambda *args: None
    try:
        yield
    finally:
        gait._filament_variational = default


def orbit_row(n_links: int, repeats: int) -> str:
    """``find_orbit`` from the straight start with compiled and with Python variational callbacks."""
    params = FilamentParams(sperm_number=3.0, m0_fraction=0.05, polarity="opposite", n_links=n_links)

    def solve(compiled: bool):
        with variational_callbacks(compiled):
            return find_orbit(params)

    for compiled in (True, False):
        solve(compiled)  # warm-up
    baseline, _ = best(lambda: simulate(params, periods=25), repeats)
    python, slow = best(lambda: solve(False), repeats)
    fast, quick = best(lambda: solve(True), repeats)
    return (
        f"| {n_links} | {baseline:.4f} | {python:.3f} ({python / baseline:.2f}) | "
        f"{fast:.3f} ({fast / baseline:.2f}) | {python / fast:.2f} | {abs(quick.drift - slow.drift):.1e} |"
    )


def branch_rows(sp_range: str, n_links: int = 20) -> None:
    """``magfil continue`` over ``sp_range`` with the compiled and with the Python variational callbacks."""
    import io
    import tempfile
    import time

    import xarray as xr
    from scipy.interpolate import CubicSpline

    from magfil.cli import main as cli

    # warm-up: numba's compilation of the callbacks (a minute where its cache is stale) is not timed
    find_orbit(FilamentParams(sperm_number=1.5, m0_fraction=0.05, polarity="opposite", n_links=n_links))
    runs = {}
    with tempfile.TemporaryDirectory() as folder:
        for name in ("compiled", "python"):
            out, printed = f"{folder}/{name}.nc", io.StringIO()
            argv = ["continue", "--m0", "0.05", "--polarity", "opposite", "--sp", sp_range]
            start = time.perf_counter()
            try:
                with (
                    variational_callbacks(name == "compiled"),
                    contextlib.redirect_stdout(printed),
                    contextlib.redirect_stderr(io.StringIO()),
                ):
                    cli([*argv, "--links", str(n_links), "--out", out])
            except SystemExit:
                pass
            wall = time.perf_counter() - start
            with xr.open_dataset(out) as branch:
                runs[name] = (
                    wall,
                    branch.parameter.values.copy(),
                    branch.D.values.copy(),
                    printed.getvalue(),
                )
    (fast, p, D, text), (slow, q, E, _) = runs["compiled"], runs["python"]
    inside = (p > q.min()) & (p < q.max())
    order = np.argsort(q)
    difference = np.abs(D[inside] - CubicSpline(q[order], E[order])(p[inside]))
    print(f"\n# magfil continue --m0 0.05 --polarity opposite --sp {sp_range} --links {n_links}")
    print("| path | wall, s | points | D difference at the same Sp, max / median |")
    print("|---|---|---|---|")
    print(f"| compiled | {fast:.1f} | {p.size} | {difference.max():.1e} / {np.median(difference):.1e} |")
    print(f"| Python callbacks | {slow:.1f} | {q.size} | |")
    print(f"Python / compiled: {slow / fast:.2f}")
    print("\n".join(line for line in text.splitlines() if line.strip()))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--links", default="10,14,20,30", help="comma-separated N (default 10,14,20,30)")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument(
        "--branch", default=None, help="an Sp range for a continued branch at N = 20, e.g. 1.5:6"
    )
    args = parser.parse_args()
    print(
        f"# dense monodromy, {platform.processor() or platform.machine()}, python {platform.python_version()}"
    )
    print(f"# same polarity, Sp = 5, M0 = 0 (leading multiplier ~0.6), rtol = {ORBIT_OPTIONS.rtol:g}")
    print(
        "| N | unknowns | default solver | one period, s | Python dense LU, s | Python block LU, s | "
        "compiled, s | dense / block | Python / compiled | max diff dense-block | max diff compiled-Python |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    sizes = [int(x) for x in args.links.split(",")]
    for n_links in sizes:
        print(row(n_links, args.repeats), flush=True)
    print("\n# find_orbit from the straight start, opposite polarity, M0 = 0.05, Sp = 3 (ratio to simulate)")
    print(
        "| N | simulate 25 periods, s | Python callbacks, s | compiled, s | Python / compiled | D difference |"
    )
    print("|---|---|---|---|---|---|")
    for n_links in sizes:
        print(orbit_row(n_links, args.repeats), flush=True)
    if args.branch:
        branch_rows(args.branch)


if __name__ == "__main__":
    main()
