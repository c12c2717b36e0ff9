"""Pseudo-arclength continuation through a sharp bend with secant tangents (matrix-free).

Truth: the branch of fixed points of ``x' = -(x - g(p))``, ``g(p) = sqrt(p^2 + eps^2)``
(a forced slaved mode ``y`` makes the period map two-dimensional), is ``x = g(p)``; at
``eps = 0.01`` it turns by 90 degrees within ~0.02 of arclength at ``p = 0``. With
difference products the continuation carries the secant of the last step as its tangent,
which is the tangent at the step's middle: after a long step into the bend it is off by
more than the turn test allows however short the next step, unless the true tangent is
taken there (``Continuation.advance``; the filament's M0 = 0.3 branch at N = 20 stalled at
Sp = 1.052 this way).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from magfil import SolverOptions
from magfil.orbit import PeriodicSystem
from magfil.orbit.continuation import Continuation, ContinuationError, Family

EPS = 0.01


def system(p: float) -> PeriodicSystem:
    g = np.sqrt(p**2 + EPS**2)

    def rhs(t, s):
        return np.array([-(s[0] - g), -(s[1] - s[0]) + 0.1 * np.cos(t)])

    def jac(t, s):
        return np.array([[-1.0, 0.0], [1.0, -1.0]])

    return PeriodicSystem(rhs, jac, 2)


def bend_branch(family=system, size: int = 2, with_continuation: bool = False):
    """The matrix-free continuation of ``family``'s branch from ``p = -0.5`` to ``0.5``
    (and the :class:`Continuation`, if ``with_continuation``)."""
    cont = Continuation(
        Family(family, "p"),
        options=SolverOptions(rtol=1e-10, atol=1e-10),
        tol=1e-9,
        method="krylov",
        step=0.05,
        max_step=0.2,
    )
    p0 = -0.5
    g0 = np.sqrt(p0**2 + EPS**2)
    branch = cont.run(cont.start(np.full(size, g0), p0, +1), (p0, 0.5), max_points=100)
    return (branch, cont) if with_continuation else branch


def test_secant_continuation_passes_a_sharp_bend_and_stays_on_the_branch():
    branch = bend_branch()
    assert branch.stop_reason == "reached the end of the range, p = 0.5", branch.stop_reason
    assert branch.parameter[-1] == 0.5 and len(branch.points) <= 60  # landed on the end
    err = max(abs(pt.u[0] - np.sqrt(pt.parameter**2 + EPS**2)) for pt in branch.points)
    assert err <= 1e-8
    # it went through the bend, not around it: points on both sides close to p = 0
    assert np.min(np.abs(branch.parameter)) <= 0.02


def _bend_curvature(p):
    """Curvature (radians per unit arclength) and speed ``ds/dp`` of the bend's branch
    ``X(p) = (g, g + 0.05, p)`` (y's orbit at t = 0 is ``g + 0.05``): in the plane of
    ``(1, 1, 0) / sqrt 2`` and ``p`` it is the graph ``q = sqrt(2) g(p)``."""
    g = np.sqrt(p**2 + EPS**2)
    q1, q2 = np.sqrt(2) * p / g, np.sqrt(2) * EPS**2 / g**3
    return q2 / (1 + q1**2) ** 1.5, np.sqrt(1 + q1**2)


def test_the_curvature_the_step_control_measures_is_the_branchs():
    """Each point's curvature (its step's turn over the distance between where the two
    tangents sit) against the hyperbola's. The turn between consecutive secants is the
    turn between the mean directions of two steps, i.e. the curvature averaged with a
    triangular weight over both steps (peak at the middle point), over half their summed
    length; where the tangent before is a true one (the step control takes it once in the
    bend), the weight falls linearly over the last step only, over half its length."""
    branch = bend_branch()
    grid = np.linspace(-0.6, 0.6, 400_001)
    kappa, speed = _bend_curvature(grid)
    s = np.concatenate([[0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * np.diff(grid))])
    ds = np.gradient(s)
    at = lambda p: np.interp(p, grid, s)  # noqa: E731 (arclength at p)

    def mean(w):  # of the curvature over the arclength, with the weight w(s)
        return np.sum(kappa * w * ds) / np.sum(w * ds)

    p = branch.parameter
    both_secants = 0
    for k in range(2, len(p)):
        a, m, c = at(p[k - 2]), at(p[k - 1]), at(p[k])
        triangle = np.clip(np.where(s <= m, (s - a) / (m - a), (c - s) / (c - m)), 0.0, None)
        falling = np.where((s >= m) & (s <= c), (c - s) / (c - m), 0.0)
        expected = {"secants": mean(triangle), "true before": mean(falling)}
        measured = np.radians(branch.points[k].curvature)
        close = [key for key, value in expected.items() if abs(measured - value) <= 0.02 * value + 1e-6]
        assert close, (p[k], measured, expected)
        both_secants += "secants" in close
    assert both_secants >= len(p) - 4


def test_the_next_step_is_cut_to_turn_by_the_target_at_the_measured_curvature():
    """``next_step`` after an easy correction grows the step 1.5x, then caps it where it
    would turn by more than its target at the point's curvature: 8 degrees with the dense
    monodromy, over the step itself; 5 matrix-free (where a thrown-away step costs several
    points), with secants over half the step plus the half step the point's own secant lags.
    A curvature that grew is extrapolated (at most 2x), and a step is at most halved by it."""
    from magfil.orbit.continuation import DENSE_TURN_TARGET_DEGREES, TURN_TARGET_DEGREES, BranchPoint

    assert (DENSE_TURN_TARGET_DEGREES, TURN_TARGET_DEGREES) == (8.0, 5.0)

    def after(method, curvature, previous=float("nan"), step=0.2):
        cont = Continuation(Family(system, "p"), method=method, step=0.05, max_step=1.0)
        point = BranchPoint(0.0, np.zeros(2), np.ones(3) / np.sqrt(3), np.array([0.5 + 0j]), 0.0, 1,
                            step, curvature=curvature, previous_curvature=previous)  # fmt: skip
        return cont.next_step(point, step)

    assert after("dense", float("nan")) == pytest.approx(0.3)  # no curvature known: grown
    assert after("dense", 20.0) == pytest.approx(0.3)  # 8 / 20 = 0.4 allows it
    assert after("dense", 32.0) == pytest.approx(0.25)  # 8 / 32
    assert after("dense", 32.0, previous=25.6) == pytest.approx(0.2)  # 8 / (32 * 1.25)
    assert after("dense", 16.0, previous=3.2) == pytest.approx(0.25)  # growth 5x taken as 2x
    assert after("dense", 160.0) == pytest.approx(0.1)  # 8 / 160 = 0.05, but halved at most
    # secants: (5 / 25 - 0.2 / 2) / 0.5 = 0.2
    assert after("krylov", 25.0) == pytest.approx(0.2)


def test_the_curvature_cap_spares_rejected_steps_in_the_bend(monkeypatch):
    """Without the cap the step control learns of the bend only from steps it throws away
    (turned by more than 10 degrees); with it, from the curvature of those it kept."""
    import magfil.orbit.continuation as continuation

    rejected = {}
    for cap in (continuation.TURN_TARGET_DEGREES, np.inf):
        monkeypatch.setattr(continuation, "TURN_TARGET_DEGREES", cap)
        branch, cont = bend_branch(with_continuation=True)
        assert branch.stop_reason.startswith("reached the end of the range"), branch.stop_reason
        rejected[cap] = cont.rejected
    assert 2 * rejected[5.0] <= rejected[np.inf], rejected


# ---------------------------------------------------------------- the Newton-Picard corrector
def test_newton_picard_bordered_solve_is_exact_when_the_monodromy_lives_on_the_subspace():
    """``picard_solve`` assumes ``M q = 0`` for ``q`` orthogonal to ``V``; for ``M = A V^T``
    that holds exactly, so it must equal a dense solve of the whole bordered system."""
    from magfil.orbit.continuation import _Linear

    rng = np.random.default_rng(3)
    n = 9
    for k in (0, 1, 3, n):
        V, _ = np.linalg.qr(rng.standard_normal((n, n)))
        V = V[:, :k]
        M = rng.standard_normal((n, k)) @ V.T
        lin = _Linear(np.zeros(n), 0.0, np.zeros(n), rng.standard_normal(n), None, None)
        row, r, s = rng.standard_normal(n + 1), rng.standard_normal(n), rng.standard_normal()
        A = np.zeros((n + 1, n + 1))
        A[:n, :n] = M - np.eye(n)
        A[:n, n] = lin.Fp
        A[n] = row
        exact = np.linalg.solve(A, np.concatenate([r, [s]]))
        got = lin.picard_solve(V, M @ V, row, r, s)
        assert np.max(np.abs(got - exact)) <= 1e-10 * np.max(np.abs(exact)), k


def slow_system(p: float) -> PeriodicSystem:
    """The bend's system with a third, slowly relaxing mode ``s2' = -RATE (s2 - s0)``: its
    multiplier ``e^(-2 pi RATE) = 0.73`` is the one the chords must solve for exactly."""
    g = np.sqrt(p**2 + EPS**2)
    rate = 0.05

    def rhs(t, s):
        return np.array([-(s[0] - g), -(s[1] - s[0]) + 0.1 * np.cos(t), -rate * (s[2] - s[0])])

    def jac(t, s):
        return np.array([[-1.0, 0.0, 0.0], [1.0, -1.0, 0.0], [rate, 0.0, -rate]])

    return PeriodicSystem(rhs, jac, 3)


@pytest.mark.parametrize("family, size", [(system, 2), (slow_system, 3)])
def test_matrix_free_continuation_corrects_by_newton_picard_chords(family, size):
    """Multipliers e^(-2 pi) (and 0.73 for ``slow_system``): the chords, exact on the span of
    the multipliers >= PICARD_SUBSPACE and M ~ 0 off it, converge at nearly every point and
    GMRES-Newton is not needed; the points are as exact as Newton's."""
    branch = bend_branch(family, size)
    chords = [pt.corrector == "newton-picard" for pt in branch.points[1:]]
    assert np.mean(chords) >= 0.8, np.mean(chords)
    err = max(abs(pt.u[0] - np.sqrt(pt.parameter**2 + EPS**2)) for pt in branch.points)
    assert err <= 1e-8


