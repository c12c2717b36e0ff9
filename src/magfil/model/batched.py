"""The balance solved for eight problems at a time: the Jacobian's columns, the midpoint
velocities of many states.

One solve of the balance (:func:`magfil.model.mobility._factorize` and
:func:`~magfil.model.mobility._solve_loads`) is a chain of dependent divisions from the
right end to the left and back, so it runs at the latency of its divisions, not at the
machine's throughput. Where many independent solves are wanted - the ``N + 2`` columns of
the exact Jacobian (one load solve each on the same shape), or the midpoint velocity at the
~4000 states of a run's quadrature of ``D`` (one factorisation and solve each) - this
module runs :data:`BATCH` of them side by side, the batch index innermost, so that each
step of the recursion is one vector operation over eight problems.

Each lane gets exactly the arithmetic of the single solve - the same expressions, in the
same order, rounded the same way (no fused multiply-adds without ``fastmath``) - so the
results are the same to the last bit (``tests/test_dense_lu.py``), and so are CVODE's
Newton matrices and steps.
"""

from __future__ import annotations

import numpy as np
from numba import njit, uint64

from .drag import rft_moments, rft_translational

BATCH = 8


@njit(boundscheck=False, cache=True)
def _factorize_batch(ct, st, ell, xi_perp, xi_par, K, g, d):
    """:func:`~magfil.model.mobility._factorize` for ``BATCH`` shapes ``ct, st (N, BATCH)``:
    ``K (N + 1, 3, BATCH)``, ``g (N, 2, BATCH)``, ``d (N, BATCH)``."""
    n = ct.shape[0]
    nb = uint64(BATCH)
    h2, h3 = rft_moments(ell, xi_perp)
    for q in range(nb):
        K[n, 0, q] = 0.0
        K[n, 1, q] = 0.0
        K[n, 2, q] = 0.0
    for i in range(n - 1, -1, -1):
        for q in range(nb):
            tx, ty = ct[i, q], st[i, q]
            nx, ny = -ty, tx
            kxx, kxy, kyy = K[i + 1, 0, q], K[i + 1, 1, q], K[i + 1, 2, q]
            knx = kxx * nx + kxy * ny
            kny = kxy * nx + kyy * ny
            gx = ell * knx + h2 * nx
            gy = ell * kny + h2 * ny
            di = h3 + ell * ell * (nx * knx + ny * kny)
            g[i, 0, q] = gx
            g[i, 1, q] = gy
            d[i, q] = di
            rxx, rxy, ryy = rft_translational(ell, xi_perp, xi_par, nx, ny, tx, ty)
            K[i, 0, q] = kxx + rxx - gx * gx / di
            K[i, 1, q] = kxy + rxy - gx * gy / di
            K[i, 2, q] = kyy + ryy - gy * gy / di


@njit(boundscheck=False, cache=True)
def _solve_batch(ct, st, ell, K, g, d, tau, fx, fy, kx, ky, prescribed, v0, omega, v, cx, cy, b):
    """:func:`~magfil.model.mobility._solve_loads` for ``BATCH`` problems at once.

    Shapes as :func:`_factorize_batch` gives them; loads ``tau, fx, fy, kx, ky (N, BATCH)``
    (torque, force, chain); ``prescribed (BATCH,)`` and ``v0 (2, BATCH)`` the left end.
    Outputs ``omega (N, BATCH)`` and the left node's velocity ``v (2, BATCH)``; work arrays
    ``cx, cy (N + 1, BATCH)``, ``b (N, BATCH)``.
    """
    n = ct.shape[0]
    nb = uint64(BATCH)
    for q in range(nb):
        cx[n, q] = 0.0
        cy[n, q] = 0.0
    for i in range(n - 1, -1, -1):
        for q in range(nb):
            nx, ny = -st[i, q], ct[i, q]
            kxx, kxy, kyy = K[i + 1, 0, q], K[i + 1, 1, q], K[i + 1, 2, q]
            kcx = kxx * kx[i, q] + kxy * ky[i, q] + cx[i + 1, q]
            kcy = kxy * kx[i, q] + kyy * ky[i, q] + cy[i + 1, q]
            bi = (tau[i, q] - ell * (nx * kcx + ny * kcy)) / d[i, q]
            b[i, q] = bi
            cx[i, q] = kcx - fx[i, q] + g[i, 0, q] * bi
            cy[i, q] = kcy - fy[i, q] + g[i, 1, q] * bi
    for q in range(nb):
        if prescribed[q]:
            v[0, q] = v0[0, q]
            v[1, q] = v0[1, q]
        else:  # Lambda_0 = K_0 v_0 + c_0 = 0
            kxx, kxy, kyy = K[0, 0, q], K[0, 1, q], K[0, 2, q]
            det = kxx * kyy - kxy * kxy
            v[0, q] = -(kyy * cx[0, q] - kxy * cy[0, q]) / det
            v[1, q] = -(-kxy * cx[0, q] + kxx * cy[0, q]) / det
    vx = v[0].copy()
    vy = v[1].copy()
    for i in range(n):
        for q in range(nb):
            w = b[i, q] - (g[i, 0, q] * vx[q] + g[i, 1, q] * vy[q]) / d[i, q]
            omega[i, q] = w
            vx[q] = vx[q] - ell * w * st[i, q] + kx[i, q]
            vy[q] = vy[q] + ell * w * ct[i, q] + ky[i, q]


