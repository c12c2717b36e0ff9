"""The blocked dense LU (magfil.dense_lu) against SUNDIALS' own, alone and inside a run.

Run: ``python benchmarks/bench_dense_lu.py`` (~1 minute). Prints, for each size, the time
of one factorisation of a Newton-like matrix by SUNDIALS' ``denseGETRF`` and by
:func:`magfil.dense_lu.lu_factor` (best of several repeats, one core), and the time of a
whole 25-period seed run with SUNDIALS' solver and with ours in its slots, as a ratio
measured in this process; the runs must be the same step for step (identical states).
This is what sets ``magfil.native.LU_FROM_SIZE``. Last, the paper's point with LAPACK's
``dgetrf`` (SUNDIALS' ``SUNLinSol_LapackDense``, OpenBLAS) in place of either: the same
matrices factorised with other rounding, which shows how far D at the default tolerance
moves with the last bits of the Newton corrections alone.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import ctypes  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from magfil import FilamentParams, native, simulate  # noqa: E402
from magfil.dense_lu import lu_factor  # noqa: E402


def best_of(fn, repeats: int, rounds: int = 5) -> float:
    best = np.inf
    for _ in range(rounds):
        t0 = time.perf_counter()
        for _ in range(repeats):
            fn()
        best = min(best, (time.perf_counter() - t0) / repeats)
    return best


def factorisations() -> None:
    core = native._LIBS["core"]
    getrf = core.SUNDlsMat_denseGETRF
    getrf.restype = ctypes.c_long
    print("| size N + 2 | SUNDIALS denseGETRF [us] | magfil.dense_lu [us] | ratio |")
    print("|---|---|---|---|")
    rng = np.random.default_rng(0)
    for n in (12, 22, 42, 52, 82, 102, 152, 198):
        m = np.eye(n) - 0.05 * (0.3 * rng.standard_normal((n, n)) - np.diag(rng.uniform(0.0, 50.0, n)))
        start = np.array(m.T, order="C")
        a = start.copy()
        cols = (ctypes.c_void_p * n)(*[a.ctypes.data + 8 * n * j for j in range(n)])
        piv = (ctypes.c_int * n)()
        flat, ours_piv = start.ravel().copy(), np.zeros(n, dtype=np.int32)
        reps = max(200, int(3e7 / n**3))

        def theirs(a=a, start=start, cols=cols, piv=piv, n=n):
            a[:] = start
            getrf(cols, n, n, piv)

        def ours(flat=flat, start=start, p=ours_piv, n=n):
            flat[:] = start.ravel()
            lu_factor(flat, n, p)

        ours()
        t_theirs, t_ours = best_of(theirs, reps), best_of(ours, reps)
        print(f"| {n} | {t_theirs * 1e6:.1f} | {t_ours * 1e6:.1f} | {t_ours / t_theirs:.2f} |")


def runs() -> None:
    print()
    print("| N | run, SUNDIALS' LU [s] | run, magfil.dense_lu [s] | ratio | identical states |")
    print("|---|---|---|---|---|")
    saved = native.LU_FROM_SIZE
    try:
        for n in (20, 40, 60, 80, 100, 150):
            params = FilamentParams(sperm_number=2.5, m0_fraction=0.0, n_links=n)
            times, results = [], []
            for threshold in (10**9, 0):
                native.LU_FROM_SIZE = threshold
                simulate(params, periods=2)
                best, run = np.inf, None
                for _ in range(5):
                    t0 = time.perf_counter()
                    run = simulate(params)
                    best = min(best, time.perf_counter() - t0)
                times.append(best)
                results.append(run)
            same = np.array_equal(results[0].states, results[1].states)
            print(f"| {n} | {times[0]:.3f} | {times[1]:.3f} | {times[1] / times[0]:.2f} | {same} |")
    finally:
        native.LU_FROM_SIZE = saved


def lapack_rounding() -> None:
    import glob

    libs = os.path.dirname(native._LIBS["core"]._name)
    found = glob.glob(os.path.join(libs, "libsundials_sunlinsollapackdense-*.so*"))
    if not found:
        print("\n(LAPACK dense solver not in this SUNDIALS build: skipped)")
        return
    lapack = ctypes.CDLL(found[0], mode=ctypes.RTLD_GLOBAL).SUNLinSol_LapackDense
    lapack.restype, lapack.argtypes = ctypes.c_void_p, [ctypes.c_void_p] * 3
    params = FilamentParams(sperm_number=2.5, m0_fraction=0.0, n_links=100)
    ours = simulate(params)
    saved, lu_from = native._CALLS["ls_new"], native.LU_FROM_SIZE
    native._CALLS["ls_new"], native.LU_FROM_SIZE = lapack, 10**9  # LAPACK's own setup and solve
    try:
        theirs = simulate(params)
    finally:
        native._CALLS["ls_new"], native.LU_FROM_SIZE = saved, lu_from
    print("\n| paper's point, N = 100 | D | rhs evals | Jacobians |")
    print("|---|---|---|---|")
    for label, run in (
        ("magfil.dense_lu (= SUNDIALS' LU, bit for bit)", ours),
        ("LAPACK dgetrf (OpenBLAS)", theirs),
    ):
        print(f"| {label} | {run.displacement_per_cycle():.10f} | {run.nfev} | {run.njev} |")
    dd = theirs.displacement_per_cycle() - ours.displacement_per_cycle()
    print(f"\nD moves by {dd:.2e} with the rounding of the LU alone (rtol = atol = 1e-7)")


if __name__ == "__main__":
    print(f"load average at start: {os.getloadavg()[0]:.2f}")
    factorisations()
    runs()
    lapack_rounding()
    print(f"load average at the end: {os.getloadavg()[0]:.2f}")