def test_central_parameter_derivative_where_the_branch_is_nearly_vertical(monkeypatch):
    """``F_p`` of the bend's map at ``p = 0``, where ``g'' = 1 / EPS``: exactly
    ``g'(p) (1 - e^(-2 pi))`` for the first unknown. The forward difference is off by
    ``dp g'' / 2 ~ 5e-4``, the central one by ``O(dp^2)``; Newton-Picard chords keep their
    ``F_p`` for every step, so they take the central one where ``|tau_p| < VERTICAL``."""
    from magfil.orbit import continuation

    cont = Continuation(Family(system, "p"), options=SolverOptions(rtol=1e-12, atol=1e-12), method="krylov")
    u = np.array([EPS, EPS])  # on the branch at p = 0 (g = EPS)
    exact = 0.0  # g'(0) (1 - e^(-2 pi)), g'(0) = 0
    forward = cont.linearise(u, 0.0).Fp[0]
    central = cont.linearise(u, 0.0, central=True).Fp[0]
    assert abs(forward - exact) > 1e-4 and abs(central - exact) <= 1e-6

    asked = []
    original = Continuation.linearise

    def spy(self, u, p, central=False):
        asked.append(central)
        return original(self, u, p, central)

    monkeypatch.setattr(Continuation, "linearise", spy)
    V = np.zeros((2, 0))
    for tau_p, expected in ((0.5, False), (0.5 * continuation.VERTICAL, True)):
        row = np.array([np.sqrt(1 - tau_p**2), 0.0, tau_p])
        asked.clear()
        cont.correct_picard(np.array([EPS, EPS, 0.0]), row, V)
        assert bool(asked[0]) == expected


