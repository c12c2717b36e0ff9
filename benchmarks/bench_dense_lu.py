"""The blocked dense LU (magfil.dense_lu) against SUNDIALS' own, alone and inside a run;
the batched balance solves (magfil.model.batched) against one solve at a time.

Run: ``python benchmarks/bench_dense_lu.py`` (~1 minute). Prints, for each size, the time
of one factorisation of a Newton-like matrix by SUNDIALS' ``denseGETRF`` and by
:func:`magfil.dense_lu.lu_factor` (best of several repeats, one core), and the time of a
whole 25-period seed run with SUNDIALS' solver and with ours in its slots (best of 7, interleaved), as a ratio
measured in this process; the runs must be the same step for step (identical states).
This is what sets ``magfil.native.LU_FROM_SIZE``. Then the Jacobian's columns and the
midpoint velocities of D's quadrature, eight problems at a time, against a compiled loop
of one solve each (the references of ``tests/test_dense_lu.py``). Last, the paper's point with LAPACK's
``dgetrf`` (SUNDIALS' ``SUNLinSol_LapackDense``, OpenBLAS) in place of either: the same
matrices factorised with other rounding, which shows how far D at the default tolerance
moves with the last bits of the Newton corrections alone. Also: the variational equation's
block solve (``N + 1`` right-hand sides of one LU), :func:`magfil.dense_lu.lu_solve_many`
against :func:`magfil.dense_lu.lu_solve_blocks`, which it equals bit for bit.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import ctypes  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
from numba import njit  # noqa: E402

from magfil import FilamentModel, FilamentParams, native, simulate  # noqa: E402
from magfil.dense_lu import lu_factor, lu_solve_blocks, lu_solve_many  # noqa: E402
from magfil.model import batched, kernels, mobility  # noqa: E402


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
        for n in (20, 40, 50, 60, 80, 100, 150):
            params = FilamentParams(sperm_number=2.5, m0_fraction=0.0, n_links=n)
            times, results = [np.inf, np.inf], [None, None]
            for threshold in (10**9, 0):  # warm both
                native.LU_FROM_SIZE = threshold
                simulate(params, periods=2)
            for _ in range(7):  # interleaved, so that a change of the machine's speed hits both
                for which, threshold in enumerate((10**9, 0)):
                    native.LU_FROM_SIZE = threshold
                    t0 = time.perf_counter()
                    run = simulate(params)
                    wall = time.perf_counter() - t0
                    if wall < times[which]:
                        times[which], results[which] = wall, run
            same = np.array_equal(results[0].states, results[1].states)
            print(f"| {n} | {times[0]:.3f} | {times[1]:.3f} | {times[1] / times[0]:.2f} | {same} |")
    finally:
        native.LU_FROM_SIZE = saved


@njit(cache=True)
def _midpoints_one_by_one(states, k, xi_perp, xi_par, links, strengths, b, out):
    n = states.shape[1] - 2
    ell, half, rate = 1.0 / n, n // 2, np.empty(n + 2)
    for r in range(states.shape[0]):
        y = states[r]
        kernels.seed_rhs(y, k, xi_perp, xi_par, links, strengths, b[r, 0], b[r, 1], False, np.zeros(2), rate)
        ux, uy = rate[0], rate[1]
        for i in range(half):
            ux -= ell * rate[2 + i] * np.sin(y[2 + i])
            uy += ell * rate[2 + i] * np.cos(y[2 + i])
        out[r, 0], out[r, 1] = ux, uy


def batched_solves() -> None:
    params = FilamentParams(sperm_number=2.5, m0_fraction=0.0, n_links=100)
    run = simulate(params, periods=3)
    model, n = FilamentModel.from_params(params), params.n_links
    f, rng = model.fused, np.random.default_rng(0)
    theta = run.states[-1, 2:].copy()
    ct, st, K, g, d, *_ = mobility._base_solve(
        theta, f.xi_perp, f.xi_par, rng.standard_normal(n), np.zeros((n, 2)), False, np.zeros(2)
    )
    loads = (
        rng.standard_normal((n, 2)),
        rng.standard_normal(n),
        rng.standard_normal((n, 2)),
        rng.standard_normal((n, n + 2)),
        rng.standard_normal((n, 2, n + 2)),
    )
    J1, J2 = np.empty((n + 2, n + 2)), np.empty((n + 2, n + 2))
    one = best_of(
        lambda: mobility.jacobian_columns_one_by_one(ct, st, 1.0 / n, K, g, d, *loads, False, J1), 200
    )
    eight = best_of(lambda: batched.jacobian_columns(ct, st, 1.0 / n, K, g, d, *loads, False, J2), 200)
    print("\n| N = 100 | one solve at a time [us] | eight at a time [us] | ratio | identical |")
    print("|---|---|---|---|---|")
    print(
        f"| Jacobian columns (102 load solves) | {one * 1e6:.0f} | {eight * 1e6:.0f} | {eight / one:.2f} | {np.array_equal(J1, J2)} |"
    )
    states, b = run.states, np.column_stack([np.ones(len(run.times)), np.sin(run.times)])
    u1, u2 = np.empty((len(states), 2)), np.empty((len(states), 2))
    args = (model.spring_constant, f.xi_perp, f.xi_par, f.links, f.strengths, b)
    held, v0 = np.zeros(len(states), dtype=bool), np.zeros((len(states), 2))
    one = best_of(lambda: _midpoints_one_by_one(states, *args, u1), 10) / len(states)
    eight = best_of(lambda: kernels.midpoint_velocities(states, *args, held, v0, u2), 10) / len(states)
    print(
        f"| midpoint velocity, per state ({len(states)} states) | {one * 1e6:.2f} | {eight * 1e6:.2f} | {eight / one:.2f} | {np.array_equal(u1, u2)} |"
    )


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


def block_solves() -> None:
    """The variational equation's Newton solves: ``N + 1`` blocks of ``N + 2`` with one LU."""
    print("\n| N | blocks | lu_solve_blocks [us] | lu_solve_many [us] | ratio | identical |")
    print("|---|---|---|---|---|---|")
    rng = np.random.default_rng(5)
    for n_links in (10, 20, 30, 39):
        n, blocks = n_links + 2, n_links + 1
        a = np.array((np.eye(n) + 0.3 * rng.standard_normal((n, n))).T, order="C").ravel()
        piv = np.zeros(n, dtype=np.int32)
        lu_factor(a, n, piv)
        rhs = rng.standard_normal(n * blocks)
        outs = [rhs.copy(), rhs.copy()]
        lu_solve_blocks(a, n, piv, outs[0], blocks)
        lu_solve_many(a, n, piv, outs[1], blocks)
        args = (a, n, piv, rhs.copy(), blocks)
        t_blocks = best_of(lambda args=args: lu_solve_blocks(*args), 2000)
        t_many = best_of(lambda args=args: lu_solve_many(*args), 2000)
        same = np.array_equal(outs[0], outs[1])
        print(
            f"| {n_links} | {blocks} | {t_blocks * 1e6:.1f} | {t_many * 1e6:.1f} | {t_many / t_blocks:.2f} | {same} |"
        )


if __name__ == "__main__":
    print(f"load average at start: {os.getloadavg()[0]:.2f}")
    block_solves()
    factorisations()
    runs()
    batched_solves()
    lapack_rounding()
    print(f"load average at the end: {os.getloadavg()[0]:.2f}")
