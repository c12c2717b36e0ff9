"""The exact Jacobian's columns, eight load solves at a time.

A column of ``J = d(v_1, omega)/d(state)`` is one ``O(N)`` load solve of the linearised
balance (:func:`magfil.model.mobility._solve_loads` with the column's loads), so the
Jacobian costs ``N + 2`` of them. Each is a chain of dependent divisions from the right
end to the left and back, so one solve runs at the latency of its divisions, not at the
machine's throughput. The columns are independent: :func:`jacobian_columns` runs
:data:`BATCH` of them side by side, the batch index innermost, so that each step of the
recursion is one vector operation over eight columns.

Each column gets exactly the arithmetic of ``_solve_loads`` - the same expressions, in the
same order, rounded the same way (no fused multiply-adds without ``fastmath``) - so the
Jacobian is the same to the last bit, and so are CVODE's Newton matrices and steps
(``tests/test_speed.py`` compares the columns with ``_solve_loads`` bit for bit).
"""

from __future__ import annotations

import numpy as np
from numba import njit, uint64

BATCH = 8


@njit(boundscheck=False, cache=True)
def _solve_batch(ct, st, ell, K, g, d, tau, fx, fy, kx, ky, prescribed, omega, v, cx, cy, b):
    """:func:`~magfil.model.mobility._solve_loads` for ``BATCH`` load sets at once.

    Loads ``tau, fx, fy, kx, ky (N, BATCH)`` (torque, force, chain); the left end is free
    or held still (``prescribed``). Outputs ``omega (N, BATCH)`` and the left node's
    velocity ``v (2, BATCH)``; work arrays ``cx, cy (N + 1, BATCH)``, ``b (N, BATCH)``.
    """
    n = ct.shape[0]
    nb = uint64(BATCH)
    for q in range(nb):
        cx[n, q] = 0.0
        cy[n, q] = 0.0
    for i in range(n - 1, -1, -1):
        nx, ny = -st[i], ct[i]
        kxx, kxy, kyy = K[i + 1, 0], K[i + 1, 1], K[i + 1, 2]
        gx, gy, di = g[i, 0], g[i, 1], d[i]
        for q in range(nb):
            kcx = kxx * kx[i, q] + kxy * ky[i, q] + cx[i + 1, q]
            kcy = kxy * kx[i, q] + kyy * ky[i, q] + cy[i + 1, q]
            bi = (tau[i, q] - ell * (nx * kcx + ny * kcy)) / di
            b[i, q] = bi
            cx[i, q] = kcx - fx[i, q] + gx * bi
            cy[i, q] = kcy - fy[i, q] + gy * bi
    kxx, kxy, kyy = K[0, 0], K[0, 1], K[0, 2]
    det = kxx * kyy - kxy * kxy
    for q in range(nb):
        if prescribed:
            v[0, q] = 0.0
            v[1, q] = 0.0
        else:  # Lambda_0 = K_0 v_0 + c_0 = 0
            v[0, q] = -(kyy * cx[0, q] - kxy * cy[0, q]) / det
            v[1, q] = -(-kxy * cx[0, q] + kxx * cy[0, q]) / det
    vx = v[0].copy()
    vy = v[1].copy()
    for i in range(n):
        gx, gy, di = g[i, 0], g[i, 1], d[i]
        s, c = st[i], ct[i]
        for q in range(nb):
            w = b[i, q] - (gx * vx[q] + gy * vy[q]) / di
            omega[i, q] = w
            vx[q] = vx[q] - ell * w * s + kx[i, q]
            vy[q] = vy[q] + ell * w * c + ky[i, q]


@njit(cache=True)
def jacobian_columns(ct, st, ell, K, g, d, own_force, own_torque, own_kappa, dtau, df, prescribed, J):
    """The columns of ``J = d(v1, omega)/d(state)``, :data:`BATCH` load solves at a time.

    Column ``col`` loads every link with the state derivatives of the applied torques
    ``dtau (N, N+2)`` and forces ``df (N, 2, N+2)``; for ``col = 2 + j`` link ``j`` also
    carries the partial derivatives of its own residuals in ``theta_j`` at fixed velocities
    and joint forces - ``own_force (N, 2)``, ``own_torque (N,)`` and the chain's
    ``own_kappa (N, 2)`` - which depend on the hydrodynamics and are computed by the caller.
    """
    n = ct.shape[0]
    tau = np.empty((n, BATCH))
    fx = np.empty((n, BATCH))
    fy = np.empty((n, BATCH))
    kx = np.zeros((n, BATCH))
    ky = np.zeros((n, BATCH))
    omega = np.empty((n, BATCH))
    v = np.empty((2, BATCH))
    cx = np.empty((n + 1, BATCH))
    cy = np.empty((n + 1, BATCH))
    b = np.empty((n, BATCH))
    for first in range(0, n + 2, BATCH):
        width = min(BATCH, n + 2 - first)
        for q in range(BATCH):
            col = first + q if q < width else first  # a spare slot repeats a column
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
        _solve_batch(ct, st, ell, K, g, d, tau, fx, fy, kx, ky, prescribed, omega, v, cx, cy, b)
        for q in range(width):
            col = first + q
            J[0, col] = v[0, q]
            J[1, col] = v[1, q]
            for i in range(n):
                J[2 + i, col] = omega[i, q]
            j = col - 2
            if j >= 0:
                kx[j, q] = 0.0
                ky[j, q] = 0.0
        for q in range(width, BATCH):  # the spare slots' chain loads
            j = first - 2
            if j >= 0:
                kx[j, q] = 0.0
                ky[j, q] = 0.0
