"""Mode maps from orbits: curves of the gait's transitions in the (Sp, M0) plane (issue #9, item 5).

Opposite polarity, seed Fig. 5: small Sp swims forward, then backward, then in the
"horseshoe" mode. On orbits (docs/bifurcations.md) the forward and backward gaits are one
mirror-symmetric gait, ``theta(t + pi) = -theta(t)``, whose D changes sign smoothly, and it
loses stability at a symmetry-breaking pitchfork to a pair of asymmetric gaits. Both
transitions are zeros of a scalar on the symmetric gait:

* reversal: ``D = 0``;
* pitchfork: ``mu + 1 = 0`` for the multiplier ``mu`` of the *half-period map*
  ``G = S o H`` nearest -1 (``P = G o G``; ``G`` through -1 is ``P`` through +1).

The symmetric gait is computed as a fixed point of ``G`` (:class:`MirroredMap`), which is
non-degenerate at the pitchfork (``G - I`` is regular when ``G`` has -1), so Newton converges
right through the transition, over half a period per evaluation.

:func:`trace_zero` then continues the zero ``p*(q)`` of a test function in a second parameter
``q`` - the two-parameter continuation of the bifurcation by its test function (Kuznetsov,
*Elements of Applied Bifurcation Theory*, §10.2): a secant predictor in ``q``, a secant
(Illinois-safeguarded) corrector in ``p``, each evaluation warm-started from the nearest
gait already computed.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..errors import ComputationError, InputError
from ..model import FilamentModel, geometry
from ..params import FilamentParams, SolverOptions
from ..simulation import D_QUADRATURE_NODES, PERIOD, midpoint_velocities
from .gait import (
    GUESS_OPTIONS,
    GUESS_PERIODS,
    ORBIT_OPTIONS,
    ORBIT_TOL,
    field_name,
    filament_system,
    mirror_symmetric_field,
)
from .marching import march
from .newton import solve_fixed_point
from .shooting import MirroredMap, PeriodMap, Work, sort_multipliers  # noqa: F401 (MirroredMap: re-exported)

TRACE_TOL = 1e-5  # |p - p*| at which a point of a traced curve is accepted
TRACE_MAXITER = 12  # corrector evaluations per point
MAX_SECANT = 0.25  # longest unbracketed secant step, relative to max(1, |p|)


@dataclass(frozen=True)
class SymmetricGait:
    """A mirror-symmetric gait, as a fixed point of ``G``, with its D and ``G``'s multipliers."""

    params: FilamentParams
    theta: np.ndarray  # (N,) at t = 0
    drift: float  # D per field period (twice the half period's: the mirror keeps x)
    residual: float  # max |G(theta) - theta|
    multipliers: np.ndarray  # of G, by decreasing modulus
    periods: float  # field periods integrated

    @property
    def flip(self) -> float:
        """``mu + 1`` for the smallest real multiplier ``mu`` of ``G``: the pitchfork's test function.

        Positive while every real multiplier is above -1, zero at the pitchfork, negative
        beyond it; continuous as ``mu`` passes -1 (the multiplier *nearest* -1 would jump
        to the cluster near 0 once ``mu < -2``).
        """
        real = self.multipliers[
            np.abs(self.multipliers.imag) <= 1e-9 * np.maximum(1, np.abs(self.multipliers))
        ]
        return float(np.min(real.real) + 1.0) if real.size else float("nan")

    @property
    def stable(self) -> bool:
        return bool(np.max(np.abs(self.multipliers)) < 1.0)


def half_period_drift(params: FilamentParams):
    """``(times, observer)`` for :class:`MirroredMap`: D per field period from half a period."""
    model = FilamentModel.from_params(params)
    x, w = np.polynomial.legendre.leggauss(D_QUADRATURE_NODES)
    half = PERIOD / 2
    times = 0.5 * (x + 1.0) * half

    def observe(t, states):
        u = midpoint_velocities(model, t, states)[:, 0]
        return 2.0 * float(u @ (0.5 * half * w))

    return times, observe


