"""Dense LU with partial pivoting, bit for bit SUNDIALS' own, in about half its time.

CVODE spends most of a seed run at ``N = 100`` refactorising its dense Newton matrix
``I - gamma J`` (~1340 times in 25 periods). SUNDIALS' dense solver (``denseGETRF`` /
``denseGETRS``) is the textbook right-looking elimination, column by column: pick the
largest pivot, swap whole rows, scale the column below the pivot by the pivot's
*reciprocal*, subtract ``a_kj`` times that column from every later column. Its results
decide CVODE's step sizes, and at the default tolerance the run is sensitive to them: a
LAPACK ``dgetrf`` of the same matrices differs in the last bits, takes 5 % more steps and
moves ``D`` by 1.3e-6 (measured at the paper's point). So a faster factorisation must make
the *same* floating-point operations in the same order on each entry.

:func:`lu_factor` does. It works in panels of four columns: each panel is eliminated as
above (whole-row swaps included), then every later column receives the panel's four
updates in one pass, ``((((a_ij - u_0 l_i0) - u_1 l_i1) - u_2 l_i2) - u_3 l_i3)``: per
entry the same products and subtractions, in the same order, each rounded (numba does
not contract them into fused multiply-adds without ``fastmath``), so the factors and the
pivots are identical, while each column is read and written once per panel instead of
four times, in vector registers. A zero ``u_k`` makes SUNDIALS skip that update (it
never forms ``0 * inf``); such a column takes the unfused route. :func:`lu_solve` is the
same forward and back substitution as ``denseGETRS``, blocked the same way. ``tests/test_dense_lu.py`` compares
both with the SUNDIALS functions bit for bit.

Storage is SUNDIALS' dense matrix: column-major, column ``j`` at ``a[j n : (j + 1) n]``.
Loop counters are unsigned so that numba emits no negative-index wraparound and LLVM
vectorises the inner loops.
"""

from __future__ import annotations

import numpy as np
from numba import njit, uint64

PANEL = 4


@njit(boundscheck=False, inline="always")
def _axpy(cj, ck, lo, hi, akj):
    """``cj[lo:hi] -= akj * ck[lo:hi]``, entry by entry."""
    for i in range(uint64(lo), uint64(hi)):
        cj[i] = cj[i] - akj * ck[i]


@njit(boundscheck=False, inline="always")
def _axpy4(cj, c0, c1, c2, c3, lo, hi, u0, u1, u2, u3):
    """Four column updates of :func:`_axpy` fused per entry, in their order."""
    for i in range(uint64(lo), uint64(hi)):
        cj[i] = (((cj[i] - u0 * c0[i]) - u1 * c1[i]) - u2 * c2[i]) - u3 * c3[i]


@njit(boundscheck=False, cache=True)
def _eliminate_panel(a, n, piv, k0, k1):
    """Pivot, swap, scale and update columns ``k0 .. k1 - 1`` among themselves.

    Returns ``k + 1`` for a zero pivot in column ``k`` (SUNDIALS' convention), else 0.
    """
    for k in range(k0, k1):
        ck = a[k * n : (k + 1) * n]
        # SUNDIALS' scan keeps the first row of the largest |a_ik| (a NaN never wins, and a
        # NaN on the diagonal keeps row k): the largest first, then where it first occurs
        largest = abs(ck[k])
        for i in range(uint64(k + 1), uint64(n)):
            size = abs(ck[i])
            if size > largest:
                largest = size
        pivot_row = k
        if largest > abs(ck[k]):
            for i in range(k + 1, n):
                if abs(ck[i]) == largest:
                    pivot_row = i
                    break
        piv[k] = pivot_row
        if ck[pivot_row] == 0.0:
            return k + 1
        if pivot_row != k:  # the whole row: the factored columns' multipliers too
            for j in range(n):
                held = a[j * n + pivot_row]
                a[j * n + pivot_row] = a[j * n + k]
                a[j * n + k] = held
        mult = 1.0 / ck[k]
        for i in range(uint64(k + 1), uint64(n)):
            ck[i] = ck[i] * mult
        for j in range(k + 1, k1):
            cj = a[j * n : (j + 1) * n]
            akj = cj[k]
            if akj != 0.0:
                _axpy(cj, ck, k + 1, n, akj)
    return 0