# ---------------------------------------------------------------- noise-limited integration
def _noisy(base_family, gain: float, from_p: float = -np.inf):
    """``base_family`` (a parameter -> PeriodicSystem) whose period map carries an error
    ``gain * rtol`` that varies erratically with the start, as an integrator's does (from
    ``p >= from_p`` on): Newton stalls at it."""
    from magfil.integrate import IntegrationResult, integrate

    def family(p: float):
        base = base_family(p)

        def integrator(y0, times, options):
            out = integrate(base.rhs, y0, times, options, jac=base.jacobian)
            y = out.y.copy()
            if p >= from_p:
                y[-1] += gain * options.rtol * np.sin(1e7 * (y0 + np.arange(y0.size)))
            return IntegrationResult(out.t, y, out.nfev, out.njev, out.method)

        return replace(base, integrator=integrator)

    return family


W_NOISY = 0.95  # below the Duffing resonance: the linear response is a fine first guess


def _noisy_continuation(family, tol: float, tightest, step: float = 0.01) -> Continuation:
    """Matrix-free continuation of ``family`` from rtol = 1e-10 (krylov: the period map goes
    through the noisy integrator; dense would take the variational one)."""
    cont = Continuation(
        Family(family, "p", observable=lambda p, u, m: float(np.hypot(*u))),
        options=SolverOptions(rtol=1e-10, atol=1e-10),
        tol=tol,
        step=step,
        max_step=2 * step,
        method="krylov",
        tightest_rtol=tightest,
    )
    return cont