def solve_on_half_period_map(params: FilamentParams, guess, options, tol, work=None, **newton):
    """``(G, its fixed point near guess, D per field period there)``: Newton on ``G = S o H``.

    ``work`` (optional) is the :class:`~magfil.orbit.shooting.Work` to count into;
    ``newton`` goes to :func:`~magfil.orbit.newton.solve_fixed_point` (method,
    n_multipliers, jvp). Raises :class:`~magfil.orbit.newton.NewtonError` if it fails.
    """
    if not mirror_symmetric_field(params):
        raise InputError(
            f"the half-period map needs a field that is its own mirror image half a period on, "
            f"B(t + pi) = (Bx, -By)(t); the {field_name(params)} field is not."
        )
    times, observe = half_period_drift(params)
    gmap = MirroredMap(
        filament_system(params),
        options,
        observer=observe,
        observe_times=times,
        work=Work() if work is None else work,
    )
    fixed = solve_fixed_point(gmap, np.asarray(guess, float), tol=tol, **newton)
    return gmap, fixed, float(gmap.observed_at(fixed.u))


def symmetric_gait(
    params: FilamentParams,
    guess=None,
    options: SolverOptions = ORBIT_OPTIONS,
    tol: float = ORBIT_TOL,
    method: str = "krylov",
    n_multipliers: int = 4,
) -> SymmetricGait:
    """The mirror-symmetric gait of ``params`` near ``guess`` (default: the straight start's).

    Raises :class:`~magfil.orbit.newton.NewtonError` if Newton on ``G`` does not converge
    (e.g. no symmetric gait near the guess). ``method="krylov"`` (Newton-Picard on
    difference products) is the default at every N: the dense variational monodromy is
    several times dearer already at N = 10.
    """
    from ..simulation import simulate

    guess_periods = 0
    if guess is None:
        run = simulate(params, periods=GUESS_PERIODS, samples_per_period=4, options=GUESS_OPTIONS)
        guess = geometry.unpack(run.states[-1])[1]
        guess_periods = GUESS_PERIODS
    gmap, fixed, drift = solve_on_half_period_map(
        params, guess, options, tol, method=method, n_multipliers=n_multipliers
    )
    gmap.work.periods += guess_periods
    return SymmetricGait(
        params,
        fixed.u,
        float(drift),
        fixed.residual,
        sort_multipliers(fixed.multipliers),
        gmap.work.periods + gmap.work.variational_periods,
    )


@dataclass
class TracedCurve:
    """Points ``(q, p*)`` of a traced zero and what was computed there."""

    q: list[float] = field(default_factory=list)
    p: list[float] = field(default_factory=list)
    states: list = field(default_factory=list)
    evaluations: list[int] = field(default_factory=list)
    stop_reason: str = "done"


def trace_zero(
    evaluate: Callable[[float, float, object], tuple[float, object]],
    q_values,
    p_range: tuple[float, float],
    tol: float = TRACE_TOL,
    scan_step: float = 0.02,
    max_halvings: int = 3,
    on_point: Callable[[TracedCurve], None] | None = None,
) -> TracedCurve:
    """Continue the zero ``p*(q)`` of ``psi(p, q)`` along ``q_values``.

    ``evaluate(p, q, guess) -> (psi, state)`` computes the test function at ``(p, q)``
    from a guess ``state`` (``None``: its own default) and returns the state it converged
    to. The first zero is bracketed by a scan of ``p_range`` in steps of ``scan_step``,
    each evaluation warm-started from the previous one, then located by Illinois. Each
    next one starts from the secant predictor through the last two points (the last one
    only, at the second), corrected by secant steps that keep a bracket (Illinois) once
    one is found. A point whose corrector fails is retried at the midpoint in ``q`` (at
    most ``max_halvings`` times); then the trace stops (``stop_reason``).
    """
    curve = TracedCurve()
    q_values = [float(q) for q in q_values]
    try:
        a, fa, sa, b, fb, sb, n = _scan(evaluate, q_values[0], p_range, scan_step)
        p, state, n_eval = _zero_in_p(evaluate, q_values[0], (a, fa, sa), (b, fb, sb), tol)
    except (ComputationError, ValueError) as exc:
        curve.stop_reason = f"at q = {q_values[0]:g}: {exc}"
        return curve
    _append(curve, q_values[0], p, state, n + n_eval, on_point)

    def attempt(q: float) -> None:
        if len(curve.q) == 1:
            a = curve.p[-1]
        else:
            slope = (curve.p[-1] - curve.p[-2]) / (curve.q[-1] - curve.q[-2])
            a = curve.p[-1] + slope * (q - curve.q[-1])
        b = a + max(10 * tol, 1e-3 * max(1.0, abs(a)))
        fa, sa = evaluate(a, q, curve.states[-1])
        fb, sb = evaluate(b, q, sa)
        p, state, n_eval = _zero_in_p(evaluate, q, (a, fa, sa), (b, fb, sb), tol)
        _append(curve, q, p, state, n_eval + 2, on_point)

    curve.stop_reason = march(q_values[1:], lambda: curve.q[-1], attempt, max_halvings)
    return curve


