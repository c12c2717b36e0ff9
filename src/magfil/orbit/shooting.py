"""Shooting on the period map of a periodically forced ODE; knows nothing of filaments.

The problem is ``dy/dt = f(t, y)`` with ``f`` periodic in ``t`` of period ``T``, and
``n_neutral`` leading components (translations) that ``f`` does not depend on. Write
``y = (z, u)`` with ``z`` the neutral part (``n_neutral``) and ``u`` the shape (``n``). The
shape then obeys a closed ODE, and the period map over ``m`` periods

    P(u) = u(m T)  for  y(0) = (0, u)

does not depend on ``z(0)``. A periodic orbit is a fixed point ``P(u) = u``; the drift of
``z`` over one orbit period is then the same from every point of it.

Derivatives of ``P``: the variational equation ``dV/dt = J(t, y(t)) V`` with ``J`` the
exact Jacobian of ``f`` is integrated *alongside* ``y`` (one augmented ODE of size
``M (k + 1)`` for ``k`` directions, ``M = n_neutral + n``), so ``dP/du`` applied to a vector
(:meth:`PeriodMap.jvp`) or to all ``n`` unit vectors (:meth:`PeriodMap.monodromy`) is as
accurate as the integration itself, with no finite-difference step to choose.

The full-state monodromy ``dy(mT)/dy(0)`` has the block form ``[[I, *], [0, M_u]]``: the
``n_neutral`` multipliers equal to 1 are *trivial* (translation), and the Floquet
multipliers of the orbit are the eigenvalues of ``M_u = dP/du``; this module works with
``M_u`` only.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from ..dense_lu import lu_factor, lu_solve_many
from ..errors import SolverError
from ..integrate import integrate
from ..params import SolverOptions
from ..validation import require_int

FD_STEP = 1e-4  # forward-difference step of PeriodMap.jvp_fd, for a unit direction


@dataclass(frozen=True)
class PeriodicSystem:
    """``dy/dt = rhs(t, y)``, ``T``-periodic in ``t``; ``rhs`` ignores ``y[:n_neutral]``.

    ``jacobian(t, y)`` is the exact ``(M, M)`` derivative of ``rhs``.
    """

    rhs: Callable[[float, np.ndarray], np.ndarray]
    jacobian: Callable[[float, np.ndarray], np.ndarray]
    size: int
    period: float = 2.0 * np.pi
    n_neutral: int = 0
    # Optional faster route to the same integration, ``integrator(y0, times, options)`` ->
    # :class:`~magfil.integrate.IntegrationResult` (the filament: CVODE with compiled
    # callbacks, step for step the run of ``integrate(rhs, ...)``); None: ``integrate``.
    integrator: Callable | None = None
    # Optional faster route to the variational integration of PeriodMap._variational,
    # ``variational(z0, blocks, times, options)`` -> IntegrationResult, or ``None`` where it
    # does not serve those options (the filament: CVODE with compiled callbacks, the same
    # Newton matrices and conduit as ``integrate``'s); None: ``integrate`` with Python callbacks.
    variational: Callable | None = None
    # Optional shape vector ``c (n,)`` with ``(z, u)`` and ``(z, u + k c)`` the same state for
    # every integer ``k`` (the filament: every link angle turned by 2 pi, the whole filament
    # turned once). The period map is then taken modulo whole turns (PeriodMap.unturned):
    # a gait that turns k times a period (in a rotating field) is a fixed point of it.
    turn: np.ndarray | None = None

    def integrate(self, y0, times, options):
        """The solution at ``times`` from ``y0`` (``integrator`` if given)."""
        if self.integrator is not None:
            return self.integrator(y0, times, options)
        return integrate(self.rhs, y0, times, options, jac=self.jacobian)

    @property
    def n_shape(self) -> int:
        return self.size - self.n_neutral

    def full_state(self, u) -> np.ndarray:
        """The state ``(0, u)``, ``(M,)``, from the shape ``u (n,)``."""
        y = np.zeros(self.size)
        y[self.n_neutral :] = u
        return y


@dataclass
class Work:
    """What the shooting cost: field periods integrated and function evaluations.

    ``periods`` counts plain integrations (in field periods), ``variational_periods``
    counts periods of augmented integrations weighted by their number of directions
    (``k`` directions over one period count ``k``).
    """

    periods: float = 0.0
    variational_periods: float = 0.0
    nfev: int = 0
    njev: int = 0
    newton_iterations: int = 0
    gmres_iterations: int = 0
    picard_iterations: int = 0
    anderson_iterations: int = 0

    def frozen(self) -> WorkRecord:
        return WorkRecord(**self.__dict__)


@dataclass(frozen=True)
class WorkRecord:
    """An immutable copy of :class:`Work`."""

    periods: float
    variational_periods: float
    nfev: int
    njev: int
    newton_iterations: int
    gmres_iterations: int
    picard_iterations: int = 0
    anderson_iterations: int = 0


class BlockNewton:
    """CVODE's Newton systems ``(I - gamma diag(J, ..., J)) x = r`` of a variational
    integration with ``blocks`` copies of the ``M x M`` Jacobian ``J`` of the state on the
    diagonal (:class:`~magfil.integrate.NewtonSystems`): one LU of ``I - gamma J`` serves
    every block, ``O(M^3 + blocks M^2)`` per factorisation and solve instead of the dense
    path's ``O((blocks M)^3)``: the same matrix (CVODE reaches it through its iterative
    interface, whose Newton iteration takes other steps: the result agrees to the integration's
    error, 1e-9 at rtol 1e-11, not to the bit).
    The LU is :mod:`magfil.dense_lu`'s (compiled, SUNDIALS' own elimination), not LAPACK's:
    with several right-hand sides LAPACK calls a threaded BLAS, whose threads, spinning on
    cores that other jobs hold, had made a solve of 22 x 22 with 21 blocks cost 1 ms
    instead of 10 us.
    """

    def __init__(self, jacobian: Callable[[float, np.ndarray], np.ndarray], size: int, blocks: int):
        self.jacobian, self.size, self.blocks = jacobian, size, blocks
        self.setups = 0
        self._J: np.ndarray | None = None
        self._lu = np.empty(size * size)  # column-major, as dense_lu keeps it
        self._piv = np.empty(size, dtype=np.int32)

    def setup(self, t: float, z: np.ndarray) -> None:
        self._J = np.asarray(self.jacobian(t, z[: self.size]), dtype=float)
        self.setups += 1

    def factor(self, gamma: float) -> None:
        # column-major storage of I - gamma J: the rows of its transpose
        self._lu[:] = (np.eye(self.size) - gamma * self._J).T.ravel()
        failed = lu_factor(self._lu, self.size, self._piv)
        if failed:
            raise SolverError(f"the variational Newton matrix is singular (no pivot in column {failed - 1}).")

    def solve_factored(self, r: np.ndarray, out: np.ndarray) -> None:
        out[:] = r
        lu_solve_many(self._lu, self.size, self._piv, out, self.blocks)


@dataclass
class PeriodMap:
    """``P(u)`` over ``multiple`` forcing periods from ``t = t0`` and its derivative."""

    system: PeriodicSystem
    options: SolverOptions
    multiple: int = 1
    work: Work = field(default_factory=Work)
    t0: float = 0.0
    duration: float | None = None  # default multiple * period; a half period for symmetries
    # Optional observation of every plain evaluation ``P(u)``: the state is also sampled at
    # ``t0 + observe_times`` (inside the period; CVODE interpolates, its steps do not
    # change) and ``observer(times, states)`` is kept in ``observed`` with the ``u`` it
    # belongs to. The filament measures D on the orbit this way from the same integration
    # that checks the residual, instead of a second run.
    observer: Callable[[np.ndarray, np.ndarray], object] | None = None
    observe_times: np.ndarray | None = None
    observed: tuple[np.ndarray, object] | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        self.multiple = require_int("period_multiple", self.multiple, 1, 64)
        if self.duration is None:
            self.duration = self.multiple * self.system.period

    @property
    def _periods(self) -> float:
        return self.duration / self.system.period

    def _times(self) -> np.ndarray:
        # Three output times: the CVODE wrapper reads a two-element t_eval as a span and
        # returns every internal step.
        return self.t0 + self.duration * np.array([0.0, 0.5, 1.0])

    def flow(self, y0, observe: bool = False) -> np.ndarray:
        """The full state after ``duration`` from ``y0 (M,)`` (``observe``: run the observer)."""
        times = self._times()
        extra = None
        if observe and self.observer is not None:
            extra = self.t0 + np.asarray(self.observe_times, dtype=float)
            times, where = np.unique(np.concatenate([times, extra]), return_inverse=True)
        out = self.system.integrate(y0, times, self.options)
        self.work.periods += self._periods
        self.work.nfev += out.nfev
        self.work.njev += out.njev
        if extra is not None:
            rows = where[3:]
            self.observed = (np.array(y0, dtype=float), self.observer(out.t[rows], out.y[rows]))
        return out.y[-1]

    def __call__(self, u) -> np.ndarray:
        """``P(u)``, shape ``(n,)`` (observed, if there is an observer), less whole turns.

        Whole turns come off the image with its ``sign`` (``MirroredMap``: -theta and
        -theta + 2 pi are the same mirror image, so a filament along -x has G(theta) ~ pi)."""
        return self.unturned(self._shape(self.flow(self.system.full_state(u), observe=True)), u)

    # The sign the map puts on the shape after the flow: +1, and -1 for the mirror S of
    # MirroredMap (multiplying by +-1 is exact, so P's numbers are the flow's to the bit).
    sign: ClassVar[float] = 1.0

    def _shape(self, y) -> np.ndarray:
        return self.sign * y[self.system.n_neutral :]

    def unturned(self, image, near) -> np.ndarray:
        """``image - k c`` with ``c`` the system's ``turn`` and ``k`` the integer that brings
        it nearest ``near`` (least squares); ``image`` itself where ``k = 0`` or the system
        has no ``turn``. The gait's multipliers and products are those of the map modulo
        turns: ``k`` is locally constant, so its derivative is ``dP/du``."""
        c = self.system.turn
        if c is None:
            return image
        k = np.rint(np.dot(np.asarray(image) - near, c) / np.dot(c, c))
        return image if k == 0 else image - k * c

    def observation(self, u):
        """What the observer saw on the latest ``P(u)`` from this ``u``, or ``None``."""
        if self.observed is None:
            return None
        y0, seen = self.observed
        return seen if np.array_equal(y0, self.system.full_state(u)) else None

    def observed_at(self, u):
        """What the observer sees on ``P(u)``: the latest evaluation's, or one more if that
        was not at ``u`` (e.g. the last step was a variational one)."""
        seen = self.observation(u)
        if seen is None:
            self(u)
            seen = self.observation(u)
        return seen

    def jvp_fd(self, u, v, Pu) -> np.ndarray:
        """``dP/du (u) . v`` by a forward difference: one plain integration.

        ``|v| (P(u + e w) - P(u)) / e`` with ``w = v / |v|`` and ``e = FD_STEP``. The error
        per unit ``w`` is ``~ e c2 + delta / e``: ``c2 ~ 0.02`` the curvature of ``P`` and
        ``delta ~ 2e-10`` the global integration error at ``tol = 1e-11`` (not ``tol``:
        the error accumulates over a period). Measured against the variational product
        at N = 10 and 100 (docs/bifurcations.md): ``e = 1e-4`` gives ``2e-7 .. 3e-6``,
        ``1e-3`` up to ``2e-5`` near a bifurcation, ``1e-5`` and below worse (noise).
        Ample for a Newton direction, at a twentieth of the variational integration's cost
        (whose right-hand side needs the Jacobian at every call); not for multipliers near
        the unit circle, which are taken from centred products (:func:`floquet_multipliers`):
        the ``e c2`` part is a bias that Arnoldi carries into them. ``Pu = P(u)`` is the
        caller's: each product is one period.
        """
        return self._one_sided(u, v, Pu, 1.0)

    def jvp_back(self, u, v, Pu) -> np.ndarray:
        """``dP/du (u) . v`` by a backward difference ``|v| (P(u) - P(u - e w)) / e``: one
        plain integration. With :meth:`jvp_fd` along the same ``w``, their mean is the
        centred difference, whose error is ``O(e^2)`` (:func:`floquet_multipliers`)."""
        return self._one_sided(u, v, Pu, -1.0)

    def _one_sided(self, u, v, Pu, side: float) -> np.ndarray:
        """``|v| (P(u + side e w) - P(u)) / (side e)``, ``w = v / |v|``, ``e = FD_STEP``."""
        v = np.asarray(v, dtype=float)
        scale = float(np.linalg.norm(v))
        if scale == 0.0:
            return np.zeros_like(v)
        eps = side * FD_STEP
        shifted = self._shape(self.flow(self.system.full_state(u + (eps / scale) * v)))
        return (self.unturned(shifted, Pu) - Pu) * (scale / eps)

    def _variational(self, u, directions) -> tuple[np.ndarray, np.ndarray]:
        """``(y(t0 + duration), V(t0 + duration))`` for shape directions ``(n, k)``.

        ``V (M, k)`` solves ``dV/dt = J(t, y) V`` from ``V(0) = (0, directions)``. The
        augmented state is ``(y, V[:, 0], ..., V[:, k-1])``. CVODE gets the block-diagonal
        ``diag(J, ..., J)`` as its Newton matrix: exact for ``y``, and it omits only the
        coupling ``d(J V)/dy`` of the ``V`` rows, which slows its Newton iteration a little
        but does not touch the accuracy (the error test is on the full augmented state).
        From ``M (k + 1) = BANDED_FROM_SIZE`` its systems are solved block by block
        (:class:`BlockNewton`: one ``M x M`` LU for all ``k + 1`` blocks) rather than by the
        dense LU of the whole ``(M (k + 1))^2`` matrix, which had been 83 % of a dense
        monodromy's time at N = 20: 0.22 s instead of 1.06 at N = 20, 0.32 s instead of 6.9
        at N = 30 (``benchmarks/bench_monodromy.py``, docs/performance.md). Below it the
        dense LU is as fast, and ``jac`` (the same matrix) serves it, ``linear_solver =
        "dense"`` and the scipy engines. Where the system has a compiled ``variational`` that
        serves the options (the filament's seed pieces: ``magfil.native``), it runs the same
        integration instead, 2.5-5x faster at N = 10-30.
        """
        sys_ = self.system
        m, k = sys_.size, directions.shape[1]
        z0 = np.zeros(m * (k + 1))
        z0[:m] = sys_.full_state(u)
        V0 = np.zeros((m, k))
        V0[sys_.n_neutral :] = directions
        z0[m:] = V0.T.ravel()

        def rhs(t, z):
            y = z[:m]
            J = sys_.jacobian(t, y)
            out = np.empty_like(z)
            out[:m] = sys_.rhs(t, y)
            out[m:] = (J @ z[m:].reshape(k, m).T).T.ravel()
            return out

        def jac(t, z):
            return np.kron(np.eye(k + 1), sys_.jacobian(t, z[:m]))

        out = None if sys_.variational is None else sys_.variational(z0, k + 1, self._times(), self.options)
        if out is None:
            newton = BlockNewton(sys_.jacobian, m, k + 1)
            out = integrate(rhs, z0, self._times(), self.options, jac=jac, newton=newton)
        self.work.variational_periods += k * self._periods
        self.work.nfev += out.nfev
        self.work.njev += out.njev
        z = out.y[-1]
        return z[:m], z[m:].reshape(k, m).T

    def jvp(self, u, v) -> np.ndarray:
        """``dP/du (u) . v``, shape ``(n,)`` (linear in ``v``; ``v`` is scaled to norm 1)."""
        v = np.asarray(v, dtype=float)
        scale = float(np.linalg.norm(v))
        if scale == 0.0:
            return np.zeros_like(v)
        _, V = self._variational(u, (v / scale)[:, None])
        return self.sign * (scale * V[self.system.n_neutral :, 0])

    def monodromy(self, u) -> tuple[np.ndarray, np.ndarray]:
        """``(P(u), dP/du (u))``: the image ``(n,)`` and the shape monodromy ``(n, n)``."""
        y, V = self._variational(u, np.eye(self.system.n_shape))
        return self.unturned(self._shape(y), u), self.sign * V[self.system.n_neutral :]


@dataclass
class MirroredMap(PeriodMap):
    """``G(u) = -H(u)``: the half-period map followed by the mirror ``S u = -u``.

    For a system with ``f(t + T/2, S y) = S f(t, y)`` on the shape (the filament:
    ``B(t + pi)`` is the mirror image of ``B(t)``), ``P = G o G``: an orbit with
    ``u(t + T/2) = S u(t)`` is a fixed point of ``G``, and the multipliers of ``G`` square
    to those of ``P`` (docs/bifurcations.md). Every evaluation costs half a period.
    """

    sign: ClassVar[float] = -1.0  # S u = -u after the half period

    def __post_init__(self) -> None:
        self.duration = self.system.period / 2
        super().__post_init__()


ARNOLDI_TOL = 1e-5  # leading Ritz values this stable between Krylov dimensions are converged
ARNOLDI_MIN = 3  # smallest Krylov dimension compared
# Ritz values below this modulus need not settle: three orders inside the unit circle they
# decide nothing (stability, a bifurcation), and below ~1e-6 they are the difference
# products' own noise (FD_STEP); they are still returned, as they are at that dimension.
ARNOLDI_FLOOR = 1e-3


def arnoldi_multipliers(
    matvec: Callable[[np.ndarray], np.ndarray],
    n: int,
    count: int,
    max_dim: int | None = None,
    tol: float = ARNOLDI_TOL,
    floor: float = ARNOLDI_FLOOR,
    v0=None,
    vectors: bool = False,
):
    """Leading multipliers of an ``(n, n)`` operator by plain Arnoldi, stopped when converged.

    The filament's monodromy is dominated by a few multipliers; the elastic modes behind
    the rest are damped to ``< 1e-4`` within a period (docs/bifurcations.md). Arnoldi
    (modified Gram-Schmidt, one re-orthogonalisation) grows the Krylov space one product
    at a time and stops when the ``min(count, dim - 1)`` leading Ritz values of modulus at
    least ``floor`` (as many as at the previous dimension) have moved by at most
    ``tol * max(1, |mu|)`` since then, or the space is invariant.
    Returns ``(multipliers by decreasing modulus (<= count), Krylov dimension used)``, and
    with ``vectors`` also their Ritz vectors ``(n, <= count)`` (unit norm; for branch
    switching). Unlike ARPACK, nothing is restarted: a handful of products, each one period.
    """
    max_dim = min(n, max_dim or count + 6)
    rng = np.random.default_rng(0)  # a fixed start vector: reproducible multipliers
    q = rng.standard_normal(n) if v0 is None else np.array(v0, dtype=float)
    Q = np.zeros((n, max_dim + 1))
    H = np.zeros((max_dim + 1, max_dim))
    Q[:, 0] = q / np.linalg.norm(q)
    previous = None
    mu = np.zeros(0, dtype=complex)

    def done(j: int):
        if not vectors:
            return mu[:count], j
        return mu[:count], j, _ritz_pairs(H[:j, :j], Q[:, :j], count)[1]

    for j in range(max_dim):
        w = matvec(Q[:, j])
        for _ in range(2):  # twice is enough (Kahan): orthogonal to working precision
            c = Q[:, : j + 1].T @ w
            w -= Q[:, : j + 1] @ c
            H[: j + 1, j] += c
        H[j + 1, j] = np.linalg.norm(w)
        mu = sort_multipliers(np.linalg.eigvals(H[: j + 1, : j + 1]))
        invariant = H[j + 1, j] <= 1e-12 * max(1.0, float(np.abs(H[: j + 1, : j + 1]).max()))
        if previous is not None and j + 1 >= ARNOLDI_MIN:
            # the leading values above the floor, as many now as at the previous dimension
            k = min(count, j, int(np.sum(np.abs(mu) >= floor)))
            same_count = k == min(count, j, int(np.sum(np.abs(previous) >= floor)))
            change = np.abs(mu[:k] - previous[:k]) / np.maximum(1.0, np.abs(previous[:k]))
            if same_count and np.all(change <= tol):
                return done(j + 1)
        if invariant:
            return done(j + 1)
        Q[:, j + 1] = w / H[j + 1, j]
        previous = mu
    return done(max_dim)


# Multipliers whose modulus is within this of 1 are recomputed from centred products
# (forward ones carry a bias of up to ~1e-3, measured at the pitchforks; far from the
# unit circle it decides nothing, and the forward Arnoldi is kept)
NEAR_UNIT = 0.02


def floquet_multipliers(
    pmap: PeriodMap,
    u,
    count: int,
    Pu=None,
    jvp: str = "fd",
    floor: float = ARNOLDI_FLOOR,
    vectors: bool = False,
):
    """Leading multipliers of ``dP/du`` at ``u``, as :func:`arnoldi_multipliers` returns them.

    ``jvp="variational"``: Arnoldi on exact products. ``"fd"``: Arnoldi on forward
    difference products around ``Pu = P(u)`` (one period each); if a Ritz value above
    ``floor`` then lies within ``NEAR_UNIT`` of the unit circle, where it may decide
    stability or a bifurcation, the Ritz values are taken again on the same Krylov basis
    ``Q`` from *centred* products (``C = (F + B) / 2`` with the backward differences ``B``,
    one more period each; eigenvalues of ``Q^T C``). A forward difference's error ``e c2``
    is a bias that Arnoldi carries into the multipliers, and at a bifurcation ``c2`` is not
    small: on ``G`` at the pitchfork the multiplier near -1 came out 1.5e-4 (N = 100,
    M0 = 0.05), 2.6e-4 (N = 20, M0 = 0.05) and 1.1e-3 (N = 20, M0 = 0.1) off the dense
    variational monodromy's, which moved the pitchforks located on it by 5e-6 to 2e-5
    in Sp. Centred, the bias is ``O(e^2)`` and what is left is the noise ``delta / e``
    (~1e-6).
    """
    n = u.size
    if jvp == "variational":
        return arnoldi_multipliers(lambda v: pmap.jvp(u, v), n, count, floor=floor, vectors=vectors)
    if Pu is None:
        Pu = pmap(u)
    basis, images = [], []

    def forward(v):
        basis.append(np.array(v, dtype=float))
        images.append(pmap.jvp_fd(u, v, Pu))
        return images[-1].copy()

    out = arnoldi_multipliers(forward, n, count, floor=floor, vectors=vectors)
    mu = out[0]
    if not np.any((np.abs(mu) >= floor) & (np.abs(np.abs(mu) - 1.0) < NEAR_UNIT)):
        return out
    Q = np.column_stack(basis)
    C = 0.5 * (np.column_stack(images) + np.column_stack([pmap.jvp_back(u, q, Pu) for q in basis]))
    mu, ritz = _ritz_pairs(Q.T @ C, Q, count)
    return (mu, Q.shape[1], ritz) if vectors else (mu, Q.shape[1])


def _ritz_pairs(H, Q, count: int) -> tuple[np.ndarray, np.ndarray]:
    """The ``count`` leading Ritz values of the projection ``H = Q^T A Q`` (by decreasing
    modulus, ties by argument, as :func:`sort_multipliers`) and their unit Ritz vectors."""
    theta, y = np.linalg.eig(H)
    order = np.lexsort((-np.angle(theta), -np.abs(theta)))[:count]
    ritz = Q @ y[:, order]
    return np.asarray(theta[order], dtype=complex), ritz / np.linalg.norm(ritz, axis=0)


def sort_multipliers(mu) -> np.ndarray:
    """Multipliers by decreasing modulus (ties: by argument), as a complex array."""
    mu = np.asarray(mu, dtype=complex)
    return mu[np.lexsort((-np.angle(mu), -np.abs(mu)))]