@pytest.mark.parametrize("tighten", [True, False])
def test_continuation_tightens_the_integration_where_its_noise_reaches_tol(tighten):
    """Noise 1e3 rtol = 1e-7 against tol = 1e-8: correctors stall at the noise. With
    tightening the start is redone at rtol 1e-12 (noise 1e-9) and every point meets tol;
    without, the start fails (or points are accepted above tol)."""
    from test_orbit import duffing

    W0 = W_NOISY
    cont = _noisy_continuation(_noisy(duffing, 1e3), 1e-8, 1e-12 if tighten else None)
    try:
        start = cont.start(np.array([0.01 / (1 - W0**2), 0.0]), W0, +1)
        branch = cont.run(start, (W0, 1.0), max_points=40)
        residuals = [p.residual for p in branch.points]
    except ContinuationError:  # the noise stops the start, or collapses a step
        residuals, branch = [np.inf], None
    if tighten:
        assert cont.tightened == [(W0, 1e-12)] and cont.options.rtol == 1e-12
        assert max(residuals) <= 1e-8 and branch.stop_reason.startswith("reached the end of the range")
        assert branch.parameter[-1] == 1.0
    else:
        assert not cont.tightened and max(residuals) > 1e-8


def _stalling_between(monkeypatch, start: float, end: float, stalled: float = 5e-8) -> None:
    """Correctors return 5e-8 above their residual for ``start <= p < end`` while the
    integration is looser than 1e-12: a stall at the noise, mimicked (see above)."""
    original = Continuation.correct

    def stalling(self, X_pred, row, offset=0.0):
        out = original(self, X_pred, row, offset)
        if out is not None and start <= out[0][-1] < end and self.options.rtol > 1e-12:
            X, lin, it = out
            out = X, replace(lin, F=lin.F + stalled), it
        return out

    monkeypatch.setattr(Continuation, "correct", stalling)


def _pitchfork_continuation(step: float = 0.02, max_step: float = 0.02, **kw) -> Continuation:
    """The x = 0 branch of x' = p x - x^3 beside a forced y (tests/test_orbit.py), from rtol 1e-10."""
    from test_orbit import pitchfork

    return Continuation(
        Family(pitchfork, "p"),
        options=SolverOptions(rtol=1e-10, atol=1e-10),
        tol=1e-8,
        step=step,
        max_step=max_step,
        method="dense",
        **kw,
    )


def test_a_point_accepted_at_the_noise_tightens_the_integration_on_the_way(monkeypatch):
    """A corrector that returns a point above tol (as one stalled at the noise does) from
    p = -0.6 on, while the integration is looser than 1e-12: that point is not kept, the
    integration is tightened to 1e-12 there and the step redone; without tightening the
    branch keeps such points. (The x = 0 branch of x' = p x - x^3 beside a forced y,
    tests/test_orbit.py; the stall itself is mimicked, whose size depends on the platform's
    integrator, by adding 5e-8 to the returned residual.)"""
    p0, noisy_from = -0.8, -0.6
    _stalling_between(monkeypatch, noisy_from, np.inf)
    above = {}
    for tightest in (1e-12, None):
        cont = _pitchfork_continuation(0.05, 0.1, tightest_rtol=tightest)
        branch = cont.run(cont.start(np.array([0.0, 0.5]), p0, +1), (p0, -0.3), max_points=40)
        assert branch.stop_reason.startswith("reached the end of the range"), branch.stop_reason
        above[tightest] = [p.parameter for p in branch.points if p.residual > 1e-8]
        if tightest:
            ((where, rtol),) = cont.tightened
            assert noisy_from <= where < -0.3 and rtol == 1e-12
            assert not above[tightest]  # redone tighter, not kept
            assert {p.rtol for p in branch.points} == {1e-10, 1e-12}
    assert above[None] and min(above[None]) >= noisy_from


