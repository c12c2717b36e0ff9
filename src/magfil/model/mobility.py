"""The mobility problem: applied loads -> link velocities, in two formulations.

Given the link angles, the applied torque on each link ``tau (N,)`` (springs and magnets)
and, optionally, a prescribed left-end velocity, find the left-end velocity ``v_1 (2,)``
and the angular velocities ``omega (N,)`` such that every link is force- and torque-free
(zero Reynolds number), with the RFT drag of :mod:`magfil.model.drag`.

Two independent formulations solve it:

* :func:`dense_velocities`, the reference. It assembles the ``(N + 2) x (N + 2)`` system
  exactly as the seed writes it: the total force balance (eq. 5), the total torque balance
  about ``x_1`` (eq. 6) and the torque balances of the sub-assemblies right of each joint
  (eq. 7), with the velocity of every link written through the chain (eq. 2). It costs
  ``O(N**2)`` to build and ``O(N**3)`` to solve and is kept plain on purpose.
* :func:`fast_velocities` (and :func:`fast_jacobian`), the production path. With the
  joint forces ``Lambda_i`` as extra unknowns the balance of each link is local and the
  system is block-banded; eliminating it from the free right end toward the left end (an
  articulated-body recursion with 2 x 2 blocks) costs ``O(N)``. Per link ``i`` and node
  ``i`` (0-based; ``Lambda_i`` is the force link ``i-1`` exerts on link ``i``)::

      F_i^h + Lambda_i - Lambda_{i+1} + f_i = 0                    force on link i
      T_i^h + tau_i - l n_i . Lambda_{i+1} = 0                     torque about node i
      v_{i+1} = v_i + l omega_i n_i + kappa_i                      chain (eq. 2)

  with ``Lambda_N = 0`` (free right end) and ``Lambda_0 = 0`` for a free left end. Writing
  ``Lambda_i = K_i v_i + c_i`` from the right, ``K_i`` (symmetric 2 x 2, the resistance of
  the sub-chain right of node i) depends on the shape only, ``c_i`` on the loads. The extra
  loads ``f`` and ``kappa`` are zero for the physical problem; they carry the partial
  derivatives of the residual when :func:`fast_jacobian` differentiates the balance
  exactly, one ``O(N)`` solve per state component instead of ``N + 2`` right-hand sides.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .batched import jacobian_columns as _jacobian_columns
from .drag import block_diagonal, rft_link_blocks, rft_moments, rft_translational
from .geometry import normals, tangents


# --------------------------------------------------------------------------- dense path
def dense_velocities(
    theta, xi_perp: float, xi_par: float, tau, left_velocity=None, force=None, left_angular_velocity=None
):
    """Reference solve of seed eqs. 5-7, dense.

    Parameters
    ----------
    theta : (N,) link angles.
    xi_perp, xi_par : RFT coefficients.
    tau : (N,) applied torque on each link (elastic + magnetic).
    left_velocity : None for a free left end, else the prescribed ``(2,)`` velocity of
        node 0; the force balance (eq. 5) is then replaced by this constraint.
    force : None or ``(N, 2)`` external force on each link, applied at its left node
        (magnets in a field gradient); eqs. 5-7 then include it and its moment.
    left_angular_velocity : None, or the prescribed ``omega_1`` of a clamped left end
        (then ``left_velocity`` must be given too); the total torque balance about ``x_1``
        (eq. 6) is then replaced by this constraint, its residual being the clamp's torque.

    Returns
    -------
    (v1, omega) : left-end velocity ``(2,)`` and link angular velocities ``(N,)``.
    """
    theta = np.asarray(theta, dtype=float)
    R = block_diagonal(*rft_link_blocks(theta, 1.0 / theta.size, xi_perp, xi_par)[:3])
    return resistance_velocities(theta, R, tau, left_velocity, force, left_angular_velocity)


def resistance_velocities(theta, resistance, tau, left_velocity=None, force=None, left_angular_velocity=None):
    """Dense solve of seed eqs. 5-7 for any hydrodynamics, local or not.

    ``resistance (3N, 3N)`` maps the links' generalised velocities ``q`` (per link: its
    left node's velocity and its angular velocity) to minus their hydrodynamic force and
    torque about the left node (:class:`~magfil.model.protocols.Hydrodynamics`); the other
    arguments and the result are those of :func:`dense_velocities`.
    """
    theta = np.asarray(theta, dtype=float)
    n = theta.size
    ell = 1.0 / n
    m = n + 2  # unknowns u = (v1x, v1y, omega_1..omega_N)
    nrm = normals(theta)
    x = np.zeros((n + 1, 2))
    x[1:] = np.cumsum(ell * tangents(theta), axis=0)

    # Velocity of each link's left end as a linear map of u: E (N, 2, m) (eq. 2).
    E = np.zeros((n, 2, m))
    E[:, 0, 0] = 1.0
    E[:, 1, 1] = 1.0
    for i in range(1, n):
        E[i] = E[i - 1]
        E[i, :, 2 + i - 1] += ell * nrm[i - 1]
    Q = np.zeros((n, 3, m))  # q = Q u
    Q[:, :2] = E
    Q[np.arange(n), 2, 2 + np.arange(n)] = 1.0
    # Hydrodynamic force (eq. 3) and torque about each left end (eq. 4) as maps of u.
    loads = -(np.asarray(resistance, dtype=float) @ Q.reshape(3 * n, m)).reshape(n, 3, m)
    F, Th = loads[:, :2], loads[:, 2]

    # Torque about node p of links p..N-1 = sum_{i>=p} [Th_i + (x_i - x_p) x F_i].
    xF = x[:n, 0, None] * F[:, 1, :] - x[:n, 1, None] * F[:, 0, :]
    S_T = np.cumsum((Th + xF)[::-1], axis=0)[::-1]  # (N, m)
    S_F = np.cumsum(F[::-1], axis=0)[::-1]  # (N, 2, m)
    S_tau = np.cumsum(np.asarray(tau, dtype=float)[::-1])[::-1]
    f = np.zeros((n, 2)) if force is None else np.asarray(force, dtype=float)
    S_f = np.cumsum(f[::-1], axis=0)[::-1]  # (N, 2) external force on links p..N-1
    xf = x[:n, 0] * f[:, 1] - x[:n, 1] * f[:, 0]
    S_xf = np.cumsum(xf[::-1])[::-1]  # moment of those forces about the origin

    A = np.zeros((m, m))
    b = np.zeros(m)
    if left_velocity is None:
        A[0:2] = S_F[0]  # eq. 5: hydrodynamic plus external forces vanish
        b[0:2] = -S_f[0]
    else:
        A[0, 0] = A[1, 1] = 1.0
        b[0:2] = left_velocity
    # p = 0: eq. 6 (total torque about x_1); p >= 1: eq. 7 (assembly right of joint p).
    A[2:] = S_T - (x[:n, 0, None] * S_F[:, 1, :] - x[:n, 1, None] * S_F[:, 0, :])
    moment_f = S_xf - (x[:n, 0] * S_f[:, 1] - x[:n, 1] * S_f[:, 0])  # about node p
    b[2:] = -S_tau - moment_f
    if left_angular_velocity is not None:
        if left_velocity is None:
            raise ValueError("a clamped left end (left_angular_velocity) needs left_velocity too")
        # Clamp: omega_1 is given; the clamp's torque takes up eq. 6's residual.
        A[2] = 0.0
        A[2, 2] = 1.0
        b[2] = left_angular_velocity
    u = np.linalg.solve(A, b)
    return u[:2], u[2:]


# ---------------------------------------------------------------------------- fast path
@njit(cache=True)
def _factorize(ct, st, ell, xi_perp, xi_par, K, g, d):
    """Shape-only part of the right-to-left elimination.

    ``K (N+1, 3)`` holds the symmetric ``K_i`` as (xx, xy, yy), ``K_N = 0``;
    ``g (N, 2)`` and ``d (N,)`` give ``omega_i = b_i - g_i . v_i / d_i``.
    """
    n = ct.shape[0]
    K[n, 0] = 0.0
    K[n, 1] = 0.0
    K[n, 2] = 0.0
    h2, h3 = rft_moments(ell, xi_perp)
    for i in range(n - 1, -1, -1):
        tx, ty = ct[i], st[i]
        nx, ny = -ty, tx
        kxx, kxy, kyy = K[i + 1, 0], K[i + 1, 1], K[i + 1, 2]
        knx = kxx * nx + kxy * ny
        kny = kxy * nx + kyy * ny
        gx = ell * knx + h2 * nx
        gy = ell * kny + h2 * ny
        di = h3 + ell * ell * (nx * knx + ny * kny)
        g[i, 0] = gx
        g[i, 1] = gy
        d[i] = di
        # K_i = K_{i+1} + l R_i - g g^T / d,  R = xi_perp n n + xi_par t t
        rxx, rxy, ryy = rft_translational(ell, xi_perp, xi_par, nx, ny, tx, ty)
        K[i, 0] = kxx + rxx - gx * gx / di
        K[i, 1] = kxy + rxy - gx * gy / di
        K[i, 2] = kyy + ryy - gy * gy / di


@njit(cache=True)
def _solve_loads(ct, st, ell, K, g, d, tau, force, kappa, prescribed, v0, vel, omega, lam, c, b):
    """Loads -> velocities for a factorized shape; ``O(N)``.

    Outputs: ``vel (N+1, 2)`` node velocities, ``omega (N,)``, ``lam (N+1, 2)`` joint
    forces (``lam[0]`` is the external force needed at node 0). Work arrays ``c (N+1, 2)``
    and ``b (N,)``.
    """
    n = ct.shape[0]
    c[n, 0] = 0.0
    c[n, 1] = 0.0
    for i in range(n - 1, -1, -1):
        nx, ny = -st[i], ct[i]
        kxx, kxy, kyy = K[i + 1, 0], K[i + 1, 1], K[i + 1, 2]
        kcx = kxx * kappa[i, 0] + kxy * kappa[i, 1] + c[i + 1, 0]
        kcy = kxy * kappa[i, 0] + kyy * kappa[i, 1] + c[i + 1, 1]
        bi = (tau[i] - ell * (nx * kcx + ny * kcy)) / d[i]
        b[i] = bi
        c[i, 0] = kcx - force[i, 0] + g[i, 0] * bi
        c[i, 1] = kcy - force[i, 1] + g[i, 1] * bi
    if prescribed:
        vx, vy = v0[0], v0[1]
    else:  # Lambda_0 = K_0 v_0 + c_0 = 0
        kxx, kxy, kyy = K[0, 0], K[0, 1], K[0, 2]
        det = kxx * kyy - kxy * kxy
        vx = -(kyy * c[0, 0] - kxy * c[0, 1]) / det
        vy = -(-kxy * c[0, 0] + kxx * c[0, 1]) / det
    vel[0, 0] = vx
    vel[0, 1] = vy
    lam[0, 0] = K[0, 0] * vx + K[0, 1] * vy + c[0, 0]
    lam[0, 1] = K[0, 1] * vx + K[0, 2] * vy + c[0, 1]
    for i in range(n):
        w = b[i] - (g[i, 0] * vx + g[i, 1] * vy) / d[i]
        omega[i] = w
        vx = vx - ell * w * st[i] + kappa[i, 0]
        vy = vy + ell * w * ct[i] + kappa[i, 1]
        vel[i + 1, 0] = vx
        vel[i + 1, 1] = vy
        lam[i + 1, 0] = K[i + 1, 0] * vx + K[i + 1, 1] * vy + c[i + 1, 0]
        lam[i + 1, 1] = K[i + 1, 1] * vx + K[i + 1, 2] * vy + c[i + 1, 1]


@njit(cache=True)
def _add_spring_torques(theta, k, tau):
    """Seed eq. 8: joint n puts -k (theta_{n+1} - theta_n) on link n+1, the opposite on n."""
    for i in range(theta.shape[0] - 1):
        m = k * (theta[i + 1] - theta[i])
        tau[i] += m
        tau[i + 1] -= m


@njit(cache=True)
def _add_spring_jacobian(n, k, dtau):
    """``d tau / d state`` of :func:`_add_spring_torques` (theta_i is state column i + 2)."""
    for i in range(n - 1):
        dtau[i, i + 2] -= k
        dtau[i, i + 3] += k
        dtau[i + 1, i + 3] -= k
        dtau[i + 1, i + 2] += k


@njit(cache=True)
def _fast_rhs(theta, k, xi_perp, xi_par, tau_ext, f_ext, prescribed, v0, out):
    """``out (N+2,) = (v1, omega)`` for springs ``k`` plus external torques ``tau_ext (N,)``
    and forces ``f_ext (N, 2)`` (each at its link's left node)."""
    tau = tau_ext.copy()
    _add_spring_torques(theta, k, tau)
    vel, omega, _ = _fast_solve(theta, xi_perp, xi_par, tau, f_ext, prescribed, v0)
    out[0] = vel[0, 0]
    out[1] = vel[0, 1]
    out[2:] = omega


@njit(cache=True)
def _fast_rhs_jacobian(theta, k, xi_perp, xi_par, tau_ext, f_ext, dtau_ext, df_ext, prescribed, v0, J):
    """Exact Jacobian of :func:`_fast_rhs` into ``J``; ``dtau_ext (N, N+2)``, ``df_ext (N, 2, N+2)``."""
    tau = tau_ext.copy()
    _add_spring_torques(theta, k, tau)
    dtau = dtau_ext.copy()
    _add_spring_jacobian(theta.shape[0], k, dtau)
    _fast_jacobian(theta, xi_perp, xi_par, tau, f_ext, dtau, df_ext, prescribed, v0, J)


@njit(cache=True)
def _base_solve(theta, xi_perp, xi_par, tau, force, prescribed, v0):
    """Factorize the shape and solve the physical loads (torques, external forces; no ``kappa``).

    Returns everything a later load solve reuses: ``ct, st, K, g, d`` (the shape) and
    ``vel, omega, lam`` (the solution) plus the work arrays ``c, b``.
    """
    n = theta.shape[0]
    ell = 1.0 / n
    ct, st = np.cos(theta), np.sin(theta)
    K = np.empty((n + 1, 3))
    g = np.empty((n, 2))
    d = np.empty(n)
    _factorize(ct, st, ell, xi_perp, xi_par, K, g, d)
    vel = np.empty((n + 1, 2))
    lam = np.empty((n + 1, 2))
    omega = np.empty(n)
    c = np.empty((n + 1, 2))
    b = np.empty(n)
    zeros2 = np.zeros((n, 2))
    _solve_loads(ct, st, ell, K, g, d, tau, force, zeros2, prescribed, v0, vel, omega, lam, c, b)
    return ct, st, K, g, d, vel, omega, lam, c, b


@njit(cache=True)
def _fast_solve(theta, xi_perp, xi_par, tau, force, prescribed, v0):
    _, _, _, _, _, vel, omega, lam, _, _ = _base_solve(theta, xi_perp, xi_par, tau, force, prescribed, v0)
    return vel, omega, lam


@njit(cache=True)
def jacobian_columns_one_by_one(
    ct, st, ell, K, g, d, own_force, own_torque, own_kappa, dtau, df, prescribed, J
):
    """:func:`~magfil.model.batched.jacobian_columns` as the definition reads: one load solve per column
    (``mobility._solve_loads``); the reference the batched columns are tested and timed
    against."""
    n = ct.shape[0]
    vel, lam, c = np.empty((n + 1, 2)), np.empty((n + 1, 2)), np.empty((n + 1, 2))
    omega, b = np.empty(n), np.empty(n)
    for col in range(n + 2):
        tau, force, kappa = dtau[:, col].copy(), df[:, :, col].copy(), np.zeros((n, 2))
        if col >= 2:
            j = col - 2
            force[j, 0] += own_force[j, 0]
            force[j, 1] += own_force[j, 1]
            tau[j] += own_torque[j]
            kappa[j, 0] = own_kappa[j, 0]
            kappa[j, 1] = own_kappa[j, 1]
        _solve_loads(ct, st, ell, K, g, d, tau, force, kappa, prescribed, np.zeros(2), vel, omega, lam, c, b)
        J[0, col] = vel[0, 0]
        J[1, col] = vel[0, 1]
        J[2:, col] = omega


@njit(cache=True)
def _rft_own_partials(ct, st, ell, xi_perp, xi_par, vel, omega, lam, own_force, own_torque, own_kappa):
    """Partial derivatives of each link's RFT residuals in its own angle at fixed velocities
    and joint forces: ``dR/dtheta = (xi_par - xi_perp)(n t + t n)``, ``dn/dtheta = -t`` (the
    derivatives of ``drag.rft_link_blocks``, written out): force ``own_force (N, 2)``,
    torque ``own_torque (N,)`` (without the applied torques' own derivative), chain
    ``own_kappa (N, 2)``."""
    h2, _ = rft_moments(ell, xi_perp)
    dxi = xi_par - xi_perp
    for j in range(ct.shape[0]):
        tx, ty = ct[j], st[j]
        nx, ny = -ty, tx
        vx, vy = vel[j, 0], vel[j, 1]
        tv = tx * vx + ty * vy
        nv = nx * vx + ny * vy
        own_force[j, 0] = -ell * dxi * (nx * tv + tx * nv) + h2 * omega[j] * tx
        own_force[j, 1] = -ell * dxi * (ny * tv + ty * nv) + h2 * omega[j] * ty
        own_torque[j] = h2 * tv + ell * (tx * lam[j + 1, 0] + ty * lam[j + 1, 1])
        own_kappa[j, 0] = -ell * omega[j] * tx
        own_kappa[j, 1] = -ell * omega[j] * ty


@njit(cache=True)
def _fast_jacobian(theta, xi_perp, xi_par, tau, f, dtau, df, prescribed, v0, J):
    """Exact ``d(v1, omega)/d(state)`` into ``J (N+2, N+2)``.

    ``f (N, 2)`` external forces, ``dtau (N, N+2)`` and ``df (N, 2, N+2)`` the derivatives
    of the applied torques and forces with respect to the state.
    """
    n = theta.shape[0]
    ell = 1.0 / n
    ct, st, K, g, d, vel, omega, lam, _, _ = _base_solve(theta, xi_perp, xi_par, tau, f, prescribed, v0)
    own_force = np.empty((n, 2))
    own_torque = np.empty(n)
    own_kappa = np.empty((n, 2))
    _rft_own_partials(ct, st, ell, xi_perp, xi_par, vel, omega, lam, own_force, own_torque, own_kappa)
    _jacobian_columns(ct, st, ell, K, g, d, own_force, own_torque, own_kappa, dtau, df, prescribed, J)


def _end_and_forces(n: int, left_velocity, force):
    """The compiled solvers' ``prescribed, v0 (2,), f (N, 2)`` from the public arguments."""
    prescribed = left_velocity is not None
    v0 = np.zeros(2) if left_velocity is None else np.asarray(left_velocity, dtype=float)
    f = np.zeros((n, 2)) if force is None else np.ascontiguousarray(force, dtype=float)
    return prescribed, v0, f


def _force_derivatives(n: int, dforce):
    """``df (N, 2, N + 2)`` for the compiled Jacobians (zero when there are no forces)."""
    return np.zeros((n, 2, n + 2)) if dforce is None else np.ascontiguousarray(dforce, dtype=float)


def fast_velocities(theta, xi_perp: float, xi_par: float, tau, left_velocity=None, force=None):
    """``O(N)`` solve of the same problem as :func:`dense_velocities`.

    Returns ``(v1 (2,), omega (N,), joint_forces (N+1, 2))``; ``joint_forces[0]`` is the
    external force on node 0 (zero for a free end, the reaction for a prescribed one).
    """
    theta = np.ascontiguousarray(theta, dtype=float)
    prescribed, v0, f = _end_and_forces(theta.size, left_velocity, force)
    vel, omega, lam = _fast_solve(
        theta, float(xi_perp), float(xi_par), np.ascontiguousarray(tau, dtype=float), f, prescribed, v0
    )
    return vel[0].copy(), omega, lam


def fast_jacobian(
    theta, xi_perp: float, xi_par: float, tau, dtau, left_velocity=None, force=None, dforce=None
):
    """Exact Jacobian ``(N+2, N+2)`` of ``(v1, omega)`` with respect to the state.

    ``dtau (N, N+2)`` and ``dforce (N, 2, N+2)`` are the derivatives of the applied torques
    and forces with respect to the state.
    """
    theta = np.ascontiguousarray(theta, dtype=float)
    n = theta.size
    J = np.empty((n + 2, n + 2))
    prescribed, v0, f = _end_and_forces(n, left_velocity, force)
    df = _force_derivatives(n, dforce)
    _fast_jacobian(
        theta,
        float(xi_perp),
        float(xi_par),
        np.ascontiguousarray(tau, dtype=float),
        f,
        np.ascontiguousarray(dtau, dtype=float),
        df,
        prescribed,
        v0,
        J,
    )
    return J


# ------------------------------------------------------- fast path, any local hydrodynamics
# The same recursion with each link's resistance given as blocks (Rvv (N, 2, 2), Rvw (N, 2),
# Rww (N,)) instead of the RFT formulas: ``g_i = l K_{i+1} n_i + Rvw_i``,
# ``d_i = Rww_i + l**2 n_i.K_{i+1} n_i``, ``K_i = K_{i+1} + Rvv_i - g g^T / d``.
# :func:`_solve_loads` only reads ``K, g, d`` and is shared. The seed's RFT filament keeps
# the kernels above (bit for bit); these serve e.g. a filament with heads (:mod:`.heads`).
@njit(cache=True)
def _factorize_blocks(ct, st, ell, Rvv, Rvw, Rww, K, g, d):
    n = ct.shape[0]
    K[n, 0] = 0.0
    K[n, 1] = 0.0
    K[n, 2] = 0.0
    for i in range(n - 1, -1, -1):
        nx, ny = -st[i], ct[i]
        kxx, kxy, kyy = K[i + 1, 0], K[i + 1, 1], K[i + 1, 2]
        knx = kxx * nx + kxy * ny
        kny = kxy * nx + kyy * ny
        gx = ell * knx + Rvw[i, 0]
        gy = ell * kny + Rvw[i, 1]
        di = Rww[i] + ell * ell * (nx * knx + ny * kny)
        g[i, 0] = gx
        g[i, 1] = gy
        d[i] = di
        K[i, 0] = kxx + Rvv[i, 0, 0] - gx * gx / di
        K[i, 1] = kxy + Rvv[i, 0, 1] - gx * gy / di
        K[i, 2] = kyy + Rvv[i, 1, 1] - gy * gy / di


@njit(cache=True)
def _block_base(theta, Rvv, Rvw, Rww, tau, force, prescribed, v0):
    n = theta.shape[0]
    ell = 1.0 / n
    ct, st = np.cos(theta), np.sin(theta)
    K = np.empty((n + 1, 3))
    g = np.empty((n, 2))
    d = np.empty(n)
    _factorize_blocks(ct, st, ell, Rvv, Rvw, Rww, K, g, d)
    vel = np.empty((n + 1, 2))
    lam = np.empty((n + 1, 2))
    omega = np.empty(n)
    c = np.empty((n + 1, 2))
    b = np.empty(n)
    _solve_loads(ct, st, ell, K, g, d, tau, force, np.zeros((n, 2)), prescribed, v0, vel, omega, lam, c, b)
    return ct, st, K, g, d, vel, omega, lam, c, b


@njit(cache=True)
def _block_jacobian(theta, Rvv, Rvw, Rww, dRvv, dRvw, dRww, tau, f, dtau, df, prescribed, v0, J):
    """Exact ``d(v1, omega)/d(state)`` into ``J``; ``dR*`` are the blocks' derivatives in
    each link's own angle (local hydrodynamics: link i's resistance depends on theta_i only)."""
    n = theta.shape[0]
    ell = 1.0 / n
    ct, st, K, g, d, vel, omega, lam, _, _ = _block_base(theta, Rvv, Rvw, Rww, tau, f, prescribed, v0)
    own_force = np.empty((n, 2))
    own_torque = np.empty(n)
    own_kappa = np.empty((n, 2))
    for j in range(n):
        # d/dtheta_j of link j's residuals at fixed velocities and joint forces:
        # force  -(dRvv v + dRvw omega); torque -(dRvw . v + dRww omega) + l t . Lambda_{j+1}.
        tx, ty = ct[j], st[j]
        vx, vy = vel[j, 0], vel[j, 1]
        w = omega[j]
        own_force[j, 0] = -(dRvv[j, 0, 0] * vx + dRvv[j, 0, 1] * vy + dRvw[j, 0] * w)
        own_force[j, 1] = -(dRvv[j, 1, 0] * vx + dRvv[j, 1, 1] * vy + dRvw[j, 1] * w)
        own_torque[j] = -(dRvw[j, 0] * vx + dRvw[j, 1] * vy + dRww[j] * w)
        own_torque[j] += ell * (tx * lam[j + 1, 0] + ty * lam[j + 1, 1])
        own_kappa[j, 0] = -ell * w * tx
        own_kappa[j, 1] = -ell * w * ty
    _jacobian_columns(ct, st, ell, K, g, d, own_force, own_torque, own_kappa, dtau, df, prescribed, J)


def _blocks_args(blocks):
    return tuple(np.ascontiguousarray(b, dtype=float) for b in blocks)


def block_velocities(theta, blocks, tau, left_velocity=None, force=None):
    """``O(N)`` solve with local link resistance ``blocks`` (the six arrays of
    :meth:`~magfil.model.protocols.Hydrodynamics.link_blocks`, the first three used).

    Returns ``(v1 (2,), omega (N,), joint_forces (N+1, 2))`` like :func:`fast_velocities`.
    """
    theta = np.ascontiguousarray(theta, dtype=float)
    prescribed, v0, f = _end_and_forces(theta.size, left_velocity, force)
    Rvv, Rvw, Rww = _blocks_args(blocks[:3])
    out = _block_base(theta, Rvv, Rvw, Rww, np.ascontiguousarray(tau, dtype=float), f, prescribed, v0)
    vel, omega, lam = out[5], out[6], out[7]
    return vel[0].copy(), omega, lam


def block_jacobian(theta, blocks, tau, dtau, left_velocity=None, force=None, dforce=None):
    """Exact Jacobian ``(N+2, N+2)`` of :func:`block_velocities` with respect to the state."""
    theta = np.ascontiguousarray(theta, dtype=float)
    n = theta.size
    J = np.empty((n + 2, n + 2))
    prescribed, v0, f = _end_and_forces(n, left_velocity, force)
    df = _force_derivatives(n, dforce)
    _block_jacobian(
        theta,
        *_blocks_args(blocks),
        np.ascontiguousarray(tau, dtype=float),
        f,
        np.ascontiguousarray(dtau, dtype=float),
        df,
        prescribed,
        v0,
        J,
    )
    return J
