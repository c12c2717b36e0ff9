"""The filament's Newton systems in ``O(N)``: the balance equations as a banded system.

An implicit (BDF) step solves ``(I - gamma J) x = r`` with ``J = d(dy/dt)/dy``, which is
dense: ``omega`` of every link depends on every angle. Factorising it costs ``O(N**3)``.
With the velocities and joint forces as unknowns the same system is banded. Write the
balance of :mod:`magfil.model.mobility` as ``G(u, y) = 0``, linear in the unknowns
``u = (v_i, omega_i, Lambda_i)`` (node velocities, angular velocities, joint forces), and
``dy/dt = S u`` (``S`` picks ``v_0`` and ``omega``). Then ``J x = S z`` with
``G_u z = -G_y x``, and ``(I - gamma J) x = r`` is equivalent to::

    (G_u + gamma G_y S) z = -G_y r,        x = r + gamma S z.

Per link ``i`` (0-based), ``G`` has five rows - the torque about node ``i``, the force and
the chain ``v_{i+1} = v_i + l omega_i n_i`` (seed eqs. 2-4) - and ``u`` five unknowns
``(v_i, omega_i, Lambda_i)``. ``G_y`` is local: each link's residuals depend on its own
angle, the springs couple a link to its neighbours, and point moments in a uniform field
act on their own link (seed §2.2). Interleaved per link, the matrix has 6 sub- and 7
super-diagonals; a banded LU with partial pivoting (LAPACK's ``dgbtf2`` algorithm, compiled here so
that a solve is one call) factorises it in ``O(N)`` and each solve is ``O(N)``. :class:`BandedNewton` offers exactly what an implicit
integrator needs: a setup at ``(t, y)``, the solve for the current ``gamma``, and the
product ``J v`` of the same (set-up) Jacobian - one ``O(N)`` load solve.

It serves the seed's pieces (:attr:`~magfil.model.filament.FilamentModel.fused`); the
dense Jacobian of :meth:`~magfil.model.filament.FilamentModel.jacobian` is the reference
it is tested against.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .drag import rft_moments, rft_translational
from .kernels import moment_torque_derivative, moment_torques
from .mobility import _add_spring_torques, _base_solve, _rft_own_partials, _solve_loads

KL, KU = 6, 7  # sub- and super-diagonals of the interleaved matrix (derived in _assemble)
WIDTH = 5  # unknowns (and rows) per link: v (2), omega, Lambda (2)


@njit(cache=True)
def _setup(y, k, xi_perp, xi_par, links, strengths, bx, by, prescribed, v0, part):
    """Balance solve at ``y`` and the partial derivatives of ``G`` in each link's own angle.

    ``part (N, 5)`` per link ``j``: the force-row partials (2), the torque-row partial
    (hydrodynamic, joint force and moments; the springs are added from ``k``), and the
    chain partial (2) - the loads :func:`~magfil.model.mobility._fast_jacobian` builds for
    column ``theta_j``. Returns the shape factorisation ``ct, st, K, g, d`` for ``J v``.
    """
    theta = y[2:]
    n = theta.shape[0]
    ell = 1.0 / n
    tau = np.empty(n)
    moment_torques(theta, links, strengths, bx, by, tau)
    _add_spring_torques(theta, k, tau)
    ct, st, K, g, d, vel, omega, lam, _, _ = _base_solve(
        theta, xi_perp, xi_par, tau, np.zeros((n, 2)), prescribed, v0
    )
    diag = np.empty(n)
    moment_torque_derivative(theta, links, strengths, bx, by, diag)
    own_force, own_torque, own_kappa = np.empty((n, 2)), np.empty(n), np.empty((n, 2))
    _rft_own_partials(ct, st, ell, xi_perp, xi_par, vel, omega, lam, own_force, own_torque, own_kappa)
    for j in range(n):  # the loads _fast_jacobian builds for column theta_j
        part[j, 0] = own_force[j, 0]
        part[j, 1] = own_force[j, 1]
        part[j, 2] = own_torque[j] + diag[j]
        part[j, 3] = own_kappa[j, 0]
        part[j, 4] = own_kappa[j, 1]
    return ct, st, K, g, d


@njit(cache=True)
def _put(ab, i, j, value):
    """``A[i, j] += value`` in the band storage of :func:`band_lu`."""
    ab[j, KL + KU + i - j] += value


@njit(cache=True)
def _assemble(ct, st, xi_perp, xi_par, k, part, prescribed, gamma, ab):
    """``G_u + gamma G_y S`` into ``ab (5 N + 5, 2 KL + KU + 1)`` (storage of :func:`band_lu`).

    Rows: ``0, 1`` the left-end condition (``Lambda_0 = 0`` free, ``v_0`` given otherwise);
    per link ``i`` from ``r = 2 + 5 i``: torque about node ``i``, force (x, y), chain
    (x, y); last three: ``Lambda_N = 0`` (free right end) and a placeholder. Columns per
    link from ``c = 5 i``: ``v_i`` (2), ``omega_i``, ``Lambda_i`` (2); node ``N`` has the
    same five with a placeholder for ``omega``. Residuals (mobility.py): torque
    ``-h2 n.v - h3 omega + tau - l n.Lambda_{i+1}``, force ``-(l R v + h2 omega n) +
    Lambda_i - Lambda_{i+1}``, chain ``v_i + l omega n - v_{i+1}``. Band: the torque row
    reaches ``Lambda_{i+1}`` (7 above), the chain row ``v_i`` (6 below).
    """
    n = ct.shape[0]
    ell = 1.0 / n
    h2, h3 = rft_moments(ell, xi_perp)
    ab[:, :] = 0.0
    if prescribed:
        _put(ab, 0, 0, 1.0)
        _put(ab, 1, 1, 1.0)
    else:
        _put(ab, 0, 3, 1.0)
        _put(ab, 1, 4, 1.0)
    for i in range(n):
        tx, ty = ct[i], st[i]
        nx, ny = -ty, tx
        rxx, rxy, ryy = rft_translational(ell, xi_perp, xi_par, nx, ny, tx, ty)
        c = WIDTH * i
        rt, rfx, rfy, rcx, rcy = c + 2, c + 3, c + 4, c + 5, c + 6
        # torque about node i
        _put(ab, rt, c, -h2 * nx)
        _put(ab, rt, c + 1, -h2 * ny)
        _put(ab, rt, c + 2, -h3)
        _put(ab, rt, c + 8, -ell * nx)
        _put(ab, rt, c + 9, -ell * ny)
        # force
        _put(ab, rfx, c, -rxx)
        _put(ab, rfx, c + 1, -rxy)
        _put(ab, rfy, c, -rxy)
        _put(ab, rfy, c + 1, -ryy)
        _put(ab, rfx, c + 2, -h2 * nx)
        _put(ab, rfy, c + 2, -h2 * ny)
        _put(ab, rfx, c + 3, 1.0)
        _put(ab, rfy, c + 4, 1.0)
        _put(ab, rfx, c + 8, -1.0)
        _put(ab, rfy, c + 9, -1.0)
        # chain
        _put(ab, rcx, c, 1.0)
        _put(ab, rcy, c + 1, 1.0)
        _put(ab, rcx, c + 2, ell * nx)
        _put(ab, rcy, c + 2, ell * ny)
        _put(ab, rcx, c + 5, -1.0)
        _put(ab, rcy, c + 6, -1.0)
        # gamma G_y S: column omega_i carries gamma d G / d theta_i
        spring = 0.0
        if i > 0:
            spring -= k
            _put(ab, rt - WIDTH, c + 2, gamma * k)  # d tau_{i-1} / d theta_i
        if i < n - 1:
            spring -= k
            _put(ab, rt + WIDTH, c + 2, gamma * k)  # d tau_{i+1} / d theta_i
        _put(ab, rt, c + 2, gamma * (part[i, 2] + spring))
        _put(ab, rfx, c + 2, gamma * part[i, 0])
        _put(ab, rfy, c + 2, gamma * part[i, 1])
        _put(ab, rcx, c + 2, gamma * part[i, 3])
        _put(ab, rcy, c + 2, gamma * part[i, 4])
    c = WIDTH * n
    _put(ab, c + 2, c + 3, 1.0)  # Lambda_N = 0
    _put(ab, c + 3, c + 4, 1.0)
    _put(ab, c + 4, c + 2, 1.0)  # placeholder omega_N = 0


@njit(cache=True)
def band_lu(ab, piv):
    """LU with partial pivoting of a band matrix in place (LAPACK ``dgbtf2``'s algorithm).

    ``KL`` sub- and ``KU`` super-diagonals (compile-time constants, so that the inner loops
    unroll); ``A[i, j]`` sits at ``ab[j, KL + KU + i - j]`` (LAPACK's band storage,
    transposed so that a column is contiguous); ``ab[:, :KL]`` receives the fill-in and
    must be zero on entry. Returns ``False`` if a pivot is exactly zero.
    """
    n = ab.shape[0]
    kv = KL + KU
    ju = 0
    for j in range(n):
        km = min(KL, n - 1 - j)
        col = ab[j]
        p = 0
        big = abs(col[kv])
        for r in range(1, km + 1):
            a = abs(col[kv + r])
            if a > big:
                big, p = a, r
        piv[j] = j + p
        if big == 0.0:
            return False
        ju = max(ju, min(j + KU + p, n - 1))
        if p != 0:
            for c in range(j, ju + 1):
                tmp = ab[c, kv + j - c]
                ab[c, kv + j - c] = ab[c, kv + j + p - c]
                ab[c, kv + j + p - c] = tmp
        inv = 1.0 / col[kv]
        for r in range(1, km + 1):
            col[kv + r] *= inv
        for c in range(j + 1, ju + 1):
            other = ab[c]
            off = kv + j - c
            a = other[off]
            if a == 0.0:
                continue
            if km == KL:  # interior: a fixed trip count, unrolled by the compiler
                for r in range(1, KL + 1):
                    other[off + r] -= col[kv + r] * a
            else:
                for r in range(1, km + 1):
                    other[off + r] -= col[kv + r] * a
    return True


@njit(cache=True)
def band_solve(ab, piv, b):
    """Solve ``A x = b`` in place with the factors of :func:`band_lu` (``dgbtrs``)."""
    n = ab.shape[0]
    kv = KL + KU
    for j in range(n - 1):
        p = piv[j]
        if p != j:
            tmp = b[j]
            b[j] = b[p]
            b[p] = tmp
        bj = b[j]
        col = ab[j]
        if j + KL < n:
            for r in range(1, KL + 1):
                b[j + r] -= col[kv + r] * bj
        else:
            for r in range(1, n - j):
                b[j + r] -= col[kv + r] * bj
    for j in range(n - 1, -1, -1):
        col = ab[j]
        bj = b[j] / col[kv]
        b[j] = bj
        if j >= kv:
            for q in range(1, kv + 1):
                b[j - q] -= col[kv - q] * bj
        else:
            for q in range(1, j + 1):
                b[j - q] -= col[kv - q] * bj


@njit(cache=True)
def _factor(ct, st, xi_perp, xi_par, k, part, prescribed, gamma, ab, piv):
    _assemble(ct, st, xi_perp, xi_par, k, part, prescribed, gamma, ab)
    return band_lu(ab, piv)


@njit(cache=True)
def _solve(r, k, part, gamma, ab, piv, b, x):
    """``x = (I - gamma J)^-1 r`` from the factors of :func:`_factor`."""
    _newton_rhs(r, k, part, b)
    band_solve(ab, piv, b)
    _newton_update(r, b, gamma, x)


@njit(cache=True)
def _loads(v, k, part, tau, force, kappa):
    """``G_y v`` as the loads of :func:`~magfil.model.mobility._solve_loads`."""
    n = part.shape[0]
    for j in range(n):
        w = v[2 + j]
        tau[j] = part[j, 2] * w
        force[j, 0] = part[j, 0] * w
        force[j, 1] = part[j, 1] * w
        kappa[j, 0] = part[j, 3] * w
        kappa[j, 1] = part[j, 4] * w
    _add_spring_torques(v[2:], k, tau)


@njit(cache=True)
def _newton_rhs(r, k, part, b):
    """``b = -G_y r`` in the row order of :func:`_assemble`."""
    n = part.shape[0]
    tau = np.empty(n)
    force = np.empty((n, 2))
    kappa = np.empty((n, 2))
    _loads(r, k, part, tau, force, kappa)
    b[:] = 0.0
    for i in range(n):
        c = WIDTH * i
        b[c + 2] = -tau[i]
        b[c + 3] = -force[i, 0]
        b[c + 4] = -force[i, 1]
        b[c + 5] = -kappa[i, 0]
        b[c + 6] = -kappa[i, 1]


@njit(cache=True)
def _newton_update(r, z, gamma, x):
    """``x = r + gamma S z``."""
    n = r.shape[0] - 2
    x[0] = r[0] + gamma * z[0]
    x[1] = r[1] + gamma * z[1]
    for i in range(n):
        x[2 + i] = r[2 + i] + gamma * z[WIDTH * i + 2]


@njit(cache=True)
def _jtimes(v, k, part, ct, st, K, g, d, prescribed, out):
    """``out = J v``: one load solve ``G_u du = -G_y v`` on the set-up shape."""
    n = ct.shape[0]
    tau = np.empty(n)
    force = np.empty((n, 2))
    kappa = np.empty((n, 2))
    _loads(v, k, part, tau, force, kappa)
    vel = np.empty((n + 1, 2))
    lam = np.empty((n + 1, 2))
    omega = np.empty(n)
    c = np.empty((n + 1, 2))
    b = np.empty(n)
    _solve_loads(ct, st, 1.0 / n, K, g, d, tau, force, kappa, prescribed, np.zeros(2), vel, omega, lam, c, b)
    out[0] = vel[0, 0]
    out[1] = vel[0, 1]
    for i in range(n):
        out[2 + i] = omega[i]


class BandedNewton:
    """``O(N)`` Newton systems ``(I - gamma J) x = r`` of a model with the seed's pieces.

    Call :meth:`setup` at ``(t, y)`` (the Jacobian's point), then :meth:`solve` for any
    ``gamma`` (refactorised in ``O(N)`` when ``gamma`` changes) and :meth:`jtimes` for
    ``J v`` of the same Jacobian. Built by
    :meth:`~magfil.model.filament.FilamentModel.banded_newton`.
    """

    def __init__(self, model) -> None:
        fused = model.fused
        if fused is None:
            raise ValueError("BandedNewton needs a model with the seed's pieces (model.fused).")
        self.model = model
        self.fused = fused
        n = model.n_links
        self.size = n + 2
        self.part = np.zeros((n, WIDTH))
        self.ab = np.zeros((WIDTH * (n + 1), 2 * KL + KU + 1))
        self.b = np.zeros(WIDTH * (n + 1))
        self.piv = np.zeros(WIDTH * (n + 1), dtype=np.int64)
        self.setups = 0  # Jacobian evaluations (setups at a new point)
        self.factorizations = 0
        self._shape = None
        self._gamma = None

    def setup(self, t: float, y: np.ndarray) -> None:
        """Evaluate the Jacobian's data at ``(t, y)``; ``O(N)``."""
        m, f = self.model, self.fused
        bx, by = m.field.value(t)
        v0 = m.left_end.left_velocity(t)
        self._prescribed = v0 is not None
        v0 = np.zeros(2) if v0 is None else np.asarray(v0, dtype=float)
        self._shape = _setup(
            np.ascontiguousarray(y, dtype=float),
            m.spring_constant,
            f.xi_perp,
            f.xi_par,
            f.links,
            f.strengths,
            float(bx),
            float(by),
            self._prescribed,
            v0,
            self.part,
        )
        self._gamma = None
        self.setups += 1

    def factor(self, gamma: float) -> None:
        """Banded LU of ``G_u + gamma G_y S``; ``O(N)``."""
        ct, st = self._shape[0], self._shape[1]
        f = self.fused
        ok = _factor(
            ct,
            st,
            f.xi_perp,
            f.xi_par,
            self.model.spring_constant,
            self.part,
            self._prescribed,
            gamma,
            self.ab,
            self.piv,
        )
        if not ok:
            raise np.linalg.LinAlgError("the banded Newton matrix is singular.")
        self._gamma = gamma
        self.factorizations += 1

    def solve(self, r: np.ndarray, gamma: float, out: np.ndarray) -> None:
        """``out = (I - gamma J)^-1 r``, refactorised if ``gamma`` differs from the last factor's."""
        if gamma != self._gamma:
            self.factor(gamma)
        self.solve_factored(r, out)

    def solve_factored(self, r: np.ndarray, out: np.ndarray) -> None:
        """``out = (I - gamma_f J)^-1 r`` with ``gamma_f`` that of the last :meth:`factor`."""
        if self._gamma is None:
            raise RuntimeError("BandedNewton.solve_factored needs factor() after setup().")
        _solve(r, self.model.spring_constant, self.part, self._gamma, self.ab, self.piv, self.b, out)

    def jtimes(self, v: np.ndarray, out: np.ndarray) -> None:
        """``out = J v`` with the Jacobian of the last :meth:`setup`; ``O(N)``."""
        ct, st, K, g, d = self._shape
        _jtimes(v, self.model.spring_constant, self.part, ct, st, K, g, d, self._prescribed, out)

    def matrix(self) -> np.ndarray:
        """The set-up Jacobian as a dense ``(N + 2, N + 2)`` array, column by column (tests)."""
        J = np.empty((self.size, self.size))
        e = np.zeros(self.size)
        for j in range(self.size):
            e[:] = 0.0
            e[j] = 1.0
            self.jtimes(e, J[:, j])
        return J