@njit(cache=True)
def jacobian_columns(ct, st, ell, K, g, d, own_force, own_torque, own_kappa, dtau, df, prescribed, J):
    """The columns of ``J = d(v1, omega)/d(state)``, :data:`BATCH` load solves at a time.

    Column ``col`` loads every link with the state derivatives of the applied torques
    ``dtau (N, N+2)`` and forces ``df (N, 2, N+2)``; for ``col = 2 + j`` link ``j`` also
    carries the partial derivatives of its own residuals in ``theta_j`` at fixed velocities
    and joint forces - ``own_force (N, 2)``, ``own_torque (N,)`` and the chain's
    ``own_kappa (N, 2)`` - which depend on the hydrodynamics and are computed by the caller.
    The shape ``ct, st, K, g, d`` is the single one of ``_factorize``, in every lane.
    """
    n = ct.shape[0]
    cts, sts = np.empty((n, BATCH)), np.empty((n, BATCH))
    Ks, gs, ds = np.empty((n + 1, 3, BATCH)), np.empty((n, 2, BATCH)), np.empty((n, BATCH))
    for q in range(BATCH):
        cts[:, q] = ct
        sts[:, q] = st
        Ks[:, :, q] = K
        gs[:, :, q] = g
        ds[:, q] = d
    held = np.full(BATCH, prescribed)
    still = np.zeros((2, BATCH))  # a held end's velocity does not change with the state
    tau, fx, fy = np.empty((n, BATCH)), np.empty((n, BATCH)), np.empty((n, BATCH))
    kx, ky = np.zeros((n, BATCH)), np.zeros((n, BATCH))
    omega, v = np.empty((n, BATCH)), np.empty((2, BATCH))
    cx, cy, b = np.empty((n + 1, BATCH)), np.empty((n + 1, BATCH)), np.empty((n, BATCH))
    for first in range(0, n + 2, BATCH):
        width = min(BATCH, n + 2 - first)
        for q in range(BATCH):
            col = first + q if q < width else first  # a spare lane repeats a column
            for i in range(n):
                tau[i, q] = dtau[i, col]
                fx[i, q] = df[i, 0, col]
                fy[i, q] = df[i, 1, col]
            j = col - 2
            if j >= 0:
                fx[j, q] += own_force[j, 0]
                fy[j, q] += own_force[j, 1]
                tau[j, q] += own_torque[j]
                kx[j, q] = own_kappa[j, 0]
                ky[j, q] = own_kappa[j, 1]
        _solve_batch(cts, sts, ell, Ks, gs, ds, tau, fx, fy, kx, ky, held, still, omega, v, cx, cy, b)
        for q in range(BATCH):
            col = first + q if q < width else first
            if q < width:
                J[0, col] = v[0, q]
                J[1, col] = v[1, q]
                for i in range(n):
                    J[2 + i, col] = omega[i, q]
            if col >= 2:  # clear the chain load for the next block
                kx[col - 2, q] = 0.0
                ky[col - 2, q] = 0.0


@njit(cache=True)
def midpoint_batch(states, tau, prescribed, v0, xi_perp, xi_par, out):
    """Velocity ``out (T, 2)`` of ``s = 1/2`` at ``states (T, N + 2)`` under the applied
    torques ``tau (T, N)``, left ends ``prescribed (T,)`` with velocities ``v0 (T, 2)``.

    ``u(1/2) = v_1 + l sum_{i < N/2} omega_i n_i`` (the chain, seed eq. 2), plus half a
    link of the middle link for odd ``N``; each state's balance as ``_fast_solve`` solves it.
    """
    count, n = states.shape[0], states.shape[1] - 2
    ell = 1.0 / n
    half = n // 2
    ct, st = np.empty((n, BATCH)), np.empty((n, BATCH))
    K, g, d = np.empty((n + 1, 3, BATCH)), np.empty((n, 2, BATCH)), np.empty((n, BATCH))
    torque, none = np.empty((n, BATCH)), np.zeros((n, BATCH))  # no force or chain loads
    held, ends = np.zeros(BATCH, dtype=np.bool_), np.zeros((2, BATCH))
    omega, v = np.empty((n, BATCH)), np.empty((2, BATCH))
    cx, cy, b = np.empty((n + 1, BATCH)), np.empty((n + 1, BATCH)), np.empty((n, BATCH))
    for first in range(0, count, BATCH):
        width = min(BATCH, count - first)
        for q in range(BATCH):
            r = first + q if q < width else first
            for i in range(n):
                ct[i, q] = np.cos(states[r, 2 + i])
                st[i, q] = np.sin(states[r, 2 + i])
                torque[i, q] = tau[r, i]
            held[q] = prescribed[r]
            ends[0, q] = v0[r, 0]
            ends[1, q] = v0[r, 1]
        _factorize_batch(ct, st, ell, xi_perp, xi_par, K, g, d)
        _solve_batch(ct, st, ell, K, g, d, torque, none, none, none, none, held, ends, omega, v, cx, cy, b)
        for q in range(width):
            ux, uy = v[0, q], v[1, q]
            for i in range(half):
                ux -= ell * omega[i, q] * st[i, q]
                uy += ell * omega[i, q] * ct[i, q]
            if n % 2:
                ux -= 0.5 * ell * omega[half, q] * st[half, q]
                uy += 0.5 * ell * omega[half, q] * ct[half, q]
            out[first + q, 0] = ux
            out[first + q, 1] = uy
