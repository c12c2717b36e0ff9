"""Compiled kernels of the regularised-Stokeslet slender body (:mod:`magfil.model.sbt`).

The filament is ``N`` straight links, link ``i`` from node ``x_i`` along ``t_i``
(length ``l = 1 / N``), normal ``n_i``. On every link the force density exerted on the
fluid is linear in arclength, three unknowns per link (centre-frame generalised force
``Q_i = (F_x, F_y, T_c)``)::

    f_i(s) = F_i / l + 12 T_c,i (s - l/2) n_i / l**3,      0 <= s <= l        (basis psi)

and the velocity it induces is the regularised Stokeslet integral (Cortez, Fauci &
Medovikov, Phys. Fluids 17, 031504 (2005), blob ``15 delta**4 / (8 pi (r**2 + delta**2)**(7/2))``)::

    8 pi mu u(x) = sum_j int_0^l S_delta(x - x_j - s t_j) f_j(s) ds,
    S_delta(r) = I (r**2 + 2 delta**2) / R**3 + r r^T / R**3,   R = sqrt(r**2 + delta**2).

Galerkin with the same basis (test functions ``psi``) gives the centre-frame mobility
``M (3N, 3N)``: ``P_c = (U_c, omega) = M Q`` with ``M_{ia, jb} = int int psi_a^i . S psi_b^j / (8 pi mu)``,
symmetric and positive definite (``S_delta`` is the Stokeslet smoothed by a positive blob).
The inner integral over link ``j`` is closed-form (:func:`segment_velocity`, the moments of
``1/R`` and ``1/R**3`` of Cortez, J. Comput. Phys. 375 (2018) for a straight segment); the
outer one is Gauss-Legendre on panels no longer than ``max(delta, gap)``.

The balance solve (:func:`solve_mobility`) never inverts ``M``: with the joint forces
``Lambda_k`` as unknowns the loads on the fluid are ``Q = Q0 - D^T Lambda`` (``Q0`` from the
applied torques and forces) and rigid joints require ``D M Q = c``, so

    (D M D^T) Lambda = D M Q0 - c,                                       (2(N-1) unknowns)

with ``D`` the sparse joint-compatibility map (velocity of link ``k-1``'s right end minus
link ``k``'s left end); ``c = 0`` except for a prescribed left end (row pair 0: ``-v0``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# Gauss-Legendre points per outer panel for a near pair (gap < l) and for far pairs.
NEAR_POINTS = 6
MID_POINTS = 4  # l <= gap < FAR_GAP l
FAR_POINTS = 3  # gap >= FAR_GAP l: the integrand is smooth on the scale of the gap
FAR_GAP = 4.0
VERY_FAR_POINTS = 2  # gap >= VERY_FAR_GAP l: 2 x 2 Gauss, error ~ (l / gap)**4 / 1e3 of the block
VERY_FAR_GAP = 16.0
MAX_PANELS = 64  # cap on the panels of one outer integral (a link ~64 delta long)
_GAUSS = {
    m: np.polynomial.legendre.leggauss(m) for m in (VERY_FAR_POINTS, FAR_POINTS, MID_POINTS, NEAR_POINTS)
}
GAUSS_X_VFAR, GAUSS_W_VFAR = _GAUSS[VERY_FAR_POINTS]
GAUSS_X_NEAR, GAUSS_W_NEAR = _GAUSS[NEAR_POINTS]
GAUSS_X_MID, GAUSS_W_MID = _GAUSS[MID_POINTS]
GAUSS_X_FAR, GAUSS_W_FAR = _GAUSS[FAR_POINTS]


@njit(cache=True)
def segment_velocity(px, py, x0, y0, tx, ty, ell, delta, out):
    """``8 pi mu`` times the velocity at ``(px, py)`` of the three basis densities of one link.

    Link from ``(x0, y0)`` along ``(tx, ty)``, length ``ell``. ``out (2, 3)``: column ``b``
    is the velocity of basis ``b`` (uniform x, uniform y, linear normal). With
    ``w = s - alpha`` (``alpha`` the projection of ``p - x0`` on ``t``), ``h**2 = d_perp**2
    + delta**2`` and ``R = sqrt(w**2 + h**2)`` the moments are closed-form::

        int dw/R = asinh(w/h),  int w dw/R = R,  int dw/R**3 = w/(h**2 R),
        int w dw/R**3 = -1/R,   int w**2 dw/R**3 = asinh(w/h) - w/R,   int w**3/R**3 = R + h**2/R.
    """
    dx = px - x0
    dy = py - y0
    alpha = dx * tx + dy * ty
    qx = dx - alpha * tx  # perpendicular offset p (r = p - w t)
    qy = dy - alpha * ty
    d2 = delta * delta
    h2 = qx * qx + qy * qy + d2
    h = math.sqrt(h2)
    wa = -alpha
    wb = ell - alpha
    ra = math.sqrt(wa * wa + h2)
    rb = math.sqrt(wb * wb + h2)
    l0 = math.asinh(wb / h) - math.asinh(wa / h)
    l1 = rb - ra
    i0 = wb / (h2 * rb) - wa / (h2 * ra)
    i1 = 1.0 / ra - 1.0 / rb
    i2 = l0 - (wb / rb - wa / ra)
    i3 = (rb + h2 / rb) - (ra + h2 / ra)
    nx, ny = -ty, tx
    # uniform density 1 / ell: S integrated with weight 1 (c0 = 1 / ell, c1 = 0)
    c0 = 1.0 / ell
    iso = c0 * (l0 + d2 * i0)
    a_pp = c0 * i0
    a_pt = c0 * i1
    a_tt = c0 * i2
    txx = iso + a_pp * qx * qx - 2.0 * a_pt * qx * tx + a_tt * tx * tx
    txy = a_pp * qx * qy - a_pt * (qx * ty + tx * qy) + a_tt * tx * ty
    tyy = iso + a_pp * qy * qy - 2.0 * a_pt * qy * ty + a_tt * ty * ty
    out[0, 0] = txx
    out[1, 0] = txy
    out[0, 1] = txy
    out[1, 1] = tyy
    # linear density 12 (s - l/2) / l**3 = c0 + c1 w along n
    c1 = 12.0 / (ell * ell * ell)
    c0 = c1 * (alpha - 0.5 * ell)
    iso = c0 * (l0 + d2 * i0) + c1 * (l1 + d2 * i1)
    a_pp = c0 * i0 + c1 * i1
    a_pt = c0 * i1 + c1 * i2
    a_tt = c0 * i2 + c1 * i3
    qn = qx * nx + qy * ny  # p . n (t . n = 0)
    out[0, 2] = iso * nx + a_pp * qx * qn - a_pt * tx * qn
    out[1, 2] = iso * ny + a_pp * qy * qn - a_pt * ty * qn


@njit(cache=True)
def _outer_rule(gap, ell, delta):
    """Points per panel and number of panels of the outer integral of a pair ``gap`` apart."""
    if gap >= FAR_GAP * ell:
        return FAR_POINTS, 1
    if gap >= ell:
        return MID_POINTS, 1
    scale = max(delta, gap)
    panels = int(math.ceil(ell / scale))
    return NEAR_POINTS, min(max(panels, 1), MAX_PANELS)


@njit(cache=True)
def _far_block(xi, yi, cti, sti, xj, yj, ctj, stj, ell, delta, gx, gw, block):
    """``block (3, 3)`` of a far pair by tensor Gauss (points ``gx``, weights ``gw`` on
    [-1, 1]) on both links of ``psi_a^i . S_delta psi_b^j`` (no closed form: the pair is
    ``>= FAR_GAP`` links apart)."""
    m = gx.shape[0]
    d2 = delta * delta
    nxi, nyi = -sti, cti
    nxj, nyj = -stj, ctj
    c_lin = 12.0 / (ell * ell * ell)
    for a in range(3):
        for b in range(3):
            block[a, b] = 0.0
    for p in range(m):
        s = 0.5 * ell * (gx[p] + 1.0)
        wp = 0.5 * ell * gw[p]
        px = xi + s * cti
        py = yi + s * sti
        li = c_lin * (s - 0.5 * ell)
        for q in range(m):
            u = 0.5 * ell * (gx[q] + 1.0)
            w = wp * 0.5 * ell * gw[q]
            rx = px - xj - u * ctj
            ry = py - yj - u * stj
            r2 = rx * rx + ry * ry
            big = r2 + d2
            inv3 = 1.0 / (big * math.sqrt(big))
            iso = (r2 + 2.0 * d2) * inv3
            sxx = iso + rx * rx * inv3
            sxy = rx * ry * inv3
            syy = iso + ry * ry * inv3
            lj = c_lin * (u - 0.5 * ell)
            # psi_b^j: e_x / l, e_y / l, lj n_j;  S psi_b
            vxn = sxx * nxj + sxy * nyj
            vyn = sxy * nxj + syy * nyj
            e = w / (ell * ell)
            block[0, 0] += e * sxx
            block[0, 1] += e * sxy
            block[1, 0] += e * sxy
            block[1, 1] += e * syy
            block[0, 2] += w / ell * lj * vxn
            block[1, 2] += w / ell * lj * vyn
            block[2, 0] += w / ell * li * (nxi * sxx + nyi * sxy)
            block[2, 1] += w / ell * li * (nxi * sxy + nyi * syy)
            block[2, 2] += w * li * lj * (nxi * vxn + nyi * vyn)


@njit(cache=True)
def assemble_mobility(theta, delta, inv8pimu, M):
    """Centre-frame mobility ``M (3N, 3N)`` of the chain of links at angles ``theta (N,)``
    from the origin; ``O(N**2)``."""
    n = theta.shape[0]
    ell = 1.0 / n
    xs = np.zeros(n + 1)
    ys = np.zeros(n + 1)
    for i in range(n):
        xs[i + 1] = xs[i] + ell * math.cos(theta[i])
        ys[i + 1] = ys[i] + ell * math.sin(theta[i])
    return segments_mobility(xs[:n].copy(), ys[:n].copy(), theta, ell, delta, inv8pimu, M)


@njit(cache=True)
def segments_mobility(xs, ys, theta, ell, delta, inv8pimu, M):
    """Centre-frame mobility ``M (3N, 3N)`` of ``N`` segments of length ``ell`` starting at
    ``(xs, ys) (N,)`` along ``theta (N,)`` (connected or not).

    Only blocks ``j >= i`` are integrated (outer on ``i``, closed-form inner on ``j``); the
    rest is their transpose, so ``M`` is exactly symmetric.
    """
    n = theta.shape[0]
    ct = np.cos(theta)
    st = np.sin(theta)
    vel = np.empty((2, 3))
    block = np.empty((3, 3))
    for i in range(n):
        cxi = xs[i] + 0.5 * ell * ct[i]
        cyi = ys[i] + 0.5 * ell * st[i]
        nxi, nyi = -st[i], ct[i]
        for j in range(i, n):
            cxj = xs[j] + 0.5 * ell * ct[j]
            cyj = ys[j] + 0.5 * ell * st[j]
            gap = max(0.0, math.hypot(cxi - cxj, cyi - cyj) - ell)
            m, panels = _outer_rule(gap, ell, delta)
            if m == FAR_POINTS:
                # Smooth on the link's scale: tensor Gauss of the plain kernel is cheaper
                # than the closed-form inner integral (same order of accuracy).
                if gap >= VERY_FAR_GAP * ell:
                    gx, gw = GAUSS_X_VFAR, GAUSS_W_VFAR
                else:
                    gx, gw = GAUSS_X_FAR, GAUSS_W_FAR
                _far_block(xs[i], ys[i], ct[i], st[i], xs[j], ys[j], ct[j], st[j], ell, delta, gx, gw, block)
                for a in range(3):
                    for b in range(3):
                        M[3 * i + a, 3 * j + b] = inv8pimu * block[a, b]
                        M[3 * j + b, 3 * i + a] = inv8pimu * block[a, b]
                continue
            if m == MID_POINTS:
                gx, gw = GAUSS_X_FAR, GAUSS_W_FAR
                gx, gw = GAUSS_X_MID, GAUSS_W_MID
            else:
                gx, gw = GAUSS_X_NEAR, GAUSS_W_NEAR
            for a in range(3):
                for b in range(3):
                    block[a, b] = 0.0
            width = ell / panels
            for p in range(panels):
                for k in range(m):
                    s = (p + 0.5 * (gx[k] + 1.0)) * width
                    wk = 0.5 * width * gw[k]
                    segment_velocity(
                        xs[i] + s * ct[i], ys[i] + s * st[i], xs[j], ys[j], ct[j], st[j], ell, delta, vel
                    )
                    # test functions psi_a(s): e_x / l, e_y / l, 12 (s - l/2) n_i / l**3
                    lin = 12.0 * (s - 0.5 * ell) / (ell * ell * ell)
                    for b in range(3):
                        block[0, b] += wk * vel[0, b] / ell
                        block[1, b] += wk * vel[1, b] / ell
                        block[2, b] += wk * lin * (nxi * vel[0, b] + nyi * vel[1, b])
            for a in range(3):
                for b in range(3):
                    M[3 * i + a, 3 * j + b] = inv8pimu * block[a, b]
                    M[3 * j + b, 3 * i + a] = inv8pimu * block[a, b]
    return M


@njit(cache=True)
def constraints(theta, prescribed):
    """Sparse ``D``: rows of ``(cols (rows, 4), vals (rows, 4))``, four entries each.

    Joint k = 1..N-1 (rows ``off + 2(k-1) + c``, ``c`` = x, y): velocity of link k-1's right
    end minus link k's left end, ``U_c,k-1 + (l/2) omega_k-1 n_k-1 - U_c,k + (l/2) omega_k n_k``.
    A prescribed left end adds rows 0, 1 (``off = 2``): ``-(U_c,0 - (l/2) omega_0 n_0)``.
    """
    n = theta.shape[0]
    ell = 1.0 / n
    off = 2 if prescribed else 0
    rows = 2 * (n - 1) + off
    cols = np.zeros((rows, 4), dtype=np.int64)
    vals = np.zeros((rows, 4))
    for c in range(2):
        if prescribed:
            cols[c, 0] = c
            vals[c, 0] = -1.0
            cols[c, 1] = 2
            vals[c, 1] = 0.5 * ell * (-math.sin(theta[0]) if c == 0 else math.cos(theta[0]))
        for k in range(1, n):
            row = off + 2 * (k - 1) + c
            na = -math.sin(theta[k - 1]) if c == 0 else math.cos(theta[k - 1])
            nb = -math.sin(theta[k]) if c == 0 else math.cos(theta[k])
            cols[row, 0] = 3 * (k - 1) + c
            vals[row, 0] = 1.0
            cols[row, 1] = 3 * (k - 1) + 2
            vals[row, 1] = 0.5 * ell * na
            cols[row, 2] = 3 * k + c
            vals[row, 2] = -1.0
            cols[row, 3] = 3 * k + 2
            vals[row, 3] = 0.5 * ell * nb
    return cols, vals


@njit(cache=True)
def _times_dt(A, cols, vals):
    """``A D^T`` for a symmetric ``A (3N, 3N)``: ``(3N, rows)``, built from rows of ``A``."""
    out = np.zeros((cols.shape[0], A.shape[1]))  # (D A)^T = A D^T for symmetric A
    for r in range(cols.shape[0]):
        for e in range(4):
            v = vals[r, e]
            if v != 0.0:
                c = cols[r, e]
                for i in range(A.shape[1]):
                    out[r, i] += v * A[c, i]
    return np.ascontiguousarray(out.T)


@njit(cache=True)
def _d_times(cols, vals, B):
    """``D B`` for ``B (3N, k)``: ``(rows, k)``."""
    out = np.zeros((cols.shape[0], B.shape[1]))
    for r in range(cols.shape[0]):
        for e in range(4):
            v = vals[r, e]
            if v != 0.0:
                c = cols[r, e]
                for j in range(B.shape[1]):
                    out[r, j] += v * B[c, j]
    return out


@njit(cache=True, fastmath=True)
def _cho_solve(L, B):
    """``(L L^T)^{-1} B`` for lower-triangular ``L (m, m)`` and ``B (m, k)``; ``O(m**2 k)``."""
    m, k = B.shape
    Y = B.copy()
    for j in range(k):
        for i in range(m):
            s = Y[i, j]
            for p in range(i):
                s -= L[i, p] * Y[p, j]
            Y[i, j] = s / L[i, i]
        for i in range(m - 1, -1, -1):
            s = Y[i, j]
            for p in range(i + 1, m):
                s -= L[p, i] * Y[p, j]
            Y[i, j] = s / L[i, i]
    return Y


@njit(cache=True, fastmath=True)
def _cholesky(S):
    """Lower factor of the SPD ``S (m, m)``, in plain loops: no BLAS call, so no BLAS
    threads (which, oversubscribed on a shared machine, made a 198 x 198 factorisation cost
    10-15 ms instead of 0.2); row-wise dot products, vectorised (``fastmath`` lets the
    compiler reorder the sums)."""
    m = S.shape[0]
    L = np.zeros((m, m))
    for i in range(m):
        for j in range(i + 1):
            s = S[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            if i == j:
                if s <= 0.0:
                    raise np.linalg.LinAlgError("D M D^T is not positive definite")
                L[i, i] = math.sqrt(s)
            else:
                L[i, j] = s / L[j, j]
    return L


@njit(cache=True, fastmath=True)
def _matmul(A, B):
    """``A B`` for ``A (m, k)``, ``B (k, p)`` in loops (no BLAS threads, see :func:`_cholesky`)."""
    m, k = A.shape
    p = B.shape[1]
    out = np.zeros((m, p))
    if p == 1:  # a matrix-vector product: row-wise dot products, vectorised
        for i in range(m):
            acc = 0.0
            for q in range(k):
                acc += A[i, q] * B[q, 0]
            out[i, 0] = acc
        return out
    for i in range(m):
        for q in range(k):
            a = A[i, q]
            if a != 0.0:
                for c in range(p):
                    out[i, c] += a * B[q, c]
    return out


@njit(cache=True)
def _applied_loads(theta, tau, force):
    """``Q0 (3N, 1)``: the applied loads carried to the fluid if no joint force acted, centre frame.

    A force ``f_i`` at the left node has the moment ``-(l/2) n_i . f_i`` about the centre.
    """
    n = theta.shape[0]
    ell = 1.0 / n
    q0 = np.empty((3 * n, 1))
    for i in range(n):
        nx, ny = -math.sin(theta[i]), math.cos(theta[i])
        q0[3 * i, 0] = force[i, 0]
        q0[3 * i + 1, 0] = force[i, 1]
        q0[3 * i + 2, 0] = tau[i] - 0.5 * ell * (nx * force[i, 0] + ny * force[i, 1])
    return q0


@njit(cache=True)
def solve_mobility(theta, delta, inv8pimu, tau, force, prescribed, v0):
    """Applied torques ``tau (N,)`` and forces ``force (N, 2)`` -> ``v1 (2,)``, ``omega (N,)``,
    joint forces ``lam (N+1, 2)`` (``lam[0]`` the reaction of a prescribed end, else 0).

    Also returns ``M``, ``D`` (sparse) and the Cholesky factor ``L`` of ``D M D^T`` for reuse.
    """
    n = theta.shape[0]
    ell = 1.0 / n
    M = assemble_mobility(theta, delta, inv8pimu, np.empty((3 * n, 3 * n)))
    cols, vals = constraints(theta, prescribed)
    MDt = _times_dt(M, cols, vals)
    L = _cholesky(_d_times(cols, vals, MDt))
    q0 = _applied_loads(theta, tau, force)
    mq0 = _matmul(M, q0)
    rhs = _d_times(cols, vals, mq0)
    if prescribed:
        rhs[0, 0] += v0[0]
        rhs[1, 0] += v0[1]
    lam_vec = _cho_solve(L, rhs)
    pc = mq0 - _matmul(MDt, lam_vec)
    omega = np.empty(n)
    for i in range(n):
        omega[i] = pc[3 * i + 2, 0]
    v1 = np.empty(2)
    v1[0] = pc[0, 0] + 0.5 * ell * omega[0] * math.sin(theta[0])
    v1[1] = pc[1, 0] - 0.5 * ell * omega[0] * math.cos(theta[0])
    lam = np.zeros((n + 1, 2))
    off = 2 if prescribed else 0
    if prescribed:
        lam[0, 0] = lam_vec[0, 0]
        lam[0, 1] = lam_vec[1, 0]
    for k in range(1, n):
        lam[k, 0] = lam_vec[off + 2 * (k - 1), 0]
        lam[k, 1] = lam_vec[off + 2 * (k - 1) + 1, 0]
    return v1, omega, lam, M, MDt, cols, vals, L


@njit(cache=True)
def frozen_jacobian(theta, delta, inv8pimu, tau, force, dtau, dforce, prescribed, v0):
    """``d(v1, omega)/dy`` with the hydrodynamics frozen at ``theta``: ``(N+2, N+2)``.

    Differentiates only the applied loads (springs, magnets: the stiff part, seed eq. 8)
    through the mobility solve; the derivative of ``M`` and ``D`` with the shape, which
    multiplies the velocities and is not stiff, is left out. ``dtau (N, N+2)``,
    ``dforce (N, 2, N+2)``.
    """
    n = theta.shape[0]
    _, _, _, M, MDt, cols, vals, L = solve_mobility(theta, delta, inv8pimu, tau, force, prescribed, v0)
    ell = 1.0 / n
    dq0 = np.empty((3 * n, n + 2))
    for i in range(n):
        nx, ny = -math.sin(theta[i]), math.cos(theta[i])
        for c in range(n + 2):
            dq0[3 * i, c] = dforce[i, 0, c]
            dq0[3 * i + 1, c] = dforce[i, 1, c]
            dq0[3 * i + 2, c] = dtau[i, c] - 0.5 * ell * (nx * dforce[i, 0, c] + ny * dforce[i, 1, c])
    mdq = _matmul(M, dq0)
    dlam = _cho_solve(L, _d_times(cols, vals, mdq))
    dpc = mdq - _matmul(MDt, dlam)
    J = np.empty((n + 2, n + 2))
    for c in range(n + 2):
        J[0, c] = dpc[0, c] + 0.5 * ell * dpc[2, c] * math.sin(theta[0])
        J[1, c] = dpc[1, c] - 0.5 * ell * dpc[2, c] * math.cos(theta[0])
        for i in range(n):
            J[2 + i, c] = dpc[3 * i + 2, c]
    return J


@njit(cache=True, inline="always")
def _node_to_link(xs, ys, k, j, ell):
    """Distance from node ``k`` to link ``j`` (the segment from node ``j`` to ``j + 1``)."""
    ex = xs[j + 1] - xs[j]
    ey = ys[j + 1] - ys[j]
    u = ((xs[k] - xs[j]) * ex + (ys[k] - ys[j]) * ey) / (ell * ell)
    u = min(1.0, max(0.0, u))
    return math.hypot(xs[k] - xs[j] - u * ex, ys[k] - ys[j] - u * ey)


@njit(cache=True)
def min_self_distance(states, min_arc):
    """Closest approach ``(T,)`` of points of the centreline at least ``min_arc`` apart in
    arclength, per sample of ``states (T, N+2)`` (links as segments; node-to-segment).

    Exact, with pruning: each sample starts from the distance of the previous sample's
    closest pair, and a pair whose node lies farther than ``best + l`` from the link's
    left node is skipped (every point of a link is within ``l`` of that node).
    """
    t_count = states.shape[0]
    n = states.shape[1] - 2
    ell = 1.0 / n
    out = np.empty(t_count)
    xs = np.empty(n + 1)
    ys = np.empty(n + 1)
    pair_k, pair_j = -1, -1
    for t in range(t_count):
        xs[0] = states[t, 0]
        ys[0] = states[t, 1]
        for i in range(n):
            xs[i + 1] = xs[i] + ell * math.cos(states[t, 2 + i])
            ys[i + 1] = ys[i] + ell * math.sin(states[t, 2 + i])
        best = np.inf if pair_k < 0 else _node_to_link(xs, ys, pair_k, pair_j, ell)
        for k in range(n + 1):  # node k at s = k l
            for j in range(n):  # link j spans [j l, (j + 1) l]
                gap = max(j * ell - k * ell, k * ell - (j + 1) * ell)
                if gap < min_arc - 1e-12:
                    continue
                dx, dy = xs[k] - xs[j], ys[k] - ys[j]
                reach = best + 1.000001 * ell  # the margin covers rounding
                if dx * dx + dy * dy > reach * reach:
                    continue
                d = _node_to_link(xs, ys, k, j, ell)
                if d < best:
                    best, pair_k, pair_j = d, k, j
        out[t] = best
    return out