def _append(curve: TracedCurve, q, p, state, n_eval, on_point) -> None:
    curve.q.append(q)
    curve.p.append(p)
    curve.states.append(state)
    curve.evaluations.append(n_eval)
    if on_point:
        on_point(curve)


def _scan(evaluate, q, p_range, step):
    """The first sign change of ``psi(., q)`` on ``p_range``, warm-started step by step."""
    lo, hi = p_range
    step = abs(step) * np.sign(hi - lo)
    a = lo
    fa, sa = evaluate(a, q, None)
    n = 1
    while (hi - a) * np.sign(step) > 0:
        b = a + step if (hi - a - step) * np.sign(step) > 0 else hi
        fb, sb = evaluate(b, q, sa)
        n += 1
        if np.sign(fb) != np.sign(fa):
            return a, fa, sa, b, fb, sb, n
        a, fa, sa = b, fb, sb
    raise ComputationError(f"the test function does not change sign on p in [{lo:g}, {hi:g}].")


def _zero_in_p(evaluate, q, first, second, tol):
    """Secant steps from ``first``, ``second = (p, psi, state)``; Illinois once bracketed."""
    (a, fa, sa), (b, fb, sb) = first, second
    have_bracket = np.sign(fa) != np.sign(fb)
    side = 0
    for n in range(1, TRACE_MAXITER + 1):
        if not (np.isfinite(fa) and np.isfinite(fb)) or fa == fb:
            raise ComputationError(f"the test function is flat or not finite near p = {b:g}.")
        c = (a * fb - b * fa) / (fb - fa)
        if not have_bracket and abs(c - b) > MAX_SECANT * max(1.0, abs(b)):
            raise ComputationError(f"the secant step from p = {b:g} to {c:g} is too long.")
        fc, sc = evaluate(c, q, sb if abs(c - b) <= abs(c - a) else sa)
        step = min(abs(c - a), abs(c - b))
        if have_bracket:  # Illinois: keep the bracket, halve a stale end
            if np.sign(fc) == np.sign(fa):
                a, fa, sa = c, fc, sc
                if side == -1:
                    fb *= 0.5
                side = -1
            else:
                b, fb, sb = c, fc, sc
                if side == 1:
                    fa *= 0.5
                side = 1
            done = abs(b - a) <= tol or step <= 0.1 * tol
        else:  # plain secant until the zero is bracketed
            have_bracket = np.sign(fc) != np.sign(fb)
            a, fa, sa, b, fb, sb = b, fb, sb, c, fc, sc
            done = abs(b - a) <= 0.1 * tol
        if done or fc == 0.0:
            return c, sc, n
    raise ComputationError(f"no zero of the test function to {tol:g} in {TRACE_MAXITER} evaluations.")


def symmetric_test(
    kind: str, base: FilamentParams, p_name: str = "sperm_number", q_name: str = "m0_fraction"
):
    """``evaluate(p, q, guess)`` for :func:`trace_zero` on the symmetric gait of ``base``.

    ``kind``: ``"reversal"`` (``psi = D``) or ``"pitchfork"`` (``psi = mu + 1`` of ``G``).
    The state passed along is the :class:`SymmetricGait`.
    """
    if kind not in ("reversal", "pitchfork"):
        raise ValueError(f"kind must be 'reversal' or 'pitchfork', got {kind!r}.")

    def evaluate(p: float, q: float, guess):
        params = base.replace(**{p_name: float(p), q_name: float(q)})
        gait = symmetric_gait(params, guess=None if guess is None else guess.theta)
        return (gait.drift if kind == "reversal" else gait.flip), gait

    return evaluate