@pytest.mark.parametrize("loosen", [5, None])
def test_the_integration_is_loosened_again_once_the_noise_is_behind(monkeypatch, loosen):
    """Noise in -0.6 <= p < -0.5 only: tightened to 1e-12 there, and 5 points later loosened
    back to the branch's 1e-10, where every later point meets tol again; with loosening off
    the branch stays at 1e-12 to its end."""
    _stalling_between(monkeypatch, -0.6, -0.5)
    cont = _pitchfork_continuation(loosen_after=loosen)
    branch = cont.run(cont.start(np.array([0.0, 0.5]), -0.8, +1), (-0.8, -0.1), max_points=60)
    assert branch.stop_reason.startswith("reached the end of the range"), branch.stop_reason
    assert max(p.residual for p in branch.points) <= 1e-8
    ((where, rtol),) = cont.tightened
    assert -0.6 <= where < -0.5 and rtol == 1e-12
    last = branch.points[-1]
    if loosen:
        ((back, looser),) = cont.loosened
        assert looser == 1e-10 and where < back < -0.3
        assert sum(p.rtol == 1e-12 for p in branch.points) == 5  # then back, and it held
        assert last.rtol == 1e-10 and cont.options.rtol == 1e-10
    else:
        assert not cont.loosened and last.rtol == 1e-12


def test_a_loosening_that_meets_the_noise_is_redone_and_the_next_waits_twice_as_long(monkeypatch):
    """Noise from p = -0.6 on, for 100 points: each loosening meets it at once; that step is
    redone tighter (no point kept above tol), and the waits before the tries double up to
    LOOSEN_WAIT_MAX times loosen_after: 5, 10, 20, 20, 20 points."""
    from magfil.orbit.continuation import LOOSEN_WAIT_MAX

    _stalling_between(monkeypatch, -0.6, np.inf)
    cont = _pitchfork_continuation(loosen_after=5)
    branch = cont.run(cont.start(np.array([0.0, 0.5]), -0.8, +1), (-0.8, 0.7), max_points=100)
    assert max(p.residual for p in branch.points) <= 1e-8
    assert len(cont.tightened) == len(cont.loosened) + 1  # at -0.6, then after each try
    first = next(i for i, p in enumerate(branch.points) if p.parameter >= cont.tightened[0][0])
    tries = [next(i for i, p in enumerate(branch.points) if p.parameter > q) for q, _ in cont.loosened]
    waits = np.diff([first, *tries])  # points at the tight integration before each try
    assert LOOSEN_WAIT_MAX == 4 and list(waits) == [5, 10, 20, 20, 20]


def _point_with(multipliers, previous=None, step: float = 1.0):
    from magfil.orbit.continuation import BranchPoint

    mu = np.asarray(multipliers, dtype=complex)
    before = None if previous is None else np.asarray(previous, dtype=complex)
    return BranchPoint(0.0, np.zeros(1), np.ones(2), mu, 0.0, 1, step, previous_multipliers=before)


def test_a_multiplier_beyond_two_is_measured_from_its_trend_and_one_near_the_unit_circle_is_not():
    """The step's multiplier test: a change relative beyond 1 (5 % allowed), except for a
    multiplier of modulus >= 2, which is measured from its extrapolated trend."""
    from magfil.orbit.continuation import MAX_MULTIPLIER_CHANGE, _multiplier_jump

    # growing by 30 % a step, as an unstable gait's multiplier does: 10 -> 13 -> 16.5 is on trend
    point = _point_with([13.0, 0.2], previous=[10.0, 0.2])
    assert _multiplier_jump(point, _point_with([16.5, 0.2]), 1.0) == pytest.approx(0.5 / 13)
    assert _multiplier_jump(point, _point_with([18.0, 0.2]), 1.0) > MAX_MULTIPLIER_CHANGE  # off it
    # a half step: half the trend (16.5 would then be far off it)
    assert _multiplier_jump(point, _point_with([14.5, 0.2]), 0.5) == pytest.approx(0.0)
    assert _multiplier_jump(point, _point_with([16.5, 0.2]), 0.5) > MAX_MULTIPLIER_CHANGE
    # without the point before (a branch's first step, or one resumed from a file): plainly
    alone = _point_with([13.0, 0.2])
    assert _multiplier_jump(alone, _point_with([16.5, 0.2]), 1.0) == pytest.approx(3.5 / 13)
    # near the unit circle the plain test holds, trend or not: the two branches of a pitchfork
    # near its fold have multipliers 1 -+ delta, and a trend would let the corrector jump
    near = _point_with([0.99, 0.2], previous=[0.9, 0.2])
    assert _multiplier_jump(near, _point_with([1.08, 0.2]), 1.0) == pytest.approx(0.09)
    # the second multiplier is compared too
    assert _multiplier_jump(point, _point_with([16.5, 0.3]), 1.0) == pytest.approx(0.1)


