"""Pseudo-arclength continuation of periodic orbits and their bifurcations.

Knows nothing of filaments: a :class:`Family` maps a parameter ``p`` to a
:class:`~magfil.orbit.shooting.PeriodicSystem`. The unknowns are ``X = (u, p)`` with
``F(u, p) = P(u; p) - u`` (``n`` equations for ``n + 1`` unknowns). Keller's method:

* tangent ``tau``: ``[F_u  F_p] tau = 0``, ``|tau| = 1``, oriented along the previous one
  (matrix-free with difference products: the secant of the last step instead);
* predictor ``X~ = X + h tau``; corrector: Newton on ``F = 0``, ``tau . (X - X~) = 0`` with the
  bordered matrix ``[[M - I, F_p], [tau_u^T, tau_p]]``, ``M = dP/du`` (dense monodromy or
  matrix-free GMRES, as in :mod:`~magfil.orbit.newton`), ``F_p`` by a central difference;
* step control: ``h`` grows by ``STEP_GROW`` after an easy correction, shrinks by half after a
  hard or failed one.

Between consecutive points the Floquet multipliers (Kuznetsov, *Elements of Applied
Bifurcation Theory*, ch. 7) and the tangent flag:

* ``fold`` - ``tau_p`` changes sign (a multiplier passes +1 and the branch turns back);
* ``branch_point`` - a real multiplier passes +1 while ``tau_p`` keeps its sign (pitchfork or
  transcritical: another branch crosses; for the filament, mirror-symmetry breaking);
* ``period_doubling`` - a real multiplier passes -1;
* ``torus`` - a complex pair leaves the unit circle (Neimark-Sacker).

Each is then located by the Illinois (regula falsi) method on the arclength of the secant
step, on its test function (``tau_p``, ``mu - 1``, ``mu + 1`` or ``|mu| - 1``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, fields, replace

import numpy as np

from ..errors import ComputationError
from ..params import SolverOptions
from .bifurcations import BifurcationLocator
from .newton import TIGHTEN_FACTOR, TIGHTEST_RTOL, choose_method, tighter
from .shooting import (
    MirroredMap,
    PeriodicSystem,
    PeriodMap,
    Work,
    floquet_multipliers,
)

CORRECTOR_MAXITER = 7  # Newton steps of one corrector before the step is halved
EASY_ITERATIONS = 2  # a correction in at most this many steps lets the step grow
# the same for Newton-Picard chords, which converge linearly: a step's residual shrinks
# ~10-30x, so 4 steps take a predictor error of 1e-3 below the tolerance 1e-8
EASY_PICARD_ITERATIONS = 4
STEP_GROW = 1.5
PARAM_FD = 1e-5  # relative step of the central difference F_p
DIVERGENCE = 0.9  # a corrector step must shrink the residual at least by this factor
NOISE_FACTOR = 100.0  # residuals below NOISE_FACTOR * tol are near the integration noise
MAX_TURN_DEGREES = 10.0  # largest angle between consecutive tangents
# The next step is cut so that it would turn by at most this at the branch's curvature
# (degrees per unit arclength, from the last step's turn, extrapolated where it grows): a
# step that turns by more than MAX_TURN_DEGREES is found out only after its corrector has
# run. Matrix-free, such a step costs several accepted ones (at N = 100, Sp = 3.4: its chords
# failed, then GMRES-Newton converged, ~60 periods, six points), so the target is half the
# limit; with the dense monodromy it costs about one point, and aiming closer to the limit
# takes fewer points (N = 20, Sp 1.7 -> 1.95: 5, 6, 7, 8 degrees and no cap took 1.09, 0.99,
# 0.92, 0.88 and 1.21 million right-hand sides per unit Sp).
TURN_TARGET_DEGREES = 0.5 * MAX_TURN_DEGREES
DENSE_TURN_TARGET_DEGREES = 0.8 * MAX_TURN_DEGREES
MAX_CORRECTION = 0.25  # largest corrector displacement, in units of the step
# Single shooting amplifies the integration error by the largest multiplier: beyond this the
# corrector stalls at the noise and the step collapses (multiple shooting would be needed).
MAX_SPECTRAL_RADIUS = 100.0
STALL_STEP = 1e-9  # a Newton update this small ends the corrector once the residual is near the noise
# After this many points in a row at a tightened integration, the next step tries it
# TIGHTEN_FACTOR looser again (not looser than where the branch started); a try that meets
# the noise at once is redone tighter, and doubles the wait before the next one, up to
# LOOSEN_WAIT_MAX times LOOSEN_AFTER: on a branch that stays noisy, one redone step per wait.
LOOSEN_AFTER = 20
LOOSEN_WAIT_MAX = 4
MAX_MULTIPLIER_CHANGE = 0.05  # largest change of a leading multiplier over one step (relative beyond 1)
LEADING = 2  # multipliers compared by that test
# A leading multiplier of at least this modulus is compared with its trend instead, where the
# point has one (the linear extrapolation from the two points before): no bifurcation involves
# it (they need |mu| = 1), and on an unstable gait it grows exponentially along the branch
# (N = 20, past the pitchfork: x70 per unit Sp), which a 5 % step would follow in ~100 points.
TREND_FROM = 2.0
# Newton-Picard corrector (matrix-free, difference products): multipliers of at least this
# modulus at the previous point span the subspace that is solved exactly; on the rest
# M ~ 0, which a strongly damped filament's monodromy nearly is
PICARD_SUBSPACE = 0.05
PICARD_CONTRACTION = 0.3  # a Newton-Picard step must shrink the residual at least this much
VERTICAL = 0.1  # |tau_p| below which the chords take F_p by a central difference
REFRESH_FRACTION = 1 / 16  # a step halved this far replaces a secant tangent by the true one
BORDERED_RTOL_FD = 1e-6  # GMRES tolerance of the bordered systems with difference products
KINDS = ("fold", "branch_point", "period_doubling", "torus")
SWITCHABLE = ("branch_point", "period_doubling")  # where another branch crosses
SWITCH_TRIES = (1.0, -1.0, 1 / 3, -1 / 3, 0.1, -0.1)  # switch_branch's amplitudes, in units of the one asked
SWITCH_NEAR_UNIT = 0.5  # the crossing branch's first point has a multiplier this close to +1
TWIN_FRACTION = 0.1  # a fold this much nearer its own mirror twin than the point before is a pitchfork
TWIN_ASYMMETRIC = 1e-6  # ... where that point is this far from its twin (else the branch is symmetric)


class ContinuationError(ComputationError):
    """The continuation could not go on (the step fell below its minimum)."""


@dataclass(frozen=True)
class Family:
    """A one-parameter family ``p -> PeriodicSystem`` and an optional scalar observable.

    ``observable(p, u, period_multiple)`` (e.g. the filament's ``D``) is evaluated at every
    converged point.
    """

    system: Callable[[float], PeriodicSystem]
    name: str = "p"
    observable: Callable[[float, np.ndarray, int], float] | None = None
    # A discrete invariant of an orbit (e.g. "mirror-symmetric"): a step that changes it has
    # jumped to another branch (a symmetric and an asymmetric branch only meet at a branch
    # point, which the multipliers flag); such a step is shortened.
    invariant: Callable[[float, np.ndarray, int], bool] | None = None
    # ``observe(p, period_multiple) -> (times, observer)`` for the PeriodMap: the observer
    # returns ``(observable, invariant)`` from the same integration that evaluates ``P``
    # at a corrected point, so they cost no extra period (the callables above are the
    # fallback, e.g. for a point loaded from disk).
    observe: Callable[[float, int], tuple[np.ndarray, Callable]] | None = None
    # ``mirror_observe(p) -> (times, observer)``: the observable from half a period, for
    # continuation on the half-period map ``G`` (``Continuation.half_period``); given only
    # for systems with the mirror symmetry of :class:`~magfil.orbit.shooting.MirroredMap`.
    mirror_observe: Callable[[float], tuple[np.ndarray, Callable]] | None = None
    # ``mirror(p, u) -> u'``: the state of the orbit's mirror twin (for the filament, the
    # orbit -theta(t + pi): u' = G(u), half a period). Where a branch of asymmetric orbits
    # turns at a point that is its own twin, it has met the symmetric branch at its
    # pitchfork, and beyond it runs on as its own twin (Continuation.run).
    mirror: Callable[[float, np.ndarray], np.ndarray] | None = None


@dataclass(frozen=True)
class BranchPoint:
    """A converged point: parameter, shape, tangent, multipliers, observable."""

    parameter: float
    u: np.ndarray  # (n,)
    tangent: np.ndarray  # (n + 1,), unit, parameter component last
    multipliers: np.ndarray  # (k,) complex, by decreasing modulus
    observable: float
    iterations: int
    step: float  # arclength step that reached it
    residual: float = float("nan")  # max |P(u) - u| at the last evaluation of the corrector
    invariant: bool | None = None  # Family.invariant at this point, when known
    # Ritz vectors (n, k) of the multipliers (matrix-free continuation): the next step's
    # Newton-Picard subspace. Not stored on disk; a resumed branch starts without them.
    vectors: np.ndarray | None = field(default=None, repr=False, compare=False)
    # "newton" (bordered Newton, dense or GMRES) or "newton-picard" (chords, linear rate)
    corrector: str = "newton"
    rtol: float = float("nan")  # the integration's rtol it was corrected at (Continuation.tightened)
    # the multipliers of the point before it on the branch (their trend; not stored on disk)
    previous_multipliers: np.ndarray | None = field(default=None, repr=False, compare=False)
    # the branch's curvature over the step that reached it (degrees per unit arclength: the
    # turn from the tangent before, over the distance between where the two tangents sit -
    # a secant's half a step behind its point), and the point's before it; NaN at a branch's
    # first point and on disk
    curvature: float = field(default=float("nan"), compare=False)
    previous_curvature: float = field(default=float("nan"), repr=False, compare=False)

    @property
    def stable(self) -> bool:
        return bool(np.max(np.abs(self.multipliers)) < 1.0)


@dataclass(frozen=True)
class Bifurcation:
    """A located bifurcation on a branch, between points ``index - 1`` and ``index``."""

    kind: str
    parameter: float
    u: np.ndarray
    observable: float
    multiplier: complex  # the critical multiplier at the located point (tau_p for a fold)
    index: int
    eigenvector: np.ndarray | None = None  # (n,) of the critical multiplier (dense, or a Ritz vector)
    # "mirror-symmetric" at a branch point where an asymmetric branch met the symmetric one
    # (Continuation._meets_its_twin): the branch to switch to is the symmetric one
    meets: str = ""
    # a pitchfork of the mirror-symmetric gait, classified (magfil continue --criticality,
    # orbit.modemap.pitchfork_criticality): "subcritical" or "supercritical", "" if not
    criticality: str = ""
    c2: float = float("nan")  # p - p* = c2 s^2 along the asymmetric pair
    c2_error: float = float("nan")  # its stated error (the fit's, or from the spacing check)
    # |c2 - c2 at the other spacing| where the spacing was checked (--check-spacing), else nan
    c2_spacing_change: float = float("nan")
    c2_precise: bool = False  # classified at the tighter tolerances (--precise)
    # p - p* per squared amplitude (half the distance between the pair's two orbits)
    amplitude_coefficient: float = float("nan")


@dataclass(frozen=True)
class Branch:
    """A continued branch: its points in order and the bifurcations found on it."""

    name: str
    period_multiple: int
    points: tuple[BranchPoint, ...]
    bifurcations: tuple[Bifurcation, ...]
    work: object
    stop_reason: str = "left the parameter bounds"

    @property
    def parameter(self) -> np.ndarray:
        return np.array([p.parameter for p in self.points])

    @property
    def observable(self) -> np.ndarray:
        return np.array([p.observable for p in self.points])

    @property
    def stable(self) -> np.ndarray:
        return np.array([p.stable for p in self.points])

    def switches(self, bounds: tuple[float, float]) -> list[tuple[Bifurcation, float]]:
        """``(bifurcation, toward)`` for each branch to switch to from this one, in the
        parameter range ``bounds``: one per branch point and period doubling, and at a
        pitchfork met from the asymmetric side (``meets``) the symmetric branch both ways,
        towards ``bounds[1]`` first (``toward`` matters only there:
        :meth:`Continuation.switch_branch`)."""
        start, stop = bounds
        return [
            (bif, toward)
            for bif in self.bifurcations
            if bif.kind in SWITCHABLE
            for toward in ((stop, start) if bif.meets == "mirror-symmetric" else (stop,))
        ]


@dataclass
class _Linear:
    """The linearisation at ``X = (u, p)``."""

    u: np.ndarray
    p: float
    F: np.ndarray  # (n,)
    Fp: np.ndarray  # (n,)
    pmap: PeriodMap
    M: np.ndarray | None  # (n, n) dense monodromy, or None (matrix-free)
    jvp: str = "variational"  # matrix-free products: "fd" (one period) or "variational"
    # multipliers(count) once computed: a located bifurcation's point and its critical
    # multiplier both ask for them (matrix-free: an Arnoldi of several periods each time)
    _multipliers: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    @property
    def squared(self) -> bool:
        """``pmap`` is ``G`` (half_period): the multipliers of ``P`` are the squares of its."""
        return isinstance(self.pmap, MirroredMap)

    def product(self, v) -> np.ndarray:
        """``M v``."""
        if self.M is not None:
            return self.M @ v
        if self.jvp == "fd":
            return self.pmap.jvp_fd(self.u, v, self.u + self.F)
        return self.pmap.jvp(self.u, v)

    def apply(self, v) -> np.ndarray:
        """``(M - I) v``."""
        return self.product(v) - v

    def bordered_solve(self, row, rhs_top, rhs_last) -> np.ndarray:
        """Solve ``[[M - I, F_p], [row^T]] x = (rhs_top, rhs_last)``; ``x (n + 1,)``."""
        n = self.u.size
        if self.M is not None:
            A = np.zeros((n + 1, n + 1))
            A[:n, :n] = self.M - np.eye(n)
            A[:n, n] = self.Fp
            A[n] = row
            return np.linalg.solve(A, np.concatenate([rhs_top, [rhs_last]]))
        from scipy.sparse.linalg import LinearOperator, gmres

        def matvec(x):
            return np.concatenate([self.apply(x[:n]) + self.Fp * x[n], [row @ x]])

        op = LinearOperator((n + 1, n + 1), matvec=matvec, dtype=float)
        b = np.concatenate([rhs_top, [rhs_last]])
        counter = [0]
        # A forward-difference product is good to ~sqrt(tol): asking GMRES for more would
        # only iterate on its noise.
        rtol = BORDERED_RTOL_FD if self.jvp == "fd" else 1e-10
        x, info = gmres(
            op, b, rtol=rtol, atol=0.0, restart=min(n + 1, 60), maxiter=20 if self.jvp != "fd" else 2,
            callback=lambda _: counter.__setitem__(0, counter[0] + 1), callback_type="pr_norm",
        )  # fmt: skip
        self.pmap.work.gmres_iterations += counter[0]
        if info < 0:
            raise ContinuationError(f"GMRES failed on the bordered system (info = {info}).")
        return x

    def picard_solve(self, V, MV, row, rhs_top, rhs_last) -> np.ndarray:
        """:meth:`bordered_solve` with ``M ~ M V V^T``: exact on ``span V``, ``0`` off it.

        ``V (n, k)`` is orthonormal and ``MV = M V`` (``k`` products, possibly from a nearby
        point). Writing ``x_u = V a + q`` with ``q`` orthogonal to ``V``, the bordered
        system becomes ``k + 1`` equations in ``(a, x_p)`` and ``q`` follows from them
        (Lust, Roose, Spence & Champneys 1998); ``k = 0`` is the Picard step ``M = 0``.
        """
        n, k = V.shape
        r_perp = rhs_top - V @ (V.T @ rhs_top)
        MV_perp = MV - V @ (V.T @ MV)
        Fp_perp = self.Fp - V @ (V.T @ self.Fp)
        row_u, row_p = row[:n], row[n]
        A = np.zeros((k + 1, k + 1))
        A[:k, :k] = V.T @ MV - np.eye(k)
        A[:k, k] = V.T @ self.Fp
        A[k, :k] = row_u @ V + row_u @ MV_perp
        A[k, k] = row_u @ Fp_perp + row_p
        b = np.concatenate([V.T @ rhs_top, [rhs_last + row_u @ r_perp]])
        y = np.linalg.solve(A, b)
        a, dp = y[:k], y[k]
        q = MV_perp @ a + Fp_perp * dp - r_perp
        return np.concatenate([V @ a + q, [dp]])

    def multipliers(self, count: int) -> tuple[np.ndarray, np.ndarray | None]:
        """Leading multipliers of ``P`` and their eigenvectors ``(n, k)`` (dense or Ritz)."""
        if count not in self._multipliers:
            self._multipliers[count] = self._eigen(count)
        return self._multipliers[count]

    def _eigen(self, count: int) -> tuple[np.ndarray, np.ndarray | None]:
        if self.M is not None:
            mu, vec = np.linalg.eig(self.M)
        else:
            n = self.u.size
            Pu = self.u + self.F
            mu, _, vec = floquet_multipliers(self.pmap, self.u, min(count, n), Pu, self.jvp, vectors=True)
        if self.squared:  # G's eigenvectors are P's, for the squares of G's multipliers
            mu = mu**2
        order = np.lexsort((-np.angle(mu), -np.abs(mu)))[:count]
        return mu[order], vec[:, order]


def _turn_degrees(a, b) -> float:
    """The angle between two unit tangents, either orientation (0 to 90 degrees)."""
    return float(np.degrees(np.arccos(np.clip(abs(a @ b), -1.0, 1.0))))


def _multiplier_jump(point: BranchPoint, new: BranchPoint, h: float) -> float:
    """The largest change of the ``LEADING`` multipliers from ``point`` to ``new`` (a step
    ``h``), relative beyond 1; one of modulus ``TREND_FROM`` or more is measured from its
    trend (``point``'s change over its own step, scaled to ``h``) where ``point`` has one."""
    lead = min(LEADING, new.multipliers.size, point.multipliers.size)
    old, now = point.multipliers[:lead], new.multipliers[:lead]
    scale = np.maximum(1.0, np.abs(old))
    jump = np.abs(now - old) / scale
    before = point.previous_multipliers
    if before is not None and before.size >= lead and point.step != 0.0:
        trend = old + (old - before[:lead]) * (h / point.step)
        jump = np.where(np.abs(old) >= TREND_FROM, np.minimum(jump, np.abs(now - trend) / scale), jump)
    return float(np.max(jump)) if lead else 0.0


@dataclass
class Continuation(BifurcationLocator):
    """How to continue: tolerances, step bounds, period multiple, linear algebra."""

    family: Family
    options: SolverOptions = field(default_factory=lambda: SolverOptions(rtol=1e-11, atol=1e-11))
    tol: float = 1e-8
    period_multiple: int = 1
    method: str = "auto"
    n_multipliers: int = 6
    step: float = 0.05
    min_step: float = 1e-5
    max_step: float = 0.2
    max_spectral_radius: float = MAX_SPECTRAL_RADIUS
    work: Work = field(default_factory=Work)
    # "krylov" only: "fd" products (one period each; F_p by a forward difference that reuses
    # P(u)) or "variational" (exact products, central F_p)
    jvp: str = "fd"
    # Continue mirror-symmetric orbits as fixed points of the half-period map G
    # (shooting.MirroredMap; needs Family.mirror_observe and period_multiple 1): half a
    # period per evaluation and product, and G - I stays regular where P has a
    # symmetry-breaking branch point (G has -1 there). Branches switched to are on P.
    half_period: bool = False
    # Tighten the integration where the period map's noise reaches tol (newton.TIGHTEN_FACTOR);
    # None: never. Each tightening is recorded in ``tightened`` as (parameter, rtol).
    tightest_rtol: float | None = TIGHTEST_RTOL
    tightened: list = field(default_factory=list)
    # Loosen it again after ``loosen_after`` points in a row at a tightened integration
    # (LOOSEN_AFTER; None: never), by the same factor, not above ``loosest_rtol`` (default:
    # ``options.rtol`` at construction). Each loosening is recorded in ``loosened``.
    loosen_after: int | None = LOOSEN_AFTER
    loosest_rtol: float | None = None
    loosened: list = field(default_factory=list)
    # corrected steps thrown away (turned too far, moved too far, multipliers jumped, or the
    # invariant changed) and retried shorter: work the step control failed to foresee
    rejected: int = field(default=0, init=False)
    _calm: int = field(default=0, init=False, repr=False)  # points in a row since the last change
    _wait: int = field(default=0, init=False, repr=False)  # points to wait before loosening
    _trying: bool = field(default=False, init=False, repr=False)  # the current step is a loosening's

    def __post_init__(self) -> None:
        if self.half_period and (self.family.mirror_observe is None or self.period_multiple != 1):
            raise ValueError("half_period needs Family.mirror_observe and period_multiple = 1.")
        if self.loosest_rtol is None:
            self.loosest_rtol = self.options.rtol
        self._wait = self.loosen_after or 0

    def _pmap(self, p: float, observe: bool = False) -> PeriodMap:
        extra = {}
        if self.half_period:
            if observe:
                times, observer = self.family.mirror_observe(p)
                extra = {"observer": lambda t, y: (observer(t, y), True), "observe_times": times}
            return MirroredMap(self.family.system(p), self.options, work=self.work, **extra)
        if observe and self.family.observe is not None:
            times, observer = self.family.observe(p, self.period_multiple)
            extra = {"observer": observer, "observe_times": times}
        return PeriodMap(
            self.family.system(p), self.options, multiple=self.period_multiple, work=self.work, **extra
        )

    def linearise(self, u, p, central: bool = False) -> _Linear:
        """The linearisation at ``(u, p)``. ``F_p``: a forward difference with difference
        products (one period), a central one otherwise or if ``central``."""
        pmap = self._pmap(p, observe=True)
        method = choose_method(self.method, u.size)
        fd = method == "krylov" and self.jvp == "fd"
        if method == "dense":
            Pu, M = pmap.monodromy(u)
        else:
            Pu, M = pmap(u), None
        dp = PARAM_FD * max(1.0, abs(p))
        # One-sided where the other side is not a parameter (M0 = 0, M0 = 1); forward with
        # difference products: error O(dp) + O(tol / dp) ~ 1e-6, one period instead of two.
        ahead = self._shifted_map(p + dp)
        behind = self._shifted_map(p - dp) if ahead is None or central or not fd else None
        if ahead is not None and behind is not None:
            Fp = (ahead(u) - behind(u)) / (2 * dp)
        elif ahead is None and behind is None:
            raise ValueError(f"{self.family.name} = {p:g} has no neighbour on either side to difference.")
        else:
            # against a plain P(u), run as its neighbour is (the dense monodromy's is another run)
            base = Pu if M is None else self._pmap(p)(u)
            Fp = (ahead(u) - base) / dp if ahead is not None else (base - behind(u)) / dp
        return _Linear(u, p, Pu - u, Fp, pmap, M, jvp="fd" if fd else "variational")

    def _shifted_map(self, p: float) -> PeriodMap | None:
        """The period map at ``p``, or ``None`` where ``p`` is outside the family's parameters
        (e.g. a moment fraction below 0): its difference is then taken on the other side."""
        try:
            return self._pmap(p)
        except ValueError:  # InputError is one
            return None

    def tangent(self, lin: _Linear, previous) -> np.ndarray:
        """Unit null vector of ``[F_u F_p]``, oriented along ``previous (n + 1,)``."""
        t = lin.bordered_solve(previous, np.zeros(lin.u.size), 1.0)
        t /= np.linalg.norm(t)
        return t if t @ previous >= 0 else -t

    def correct(self, X_pred, row, offset: float = 0.0):
        """Newton on ``F(u, p) = 0``, ``row . X = row . X_pred + offset``.

        Returns ``(X, linearisation at X, iterations)`` or ``None`` if it does not converge.
        """
        X = np.array(X_pred, dtype=float)
        n = X.size - 1
        target = row @ X_pred + offset
        previous = np.inf
        for it in range(CORRECTOR_MAXITER + 1):
            try:
                lin = self.linearise(X[:n], X[n])
            except (ComputationError, ValueError):  # a failed run, or a parameter out of range
                return None
            g = row @ X - target
            size = max(float(np.max(np.abs(lin.F))), abs(g))
            if size <= self.tol:
                return X, lin, it
            # Diverging (or stuck at the integration noise): give up, the caller halves h.
            if self._gives_up(it, size, previous, DIVERGENCE):
                return None
            previous = size
            self.work.newton_iterations += 1
            step = lin.bordered_solve(row, -lin.F, -g)
            X = X + step
            # Stalled at the integration noise with a negligible update: converged as far as
            # this tolerance of the integrator allows. The point records the residual at
            # its own state, from one plain evaluation there, which also observes its D (the
            # point needs that period anyway); the linearisation is the last one, a
            # negligible update away. Until 2026-12-21 it recorded the residual before the
            # update: where the branch is nearly vertical in p (F_p large), an update of
            # 1e-12 removes a residual of 1e-8, so points that P fixed to 1e-10 were
            # reported above tol, and the run tightened its integration for nothing.
            if np.max(np.abs(step)) <= STALL_STEP and size <= NOISE_FACTOR * self.tol:
                moved = self._moved(lin, X)
                return None if moved is None else (X, moved, it + 1)
        return None

    def _moved(self, lin: _Linear, X) -> _Linear | None:
        """``lin`` carried to ``X = (u, p)``: ``F`` from one plain (observed) evaluation there,
        the derivatives kept from ``lin``; ``None`` where that run fails."""
        n = X.size - 1
        try:
            pmap = self._pmap(X[n], observe=True)
            F = pmap(X[:n]) - X[:n]
        except (ComputationError, ValueError):
            return None
        return replace(lin, u=X[:n].copy(), p=float(X[n]), F=F, pmap=pmap)

    def _tighten(self, residual: float, p: float) -> bool:
        """If ``residual`` is above ``tol`` (a corrector stalled at the noise; ``inf``: it
        failed) and the integration may be tightened further, tighten it
        (:func:`~magfil.orbit.newton.tighter`, not below ``tightest_rtol``) and return True:
        the caller redoes its step."""
        options = tighter(self.options, self.tightest_rtol) if residual > self.tol else None
        if options is None:
            return False
        if self._trying:  # the loosening met the noise at once: wait twice as long next time
            self._wait = min(2 * self._wait, LOOSEN_WAIT_MAX * self.loosen_after)
        self.options = options
        self.tightened.append((float(p), options.rtol))
        self._calm, self._trying = 0, False
        return True

    def _loosen(self, p: float) -> None:
        """After ``_wait`` points in a row at a tightened integration, loosen it by
        ``TIGHTEN_FACTOR`` (not above ``loosest_rtol``) for the next step."""
        if not self.loosen_after or self._calm < self._wait or self.options.rtol >= self.loosest_rtol:
            return
        factor = min(TIGHTEN_FACTOR, self.loosest_rtol / self.options.rtol)
        self.options = self.options.replace(rtol=self.options.rtol * factor, atol=self.options.atol * factor)
        self.loosened.append((float(p), self.options.rtol))
        self._calm, self._trying = 0, True

    def _gives_up(self, it: int, size: float, previous: float, rate: float) -> bool:
        """A corrector stops at its last step, on a non-finite residual, or when a step
        shrank the residual by less than ``rate`` - only above the integration's noise,
        below which the residual may stall."""
        slow = size > rate * previous and size > NOISE_FACTOR * self.tol
        return it == CORRECTOR_MAXITER or not np.isfinite(size) or slow

    def correct_picard(self, X_pred, row, V):
        """:meth:`correct` by Newton-Picard chords: ``None`` where it contracts too slowly.

        The products ``M V`` and ``F_p`` are formed once, at the predicted point (``k + 1``
        periods for ``V (n, k)``, one more where ``F_p`` is a central difference: where the
        branch is nearly vertical in ``p``, ``|tau_p| < VERTICAL``, i.e.
        ``|(M - I)^-1 F_p| > 10``, as near a pitchfork, a chord keeps the forward
        difference's error in every step and they crawled); every step after that costs one
        period, ``P`` at the new point. The error then shrinks per step by about the largest
        multiplier off ``span V`` (below ``PICARD_SUBSPACE`` at the previous point) plus the
        change of ``M`` between the predicted and the corrected point. Steps that shrink the residual
        less than ``PICARD_CONTRACTION`` give up, and the caller takes GMRES-Newton.
        """
        X = np.array(X_pred, dtype=float)
        n = X.size - 1
        target = row @ X_pred
        try:
            lin = self.linearise(X[:n], X[n], central=abs(row[-1]) < VERTICAL)
            MV = np.column_stack([lin.product(v) for v in V.T]) if V.shape[1] else np.zeros((n, 0))
        except (ComputationError, ValueError):
            return None
        previous = np.inf
        for it in range(CORRECTOR_MAXITER + 1):
            g = row @ X - target
            size = max(float(np.max(np.abs(lin.F))), abs(g))
            if size <= self.tol:
                return X, lin, it
            if self._gives_up(it, size, previous, PICARD_CONTRACTION):
                return None
            previous = size
            self.work.newton_iterations += 1
            step = lin.picard_solve(V, MV, row, -lin.F, -g)
            X = X + step
            lin = self._moved(lin, X)
            if lin is None:
                return None
            # As in correct(): an update this small near the noise ends it. Where the branch
            # is nearly vertical in p, F_p is large (~8e3 at M0 = 0.3, N = 20, Sp = 1.2797)
            # and a residual of 5e-7 is a point off by 6e-11 in p; the period map's own
            # noise there is ~1e-8 (perturbations of 1e-9 in theta move it that much).
            if np.max(np.abs(step)) <= STALL_STEP and size <= NOISE_FACTOR * self.tol:
                return X, lin, it + 1
        return None

    def _picard_subspace(self, point: BranchPoint) -> np.ndarray | None:
        """Orthonormal ``(n, k)`` basis of ``point``'s Ritz vectors with ``|mu| >= PICARD_SUBSPACE``
        (complex pairs by their real and imaginary parts); ``None`` without Ritz vectors."""
        if point.vectors is None or choose_method(self.method, point.u.size) != "krylov" or self.jvp != "fd":
            return None
        modulus = np.abs(point.multipliers[: point.vectors.shape[1]])
        if self.half_period:  # these are P's, the squares of those of G, which the chords solve
            modulus = np.sqrt(modulus)
        keep = modulus >= PICARD_SUBSPACE
        W = point.vectors[:, keep]
        W = np.column_stack([W.real, W.imag]) if np.iscomplexobj(W) else W
        if W.shape[1] == 0:
            return W.real
        Q, R = np.linalg.qr(W)
        rank = np.abs(np.diag(R)) > 1e-8 * max(1.0, float(np.abs(R).max()))
        return Q[:, rank]

    def start(self, u0, p0, direction: float = 1.0) -> BranchPoint:
        """Correct ``u0`` at fixed ``p0`` and take the tangent pointing to ``direction * p``."""
        X0 = np.concatenate([u0, [p0]])
        row = np.zeros(X0.size)
        row[-1] = 1.0
        out = self.correct(X0, row)
        # a start that fails, or converges only to the noise, is tried again tighter
        while self._tighten(np.inf if out is None else float(np.max(np.abs(out[1].F))), p0):
            out = self.correct(X0 if out is None else out[0], row)
        if out is None:
            raise ContinuationError(
                f"no periodic orbit converged near the guess at {self.family.name} = {p0:g}."
            )
        X, lin, it = out
        tau = self.tangent(lin, np.sign(direction) * row)
        return self._point(X, lin, tau, it, 0.0)

    def _point(self, X, lin, tau, iterations, step) -> BranchPoint:
        mu, vectors = lin.multipliers(self.n_multipliers)
        p, u = float(X[-1]), X[:-1].copy()
        seen = lin.pmap.observation(u) if np.array_equal(u, lin.u) else None
        if seen is not None:
            obs, inv = seen
        else:
            obs = (
                self.family.observable(p, u, self.period_multiple) if self.family.observable else float("nan")
            )
            inv = self.family.invariant(p, u, self.period_multiple) if self.family.invariant else None
        residual = float(np.max(np.abs(lin.F)))
        vectors = vectors if lin.M is None else None  # dense: no subspace needed
        return BranchPoint(
            p, u, tau, mu, float(obs), iterations, step, residual, inv, vectors, rtol=self.options.rtol
        )

    def _invariant(self, point: BranchPoint):
        if point.invariant is not None or self.family.invariant is None:
            return point.invariant
        return self.family.invariant(point.parameter, point.u, self.period_multiple)

    def advance(self, point: BranchPoint, h: float, land_at: float | None = None):
        """One predictor-corrector step of arclength ``h``; ``(point, h used)``.

        With ``land_at``, the step ends on the parameter value ``land_at`` instead (the end
        of the range, which the step of ``h`` would cross): the predictor is cut to reach
        it, the corrector holds the parameter there, and the step must pass the same tests
        as any other; one try, ``None`` if it fails (the caller then takes the plain step).
        """
        X = np.concatenate([point.u, [point.parameter]])
        first, refreshed = h, False
        V = self._picard_subspace(point)  # the chords' subspace: the point's, for every retry
        self._loosen(point.parameter)
        natural = None
        if land_at is not None:
            h = (land_at - point.parameter) / point.tangent[-1]
            natural = np.zeros_like(point.tangent)
            natural[-1] = 1.0  # natural parameter: p = land_at
        while abs(h) >= self.min_step or land_at is not None:
            if (
                land_at is None
                and not refreshed
                and abs(h) <= REFRESH_FRACTION * abs(first)
                and self._secant(point)
            ):
                # A secant tangent is the tangent at the middle of the last step, not at its
                # end: where the branch bends sharply, it is off by half the bend however
                # short the next step, and every step fails the turn test. Take the true
                # tangent at the point once and start again from half the first step.
                lin = self.linearise(point.u, point.parameter)
                point = replace(point, tangent=self.tangent(lin, point.tangent))
                refreshed, h = True, 0.5 * first
            out, corrector = None, "newton-picard"
            row = point.tangent if natural is None else natural  # the tangent as refreshed above
            X_pred = X + h * point.tangent
            if land_at is not None:
                X_pred[-1] = land_at  # exactly, not to round-off
            if V is not None:
                out = self.correct_picard(X_pred, row, V)
            if out is None:
                out, corrector = self.correct(X_pred, row), "newton"
            if out is not None:
                Xn, lin, it = out
                if lin.jvp == "fd":
                    # The secant as the next tangent: it saves a bordered GMRES per point
                    # (a fifth of a point's periods); its parameter component changes sign
                    # across a fold just as the tangent's does. Bifurcations are still
                    # located with true tangents (locate).
                    tau = np.sign(h) * (Xn - X) / np.linalg.norm(Xn - X)
                else:
                    tau = self.tangent(lin, point.tangent)
                # A sharp turn or a long correction means the corrector may have jumped to
                # another branch (near a fold the branches come close): take a shorter step.
                turn = _turn_degrees(tau, point.tangent)
                moved = np.linalg.norm(Xn - (X + h * point.tangent))
                if turn <= MAX_TURN_DEGREES and moved <= MAX_CORRECTION * abs(h):
                    if self._tighten(float(np.max(np.abs(lin.F))), float(Xn[-1])):
                        continue  # the same step, at the tighter integration
                    new = self._point(Xn, lin, tau, it, h)
                    # the distance between where the two tangents sit (a refreshed one: at its point)
                    lag = 0.0 if refreshed else self._tangent_lag(point)
                    new = replace(
                        new,
                        corrector=corrector,
                        previous_multipliers=point.multipliers,
                        curvature=float(turn) / (abs(h) + lag - self._tangent_lag(new)),
                        previous_curvature=point.curvature,
                    )
                    # Two nearly parallel branches (a pitchfork's, near its fold) can pass
                    # both tests above; the leading multipliers still tell them apart.
                    jump = _multiplier_jump(point, new, h)
                    same_kind = self._invariant(new) == self._invariant(point)
                    if (jump <= MAX_MULTIPLIER_CHANGE and same_kind) or abs(h) <= 4 * self.min_step:
                        self._calm, self._trying = self._calm + 1, False
                        return new, h
                self.rejected += 1
            if land_at is not None:
                return None
            h *= 0.5
        # A collapsed step may be the period map's noise (correctors that neither converge
        # nor stall): before giving up, the same step at a tighter integration.
        if self._tighten(np.inf, point.parameter):
            return self.advance(point, first)
        raise ContinuationError(
            f"the step fell below {self.min_step:g} at {self.family.name} = {point.parameter:.6g}."
        )

    def _fold_behind_the_secant(self, point: BranchPoint, new: BranchPoint) -> bool:
        """Whether the multiplier through +1 between ``point`` and ``new`` is a fold that
        ``new``'s secant tangent has not turned for yet.

        A secant tangent is the direction of the last step, so it turns one step after the
        branch: a step that ends just past a fold sees the multiplier through +1 but not the
        turn, and would report a ``branch_point`` there besides the fold that the next step
        reports at the same parameter. The true tangent at ``new`` (one bordered solve, at
        these points only) decides. The fold is left to the next step to locate: between
        ``new`` and the next point, both past the turn, the bracket is short, where one from
        ``point`` can reach back to a pitchfork the branch was born at (``tau_p = 0`` there too).

        A true tangent that has turned from ``new``'s secant by more than a step may turn
        (``MAX_TURN_DEGREES``) is not the branch's: just past a branch point ``M - I`` is
        nearly singular along the other branch, and the bordered solve with difference
        products picks that direction up (N = 20, M0 = 0.1, the symmetric gait at its
        pitchfork: 30 degrees, and the pitchfork went unreported; the N = 100, M0 = 0.1
        fold behind a secant: 0.08 degrees).
        """
        tau = self._true_tangent(new)
        if np.sign(tau[-1]) == np.sign(point.tangent[-1]):
            return False
        return bool(_turn_degrees(tau, new.tangent) <= MAX_TURN_DEGREES)

    def _secant(self, point: BranchPoint) -> bool:
        """Whether ``point``'s tangent is a secant (matrix-free difference products)."""
        return point.step != 0.0 and choose_method(self.method, point.u.size) == "krylov" and self.jvp == "fd"

    def _tangent_lag(self, point: BranchPoint) -> float:
        """How far behind ``point`` its tangent sits on the branch: a secant, the direction
        of the step that reached it, half that step; a true tangent, nowhere."""
        return 0.5 * abs(point.step) if self._secant(point) else 0.0

    def next_step(self, point: BranchPoint, h: float) -> float:
        chords = point.corrector == "newton-picard"
        easy = EASY_PICARD_ITERATIONS if chords else EASY_ITERATIONS
        hard = CORRECTOR_MAXITER - (1 if chords else 2)
        if point.iterations <= easy:
            h *= STEP_GROW
        elif point.iterations >= hard:
            h *= 0.5
        kappa = point.curvature
        dense = choose_method(self.method, point.u.size) == "dense"
        target = DENSE_TURN_TARGET_DEGREES if dense else TURN_TARGET_DEGREES
        if kappa > 0.0:  # NaN (not known) compares False
            if point.previous_curvature > 0.0:  # a tightening bend tightens on (at most 2x)
                kappa *= float(np.clip(kappa / point.previous_curvature, 1.0, 2.0))
            # the next turn spans this point's tangent lag and the next step (half of it for
            # the next point's secant)
            longest = (target / kappa - self._tangent_lag(point)) / (0.5 if self._secant(point) else 1.0)
            h = min(h, max(longest, 0.5 * abs(point.step)))  # halved at most, as on a hard step
        return float(np.clip(h, self.min_step, self.max_step))

    def run(
        self,
        start: BranchPoint,
        bounds: tuple[float, float],
        max_points: int = 200,
        on_point: Callable[[BranchPoint, list[Bifurcation]], None] | None = None,
        previous: tuple[BranchPoint, ...] = (),
        h: float | None = None,
    ) -> Branch:
        """Continue from ``start`` until the parameter leaves ``bounds`` or ``max_points``.

        ``previous`` are points already on the branch (a resumed run); ``on_point`` is called
        with each new point and the bifurcations found just before it.
        """
        lo, hi = min(bounds), max(bounds)
        points = list(previous) or [start]
        if not previous and on_point:
            on_point(start, [])
        bifurcations: list[Bifurcation] = []
        h = self.step if h is None else h
        point = points[-1]
        reason = "left the parameter bounds"
        while lo <= point.parameter <= hi:
            outward = np.sign(h) * point.tangent[-1]
            if len(points) > 1 and (
                (point.parameter == hi and outward > 0) or (point.parameter == lo and outward < 0)
            ):
                reason = self._end_reason(point.parameter)  # a resumed branch that had landed there
                break
            if len(points) >= max_points:
                reason = f"reached max_points = {max_points}"
                break
            rho = float(np.max(np.abs(point.multipliers)))
            if rho > self.max_spectral_radius:
                why = (
                    "single shooting too inaccurate"
                    if self.max_spectral_radius >= MAX_SPECTRAL_RADIUS
                    else "the bound set"
                )
                reason = f"spectral radius {rho:.3g} > {self.max_spectral_radius:g}: {why}"
                break
            # A step that would cross the end of the range lands on it instead: the branch
            # ends at the value asked for, and a parameter that cannot go past it (M0 = 1)
            # is not crawled towards in ever shorter steps.
            crossing = point.parameter + h * point.tangent[-1]
            end = hi if crossing > hi else lo if crossing < lo else None
            landed = None if end is None else self.advance(point, h, land_at=end)
            try:
                new, used = landed if landed is not None else self.advance(point, h)
            except ContinuationError as exc:
                # Typically single shooting losing accuracy on a strongly unstable orbit
                # (a multiplier of several hundred amplifies the integration error by as much).
                rho = float(np.max(np.abs(point.multipliers)))
                reason = f"{exc} (spectral radius there {rho:.3g})"
                break
            kinds = self.detect(point, new)
            if "branch_point" in kinds and self._secant(new) and self._fold_behind_the_secant(point, new):
                kinds.remove("branch_point")
            before = points[-2] if len(points) >= 2 else None
            # a branch point flagged where the step went through the symmetric branch is that
            # pitchfork, located on the twin test instead (detect flags no fold beside it)
            met = self._through_its_twin(point, new, len(points)) if "branch_point" in kinds else None
            if met is not None:
                kinds.remove("branch_point")
            found = [self.locate(k, point, new, len(points), before) for k in kinds]
            if met is None:
                met = next(
                    (b for b in found if b.kind == "fold" and self._meets_its_twin(points[-3:], b)), None
                )
            else:
                found.append(met)
            if met is not None:  # one event: a fold or branch point found with it is the same pitchfork
                others = [b for b in found if b is not met and b.kind not in ("fold", "branch_point")]
                found = [replace(met, kind="branch_point", meets="mirror-symmetric"), *others]
            bifurcations.extend(found)
            points.append(new)
            if on_point:
                on_point(new, found)
            if met is not None:
                reason = (
                    f"met the mirror-symmetric branch at its pitchfork ({self.family.name} = "
                    f"{met.parameter:.6g}): beyond it this branch runs on as its own mirror twin (the same D)"
                )
                break
            if landed is not None:
                reason = self._end_reason(end)
                break
            h = self.next_step(new, used)
            point = new
        return Branch(
            self.family.name,
            self.period_multiple,
            tuple(points),
            tuple(bifurcations),
            self.work.frozen(),
            reason,
        )

    def _meets_its_twin(self, last: list[BranchPoint], fold: Bifurcation) -> bool:
        """Whether the fold located after the ``last`` points of the branch is where an
        asymmetric branch meets the symmetric one: the located orbit is its own mirror twin
        to a tenth of the farthest of those points' distance from its twin (a fold flagged a
        step late by a secant tangent lies behind the last point, which is then near it).

        At a pitchfork the asymmetric orbits are ``u* +- a v``, the parameter ``p* + c a^2``:
        along them ``p`` turns at ``a = 0``, which the fold test reports (N = 10, M0 = 0.05, opposite polarity, from Sp = 3 down: a "fold" at 2.408258
        with D = -0.164929, the pitchfork, then the twin's fold and back to Sp = 3)."""
        mirror = self.family.mirror
        if mirror is None or self.half_period or self.period_multiple != 1:
            return False
        try:
            before = max(float(np.max(np.abs(mirror(q.parameter, q.u) - q.u))) for q in last)
            at = float(np.max(np.abs(mirror(fold.parameter, fold.u) - fold.u)))
        except (ComputationError, ValueError):
            return False
        # a symmetric branch's points are their own twins to the noise: none of this applies
        return before > TWIN_ASYMMETRIC and at <= TWIN_FRACTION * before

    def _through_its_twin(self, a: BranchPoint, b: BranchPoint, index: int) -> Bifurcation | None:
        """The pitchfork where the step from ``a`` to ``b`` of an asymmetric branch passed
        through the symmetric branch onto its own mirror twin, or ``None`` where it did not.

        Near a pitchfork the asymmetric orbits are ``u* +- c v`` with ``v`` antisymmetric,
        so ``twin(u) - u ~ -+2 c v`` turns round across it: the step went through where the
        signs of ``(twin(u) - u) . (twin(u_a) - u_a)`` differ, and the pitchfork is that
        product's zero, located as any bifurcation. The fold of the parameter at the pitchfork
        (``_meets_its_twin``) shows only if the step does not also pass the twin's own fold,
        which along a branch that the parameter barely moves on is as near: N = 8,
        M0 = 0.05, opposite polarity, from Sp = 2.425 down, one step went from
        D = -0.164184, before the pitchfork (2.420854, D = -0.164599), to D = -0.131870, past
        the twin's fold (2.420666), with the same sign of the parameter's tangent at both."""
        mirror = self.family.mirror
        if mirror is None or self.half_period or self.period_multiple != 1:
            return None
        try:
            ref = mirror(a.parameter, a.u) - a.u
            if float(np.max(np.abs(ref))) <= TWIN_ASYMMETRIC:
                return None  # a symmetric branch
            ref = ref / np.linalg.norm(ref)

            def side(q: BranchPoint) -> float:
                return float((mirror(q.parameter, q.u) - q.u) @ ref)

            if side(b) >= 0:
                return None
            return replace(self.locate("branch_point", a, b, index, test=side), meets="mirror-symmetric")
        except (ComputationError, ValueError):
            return None

    def _end_reason(self, end: float) -> str:
        return f"reached the end of the range, {self.family.name} = {end:g}"

    def for_other_branch(self, period_multiple: int, half_period: bool = False) -> Continuation:
        """This continuation's settings for a branch switched to (:meth:`switch_branch`, or
        its resumption): on ``P`` (``G`` with ``half_period``), with ``period_multiple``,
        sharing ``work``, its records of tightening and loosening starting from this one's."""
        settings = {f.name: getattr(self, f.name) for f in fields(self) if f.init}
        return Continuation(
            **{
                **settings,
                "period_multiple": period_multiple,
                "work": self.work,
                "half_period": half_period,
                "tightened": list(self.tightened),
                "loosened": list(self.loosened),
            }
        )

    def switch_to_symmetric(self, bif: Bifurcation, toward: float) -> tuple[Continuation, BranchPoint]:
        """The symmetric branch through a pitchfork that an asymmetric branch met
        (``bif.meets``): its orbit there, the located one made its own twin (the mean of it
        and its mirror image), corrected on ``G`` (regular there: ``G`` has -1, not +1), and
        continued on ``G`` towards the parameter ``toward``."""
        if self.family.mirror is None or self.family.mirror_observe is None:
            raise ContinuationError(
                "switching to the symmetric branch needs a family with its mirror symmetry."
            )
        other = self.for_other_branch(1, half_period=True)
        u = 0.5 * (bif.u + self.family.mirror(bif.parameter, bif.u))
        return other, other.start(u, bif.parameter, np.sign(toward - bif.parameter) or 1.0)

    def switch_branch(
        self, bif: Bifurcation, amplitude: float = 1e-2, toward: float | None = None
    ) -> tuple[Continuation, BranchPoint]:
        """A first point on the branch that crosses at ``bif`` (its eigenvector: dense or Ritz).

        At a ``branch_point`` the other branch has the same period; at a ``period_doubling``
        it has twice the period, and the orbit's period-2 map has a multiplier +1 with the
        flip eigenvector. In both cases the new orbits are ``u* + a v + O(a^2)`` with ``v``
        the critical eigenvector: ``(u, p)`` is corrected on the hyperplane
        ``v . (u - u*) = a`` (the sign of ``amplitude`` picks the side tried first). Returns
        the :class:`Continuation` for the new branch and its first point, whose tangent
        points away from ``u*``.

        The crossing branch's first point has a multiplier near +1 (the critical one,
        continued; at a period doubling the period-2 map's). Where the corrector does not
        converge at ``amplitude``, or converges onto a point with no multiplier within
        ``SWITCH_NEAR_UNIT`` of +1 (another branch), the other side and then a third and a
        tenth of the amplitude are tried (``SWITCH_TRIES``): a square-wave field at N = 10
        failed at ``+1e-2``, and at ``+3e-2`` landed on the horseshoe (multipliers 7e-5).
        Where every converged try fails the multiplier test (a branch whose multipliers move
        fast), the first of them is returned, as before these tries.
        """
        if bif.meets == "mirror-symmetric":  # met from the asymmetric side: the symmetric branch
            return self.switch_to_symmetric(bif, bif.parameter + 1.0 if toward is None else toward)
        if bif.kind not in SWITCHABLE or bif.eigenvector is None:
            raise ContinuationError(
                "branch switching needs a branch point or a period doubling with its eigenvector."
            )
        other = self.for_other_branch(self.period_multiple * (2 if bif.kind == "period_doubling" else 1))
        v = np.real(bif.eigenvector)
        v = v / np.linalg.norm(v)
        row = np.concatenate([v, [0.0]])
        converged = None  # the first point that converged, where none passes the multiplier test
        for scale in SWITCH_TRIES:
            a = scale * amplitude
            out = other.correct(np.concatenate([bif.u + a * v, [bif.parameter]]), row)
            if out is None:
                continue
            X, lin, it = out
            first = other._point(X, lin, other.tangent(lin, np.sign(a) * row), it, 0.0)
            if np.min(np.abs(np.asarray(first.multipliers) - 1.0)) <= SWITCH_NEAR_UNIT:
                return other, first
            converged = converged or first
        if converged is not None:
            return other, converged
        raise ContinuationError(
            f"no orbit of the other branch converged near {self.family.name} = {bif.parameter:g} "
            f"(tried {', '.join(f'{s * amplitude:+.3g}' for s in SWITCH_TRIES)} along the critical "
            "eigenvector)."
        )

    def switch_period_doubling(self, bif: Bifurcation, amplitude: float = 1e-2) -> BranchPoint:
        """The first point of :meth:`switch_branch` at a period doubling."""
        return self.switch_branch(bif, amplitude)[1]