def sp_continuation(
    params: FilamentParams,
    step: float = 0.01,
    max_step: float = 0.05,
    min_step: float = 1e-6,
    options: SolverOptions = ORBIT_OPTIONS,
    **continuation,
):
    """Newton-Picard continuation in Sp of ``params``' gaits, with ``step`` and ``max_step``
    scaled by ``sqrt(N / 10)`` (``|theta|`` grows as ``sqrt(N)``), integrated at ``options``;
    ``continuation``: further :class:`~magfil.orbit.continuation.Continuation` fields (tol,
    tightest_rtol). The defaults are the steps the asymmetric branches and folds use; the
    whole-range scripts take 0.05 and 0.2."""
    from .continuation import Continuation
    from .gait import gait_family

    scale = np.sqrt(params.n_links / 10)
    return Continuation(
        gait_family(params, options=options),
        options=options,
        method="krylov",
        step=step * scale,
        max_step=max_step * scale,
        min_step=min_step,
        **continuation,
    )


def asymmetric_start(params: FilamentParams, gait: SymmetricGait, amplitude: float, continuation=None):
    """The first point of the asymmetric branch off the pitchfork at ``gait`` (``params``' Sp).

    The period map's critical Ritz vector at the symmetric gait (the multiplier nearest +1)
    is the direction in which the mirror pair leaves; the point is corrected at distance
    ``amplitude`` along it (:meth:`~magfil.orbit.continuation.Continuation.switch_branch`;
    the sign picks the twin). ``continuation`` is the
    :class:`~magfil.orbit.continuation.Continuation` to use (default: :func:`sp_continuation`). Returns ``(continuation of the new branch, its point)``.
    """
    from .continuation import Bifurcation

    if continuation is None:
        continuation = sp_continuation(params)
    mu, vec = critical_vector(params, gait.theta)
    bif = Bifurcation("branch_point", params.sperm_number, gait.theta, gait.drift, mu, 0, vec)
    return continuation.switch_branch(bif, amplitude)


def critical_vector(params: FilamentParams, u):
    """``(multiplier, Ritz vector)`` of the period map ``P`` at ``u`` nearest +1: at a pitchfork
    of the symmetric gait, the direction in which the mirror pair leaves (Arnoldi on
    difference products, 4 multipliers)."""
    from .shooting import arnoldi_multipliers

    pmap = PeriodMap(filament_system(params), ORBIT_OPTIONS)
    Pu = pmap(u)
    mu, _, vec = arnoldi_multipliers(lambda v: pmap.jvp_fd(u, v, Pu), u.size, 4, vectors=True)
    k = int(np.argmin(np.abs(mu - 1.0)))
    return complex(mu[k]), np.real(vec[:, k])


def fold_off_pitchfork(
    params: FilamentParams, gait: SymmetricGait, amplitude: float = 0.05, max_points: int = 160
):
    """The fold of the asymmetric branch born at the pitchfork ``gait`` (``params``' Sp).

    Switches onto the branch (:func:`asymmetric_start`), continues it until the tangent's
    Sp component changes sign, and locates the fold between the last two points
    (:func:`~magfil.orbit.fold.locate_fold`, hyperplanes normal to their secant). A
    subcritical pitchfork's branch runs to lower Sp and folds back; a supercritical one
    has no fold nearby. Returns ``(FoldPoint, continuation points used)``. Which member of
    the mirror pair the switch lands on follows the sign of the Ritz vector; their paths in
    the state at ``t = 0`` differ in length (N = 100, M0 = 0.05: the fold after 33 points on
    one, after more than 80 on the other), hence the room in ``max_points``.

    Raises
    ------
    ComputationError
        If no fold is met in ``max_points`` points (e.g. a supercritical pitchfork).
    """
    from .fold import locate_fold

    sp_star = params.sperm_number
    other, start = asymmetric_start(params, gait, amplitude)
    points = []

    def stop_at_fold(point, found):
        points.append(point)
        if any(b.kind == "fold" for b in found):
            raise StopIteration

    try:
        other.run(start, (sp_star - 0.2, sp_star + 0.05), max_points=max_points, on_point=stop_at_fold)
    except StopIteration:
        pass
    else:
        raise ComputationError(
            f"no fold on the asymmetric branch off Sp = {sp_star:g} in {len(points)} continuation points."
        )
    a, b = points[-2], points[-1]
    fold = locate_fold(other, 0.5 * (a.u + b.u), max(a.parameter, b.parameter), b.u - a.u)
    return fold, len(points)