def exponential(p: float) -> PeriodicSystem:
    """x' = p x beside a forced y' = -y + cos t: the orbit x = 0 has the multiplier exp(2 pi p)."""

    def rhs(t, y):
        return np.array([p * y[0], -y[1] + np.cos(t)])

    def jac(t, y):
        return np.array([[p, 0.0], [0.0, -1.0]])

    return PeriodicSystem(rhs, jac, size=2)


def test_an_exponentially_growing_multiplier_is_followed_in_few_steps(monkeypatch):
    """From mu = exp(2 pi 0.12) = 2.1 to the spectral radius 100 a 5 % step needs more than
    ln(47) / ln(1.05) = 79 points; measured from its trend, far fewer. The multipliers stay
    exact (exp(2 pi p)) either way."""
    import magfil.orbit.continuation as continuation

    counts = {}
    for kind, trend_from in (("trend", continuation.TREND_FROM), ("plain", np.inf)):
        monkeypatch.setattr(continuation, "TREND_FROM", trend_from)
        cont = Continuation(
            Family(exponential, "p"), step=0.01, max_step=0.5, options=SolverOptions(rtol=1e-10, atol=1e-10)
        )
        branch = cont.run(cont.start(np.array([0.0, 0.5]), 0.12, +1), (0.0, 2.0), max_points=300)
        assert branch.stop_reason.startswith("spectral radius")
        mu = np.array([p.multipliers[0].real for p in branch.points])
        assert np.allclose(mu, np.exp(2 * np.pi * branch.parameter), rtol=1e-6)
        counts[kind] = len(branch.points)
    assert counts["plain"] > 79 and counts["trend"] <= 30, counts


def saddle_node(p: float) -> PeriodicSystem:
    """x' = p - x^2 beside a forced y' = -y + cos t: the branch p = x^2 (y(0) = 1/2) folds
    at x = p = 0, where the multiplier exp(-4 pi x) of the period map passes 1."""

    def rhs(t, y):
        return np.array([p - y[0] ** 2, -y[1] + np.cos(t)])

    def jac(t, y):
        return np.array([[-2.0 * y[0], 0.0], [0.0, -1.0]])

    return PeriodicSystem(rhs, jac, size=2)


def test_a_fold_that_the_secants_flag_one_step_late_is_located_behind_the_point():
    """Points at x = 0.2, -0.01, -0.3 on p = x^2 (x decreasing), each with the secant of its
    step as its tangent: the secants' p-components change sign between the last two, but
    the fold (x = 0) lies between the first two. ``locate`` brackets it with the true
    tangents and finds it there, at the index of the step before. Its bracket closes in the
    arclength, not in the parameter: the true tangent at x = -0.01 has tau_p ~ 0.02, with
    which a parameter bracket of 1e-5 leaves x five times as far off."""
    from magfil.orbit.continuation import BranchPoint

    cont = Continuation(
        Family(saddle_node, "p"), method="krylov", options=SolverOptions(rtol=1e-11, atol=1e-11)
    )
    X = [np.array([x, 0.5, x**2]) for x in (0.5, 0.2, -0.01, -0.3)]
    points = []
    for k in range(1, 4):
        secant = (X[k] - X[k - 1]) / np.linalg.norm(X[k] - X[k - 1])
        mu = np.array([np.exp(-4 * np.pi * X[k][0]), np.exp(-2 * np.pi)], dtype=complex)
        step = float(np.linalg.norm(X[k] - X[k - 1]))
        points.append(BranchPoint(X[k][2], X[k][:2], secant, mu, 0.0, 1, step))
    before, a, b = points
    assert cont.detect(a, b) == ["fold"]  # flagged between a and b
    fold = cont.locate("fold", a, b, 7, before)
    assert fold.index == 6  # between `before` and `a`
    # Illinois's root of tau_p (difference products) leaves x 1.6e-5 off; the fold is then
    # placed at the extremum of p along the branch (fold.locate_fold): measured 5e-10
    assert abs(fold.parameter) <= 5e-10 and abs(fold.u[0]) <= 1e-7 and fold.u[1] == pytest.approx(0.5)
    assert abs(fold.multiplier - 1.0) <= 1e-3  # exp(-4 pi x), to the Arnoldi's products


