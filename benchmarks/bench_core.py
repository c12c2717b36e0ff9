"""Time to D for the seed's filament: magfil's fast path against a port of the paper's method.

What it measures (run: ``python benchmarks/bench_core.py [--quick]``, ~2-4 minutes):

1. ``N = 100``, ``Sp = 2.5``, ``M0 = 0``, 25 periods, both at ``rtol = atol = 1e-7``:
   * fast   - ``simulate()``: O(N) compiled mobility solve, exact analytic Jacobian, CVODE;
   * baseline - the dense formulation of seed eqs. 5-7 (``FilamentModel.rhs_dense``)
     integrated with ``scipy.integrate.solve_ivp(method="BDF")`` and its finite-difference
     Jacobian: a direct port of the paper's MATLAB ``ode15s`` approach.
   Reports both wall times, their ratio and both D values (they must agree).
2. Fast-path time to D against N = 25 ... 800 and the fitted scaling exponent.

Timings are wall-clock on whatever machine runs this; numba compilation is excluded (one
warm-up run first). Results are printed as a Markdown table for ``docs/performance.md``.
"""

from __future__ import annotations

import os

# One core: single-threaded BLAS for the baseline's dense solves (the fast path uses none).
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import platform  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
from scipy.integrate import solve_ivp  # noqa: E402

from magfil import FilamentModel, FilamentParams, SolverOptions, simulate  # noqa: E402
from magfil.model import geometry  # noqa: E402
from magfil.simulation import sample_times  # noqa: E402

TOL = 1e-7


def time_fast(params: FilamentParams, repeats: int = 3):
    best, result = np.inf, None
    for _ in range(repeats):
        t0 = time.perf_counter()
        result = simulate(params, options=SolverOptions(rtol=TOL, atol=TOL))
        best = min(best, time.perf_counter() - t0)
    return best, result.displacement_per_cycle(), result.nfev, result.njev


def time_baseline(params: FilamentParams):
    model = FilamentModel.from_params(params)
    t_eval = sample_times(25, 50)
    t0 = time.perf_counter()
    sol = solve_ivp(
        model.rhs_dense,
        (0, t_eval[-1]),
        geometry.straight(params.n_links),
        method="BDF",
        t_eval=t_eval,
        rtol=TOL,
        atol=TOL,
    )
    wall = time.perf_counter() - t0
    x = geometry.point_at(sol.y.T, 0.5)[:, 0]
    return wall, x[-1] - x[-51], sol.nfev, sol.njev


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="N up to 200 only")
    args = ap.parse_args()
    print(
        f"# magfil core benchmark on {platform.processor() or platform.machine()}, Python {platform.python_version()}"
    )
    base = FilamentParams(sperm_number=2.5, m0_fraction=0.0, n_links=100)
    simulate(base.replace(n_links=10), periods=2)  # compile / load the numba kernels

    fast_s, fast_D, fast_nfev, fast_njev = time_fast(base)
    base_s, base_D, base_nfev, base_njev = time_baseline(base)
    print("\n## N = 100, Sp = 2.5, M0 = 0, 25 periods, rtol = atol = 1e-7\n")
    print("| path | wall [s] | D | rhs evals | Jacobians |")
    print("|---|---|---|---|---|")
    print(
        f"| fast (O(N) kernel, exact Jacobian, CVODE) | {fast_s:.3f} | {fast_D:.6f} | {fast_nfev} | {fast_njev} |"
    )
    print(
        f"| baseline (dense eqs. 5-7, solve_ivp BDF, FD Jacobian) | {base_s:.3f} | {base_D:.6f} | {base_nfev} | {base_njev} |"
    )
    print(f"\nspeed-up: {base_s / fast_s:.1f}x   |D_fast - D_baseline| = {abs(fast_D - base_D):.1e}")

    ns = [25, 50, 100, 200] if args.quick else [25, 50, 100, 200, 400, 800]
    print("\n## fast path: time to D against N\n")
    print("| N | wall [s] | D | rhs evals | Jacobians |")
    print("|---|---|---|---|---|")
    walls = []
    for n in ns:
        wall, D, nfev, njev = time_fast(base.replace(n_links=n), repeats=1 if n >= 400 else 3)
        walls.append(wall)
        print(f"| {n} | {wall:.3f} | {D:.6f} | {nfev} | {njev} |")
    slope = np.polyfit(np.log(ns), np.log(walls), 1)[0]
    tail = np.polyfit(np.log(ns[-3:]), np.log(walls[-3:]), 1)[0]
    print(f"\nfitted exponent wall ~ N^p: p = {slope:.2f} over all N, p = {tail:.2f} over the last three")


if __name__ == "__main__":
    main()