def mirror_twin(continuation, fold):
    """The fold of the other member of an asymmetric gait's mirror pair, located afresh.

    The filament's forcing has ``f(t + T/2, S y) = S f(t, y)``, so an asymmetric orbit
    through ``u`` at ``t = 0`` has a twin through ``G(u) = S H(u)`` (half a period on, then
    mirrored), with the same parameter and D; a fold of one is a fold of the other. The
    twin's fold is located by :func:`~magfil.orbit.fold.locate_fold` from ``G(u*)``, along
    ``dG . tangent`` (half a period, and half for the difference product), so that its
    parameter and D are an independent measure of the first's (N = 20, M0 = 0.05: Sp
    equal to 5e-11). ``continuation``: the :class:`~magfil.orbit.continuation.Continuation`
    in ``p`` that ``fold`` was located with.
    """
    from .fold import locate_fold

    G = MirroredMap(continuation.family.system(fold.parameter), continuation.options)
    u = G(fold.u)
    w = G.jvp_fd(fold.u, fold.tangent, u)
    return locate_fold(continuation, u, fold.parameter, w / np.linalg.norm(w))


def steadier_twin(continuation_at: Callable, q0: float, fold, towards: float):
    """``(fold to trace in q, fold's twin, |dX/dq| of fold, of its twin)``: the member of the
    mirror pair whose shape at ``t = 0`` moves the less with ``q``.

    The two twins are one fold seen at two phases, but a trace in ``q``
    (:func:`~magfil.orbit.fold.trace_fold`) follows the state at ``t = 0``, and on one of
    them that state may move much faster (N = 20, M0 = 0.05: ``|dX/dq|`` 6 against 261);
    there the trace needs steps many times shorter. Both speeds are measured by
    :func:`~magfil.orbit.fold.slope_in_q` (one linearisation pair and bordered solve each),
    the twin located by :func:`mirror_twin`.
    """
    from .fold import slope_in_q

    twin = mirror_twin(continuation_at(q0), fold)
    speeds = [float(np.linalg.norm(slope_in_q(continuation_at, q0, f, towards)[:-1])) for f in (fold, twin)]
    return (twin if speeds[1] < speeds[0] else fold), twin, speeds[0], speeds[1]


# The asymmetric samples' spacing along the critical vector (unit norm), at every N: their
# four pairs reach s = 0.005. N = 40, M0 = 0.12 (c2 = -1.702e-3): at 0.0025 the c6 term shows
# (c2 off by 4.8e-5, stated 5.3e-5); at 0.000625 and 0.00125 c2 agrees to 1.6e-6.
CRITICALITY_SPACING = 0.00125
# Their correctors to 1e-12 at rtol = 1e-13: at s = 0.00125, c2 s^2 is 2.7e-9 of Sp; at the
# orbits' rtol = 1e-11 the samples' Sp scatter by 3e-10 (c2 off by 1e-4 at N = 40).
CRITICALITY_OPTIONS = SolverOptions(rtol=1e-13, atol=1e-13)
CRITICALITY_TOL = 1e-12
# Tighter (``precise=True``): at N = 100, M0 = 0.1 the same pitchfork's c2 from two base gaits
# 4e-9 apart agrees to 3.4e-5 relative instead of 5.5e-4, and a over six gaits to 1.8e-4
# instead of 6.7e-4 over four, at 1.3-1.5x the cost; a corrector to 1e-13 at rtol = 1e-13
# does not converge (the period map's own error), hence 3e-14
PRECISE_CRITICALITY_OPTIONS = SolverOptions(rtol=3e-14, atol=3e-14)
PRECISE_CRITICALITY_TOL = 1e-13
CRITICALITY_FD = 1e-3  # half-step in p of the symmetric branch's tangent (centred)