def test_a_linearisation_computes_its_multipliers_once():
    """A located bifurcation asks for the multipliers of its point and then for its critical
    one: matrix-free, each request was an Arnoldi of several periods."""
    cont = Continuation(
        Family(saddle_node, "p"), method="krylov", options=SolverOptions(rtol=1e-11, atol=1e-11)
    )
    lin = cont.linearise(np.array([0.3, 0.5]), 0.09)
    before = lin.pmap.work.periods
    mu, _ = lin.multipliers(2)
    first = lin.pmap.work.periods - before
    again, _ = lin.multipliers(2)
    assert first >= 1 and lin.pmap.work.periods - before == first
    np.testing.assert_array_equal(mu, again)
    assert abs(mu[0] - np.exp(-4 * np.pi * 0.3)) <= 1e-4  # x' = p - x^2 at x = 0.3


@pytest.mark.parametrize(("turn", "behind"), [(3.0, True), (30.0, False), (-0.5, False)])
def test_a_true_tangent_turned_beyond_a_step_is_not_taken_for_a_fold_behind_the_secant(
    monkeypatch, turn, behind
):
    """A multiplier through +1 with no turn of the secant is a fold behind it only if the
    true tangent there has turned through tau_p = 0 by no more than a step may turn
    (MAX_TURN_DEGREES): beyond that it is the other branch's direction, which the bordered
    solve picks up just past a branch point (the N = 20, M0 = 0.1 pitchfork: 30 degrees)."""
    from magfil.orbit.continuation import MAX_TURN_DEGREES, BranchPoint

    assert 3.0 < MAX_TURN_DEGREES < 30.0
    cont = Continuation(Family(saddle_node, "p"), method="krylov")

    def direction(degrees):  # in the (x, p) plane; tau_p = sin
        r = np.radians(degrees)
        return np.array([np.cos(r), 0.0, np.sin(r)])

    mu = np.array([1.01, 0.1], dtype=complex)
    point = BranchPoint(0.0, np.array([0.1, 0.5]), direction(2.0), mu, 0.0, 1, 0.1)
    new = BranchPoint(0.001, np.array([0.2, 0.5]), direction(1.0), mu, 0.0, 1, 0.1)  # a secant
    monkeypatch.setattr(cont, "_true_tangent", lambda p: direction(1.0 - turn))
    assert cont._fold_behind_the_secant(point, new) is behind


def test_a_branch_lands_on_the_end_of_a_parameter_that_can_go_no_further():
    """M0 is a fraction: a step past M0 = 1 cannot be computed. The step that would cross
    the end of the range lands on it, the parameter held there, instead of the run crawling
    towards 1 in ever shorter steps until the step collapses (before: 0.99945, 0.99984,
    0.999984, ... 0.9999998, then "the step fell below 1e-05" and a tightened integration)."""
    from magfil import FilamentParams
    from magfil.orbit import find_orbit
    from magfil.orbit.gait import ORBIT_OPTIONS, gait_family

    base = FilamentParams(sperm_number=3.0, n_links=10, m0_fraction=0.8)
    cont = Continuation(
        gait_family(base, "m0_fraction"), options=ORBIT_OPTIONS, tol=1e-8, step=0.05, max_step=0.2
    )
    start = cont.start(find_orbit(base).theta, 0.8, +1)
    branch = cont.run(start, (0.8, 1.0), max_points=40)
    assert branch.stop_reason == "reached the end of the range, m0_fraction = 1", branch.stop_reason
    assert branch.parameter[-1] == 1.0 and cont.tightened == []
    assert np.all(branch.parameter[:-1] < 1.0 - 1e-4)  # no crawl towards the end
    end = find_orbit(base.replace(m0_fraction=1.0), guess=branch.points[-1].u)
    assert end.work.newton_iterations == 0 and abs(end.drift - branch.observable[-1]) <= 1e-9
    # resumed from its points, the branch is already at its end
    again = cont.run(start, (0.8, 1.0), previous=branch.points)
    assert len(again.points) == len(branch.points) and again.stop_reason == branch.stop_reason