@njit(boundscheck=False, cache=True)
def lu_factor(a, n, piv):
    """Factorise the column-major ``n x n`` matrix ``a`` (flat) in place: ``P A = L U``.

    ``piv`` (``n``, int32) receives the pivot rows. Returns 0, or ``k + 1`` when column
    ``k`` has no non-zero pivot (the factorisation stops there, as SUNDIALS').
    """
    for k0 in range(0, n, PANEL):
        k1 = min(k0 + PANEL, n)
        failed = _eliminate_panel(a, n, piv, k0, k1)
        if failed:
            return failed
        if k1 - k0 < PANEL:  # the last, narrow panel: nothing lies right of it
            continue
        c0 = a[k0 * n : (k0 + 1) * n]
        c1 = a[(k0 + 1) * n : (k0 + 2) * n]
        c2 = a[(k0 + 2) * n : (k0 + 3) * n]
        c3 = a[(k0 + 3) * n : (k0 + 4) * n]
        l10, l20, l30 = c0[k0 + 1], c0[k0 + 2], c0[k0 + 3]  # the panel's unit lower triangle
        l21, l31, l32 = c1[k0 + 2], c1[k0 + 3], c2[k0 + 3]
        for j in range(k1, n):
            cj = a[j * n : (j + 1) * n]
            # the panel's own rows, in elimination order, in registers
            u0, u1, u2, u3 = cj[k0], cj[k0 + 1], cj[k0 + 2], cj[k0 + 3]
            if u0 != 0.0:
                u1 = u1 - u0 * l10
                u2 = u2 - u0 * l20
                u3 = u3 - u0 * l30
            if u1 != 0.0:
                u2 = u2 - u1 * l21
                u3 = u3 - u1 * l31
            if u2 != 0.0:
                u3 = u3 - u2 * l32
            cj[k0 + 1], cj[k0 + 2], cj[k0 + 3] = u1, u2, u3
            if u0 != 0.0 and u1 != 0.0 and u2 != 0.0 and u3 != 0.0:
                _axpy4(cj, c0, c1, c2, c3, k1, n, u0, u1, u2, u3)
            else:  # SUNDIALS skips a zero multiplier's update: so do we
                for k in range(k0, k1):
                    akj = cj[k]
                    if akj != 0.0:
                        _axpy(cj, a[k * n : (k + 1) * n], k1, n, akj)
    return 0