def pitchfork_criticality(
    gait: SymmetricGait,
    spacing: float | None = None,
    parameter: str = "sperm_number",
    check: bool = False,
    at: Callable[[float], FilamentParams] | None = None,
    value: float | None = None,
    precise: bool = False,
):
    """:class:`~magfil.orbit.criticality.Criticality` of the pitchfork in ``parameter`` (Sp,
    M0 or Mn) at the symmetric ``gait``.

    ``gait`` is the symmetric gait at the pitchfork (e.g. a point of :func:`trace_zero` on
    :func:`symmetric_test` ``"pitchfork"``, or one re-solved at a pitchfork that
    ``magfil continue`` located). The symmetric branch's tangent and stable side come from the
    symmetric gaits ``CRITICALITY_FD`` either side in ``parameter`` (``G``'s multiplier
    through -1), the critical vector from Arnoldi on ``P`` (its Ritz vector nearest +1), and
    the asymmetric samples from the continuation's corrector in ``parameter``, at
    ``CRITICALITY_TOL`` and ``CRITICALITY_OPTIONS``; ``spacing`` defaults to
    ``CRITICALITY_SPACING``. ``check``: also at half the spacing, the better fit taken and the
    error stated from their difference (:func:`~magfil.orbit.criticality.pitchfork_criticality`;
    6 pairs of samples instead of 4). With ``at`` (and ``value``, the gait's place on it),
    the pitchfork is crossed along the path ``at(p)`` through the parameters instead, named
    ``parameter`` (:func:`~magfil.orbit.gait.gait_family`: ``magfil design --gaits``, in
    ``ln f``). ``precise``: the samples at ``PRECISE_CRITICALITY_OPTIONS`` and
    ``PRECISE_CRITICALITY_TOL`` instead (at N = 100, ``a`` to ~1e-4 instead of ~7e-4,
    docs/bifurcations.md, *Tighter samples*).

    The kind does not depend on the parameter crossed: the asymmetric pair lies on one side
    of the pitchfork curve in the parameter plane and the symmetric gait is stable on one
    side, whichever way the curve is crossed. The coefficients do: per squared amplitude,
    ``a_q = -a_p / (dp*/dq)`` with ``p*(q)`` the pitchfork curve
    (:attr:`~magfil.orbit.criticality.Criticality.amplitude_coefficient`); ``c2`` also moves
    with the tangent its hyperplanes were made orthogonal to.
    """
    sample = _sampler(gait, parameter, at, value, precise)
    return sample(CRITICALITY_SPACING if spacing is None else spacing, check)


def _sampler(gait: SymmetricGait, parameter: str, at, value, precise: bool) -> Callable:
    """``sample(spacing, check) -> Criticality`` of the pitchfork at ``gait``
    (:func:`pitchfork_criticality`), with what does not depend on the samples (the tangent and
    stable side from the symmetric gaits either side, the critical vector, the corrector)
    computed once."""
    from .continuation import Continuation
    from .criticality import pitchfork_criticality as criticality
    from .gait import gait_family

    options = PRECISE_CRITICALITY_OPTIONS if precise else CRITICALITY_OPTIONS
    params = gait.params
    if at is None:
        p = float(getattr(params, parameter))

        def at(q: float) -> FilamentParams:
            return params.replace(**{parameter: float(q)})

        family = gait_family(params, parameter, options)
    else:
        if value is None:
            raise ValueError("a pitchfork crossed along a path (at=) needs its place on it, value=.")
        p = float(value)
        family = gait_family(params, parameter, options, at=at)
    sides = [symmetric_gait(at(p + d), guess=gait.theta) for d in (CRITICALITY_FD, -CRITICALITY_FD)]
    tangent = np.concatenate([sides[0].theta - sides[1].theta, [2 * CRITICALITY_FD]])
    stable_side = 1 if sides[0].flip > sides[1].flip else -1
    _, critical = critical_vector(params, gait.theta)
    cont = Continuation(
        family,
        options=options,
        method="krylov",
        tol=PRECISE_CRITICALITY_TOL if precise else CRITICALITY_TOL,
    )

    def sample(spacing: float, check: bool):
        return criticality(cont.correct, gait.theta, p, critical, tangent, stable_side, spacing, check=check)

    return sample


# |mu + 1| of the half-period map's multiplier at a located branch point of the symmetric
# gait below which it is its pitchfork (the located points' are ~1e-5)
PITCHFORK_FLIP = 0.05


