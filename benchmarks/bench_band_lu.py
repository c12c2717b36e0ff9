"""Why magfil factorises its banded Newton systems with its own compiled LU.

``magfil.model.banded.band_lu`` is LAPACK's ``dgbtf2`` algorithm (partial pivoting, the
same band storage, transposed) compiled by numba with the band widths as constants. This
compares it with scipy's LAPACK ``dgbtrf`` on the same random band matrices with the
banded path's widths (KL = 6, KU = 7), at the sizes of N = 100 and N = 1000 links
(5 N + 5 unknowns), one BLAS thread. Both timings include the copy of the matrix that each
factorisation overwrites. Run: ``python benchmarks/bench_band_lu.py`` (~5 s).
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import time  # noqa: E402

import numpy as np  # noqa: E402
from scipy.linalg.lapack import dgbtrf, dgbtrs  # noqa: E402

from magfil.model import banded  # noqa: E402


def best_time(fn, repeats: int) -> float:
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def main() -> None:
    kl, ku = banded.KL, banded.KU
    print("| links | unknowns | banded.band_lu [us] | scipy dgbtrf [us] | dgbtrf / band_lu | same solution |")
    print("|---:|---:|---:|---:|---:|---|")
    for links in (100, 1000):
        n = banded.WIDTH * links + 5
        rng = np.random.default_rng(0)
        lapack = np.zeros((2 * kl + ku + 1, n))  # LAPACK band storage with room for fill-in
        lapack[kl:] = rng.normal(size=(kl + ku + 1, n))
        lapack[kl + ku] += 4.0  # a few pivots still swap
        ours = np.ascontiguousarray(lapack.T)  # banded.py's layout: a column is contiguous
        piv = np.zeros(n, dtype=np.int64)
        b = rng.normal(size=n)

        work = ours.copy()
        assert banded.band_lu(work, piv)
        x_ours = b.copy()
        banded.band_solve(work, piv, x_ours)
        lu, ipiv, info = dgbtrf(lapack.copy(), kl, ku)
        x_lapack, _ = dgbtrs(lu, kl, ku, b, ipiv)
        same = np.allclose(x_ours, x_lapack, rtol=1e-10, atol=1e-12)

        repeats = 300 if links < 1000 else 50
        t_ours = best_time(lambda a=ours, p=piv: banded.band_lu(a.copy(), p), repeats)
        t_lapack = best_time(lambda a=lapack: dgbtrf(a.copy(), kl, ku), repeats)
        print(
            f"| {links} | {n} | {t_ours * 1e6:.0f} | {t_lapack * 1e6:.0f} | {t_lapack / t_ours:.2f} | {same} |"
        )


if __name__ == "__main__":
    main()
