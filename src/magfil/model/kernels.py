"""Fused compiled kernels for the seed's pieces: RFT drag, springs and point moments in a
uniform field.

:class:`~magfil.model.filament.FilamentModel` evaluates its right-hand side and Jacobian
through one compiled call each when its pieces allow it (``FilamentModel.fused``): the
torques of point moments ``m_k = s_k t_{i_k}`` in a uniform field ``B(t)`` are
``s_k (cos theta B_y - sin theta B_x)`` on link ``i_k`` (seed §2.2), their derivative is
diagonal, and they exert no force; the field is read once per call (``field.value(t)``).
The per-call Python work is then the field value and one dispatch; the balance solve is
that of :mod:`magfil.model.mobility` (the same functions, so the result is the same to the
last bit). :func:`midpoint_velocities` evaluates the centreline midpoint's velocity at
many states in one call (the quadrature of ``D``, seed §3).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .batched import midpoint_batch
from .mobility import _add_spring_jacobian, _add_spring_torques, _factorize, _fast_jacobian, _solve_loads


@njit(cache=True)
def moment_torques(theta, links, strengths, bx, by, tau):
    """``tau (N,) = sum_k s_k (cos th By - sin th Bx)`` on link ``links[k]`` (``m x B``)."""
    tau[:] = 0.0
    for k in range(links.shape[0]):
        i = links[k]
        th = theta[i]
        tau[i] += strengths[k] * (np.cos(th) * by - np.sin(th) * bx)


@njit(cache=True)
def rhs_work_size(n):
    """Length of the work array :func:`seed_rhs_work` needs for ``n`` links."""
    return 19 * n + 9


@njit(cache=True)
def seed_rhs_work(y, k, xi_perp, xi_par, links, strengths, bx, by, prescribed, v0, out, work):
    """:func:`seed_rhs` without allocating: its arrays are views of ``work``
    (:func:`rhs_work_size`), which a caller keeps across calls (the compiled callbacks of
    :mod:`magfil.native`, the batched :func:`midpoint_velocities`). The calls and their
    arithmetic are :func:`~magfil.model.mobility._fast_solve`'s, so the result is the same
    to the last bit."""
    theta = y[2:]
    n = theta.shape[0]
    tau, ct, st, d, b, omega = (
        work[:n],
        work[n : 2 * n],
        work[2 * n : 3 * n],
        work[3 * n : 4 * n],
        work[4 * n : 5 * n],
        work[5 * n : 6 * n],
    )
    at = 6 * n
    K = work[at : at + 3 * n + 3].reshape((n + 1, 3))
    at += 3 * n + 3
    g = work[at : at + 2 * n].reshape((n, 2))
    at += 2 * n
    vel = work[at : at + 2 * n + 2].reshape((n + 1, 2))
    at += 2 * n + 2
    lam = work[at : at + 2 * n + 2].reshape((n + 1, 2))
    at += 2 * n + 2
    c = work[at : at + 2 * n + 2].reshape((n + 1, 2))
    at += 2 * n + 2
    zeros = work[at : at + 2 * n].reshape((n, 2))  # the force and chain loads: none
    zeros[:] = 0.0
    moment_torques(theta, links, strengths, bx, by, tau)
    _add_spring_torques(theta, k, tau)
    for i in range(n):
        ct[i] = np.cos(theta[i])
        st[i] = np.sin(theta[i])
    ell = 1.0 / n
    _factorize(ct, st, ell, xi_perp, xi_par, K, g, d)
    _solve_loads(ct, st, ell, K, g, d, tau, zeros, zeros, prescribed, v0, vel, omega, lam, c, b)
    out[0] = vel[0, 0]
    out[1] = vel[0, 1]
    for i in range(n):
        out[2 + i] = omega[i]
    # True unless out holds nan or inf (v * 0 is 0 for finite v): the integrator's guard.
    s = 0.0
    for i in range(n + 2):
        s += out[i] * 0.0
    return s == 0.0


@njit(cache=True)
def seed_rhs(y, k, xi_perp, xi_par, links, strengths, bx, by, prescribed, v0, out):
    """``out (N+2,) = dy/dt``: springs ``k`` plus point moments in the uniform field ``(bx, by)``."""
    n = y.shape[0] - 2
    return seed_rhs_work(
        y, k, xi_perp, xi_par, links, strengths, bx, by, prescribed, v0, out, np.empty(rhs_work_size(n))
    )


@njit(cache=True)
def moment_torque_derivative(theta, links, strengths, bx, by, diag):
    """``diag (N,) = d tau_i / d theta_i`` of :func:`moment_torques` (the only non-zeros)."""
    diag[:] = 0.0
    for k in range(links.shape[0]):
        i = links[k]
        th = theta[i]
        diag[i] += -strengths[k] * (np.sin(th) * by + np.cos(th) * bx)


@njit(cache=True)
def seed_jacobian(y, k, xi_perp, xi_par, links, strengths, bx, by, prescribed, v0, J):
    """Exact ``J (N+2, N+2) = d(dy/dt)/dy`` of :func:`seed_rhs` (``O(N**2)``)."""
    theta = y[2:]
    n = theta.shape[0]
    tau = np.empty(n)
    moment_torques(theta, links, strengths, bx, by, tau)
    _add_spring_torques(theta, k, tau)
    diag = np.empty(n)
    moment_torque_derivative(theta, links, strengths, bx, by, diag)
    dtau = np.zeros((n, n + 2))
    for i in range(n):
        dtau[i, i + 2] = diag[i]
    _add_spring_jacobian(n, k, dtau)
    _fast_jacobian(
        theta, xi_perp, xi_par, tau, np.zeros((n, 2)), dtau, np.zeros((n, 2, n + 2)), prescribed, v0, J
    )


@njit(cache=True)
def midpoint_velocities(states, k, xi_perp, xi_par, links, strengths, b, prescribed, v0, out):
    """Velocity ``out (T, 2)`` of ``s = 1/2`` at states ``(T, N+2)``; field ``b (T, 2)``,
    left-end flags ``prescribed (T,)`` and velocities ``v0 (T, 2)``.

    ``u(1/2) = v_1 + l sum_{i < N/2} omega_i n_i`` (the chain, seed eq. 2), plus half a
    link of the middle link for odd ``N``; the balance of eight states at a time
    (:func:`magfil.model.batched.midpoint_batch`), the same to the last bit as
    :func:`seed_rhs` state by state.
    """
    count, n = states.shape[0], states.shape[1] - 2
    tau = np.empty((count, n))
    for r in range(count):
        theta = states[r, 2:]
        moment_torques(theta, links, strengths, b[r, 0], b[r, 1], tau[r])
        _add_spring_torques(theta, k, tau[r])
    midpoint_batch(states, tau, prescribed, v0, xi_perp, xi_par, out)