def located_pitchfork_criticality(params: FilamentParams, u, **classify):
    """``(gait, criticality)`` of a branch point that a continuation located at ``params`` (its
    orbit ``u``): the symmetric gait re-solved there from ``u``, and
    :func:`classified_pitchfork` (``classify``: its keywords) if its
    half-period map's multiplier is -1 there (``|mu + 1| < PITCHFORK_FLIP``); the criticality
    is ``None`` if it is not, the branch point then being no pitchfork of the symmetric gait.

    Raises :class:`~magfil.errors.MagfilError` if a gait or a sample does not converge.
    """
    gait = symmetric_gait(params, guess=u)
    if not abs(gait.flip) < PITCHFORK_FLIP:
        return gait, None
    return gait, classified_pitchfork(gait, **classify)


def classified_pitchfork(
    gait: SymmetricGait,
    parameter: str = "sperm_number",
    check: bool = False,
    at: Callable[[float], FilamentParams] | None = None,
    value: float | None = None,
    precise: bool = False,
):
    """:func:`pitchfork_criticality` at the default spacing, checked (``check=True``) also
    where ``check`` is off but the kind is not resolved there (``c2`` within
    :data:`~magfil.orbit.criticality.UNRESOLVED` fit errors of 0): near a degenerate
    pitchfork the default spacing can truncate (docs/bifurcations.md, *Checking the
    spacing*). What the commands classify with; the check reuses the tangent, critical vector
    and corrector of the first try."""
    from .criticality import kind_resolved

    sample = _sampler(gait, parameter, at, value, precise)
    crit = sample(CRITICALITY_SPACING, check)
    if not check and not kind_resolved(crit.coefficient, crit.error):
        crit = sample(CRITICALITY_SPACING, True)
    return crit


def degenerate_pitchfork_in(
    base: FilamentParams,
    q_values,
    p_window: tuple[float, float],
    q_name: str = "m0_fraction",
    tol: float | None = None,
    on_point: Callable | None = None,
    spacing: float | None = None,
    check: bool = False,
    precise: bool = False,
):
    """The degenerate pitchfork of ``base``'s symmetric gait in ``(Sp, q)``: the zero of the
    pitchfork's ``c2`` (:func:`~magfil.orbit.criticality.degenerate_pitchfork`), with the
    samples ``spacing`` apart (default ``CRITICALITY_SPACING``; ``check``: and at half of it;
    ``precise``: at the tighter tolerances; :func:`pitchfork_criticality`).

    At each ``q`` the pitchfork is located in Sp (``mu + 1`` of ``G``, Illinois, to
    ``TRACE_TOL``), the first one by a scan of ``p_window``, each next one from the secant
    through the two nearest in ``q`` already found; then :func:`pitchfork_criticality`.
    ``on_point(q, criticality)`` is called after each. Returns the
    :class:`~magfil.orbit.criticality.DegeneratePitchfork`.
    """
    from .criticality import ROOT_TOL, degenerate_pitchfork

    evaluate = symmetric_test("pitchfork", base, q_name=q_name)
    found: list[tuple[float, float, SymmetricGait]] = []  # (q, Sp*, gait)

    def criticality_at(q: float):
        if not found:
            a, fa, sa, b, fb, sb, _ = _scan(evaluate, q, p_window, 0.01)
        else:
            near = sorted(found, key=lambda f: abs(f[0] - q))[:2]
            guess = near[0][2]
            a = near[0][1]
            if len(near) == 2 and near[1][0] != near[0][0]:
                a += (near[0][1] - near[1][1]) / (near[0][0] - near[1][0]) * (q - near[0][0])
            b = a + 1e-3 * max(1.0, abs(a))
            fa, sa = evaluate(a, q, guess)
            fb, sb = evaluate(b, q, sa)
        sp, gait, _ = _zero_in_p(evaluate, q, (a, fa, sa), (b, fb, sb), TRACE_TOL)
        found.append((q, sp, gait))
        crit = pitchfork_criticality(gait, spacing, check=check, precise=precise)
        if on_point:
            on_point(q, crit)
        return crit

    return degenerate_pitchfork(criticality_at, q_values, tol=ROOT_TOL if tol is None else tol)