@njit(boundscheck=False, cache=True)
def lu_solve(a, n, piv, b):
    """Solve ``A x = b`` in place with the factors of :func:`lu_factor`.

    SUNDIALS' ``denseGETRS``: the row swaps, then forward substitution with the unit lower
    triangle column by column, then back substitution from the right. Four columns are
    applied per pass over ``b``, each entry receiving their subtractions in the same order.
    """
    for k in range(n):
        pk = piv[k]
        if pk != k:
            held = b[k]
            b[k] = b[pk]
            b[pk] = held
    k = 0  # L y = P b
    while k + 4 <= n - 1:
        c0, c1 = a[k * n : (k + 1) * n], a[(k + 1) * n : (k + 2) * n]
        c2, c3 = a[(k + 2) * n : (k + 3) * n], a[(k + 3) * n : (k + 4) * n]
        b0 = b[k]
        b1 = b[k + 1] - c0[k + 1] * b0
        b2 = (b[k + 2] - c0[k + 2] * b0) - c1[k + 2] * b1
        b3 = ((b[k + 3] - c0[k + 3] * b0) - c1[k + 3] * b1) - c2[k + 3] * b2
        b[k + 1], b[k + 2], b[k + 3] = b1, b2, b3
        for i in range(uint64(k + 4), uint64(n)):
            b[i] = (((b[i] - c0[i] * b0) - c1[i] * b1) - c2[i] * b2) - c3[i] * b3
        k += 4
    while k < n - 1:
        _axpy(b, a[k * n : (k + 1) * n], k + 1, n, b[k])
        k += 1
    k = n - 1  # U x = y
    while k - 3 >= 1:
        c0, c1 = a[k * n : (k + 1) * n], a[(k - 1) * n : k * n]
        c2, c3 = a[(k - 2) * n : (k - 1) * n], a[(k - 3) * n : (k - 2) * n]
        b0 = b[k] / c0[k]
        b1 = (b[k - 1] - c0[k - 1] * b0) / c1[k - 1]
        b2 = ((b[k - 2] - c0[k - 2] * b0) - c1[k - 2] * b1) / c2[k - 2]
        b3 = (((b[k - 3] - c0[k - 3] * b0) - c1[k - 3] * b1) - c2[k - 3] * b2) / c3[k - 3]
        b[k], b[k - 1], b[k - 2], b[k - 3] = b0, b1, b2, b3
        for i in range(uint64(0), uint64(k - 3)):
            b[i] = (((b[i] - c0[i] * b0) - c1[i] * b1) - c2[i] * b2) - c3[i] * b3
        k -= 4
    while k > 0:
        ck = a[k * n : (k + 1) * n]
        b[k] = b[k] / ck[k]
        _axpy(b, ck, 0, k, b[k])
        k -= 1
    b[0] = b[0] / a[0]


@njit(boundscheck=False, cache=True)
def lu_solve_blocks(a, n, piv, b, blocks):
    """:func:`lu_solve` for each of ``blocks`` right-hand sides stored one after another in
    ``b`` (``blocks * n``, in place): a block-diagonal system with the same ``n x n`` block,
    such as the Newton systems of a variational integration (``orbit.shooting.BlockNewton``)."""
    for j in range(blocks):
        lu_solve(a, n, piv, b[j * n : (j + 1) * n])


@njit(boundscheck=False, cache=True)
def lu_solve_many(a, n, piv, b, blocks):
    """:func:`lu_solve_blocks`, bit for bit, with the loops turned: each row operation of the
    substitutions is applied to all ``blocks`` right-hand sides in one pass over a transposed
    copy, whose contiguous rows LLVM vectorises (a block at a time, the substitutions' short
    inner loops and their dependence on the entry just computed do not). Per entry the same
    subtractions and divisions in the same order as :func:`lu_solve`, so the same result; it
    pays where there are many blocks (the variational equation's ``N + 1``)."""
    x = np.empty((n, blocks))
    for j in range(blocks):
        for i in range(n):
            x[i, j] = b[j * n + i]
    for k in range(n):
        pk = piv[k]
        if pk != k:
            for j in range(uint64(blocks)):
                held = x[k, j]
                x[k, j] = x[pk, j]
                x[pk, j] = held
    for k in range(n - 1):  # L y = P b, column by column
        column, xk = a[k * n : (k + 1) * n], x[k]
        for i in range(k + 1, n):
            lik, xi = column[i], x[i]
            for j in range(uint64(blocks)):
                xi[j] = xi[j] - lik * xk[j]
    for k in range(n - 1, 0, -1):  # U x = y, from the right
        column, xk = a[k * n : (k + 1) * n], x[k]
        ukk = column[k]
        for j in range(uint64(blocks)):
            xk[j] = xk[j] / ukk
        for i in range(k):
            uik, xi = column[i], x[i]
            for j in range(uint64(blocks)):
                xi[j] = xi[j] - uik * xk[j]
    for j in range(uint64(blocks)):
        x[0, j] = x[0, j] / a[0]
    for j in range(blocks):
        for i in range(n):
            b[j * n + i] = x[i, j]
