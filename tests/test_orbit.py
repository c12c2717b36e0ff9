"""Gaits as periodic orbits (magfil.orbit): shooting, Floquet multipliers, continuation.

Each test compares against an independent truth: long time-stepping, the definition of a
periodic orbit, a finite-difference monodromy, the mirror symmetry, harmonic balance for
the Duffing oscillator, and the Hénon map's closed-form bifurcations.
"""

from __future__ import annotations

import dataclasses
import json
import shutil
import subprocess
import sys

import numpy as np
import pytest
import scipy.linalg
from scipy.optimize import fsolve

from magfil import FilamentParams, SolverOptions, simulate
from magfil.errors import InputError
from magfil.model import geometry
from magfil.orbit import PeriodicSystem, PeriodMap, filament_system, find_orbit, mirror_multipliers
from magfil.orbit.bifurcations import LOCATE_TOL
from magfil.orbit.continuation import Continuation, Family
from magfil.orbit.gait import least_period_multiple
from magfil.orbit.shooting import Work

TIGHT = SolverOptions(rtol=1e-11, atol=1e-11)


def small(**kw) -> FilamentParams:
    base = dict(sperm_number=3.0, m0_fraction=0.0, polarity="same", n_links=10)
    return FilamentParams(**(base | kw))


# ---------------------------------------------------------------- (a) D against time-stepping
@pytest.mark.parametrize(
    "kw",
    [dict(sperm_number=3.0), dict(sperm_number=3.0, m0_fraction=0.05, polarity="opposite", n_links=16)],
)
def test_orbit_drift_equals_long_time_stepping(kw):
    """Where the gait is stable and unique, D on the orbit is D of the seed's 25-period run."""
    params = small(**kw)
    orbit = find_orbit(params, guess=np.zeros(params.n_links))  # straight: the solver must work
    assert orbit.work.newton_iterations + orbit.work.anderson_iterations >= 1
    assert orbit.stable and orbit.spectral_radius < 0.1  # transient gone after 24 periods
    run = simulate(params, periods=25, samples_per_period=128, options=TIGHT)
    assert abs(orbit.drift - run.displacement_per_cycle()) <= 1e-7
    # ... and one period of simulate costs less than 25: the point of shooting
    assert orbit.work.periods + orbit.work.variational_periods < 25 + 2 * params.n_links


# ---------------------------------------------------------------- (b) the orbit closes
def test_orbit_state_reproduces_itself_after_one_period_from_a_poor_guess():
    params = small(sperm_number=5.0)  # slowest decay here: spectral radius ~0.6
    orbit = find_orbit(params, guess=np.zeros(params.n_links))  # straight: Newton must work
    assert orbit.work.newton_iterations >= 2 and orbit.residual <= 1e-8
    assert orbit.work.newton_iterations <= 8  # quadratic convergence, no line-search crawl
    # two periods (simulate's rule: periods >= 2); the first one is checked
    run = simulate(params, periods=2, samples_per_period=4, options=TIGHT, initial_state=orbit.state)
    closure = np.max(np.abs(run.angles[4] - run.angles[0]))
    assert closure <= 1e-8
    # the shape closes, the filament has moved: the drift is the translation
    assert abs(run.midpoint[4, 0] - run.midpoint[0, 0] - orbit.drift) <= 1e-7


@pytest.mark.parametrize("accelerated", [True, False], ids=["anderson", "newton-gmres"])
@pytest.mark.parametrize("jvp, mu_tol", [("variational", 1e-6), ("fd", 2e-5)])
def test_newton_krylov_and_dense_agree(jvp, mu_tol, accelerated, monkeypatch):
    """Anderson-accelerated periods (or, without them, Newton-Picard-GMRES) with Arnoldi
    against dense Newton and the dense eigenvalues.

    Difference products are good to ~3e-6 per unit direction (shooting.FD_STEP), hence the
    looser bound on their multipliers.
    """
    from magfil.orbit import newton

    if not accelerated:
        monkeypatch.setattr(newton, "ANDERSON_DEPTH", 0)
    params = small(sperm_number=5.0)  # spectral radius ~0.6: Picard alone is too slow
    dense = find_orbit(params, method="dense")
    krylov = find_orbit(params, method="krylov", jvp=jvp)
    assert np.max(np.abs(dense.theta - krylov.theta)) <= 1e-7
    assert abs(dense.drift - krylov.drift) <= 1e-9
    assert np.max(np.abs(dense.multipliers[:3] - krylov.multipliers[:3])) <= mu_tol
    work = krylov.work
    if accelerated:  # the secants of the periods stand in for products: no GMRES
        assert work.anderson_iterations >= 2 and work.newton_iterations == work.gmres_iterations == 0
        assert work.periods <= 4 + 8 + (0 if jvp == "variational" else 6)  # guess, periods, Arnoldi
    else:
        assert work.anderson_iterations == 0 and work.newton_iterations >= 1  # Picard alone would not do
        assert work.gmres_iterations <= 10 * work.newton_iterations
    if jvp == "fd":
        assert work.variational_periods == 0  # plain periods only
        assert work.periods <= 25  # counted in periods, all in: the guess, Newton, Arnoldi, D


@pytest.mark.parametrize("accelerated", [True, False], ids=["anderson", "picard"])
def test_plain_periods_alone_converge_a_strongly_attracting_gait(accelerated, monkeypatch):
    """Spectral radius ~1e-5: the plain period is the Newton step; no GMRES is needed."""
    from magfil.orbit import gait, newton

    if not accelerated:
        monkeypatch.setattr(newton, "ANDERSON_DEPTH", 0)
    monkeypatch.setattr(gait, "SYMMETRIC_START", -1.0)  # on P: this straight start would go to G
    params = small(sperm_number=3.0)
    dense = find_orbit(params, method="dense")
    krylov = find_orbit(params, method="krylov")
    assert krylov.work.newton_iterations == 0
    steps = krylov.work.anderson_iterations if accelerated else krylov.work.picard_iterations
    assert 1 <= steps <= 2  # rho ~ 1e-5 per period: two plain periods take 1e-2 below 1e-8
    assert krylov.residual <= 1e-8 and abs(dense.drift - krylov.drift) <= 1e-9
    assert abs(krylov.multipliers[0] - dense.multipliers[0]) <= 2e-5


def test_a_mirror_symmetric_neighbour_is_shot_on_the_half_period_map():
    """From a symmetric neighbour's orbit, find_orbit shoots on G = S o H (half a period per
    evaluation and product): the same gait, D and multipliers (the squares of G's) as dense
    Newton on P, at a fraction of the periods that the same shooting on P takes."""
    params = small(sperm_number=5.0)
    neighbour = find_orbit(params.replace(sperm_number=4.95), method="krylov")
    assert neighbour.mirror_symmetric
    dense = find_orbit(params, method="dense")
    half = find_orbit(params, guess=neighbour, method="krylov")
    full = find_orbit(params, guess=neighbour.theta, method="krylov")  # an array: shot on P
    assert half.method == "krylov-half-period" and full.method == "krylov"
    assert np.max(np.abs(half.theta - dense.theta)) <= 1e-7 and abs(half.drift - dense.drift) <= 1e-9
    assert np.max(np.abs(half.multipliers[:3] - dense.multipliers[:3])) <= 2e-5
    assert half.residual <= 1e-8 and half.mirror_symmetric  # the residual of P = G o G
    # both take the multipliers on G (a symmetric orbit found on P too); the solve's own
    # plain periods cost half on G: 2.5 periods fewer (5 against 7.5 in all)
    assert half.work.periods <= full.work.periods - 2.0


def test_a_mirror_symmetric_straight_start_is_shot_on_the_half_period_map(monkeypatch):
    """From straight, a transient whose last half period is mirror-symmetric to within
    SYMMETRIC_START goes to G first: the same gait, D and multipliers as dense Newton on P,
    for fewer periods than the same start shot on P (0.67 is a slow multiplier: Anderson
    needs several evaluations, each half a period on G)."""
    from magfil.orbit import gait

    params = small(sperm_number=5.0)
    assert gait._initial_shape(params, None, TIGHT)[1] <= gait.SYMMETRIC_START
    dense = find_orbit(params, method="dense")
    half = find_orbit(params, method="krylov")
    monkeypatch.setattr(gait, "SYMMETRIC_START", -1.0)
    full = find_orbit(params, method="krylov")
    assert half.method == "krylov-half-period" and full.method == "krylov"
    assert np.max(np.abs(half.theta - dense.theta)) <= 1e-7 and abs(half.drift - dense.drift) <= 1e-9
    assert np.max(np.abs(half.multipliers[:2] - dense.multipliers[:2])) <= 2e-5
    assert half.residual <= 1e-8
    assert half.work.periods < full.work.periods


def test_a_symmetric_straight_start_keeps_g_s_gait_only_if_it_is_stable(monkeypatch):
    """Just past the supercritical pitchfork (N = 20, M0 = 0.3, at Sp = 1.27954) the straight
    start is still nearly mirror-symmetric after its 4 periods, and G has a symmetric gait
    there - an unstable one, which the transient leaves. find_orbit then shoots on P from the
    same start: the stable asymmetric gait that P alone finds, its cost counting both tries."""
    from magfil.orbit import gait

    params = FilamentParams(sperm_number=1.2796, m0_fraction=0.3, polarity="opposite", n_links=20)
    assert gait._initial_shape(params, None, TIGHT)[1] <= gait.SYMMETRIC_START
    orbit = find_orbit(params, method="krylov")
    monkeypatch.setattr(gait, "SYMMETRIC_START", -1.0)
    on_p = find_orbit(params, method="krylov")
    assert orbit.stable and not orbit.mirror_symmetric and orbit.method == "krylov"
    assert abs(orbit.drift - on_p.drift) <= 1e-9 and orbit.residual <= 1e-8
    assert orbit.start == on_p.start == "straight"  # P's gait from the same start: no run-on
    assert orbit.work.periods > on_p.work.periods  # the symmetric try is counted


@pytest.mark.parametrize("sp", [2.3803, 2.3805])
def test_an_unstable_orbit_from_the_straight_start_sends_the_transient_on(sp):
    """In the bistable window below the subcritical pitchfork (N = 20, M0 = 0.05: fold at
    2.38022, pitchfork at 2.38375) the 4-period start lies near the unstable middle gait,
    onto which the shooting converges; the straight filament itself swims on to the stable
    symmetric gait. find_orbit then runs the transient on to 25 periods and shoots from
    there: the gait of a 40-period run. Where Anderson's periods from the start fall short
    (2.3803), the transient is sent on at once, not after Newton-GMRES has found the unstable
    gait (182 periods in all that way, against 43)."""
    params = FilamentParams(sperm_number=sp, m0_fraction=0.05, polarity="opposite", n_links=20)
    orbit = find_orbit(params, method="krylov")
    run = simulate(params, periods=40)
    assert orbit.stable and orbit.mirror_symmetric and orbit.residual <= 1e-8
    assert abs(orbit.drift - run.displacement_per_cycle()) <= 1e-5  # the run's transient: ~2e-6
    assert orbit.work.periods <= 60
    assert orbit.start == "settled"


def test_period_two_orbit_of_a_period_one_gait_is_the_same_gait():
    params = small(sperm_number=5.0)
    one = find_orbit(params)
    two = find_orbit(params, guess=one, period_multiple=2)
    assert two.period == pytest.approx(4 * np.pi)
    assert np.max(np.abs(two.theta - one.theta)) <= 1e-7 and abs(two.drift - one.drift) <= 1e-9
    # multipliers over two periods are the squares of those over one
    assert np.max(np.abs(two.multipliers[:2] - one.multipliers[:2] ** 2)) <= 1e-7
    # and the result says it is the period-1 gait, for one more plain period
    assert one.least_period_multiple == 1 and two.least_period_multiple == 1


def test_least_period_multiple_tells_a_repeating_shape_from_one_that_does_not():
    params = small(sperm_number=5.0)
    one = find_orbit(params)
    work = Work()
    # a fixed point of P is one of P^4: it repeats after one period, found in one period
    assert least_period_multiple(params, one.theta, 4, one.options, work) == 1 and work.periods == 1
    # a shape that moves within a period (the straight start) does not repeat after 1 or 2
    work = Work()
    assert least_period_multiple(params, np.zeros(10), 4, one.options, work) == 4 and work.periods == 2


# ---------------------------------------------------------------- (c) Floquet multipliers
def finite_difference_monodromy(params, state, eps=1e-4):
    """Full-state (N + 2) monodromy by central differences of plain integrations."""
    pmap = PeriodMap(filament_system(params), SolverOptions(rtol=1e-12, atol=1e-12))
    m = state.size
    M = np.empty((m, m))
    for j in range(m):
        e = np.zeros(m)
        e[j] = eps
        M[:, j] = (pmap.flow(state + e) - pmap.flow(state - e)) / (2 * eps)
    return M


def test_multipliers_match_a_finite_difference_monodromy_and_trivial_ones_sit_at_one():
    params = small(sperm_number=5.0)
    orbit = find_orbit(params)
    M = finite_difference_monodromy(params, orbit.state)
    # translation: the first two columns are unit vectors, the shape ignores the position
    assert np.max(np.abs(M[:, :2] - np.eye(M.shape[0])[:, :2])) <= 1e-6
    mu = np.linalg.eigvals(M)
    trivial = np.argsort(np.abs(mu - 1.0))[:2]
    assert np.max(np.abs(mu[trivial] - 1.0)) <= 1e-6
    rest = np.delete(mu, trivial)
    rest = rest[np.argsort(-np.abs(rest))][: orbit.multipliers.size]
    assert np.max(np.abs(rest - orbit.multipliers)) <= 1e-6
    assert abs(orbit.multipliers[0]) > 0.1  # a multiplier that matters is being compared


def test_block_solved_variational_monodromy_equals_the_dense_one_and_central_differences(monkeypatch):
    """N = 16: the variational system (18 x 17 = 306 unknowns) is past BANDED_FROM_SIZE, so
    CVODE's Newton systems go to shooting.BlockNewton, one 18 x 18 LU for the 17 blocks.
    Its monodromy equals the dense LU's of the whole matrix (linear_solver = "dense") to
    the integration's error and the central differences of plain periods to theirs. The
    Python callbacks' path (the system without its compiled ``variational``, as for a model
    that magfil.native does not serve; the compiled one: tests/test_native.py)."""
    from magfil.orbit import shooting

    params = small(n_links=16, sperm_number=5.0)  # leading multiplier ~0.6: a matrix to compare
    orbit = find_orbit(params)
    setups = []
    original = shooting.BlockNewton.setup
    monkeypatch.setattr(
        shooting.BlockNewton, "setup", lambda self, t, z: setups.append(t) or original(self, t, z)
    )
    monodromy = {}
    for solver in ("auto", "dense"):
        before = len(setups)
        system = dataclasses.replace(filament_system(params), variational=None)
        pmap = PeriodMap(system, TIGHT.replace(linear_solver=solver))
        monodromy[solver] = pmap.monodromy(orbit.theta)[1]
        assert (len(setups) > before) == (solver == "auto")  # which path ran
    # the same matrix, but through CVODE's iterative interface (integrate._krylov_options),
    # whose Newton iteration is tuned apart from the direct one's: other steps, and the two
    # agree to the integration's own error (measured 9.5e-10 at rtol 1e-11), not to the bit
    assert np.max(np.abs(monodromy["auto"] - monodromy["dense"])) <= 1e-8
    n_neutral = filament_system(params).n_neutral
    fd = finite_difference_monodromy(params, orbit.state)[n_neutral:, n_neutral:]
    assert np.max(np.abs(monodromy["auto"] - fd)) <= 1e-6
    assert np.max(np.abs(monodromy["auto"])) > 0.05  # not a vanishing matrix compared (0.085)


def test_mirror_symmetric_gait_multipliers_are_squares_of_the_half_period_map():
    orbit = find_orbit(small(sperm_number=5.0))
    assert orbit.mirror_symmetric
    mu = mirror_multipliers(orbit)
    assert np.max(np.abs(mu[:3] ** 2 - orbit.multipliers[:3])) <= 1e-7


def test_half_period_map_multipliers_match_its_finite_difference():
    """G(theta) = -theta(pi): its Jacobian by central differences of half-period runs."""
    orbit = find_orbit(small(sperm_number=5.0))
    pmap = PeriodMap(filament_system(orbit.params), SolverOptions(rtol=1e-12, atol=1e-12), duration=np.pi)
    n, eps = orbit.theta.size, 1e-4
    J = np.empty((n, n))
    for j in range(n):
        e = np.zeros(n)
        e[j] = eps
        J[:, j] = -(pmap(orbit.theta + e) - pmap(orbit.theta - e)) / (2 * eps)
    fd = np.linalg.eigvals(J)
    fd = fd[np.argsort(-np.abs(fd))][:3]
    assert np.max(np.abs(mirror_multipliers(orbit)[:3] - fd)) <= 1e-6
    assert np.max(np.abs(-pmap(orbit.theta) - orbit.theta)) <= 1e-8  # G fixes the gait


def test_mirror_image_of_an_asymmetric_gait_is_a_gait_with_the_same_drift():
    params = small(sperm_number=3.0, m0_fraction=0.05, polarity="opposite")
    orbit = find_orbit(params)
    assert not orbit.mirror_symmetric
    run = simulate(params, periods=2, samples_per_period=4, options=TIGHT, initial_state=orbit.state)
    image = -run.angles[2]  # S H(theta): mirror y -> -y of the shape half a period later
    assert np.max(np.abs(image - orbit.theta)) > 1e-2  # a different shape
    twin = find_orbit(params, guess=image)
    assert twin.work.newton_iterations == 0  # already a fixed point to 1e-8
    assert abs(twin.drift - orbit.drift) <= 1e-9


def test_orbit_save_load_round_trip_is_exact(tmp_path):
    orbit = find_orbit(small(sperm_number=5.0))
    back = type(orbit).load(orbit.save(tmp_path / "gait.json"))
    assert np.array_equal(back.state, orbit.state) and np.array_equal(back.multipliers, orbit.multipliers)
    assert back.params == orbit.params and back.options == orbit.options and back.work == orbit.work
    assert (back.drift, back.residual, back.stable, back.mirror_symmetric, back.period, back.start) == (
        orbit.drift, orbit.residual, orbit.stable, orbit.mirror_symmetric, orbit.period, "straight"
    )  # fmt: skip
    older = json.loads((tmp_path / "gait.json").read_text())
    del older["start"]  # a file saved before the field existed
    (tmp_path / "older.json").write_text(json.dumps(older))
    assert type(orbit).load(tmp_path / "older.json").start == "unrecorded"
    assert back.least_period_multiple == orbit.least_period_multiple == 1
    del older["least_period_multiple"]
    (tmp_path / "older.json").write_text(json.dumps(older))
    assert type(orbit).load(tmp_path / "older.json").least_period_multiple is None
    again = find_orbit(back.params, guess=back)  # the saved gait is already a fixed point
    assert again.work.newton_iterations == 0 and again.work.picard_iterations == 0
    (tmp_path / "bad.json").write_text('{"format": "other"}')
    with pytest.raises(InputError, match="not an orbit file"):
        type(orbit).load(tmp_path / "bad.json")


def test_bad_guess_and_period_multiple_are_input_errors():
    with pytest.raises(InputError, match="guess must be N = 10"):
        find_orbit(small(), guess=np.zeros(3))
    with pytest.raises(InputError, match="period_multiple"):
        find_orbit(small(), period_multiple=0)


# ---------------------------------------------------------------- (d) continuation, known answers
Z, BETA, FORCE = 0.01, 1.0, 0.01  # Duffing: x'' + 2 Z x' + x + BETA x^3 = FORCE cos(W t)


def duffing(W: float) -> PeriodicSystem:
    """Duffing in the forcing phase tau = W t (period 2 pi); state (x, dx/dtau)."""

    def rhs(t, y):
        x, v = y
        return np.array([v, (FORCE * np.cos(t) - 2 * Z * W * v - x - BETA * x**3) / W**2])

    def jac(t, y):
        return np.array([[0.0, 1.0], [(-1.0 - 3.0 * BETA * y[0] ** 2) / W**2, -2.0 * Z / W]])

    return PeriodicSystem(rhs, jac, size=2)


def harmonic_balance_folds(guesses):
    """Folds (W, A) of the one-harmonic balance A^2 [(k - W^2)^2 + (2 Z W)^2] = F^2,
    k = 1 + 3/4 BETA A^2: where that curve has dG/dA = 0."""

    def G(A, W):
        k = 1 + 0.75 * BETA * A**2
        return A**2 * ((k - W**2) ** 2 + 4 * Z**2 * W**2) - FORCE**2

    def equations(z):
        A, W = z
        return [G(A, W), (G(A + 1e-7, W) - G(A - 1e-7, W)) / 2e-7]

    return [fsolve(equations, g, xtol=1e-12)[1] for g in guesses]


def test_duffing_folds_match_harmonic_balance():
    family = Family(duffing, "W", observable=lambda W, u, m: float(np.hypot(*u)))
    cont = Continuation(family, step=0.01, max_step=0.02)
    W0 = 0.95  # below resonance: the linear response, in phase with the force, is a fine guess
    start = cont.start(np.array([FORCE / (1 - W0**2), 0.0]), W0, +1)
    branch = cont.run(start, (W0, 1.1), max_points=120)
    folds = [b for b in branch.bifurcations if b.kind == "fold"]
    assert len(folds) == 2 and {b.kind for b in branch.bifurcations} == {"fold"}
    upper, lower = sorted(folds, key=lambda b: -b.parameter)
    hb_upper, hb_lower = harmonic_balance_folds(
        [(upper.observable, upper.parameter), (lower.observable, lower.parameter)]
    )
    # One harmonic neglects the third, O((BETA A^2 / 32)^2): A ~ 0.46 above, ~ 0.19 below.
    assert upper.parameter == pytest.approx(hb_upper, rel=1e-3)
    assert lower.parameter == pytest.approx(hb_lower, rel=1e-4)
    # between the folds the middle branch is unstable, outside both are stable
    p, stable = branch.parameter, branch.stable
    between = (p > lower.parameter + 1e-3) & (p < upper.parameter - 1e-3)
    assert not stable[between & ~np.isnan(p)].all()


def test_duffing_folds_matrix_free_with_newton_picard_chords_match_the_dense_ones():
    """Difference products, Newton-Picard chords on the subspace of the previous point's
    Ritz vectors (here the complex pair of the damped oscillator): the same folds as dense
    Newton on the exact monodromy, to well within their location tolerance."""
    family = Family(duffing, "W", observable=lambda W, u, m: float(np.hypot(*u)))
    W0 = 0.95
    u0 = np.array([FORCE / (1 - W0**2), 0.0])
    folds = {}
    for method in ("dense", "krylov"):
        cont = Continuation(family, step=0.01, max_step=0.02, method=method)
        branch = cont.run(cont.start(u0, W0, +1), (W0, 1.1), max_points=120)
        folds[method] = sorted(b.parameter for b in branch.bifurcations if b.kind == "fold")
        if method == "krylov":
            chords = sum(pt.corrector == "newton-picard" for pt in branch.points)
            assert chords >= len(branch.points) // 4, chords
    assert len(folds["krylov"]) == 2
    assert np.max(np.abs(np.subtract(folds["krylov"], folds["dense"]))) <= 1e-6


def pitchfork(p: float) -> PeriodicSystem:
    """x' = p x - x^3 beside a forced y' = -y + cos t: the period map of x has the fixed
    points 0 and +-sqrt(p) (equilibria), with multiplier exp(2 pi p) at 0."""

    def rhs(t, y):
        return np.array([p * y[0] - y[0] ** 3, -y[1] + np.cos(t)])

    def jac(t, y):
        return np.array([[p - 3 * y[0] ** 2, 0.0], [0.0, -1.0]])

    return PeriodicSystem(rhs, jac, size=2)


def test_pitchfork_is_a_branch_point_and_switching_finds_the_other_branch():
    cont = Continuation(Family(pitchfork, "p"), step=0.05, max_step=0.1)
    y_orbit = np.array([0.0, 0.5])  # y = (cos t + sin t) / 2 at t = 0
    branch = cont.run(cont.start(y_orbit, -0.3, +1), (-0.3, 0.3))
    (bp,) = branch.bifurcations
    assert bp.kind == "branch_point" and abs(bp.parameter) <= 1e-6
    other, first = cont.switch_branch(bp, 0.05)
    new = other.run(first, (-0.3, 0.3), max_points=8)
    p, x = new.parameter, np.array([pt.u[0] for pt in new.points])
    assert np.all(p >= -1e-9) and np.max(np.abs(x**2 - p)) <= 1e-7  # x = sqrt(p)
    assert new.stable[1:].all() and not branch.stable[-1]  # supercritical: exchange of stability


def test_a_branch_stops_where_its_spectral_radius_passes_the_bound():
    """On x = 0 of x' = p x - x^3 the multiplier is exp(2 pi p): with the bound 2 the branch
    stops at its first point past p = ln 2 / (2 pi) = 0.1103, and says why."""
    cont = Continuation(Family(pitchfork, "p"), step=0.05, max_step=0.1, max_spectral_radius=2.0)
    branch = cont.run(cont.start(np.array([0.0, 0.5]), -0.3, +1), (-0.3, 0.3))
    p = branch.parameter
    assert np.log(2) / (2 * np.pi) < p[-1] <= np.log(2) / (2 * np.pi) + 0.1 and np.all(p[:-1] < 0.1104)
    assert branch.stop_reason.startswith("spectral radius") and branch.stop_reason.endswith("the bound set")


def relaxation_on_unit_interval(p: float) -> PeriodicSystem:
    """x' = p - x beside a forced y' = -y + cos t, defined for 0 <= p <= 1 only (as M0): the
    period map is P(x) = p + (x - p) exp(-2 pi), so dP/dp = 1 - exp(-2 pi)."""
    if not 0.0 <= p <= 1.0:
        raise InputError(f"p must lie in [0, 1], got {p}.")

    def rhs(t, y):
        return np.array([p - y[0], -y[1] + np.cos(t)])

    def jac(t, y):
        return np.array([[-1.0, 0.0], [0.0, -1.0]])

    return PeriodicSystem(rhs, jac, size=2)


@pytest.mark.parametrize("p", [0.0, 0.5, 1.0])
def test_the_parameter_derivative_is_one_sided_at_the_ends_of_the_parameter_range(p):
    """At p = 0 and p = 1 the other side is no parameter: F_p by a one-sided difference, for
    dense and matrix-free. The map is linear in p, so what is left is the integration's error
    over the step dp = 1e-5: ~6e-11 / dp inside a one-sided difference (its O(tol / dp)),
    and less in the central one, whose two runs are alike."""
    for method in ("dense", "krylov"):
        cont = Continuation(Family(relaxation_on_unit_interval, "p"), method=method, options=TIGHT)
        lin = cont.linearise(np.array([p, 0.5]), p)
        central = 0 < p < 1 and method == "dense"
        assert lin.Fp == pytest.approx([1 - np.exp(-2 * np.pi), 0.0], abs=1e-7 if central else 2e-5)
    branch = cont.run(cont.start(np.array([p, 0.5]), p, +1 if p < 1 else -1), (0.0, 1.0), max_points=5)
    assert len(branch.points) == 5 and np.allclose(
        [q.u[0] for q in branch.points], branch.parameter, atol=1e-7
    )


HENON_B = -0.3  # orientation-preserving Hénon map, so that it is the period map of an ODE
HENON_LOG = np.real(scipy.linalg.logm(np.array([[0.0, 1.0], [HENON_B, 0.0]])))


def henon(a: float) -> PeriodicSystem:
    """An ODE whose period map is exactly the Hénon map (x, y) -> (1 - a x^2 + y, b x).

    First half period: the shear y += (1 - a x^2) (x frozen), with weight (2/pi) sin^2 t whose
    integral over [0, pi] is 1; second half: the linear flow of log [[0, 1], [b, 0]].
    """

    def weights(t):
        w = (2 / np.pi) * np.sin(t) ** 2
        return (w, 0.0) if (t % (2 * np.pi)) < np.pi else (0.0, w)

    def rhs(t, y):
        w1, w2 = weights(t)
        return np.array([0.0, w1 * (1 - a * y[0] ** 2)]) + w2 * (HENON_LOG @ y)

    def jac(t, y):
        w1, w2 = weights(t)
        return np.array([[0.0, 0.0], [-2 * a * y[0] * w1, 0.0]]) + w2 * HENON_LOG

    return PeriodicSystem(rhs, jac, size=2)


def henon_fixed_point(a):
    x = (-(1 - HENON_B) + np.sqrt((1 - HENON_B) ** 2 + 4 * a)) / (2 * a)
    return np.array([x, HENON_B * x])


def test_henon_period_map_is_the_map():
    pmap = PeriodMap(henon(1.1), TIGHT)
    u = np.array([0.3, -0.2])
    assert np.allclose(pmap(u), [1 - 1.1 * 0.09 - 0.2, HENON_B * 0.3], atol=1e-9)


def test_henon_period_doubling_at_its_closed_form():
    b = HENON_B
    cont = Continuation(Family(henon, "a"), step=0.05, max_step=0.1)
    up = cont.run(cont.start(henon_fixed_point(0.5), 0.5, +1), (0.5, 1.5))
    (pd,) = up.bifurcations
    assert pd.kind == "period_doubling" and abs(pd.multiplier + 1) <= 1e-6
    assert pd.parameter == pytest.approx(3 * (1 - b) ** 2 / 4, abs=1e-6)  # lambda = -1 in closed form
    assert cont.work.periods + cont.work.variational_periods < 2000  # bounded work


def test_henon_fold_at_its_closed_form():
    b = HENON_B
    cont = Continuation(Family(henon, "a"), step=0.05, max_step=0.1)
    down = cont.run(cont.start(henon_fixed_point(0.5), 0.5, -1), (-1.0, 0.5), max_points=60)
    (fold,) = down.bifurcations
    assert fold.kind == "fold" and fold.parameter == pytest.approx(-((1 - b) ** 2) / 4, abs=1e-6)
    assert cont.work.periods + cont.work.variational_periods < 2000  # bounded work


@pytest.mark.slow
def test_henon_switch_to_the_period_two_branch_and_its_period_doubling():
    b = HENON_B
    cont = Continuation(Family(henon, "a"), step=0.05, max_step=0.1)
    up = cont.run(cont.start(henon_fixed_point(0.5), 0.5, +1), (0.5, 1.5))
    first = cont.switch_period_doubling(up.bifurcations[0])
    doubled = Continuation(Family(henon, "a"), step=0.02, max_step=0.1, period_multiple=2)
    branch = doubled.run(first, (1.0, 2.0))
    pd2 = [x for x in branch.bifurcations if x.kind == "period_doubling"]
    assert pd2 and pd2[0].parameter == pytest.approx((1 - b) ** 2 + (1 + b) ** 2 / 4, abs=1e-6)


ROTATE = np.array([[0.0, np.pi / 2], [-np.pi / 2, 0.0]])  # its flow over one unit: (x, y) -> (y, -x)


def delayed_logistic(r: float) -> PeriodicSystem:
    """An ODE whose period map is exactly the delayed logistic map (x, y) -> (y, r y (1 - x)).

    In three thirds of the period, each with weight ``(3/pi) sin^2(3 t / 2)`` (integral 1 over
    its third): the quarter turn (x, y) -> (y, -x) =: (u, v); with u frozen, the scaling
    ``1 + v -> r u (1 + v)``; the shift v -> v + 1. So v ends at r u (1 + v) = r y (1 - x).
    Its fixed point x = y = 1 - 1/r has the Jacobian [[0, 1], [1 - r, 1]]: multipliers with
    ``|mu|^2 = r - 1``, a complex pair through the unit circle (a torus, Neimark-Sacker
    bifurcation) at r = 2, where they are exp(+-i pi/3). Beside it a forced z' = -z/10 + cos t,
    whose real multiplier exp(-pi/5) is not the critical one.
    """
    third = 2 * np.pi / 3

    def part(t):
        k = int((t % (2 * np.pi)) // third)
        return min(k, 2), (3 / np.pi) * np.sin(1.5 * t) ** 2

    def rhs(t, y):
        k, w = part(t)
        z = -0.1 * y[2] + np.cos(t)
        if k == 0:
            return np.array([*(w * (ROTATE @ y[:2])), z])
        if k == 1:
            return np.array([0.0, w * np.log(r * y[0]) * (1 + y[1]), z])
        return np.array([0.0, w, z])

    def jac(t, y):
        k, w = part(t)
        J = np.zeros((3, 3))
        J[2, 2] = -0.1
        if k == 0:
            J[:2, :2] = w * ROTATE
        elif k == 1:
            J[1, :2] = w * (1 + y[1]) / y[0], w * np.log(r * y[0])
        return J

    return PeriodicSystem(rhs, jac, size=3)


def test_delayed_logistic_period_map_is_the_map():
    pmap = PeriodMap(delayed_logistic(1.7), TIGHT)
    z = 0.1 / (0.01 + 1)  # z's periodic response at t = 0
    assert np.allclose(pmap(np.array([0.3, 0.6, z])), [0.6, 1.7 * 0.6 * (1 - 0.3), z], atol=1e-9)


@pytest.mark.parametrize(("method", "mu_tol"), [("dense", 1e-8), ("krylov", 2e-4)])
def test_torus_bifurcation_of_the_delayed_logistic_map_at_its_closed_form(method, mu_tol):
    """A complex pair leaving the unit circle is a torus bifurcation: located at r = 2 to the
    locator's tolerance, its critical pair (from exact products) on the closed form at the
    r it was placed at; stable before, unstable after. Along the branch the multipliers are
    the closed form's to ``mu_tol``: difference products leave up to 2.5e-5 here."""
    cont = Continuation(Family(delayed_logistic, "r"), step=0.05, max_step=0.1, method=method)
    branch = cont.run(cont.start(np.array([0.45, 0.45, 0.0]), 1.8, +1), (1.8, 2.2))
    (torus,) = branch.bifurcations
    r = torus.parameter
    assert torus.kind == "torus" and r == pytest.approx(2.0, abs=LOCATE_TOL)
    assert abs(torus.multiplier) == pytest.approx(np.sqrt(r - 1), abs=1e-7)
    assert abs(np.angle(torus.multiplier)) == pytest.approx(np.arccos(0.5 / np.sqrt(r - 1)), abs=1e-7)
    p = branch.parameter
    x = np.array([pt.u[0] for pt in branch.points])
    assert np.max(np.abs(x - (1 - 1 / p))) <= 1e-7  # the fixed point in closed form
    assert branch.stable[p < 2].all() and not branch.stable[p > 2].any()
    pairs = [np.sort_complex(pt.multipliers[np.abs(pt.multipliers.imag) > 1e-6]) for pt in branch.points]
    assert all(pair.size == 2 for pair in pairs)
    assert np.allclose(np.abs(pairs), np.sqrt(p - 1)[:, None], rtol=0, atol=mu_tol)
    real = [pt.multipliers[np.abs(pt.multipliers.imag) <= 1e-6].real for pt in branch.points]
    assert np.allclose(np.concatenate(real), np.exp(-np.pi / 5), rtol=0, atol=mu_tol)


# ---------------------------------------------------------------- CLI
MAGFIL = shutil.which("magfil")


def cli(*args):
    cmd = [MAGFIL] if MAGFIL else [sys.executable, "-m", "magfil.cli"]
    return subprocess.run([*cmd, *args], capture_output=True, text=True, timeout=300)


def test_cli_orbit_json(tmp_path):
    saved = tmp_path / "gait.json"
    out = cli("orbit", "--sp", "3", "--links", "10", "--json", "--save", str(saved))
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    assert data["stable"] and data["residual"] <= 1e-8 and data["period"] == pytest.approx(2 * np.pi)
    assert abs(data["D"] - find_orbit(small()).drift) <= 1e-9
    again = cli("orbit", "--sp", "3", "--links", "10", "--json", "--guess", str(saved))
    assert again.returncode == 0, again.stderr
    assert json.loads(again.stdout)["work"]["newton_iterations"] == 0  # started on the orbit
    assert data["start"] == "straight" and json.loads(again.stdout)["start"] == "guess"
    text = cli("orbit", "--sp", "3", "--links", "10", "--guess", str(saved))
    assert "shot from the --guess orbit" in text.stdout
    wrong = cli("orbit", "--sp", "3", "--links", "12", "--guess", str(saved))
    assert wrong.returncode == 2 and "N = 10 links" in wrong.stderr
    branch = tmp_path / "branch.nc"  # a binary file (as a branch of magfil continue) for --guess
    branch.write_bytes(b"\x89HDF\r\n\x1a\n" + bytes(range(256)))
    binary = cli("orbit", "--sp", "3", "--links", "10", "--guess", str(branch))
    assert binary.returncode == 2 and binary.stderr.count("\n") == 1
    assert f"{branch} is not an orbit file: magfil orbit --save writes JSON" in binary.stderr
    twice = cli("orbit", "--sp", "3", "--links", "10", "--period-multiple", "2", "--guess", str(saved))
    assert twice.returncode == 0, twice.stderr
    assert "the shape repeats after 1 field period(s): this is a period-1 gait" in twice.stdout
    assert "repeats after" not in text.stdout


@pytest.mark.parametrize(
    "args, words",
    [
        (("orbit", "--sp", "-1", "--links", "10"), "sperm_number"),
        (("continue", "--sp", "1:2:3", "--links", "10"), "--sp must be a number or a range"),
        (("continue", "--sp", "2", "--links", "10"), "exactly one of --sp, --m0, --mn"),
        (("continue", "--sp", "1:2", "--m0", "0:1", "--links", "10"), "exactly one"),
        (("continue", "--sp", "1:2", "--method", "lu", "--links", "10"), "--method"),
    ],
)
def test_cli_bad_input_exits_2_with_one_line(args, words):
    out = cli(*args)
    assert out.returncode == 2 and words in out.stderr and out.stderr.count("\n") == 1


def test_cli_output_folders_are_made_or_refused_before_any_work(tmp_path):
    # a missing folder is made, as magfil animate and reproduce do
    nested = tmp_path / "new" / "deeper" / "b.nc"
    args = ("continue", "--sp", "3:3.3", "--links", "6", "--no-progress", "--max-points", "2")
    out = cli(*args, "--rtol", "1e-9", "--tol", "1e-7", "--out", str(nested))
    assert out.returncode == 0, out.stderr
    assert nested.is_file()
    saved = tmp_path / "gaits" / "g.json"
    out = cli("orbit", "--sp", "3", "--links", "6", "--save", str(saved))
    assert out.returncode == 0 and saved.is_file(), out.stderr
    # a folder that cannot be made (a file is in its way), or a folder named as the file:
    # one sentence, exit 2, and before the orbit is shot (nothing is lost to it)
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    for flag, value in (("--save", blocker / "g.json"), ("--save", tmp_path)):
        out = cli("orbit", "--sp", "3", "--links", "6", flag, str(value))
        assert out.returncode == 2 and out.stderr.count("\n") == 1, out.stderr
        assert f"--save {value}" in out.stderr and "Traceback" not in out.stderr
    out = cli(*args, "--out", str(blocker / "b.nc"))
    assert out.returncode == 2 and "cannot make its folder" in out.stderr, out.stderr
    out = cli(*args, "--out", str(tmp_path / "b.nc"), "--figure", str(blocker / "f.png"))
    assert out.returncode == 2 and "--figure" in out.stderr and not (tmp_path / "b.nc").exists()


def test_cli_continue_interrupted_keeps_its_points_and_says_so(tmp_path):
    import signal
    import time

    import xarray as xr

    path = tmp_path / "branch.nc"
    args = ("continue", "--sp", "3:6", "--links", "6", "--out", str(path), "--no-progress")
    args += ("--rtol", "1e-9", "--tol", "1e-7", "--step", "0.02", "--max-step", "0.02")
    cmd = [MAGFIL] if MAGFIL else [sys.executable, "-m", "magfil.cli"]
    # SIGINT as a terminal delivers it: a suite started in the background by a shell (as
    # .ci/run starts the lowest-bounds one) passes SIGINT on ignored, and Python then keeps it so
    proc = subprocess.Popen(
        [*cmd, *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    deadline = time.monotonic() + 120
    while not path.exists() and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.2)
    time.sleep(1.0)  # a few more points
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    with xr.open_dataset(path, engine="h5netcdf") as ds:
        kept = ds.sizes["point"]
    assert kept >= 1 and f"interrupted after {kept} points, kept in {path}" in err
    out = cli(*args, "--max-points", str(kept + 1))
    assert out.returncode == 0 and f"({kept} resumed)" in out.stdout, out.stderr


def test_a_dropped_ctrl_c_is_still_recorded_for_the_next_point():
    """magfil continue's SIGINT handler sets a flag as it raises, so an interrupt that Python
    drops (here swallowed, as a weakref callback does) still stops the branch at its next
    point; the handler is put back afterwards."""
    import os
    import signal
    import time

    from magfil.commands.orbit import _sigint_flag

    outer = signal.signal(signal.SIGINT, signal.default_int_handler)  # a background run ignores it
    try:
        with _sigint_flag() as interrupted:
            assert interrupted == [False]
            try:
                os.kill(os.getpid(), signal.SIGINT)
                time.sleep(1.0)  # delivered at the next bytecode
            except KeyboardInterrupt:
                pass  # dropped
            assert interrupted == [True]
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    finally:
        signal.signal(signal.SIGINT, outer)


def test_cli_continue_writes_a_branch_and_resumes(tmp_path):
    import xarray as xr

    path = tmp_path / "branch.nc"
    # loose tolerances: this checks the plumbing; the accuracy is checked above
    common = ("continue", "--sp", "3:3.3", "--links", "6", "--out", str(path), "--no-progress")
    common += ("--rtol", "1e-9", "--tol", "1e-7", "--step", "0.1")
    out = cli(*common, "--max-points", "2")
    assert out.returncode == 0, out.stderr
    with xr.open_dataset(path, engine="h5netcdf") as ds:
        assert ds.sizes["point"] == 2 and json.loads(ds.attrs["parameter"]) == "sperm_number"
        first = ds["parameter"].values.copy()
    out = cli(*common, "--max-points", "4")
    assert out.returncode == 0 and "(2 resumed)" in out.stdout
    with xr.open_dataset(path, engine="h5netcdf") as ds:
        assert ds.sizes["point"] == 4 and np.array_equal(ds["parameter"].values[:2], first)
        assert np.all(np.diff(ds["parameter"].values) > 0) and ds["stable"].values.all()
        assert json.loads(ds.attrs["half_period"]) is True  # mirror-symmetric: on G, dense too
    other = cli(*common[:2], "3:3.4", *common[3:], "--max-points", "4")
    assert other.returncode == 2 and "different continuation" in other.stderr
    # matrix-free: the same, on the half-period map, and resumed so
    krylov = tmp_path / "krylov.nc"
    args = (*common[:6], str(krylov), *common[7:], "--method", "krylov")
    assert cli(*args, "--max-points", "2").returncode == 0
    out = cli(*args, "--max-points", "3")
    assert out.returncode == 0 and "(2 resumed)" in out.stdout, out.stderr
    with xr.open_dataset(krylov, engine="h5netcdf") as ds:
        assert json.loads(ds.attrs["half_period"]) is True and ds.sizes["point"] == 3


def test_cli_continue_starts_at_m0_zero(tmp_path):
    """M0 = 0 is the end of the moment fraction's range: the branch starts there (its F_p
    one-sided), where it used to fail at once with "no periodic orbit converged"."""
    path = tmp_path / "m0.nc"
    out = cli("continue", "--sp", "3", "--m0", "0:0.05", "--polarity", "opposite", "--links", "6",
              "--out", str(path), "--max-points", "3", "--no-progress")  # fmt: skip
    assert out.returncode == 0, out.stderr
    assert "from M0 = 0: 3 points (0 resumed), 3 stable, m0_fraction from 0 to" in out.stdout


def test_state_layout_helpers_are_used():
    orbit = find_orbit(small())
    origin, theta = geometry.unpack(orbit.state)
    assert np.array_equal(origin, [0.0, 0.0]) and theta.shape == (10,)


# ---------------------------------------------------------------- (e) mode map from orbits
def test_trace_zero_follows_a_known_curve():
    """psi = p - (1 + q^2): the traced zero is p* = 1 + q^2, to its tolerance."""
    from magfil.orbit.modemap import trace_zero

    calls = []

    def evaluate(p, q, guess):
        calls.append((p, q))
        return p - (1.0 + q * q), None

    curve = trace_zero(evaluate, [0.0, 0.25, 0.5, 0.75, 1.0], (0.5, 1.7), tol=1e-7, scan_step=0.1)
    assert curve.stop_reason == "done" and curve.q == [0.0, 0.25, 0.5, 0.75, 1.0]
    assert np.max(np.abs(np.array(curve.p) - (1 + np.array(curve.q) ** 2))) <= 1e-7
    assert len(calls) <= 60  # secant predictor and corrector: a few evaluations per point


def test_symmetric_gait_is_the_orbit_and_its_half_map_multipliers_square_to_the_orbits():
    from magfil.orbit.modemap import symmetric_gait

    params = small(sperm_number=2.3, m0_fraction=0.05, polarity="opposite")
    gait = symmetric_gait(params)
    orbit = find_orbit(params, method="dense")
    assert orbit.mirror_symmetric and gait.residual <= 1e-8
    assert np.max(np.abs(gait.theta - orbit.theta)) <= 1e-7
    assert abs(gait.drift - orbit.drift) <= 1e-9  # twice the half period's x-displacement
    assert abs(gait.multipliers[0] ** 2 - orbit.multipliers[0]) <= 2e-5
    assert gait.multipliers[0].real < 0 and gait.flip > 0  # the flip multiplier of G, inside


def test_difference_product_multipliers_carry_no_bias_at_a_pitchfork():
    """N = 20, M0 = 0.05, at the pitchfork (Sp 2.38376): G's multiplier near -1 against the
    dense monodromy of the variational equation. A forward difference's O(e) error is a
    bias there (measured 2.6e-4, which moved the located pitchfork by 1e-5 in Sp); the
    centred products of the multipliers leave ~1e-6. Both routes that locate
    bifurcations: the symmetric gait's test function and the continuation's linearisation."""
    from magfil.orbit.continuation import Continuation
    from magfil.orbit.gait import ORBIT_OPTIONS, gait_family
    from magfil.orbit.modemap import symmetric_gait
    from magfil.orbit.shooting import MirroredMap

    params = FilamentParams(sperm_number=2.38376, m0_fraction=0.05, polarity="opposite", n_links=20)
    gait = symmetric_gait(params)
    _, dG = MirroredMap(filament_system(params), ORBIT_OPTIONS).monodromy(gait.theta)
    exact = np.linalg.eigvals(dG)
    flip = exact[np.argmin(np.abs(exact + 1.0))]
    assert abs(flip + 1.0) < 1e-3  # at the pitchfork
    assert abs(gait.multipliers[np.argmin(np.abs(gait.multipliers + 1.0))] - flip) <= 2e-5
    cont = Continuation(gait_family(params), method="krylov", jvp="fd", half_period=True)
    mu, _ = cont.linearise(gait.theta, params.sperm_number).multipliers(4)  # P's: G's squared
    assert np.min(np.abs(mu - flip**2)) <= 4e-5


@pytest.mark.parametrize(
    "case",
    [
        dict(sperm_number=5.0, m0_fraction=0.0, polarity="same"),
        dict(sperm_number=2.3, m0_fraction=0.05, polarity="opposite"),
    ],
    ids=["same-Sp5-on-G", "opposite-Sp2.3-on-G"],
)
def test_difference_product_multipliers_away_from_the_unit_circle_at_n100(case):
    """docs/bifurcations.md (*At large N*, docs/scripts/multiplier_accuracy.py): where no
    multiplier is near the unit circle, Arnoldi on forward difference products gives the
    leading multipliers of a N = 100 gait to ~1e-5 (measured 8e-6 and 1.1e-5), against
    Arnoldi on exact variational products at the same state; find_orbit's own multipliers,
    P's, are their squares (the gait is mirror-symmetric, shot on G)."""
    from magfil.orbit.shooting import MirroredMap, floquet_multipliers

    params = FilamentParams(n_links=100, **case)
    orbit = find_orbit(params)
    assert orbit.mirror_symmetric and orbit.method == "krylov-half-period"
    gmap = MirroredMap(filament_system(params), orbit.options)
    exact = np.asarray(floquet_multipliers(gmap, orbit.theta, 2, jvp="variational")[0])
    fd = np.asarray(floquet_multipliers(gmap, orbit.theta, 2)[0])
    assert 0.02 < abs(exact[0]) < 0.98  # away from the circle: the forward products are kept
    assert abs(fd[0] - exact[0]) <= 3e-5
    assert abs(orbit.multipliers[0] - exact[0] ** 2) <= 6e-5


def test_pitchfork_test_function_zero_is_where_the_orbit_loses_stability():
    """The zero of mu_G + 1 (half-period map) against the period map's own multipliers."""
    from magfil.orbit.modemap import symmetric_test, trace_zero

    params = small(sperm_number=2.4, m0_fraction=0.05, polarity="opposite")
    curve = trace_zero(symmetric_test("pitchfork", params), [0.05], (2.40, 2.42), scan_step=0.01)
    sp = curve.p[0]
    below = find_orbit(params.replace(sperm_number=sp - 2e-3), guess=curve.states[0].theta)
    above = find_orbit(params.replace(sperm_number=sp + 2e-3), guess=curve.states[0].theta)
    assert below.mirror_symmetric and above.mirror_symmetric
    assert below.spectral_radius < 1.0 < above.spectral_radius
    assert 0.5 < below.multipliers[0].real < 1.0 < above.multipliers[0].real  # real, through +1


# ---------------------------------------------------------------- continuation on G
@pytest.mark.parametrize("method", ["krylov", "dense"])
def test_half_period_continuation_gives_the_period_maps_orbits_for_half_the_periods(method):
    """A mirror-symmetric branch continued on G = S o H: every point is an orbit of P
    (its residual under the full period map, D and multipliers against dense Newton on P),
    for at most 0.6 of the periods that the same continuation on P takes (matrix-free: the
    plain periods; dense: the monodromy's variational ones, half a period per column)."""
    from magfil.orbit.gait import gait_family

    params = small(sperm_number=2.5)
    start = find_orbit(params, method=method)
    assert start.mirror_symmetric
    branches = {}
    for half in (False, True):
        cont = Continuation(gait_family(params), step=0.05, max_step=0.2, method=method, half_period=half)
        branches[half] = cont.run(cont.start(start.theta, 2.5, +1), (2.5, 3.5), max_points=30)
    half, full = branches[True], branches[False]
    cost = (lambda b: b.work.periods) if method == "krylov" else (lambda b: b.work.variational_periods)
    assert half.parameter[-1] == 3.5 and cost(half) <= 0.6 * cost(full)
    for point in half.points[::3]:
        p = params.replace(sperm_number=point.parameter)
        dense = find_orbit(p, guess=point.u, method="dense")
        pmap = PeriodMap(filament_system(p), TIGHT)
        assert np.max(np.abs(pmap(point.u) - point.u)) <= 1e-8
        assert abs(point.observable - dense.drift) <= 1e-9
        assert np.max(np.abs(point.multipliers[:2] - dense.multipliers[:2])) <= 2e-5


@pytest.mark.parametrize(
    "method", ["krylov", pytest.param("dense", marks=pytest.mark.slow)]
)  # dense: 30-35 s
def test_half_period_continuation_locates_the_pitchfork_where_G_has_minus_one(method):
    """On G the symmetry-breaking pitchfork is regular (G - I is invertible, G has -1); the
    branch point reported (a multiplier of P through +1) is where the symmetric gait's
    smallest real multiplier of G passes -1."""
    from magfil.orbit.gait import gait_family
    from magfil.orbit.modemap import symmetric_gait

    params = small(sperm_number=2.36, m0_fraction=0.05, polarity="opposite")
    start = find_orbit(params, method=method)
    cont = Continuation(gait_family(params), step=0.05, max_step=0.2, method=method, half_period=True)
    branch = cont.run(cont.start(start.theta, 2.36, +1), (2.36, 2.42), max_points=60)
    (bp,) = branch.bifurcations
    assert bp.kind == "branch_point"
    flips = [
        symmetric_gait(params.replace(sperm_number=bp.parameter + d), guess=bp.u).flip for d in (-2e-3, 2e-3)
    ]
    assert flips[0] > 0 > flips[1]
    assert abs(symmetric_gait(params.replace(sperm_number=bp.parameter), guess=bp.u).flip) <= 1e-3
    # the branch switched to, the asymmetric pair, is continued on P
    other, first = cont.switch_branch(bp, 1e-2)
    assert not other.half_period and first.invariant is False


def test_a_point_accepted_at_a_stalled_update_records_the_residual_at_its_own_state():
    """N = 10, Sp = 2.5, the symmetric gait continued in M0 towards its pitchfork, where the
    branch turns nearly vertical in M0: a Newton update of ~1e-12 removes a residual of
    ~1e-8, and the corrector ends on it (STALL_STEP). Each point's recorded residual is
    G's at the point itself (an evaluation there, within the period map's noise), so none
    reads above tol and nothing is tightened. Recording the residual before that update
    had put three of these points at 1.5e-8 to 4.3e-8 (2e-12 at their state) and tightened
    the run to 1e-13 at M0 = 0.04136."""
    from magfil.orbit.gait import gait_family
    from magfil.orbit.shooting import MirroredMap

    params = small(sperm_number=2.5, m0_fraction=0.04, polarity="opposite")
    start = find_orbit(params)
    cont = Continuation(gait_family(params, "m0_fraction"), half_period=True)
    branch = cont.run(cont.start(start.theta, 0.04, +1), (0.04, 0.3), max_points=12)
    assert branch.parameter[-1] > 0.0433 and cont.tightened == []
    for point in branch.points:
        options = cont.options.replace(rtol=point.rtol, atol=point.rtol)
        gmap = MirroredMap(filament_system(params.replace(m0_fraction=point.parameter)), options)
        fresh = np.max(np.abs(gmap(point.u) - point.u))
        assert point.residual <= cont.tol and point.residual <= 10 * fresh + 1e-9


# ---------------------------------------------------------------- the slow-sweep protocol
def test_sweep_up_down_chains_the_runs_and_agrees_where_the_gait_is_unique():
    from magfil.orbit.hysteresis import disagreements, sweep_up_down

    params = small(n_links=6)
    steps = sweep_up_down(params, [2.0, 3.0], periods=4)
    assert [(s.direction, s.value) for s in steps] == [("up", 2.0), ("up", 3.0), ("down", 3.0), ("down", 2.0)]
    # each run starts where the previous ended: the third is the second run's continuation
    first = simulate(params.replace(sperm_number=2.0), periods=4, samples_per_period=8)
    state = first.states[-1].copy()
    state[:2] = 0.0
    second = simulate(params.replace(sperm_number=3.0), periods=4, samples_per_period=8, initial_state=state)
    assert steps[1].drift == second.displacement_per_cycle()
    assert steps[2].drift != steps[1].drift  # four more periods from there: a later point of the transient
    # one stable symmetric gait at each Sp (same polarity): both ways agree once converged
    long = sweep_up_down(params, [2.0, 3.0], periods=30)
    assert (
        disagreements(long, tol=1e-5) == [] and max(s.asymmetry for s in long) < 1e-4
    )  # rtol 1e-7: D to ~1e-6
    asym = sweep_up_down(small(sperm_number=3.5, m0_fraction=0.05, polarity="opposite"), [3.5], periods=30)
    assert asym[0].asymmetry > 1e-2  # the horseshoe is asymmetric


def test_anderson_that_runs_out_of_periods_hands_over_to_newton_from_its_best_point(monkeypatch):
    from magfil.orbit import newton

    monkeypatch.setattr(newton, "ANDERSON_MAXITER", 1)  # two periods, then Newton-Picard-GMRES
    params = small(sperm_number=5.0)  # spectral radius ~0.6: two periods do not converge
    dense = find_orbit(params, method="dense")
    krylov = find_orbit(params, method="krylov")
    assert krylov.work.anderson_iterations == 1 and krylov.work.newton_iterations >= 1
    assert np.max(np.abs(dense.theta - krylov.theta)) <= 1e-7 and krylov.residual <= 1e-8


@pytest.mark.parametrize(("left", "short"), [(5e-7, False), (5e-5, True)])
def test_anderson_only_gives_up_where_anderson_ends_far_from_tol_not_at_the_noise(left, short, monkeypatch):
    """solve_fixed_point(anderson_only=True) raises AndersonShort where Anderson's periods end
    above NOISE_STALL * tol (1e-5 for tol = 1e-8), and goes on with Newton-Picard where they
    end below it, at what may be the period map's noise (Anderson's ending mimicked: its best
    point moved by ``left`` off the stable fixed point sqrt(p) of x' = p x - x^3)."""
    from magfil.orbit import newton

    p = 0.1
    pmap = PeriodMap(pitchfork(p), TIGHT)
    fixed = np.array([np.sqrt(p), 0.5])  # y = (cos t + sin t) / 2 on its forced orbit

    def ending(pmap, u, tol, depth):
        v = fixed + [left, 0.0]
        return v, pmap(v) - v

    monkeypatch.setattr(newton, "_anderson", ending)
    if short:
        with pytest.raises(newton.AndersonShort, match="did not reach"):
            newton.solve_fixed_point(pmap, fixed, tol=1e-8, method="krylov", anderson_only=True)
    else:
        out = newton.solve_fixed_point(pmap, fixed, tol=1e-8, method="krylov", anderson_only=True)
        assert abs(out.u[0] - np.sqrt(p)) <= 1e-8


# ---------------------------------------------------------------- Arnoldi on noisy products
def _noisy_operator(eigs, n=60, noise=3e-6, seed=1):
    """``v -> A v + noise |v| xi``: ``A`` of known spectrum (a complex entry is a pair), in a
    random orthogonal basis; the noise is that of a difference product (shooting.FD_STEP)."""
    rng = np.random.default_rng(seed)
    Q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    D = np.zeros((n, n))
    i = 0
    for lam in eigs:
        if isinstance(lam, complex):
            D[i : i + 2, i : i + 2] = [[lam.real, lam.imag], [-lam.imag, lam.real]]
            i += 2
        else:
            D[i, i] = lam
            i += 1
    A = Q @ D @ Q.T
    noise_rng = np.random.default_rng(seed + 1)
    return lambda v: A @ v + noise * np.linalg.norm(v) * noise_rng.standard_normal(n)


def test_arnoldi_finds_the_multipliers_that_matter_through_the_products_noise():
    from magfil.orbit.shooting import arnoldi_multipliers, sort_multipliers

    eigs = [0.95, -0.6, 0.4 + 0.3j, 0.02, 1e-4, 1e-5]
    exact = sort_multipliers([0.95, -0.6, 0.4 + 0.3j, 0.4 - 0.3j, 0.02])
    mu, dim = arnoldi_multipliers(_noisy_operator(eigs), 60, 6)
    assert np.max(np.abs(mu[:5] - exact)) <= 2e-5 and abs(mu[5]) < 1e-3
    assert dim <= 8


def test_arnoldi_does_not_wait_for_multipliers_below_its_floor_to_settle():
    """One multiplier that matters (0.67, as at Sp = 5) and the rest ~1e-4 and below, seen
    through difference-product noise: three products, where settling every Ritz value to
    1e-5 takes ten (ARNOLDI_FLOOR = 0)."""
    from magfil.orbit.shooting import arnoldi_multipliers

    mu, dim = arnoldi_multipliers(_noisy_operator([0.67, 8e-5, 1e-6]), 60, 6)
    assert dim == 3 and abs(mu[0] - 0.67) <= 1e-5 and np.all(np.abs(mu[1:]) < 1e-3)
    _, settled = arnoldi_multipliers(_noisy_operator([0.67, 8e-5, 1e-6]), 60, 6, floor=0.0)
    assert settled >= 8


@pytest.mark.parametrize(("size", "words"), [(3e-8, "integration noise"), (0.1, "too far")])
def test_a_line_search_that_cannot_descend_says_whether_it_met_the_noise(size, words):
    """Near a gait whose period map is noisy at 3e-8 (M0 = 0.3, N = 20, Sp = 1.27972), a
    failed line search is the integration's error, not a poor guess: the message says so."""
    from types import SimpleNamespace

    from magfil.orbit.newton import NewtonError, _line_search

    F = np.full(3, size)

    class Rising:  # P(u) - u twice as large wherever Newton steps: nothing reduces it
        options = SimpleNamespace(rtol=1e-11)

        def __call__(self, u):
            return u + 2 * F

    with pytest.raises(NewtonError, match=words):
        _line_search(Rising(), np.zeros(3), np.ones(3), F, tol=1e-9)


@pytest.mark.parametrize(
    ("rtol", "tol"),
    [("1e-10", "5e-10"), pytest.param("1e-11", "1e-7", marks=pytest.mark.slow)],  # 25 s
)
def test_cli_continue_reports_its_tightening_and_notes_points_at_the_noise(tmp_path, rtol, tol):
    """--tol at what --rtol resolves (first case: the noise is ~2e-9 at N = 6): the
    continuation tightens the integration, and the command says where; points still
    accepted above tol are noted, exactly when the branch file holds such points. Far from
    the noise (second case) neither happens."""
    import xarray as xr

    from magfil.commands.orbit import noise_note

    path = tmp_path / "branch.nc"
    args = ("continue", "--sp", "2:2.6", "--m0", "0.05", "--polarity", "opposite", "--links", "6")
    out = cli(*args, "--no-progress", "--max-points", "15", "--out", str(path), "--rtol", rtol, "--tol", tol)
    assert out.returncode == 0, out.stderr
    with xr.open_dataset(path, engine="h5netcdf") as ds:
        above = int(np.sum(ds["residual"].values > float(tol)))
        rtols = ds["rtol"].values.copy()
    assert ("note:" in out.stdout) == (above > 0)
    tightened = "integration tightened to rtol = atol = 1e-12 at sperm_number" in out.stdout
    assert tightened == (float(tol) < 1e-9)
    # each point records the integration it was corrected at: the given one, then the tighter
    assert rtols[0] == float(rtol) and np.all(np.diff(rtols) <= 0)
    if tightened:  # 100x at a time, perhaps twice at one point, down to 1e-13
        assert (
            float(rtol) in set(rtols)
            and set(rtols) - {float(rtol)}
            and set(rtols) <= {float(rtol), 1e-12, 1e-13}
        )
    else:
        assert set(rtols) == {float(rtol)}
    if float(tol) >= 1e-7:
        assert above == 0
    else:  # resumed, it goes on at the tighter integration, not from --rtol again
        again = cli(
            *args, "--no-progress", "--max-points", "18", "--out", str(path), "--rtol", rtol, "--tol", tol
        )
        assert again.returncode == 0 and "(15 resumed)" in again.stdout
        assert "tightened to rtol = atol = 1e-12" not in again.stdout
        with xr.open_dataset(path, engine="h5netcdf") as ds:
            assert np.all(ds["rtol"].values[15:] <= 1e-12)
    Point = type("Point", (), {})
    points = [Point() for _ in range(3)]
    for p, r in zip(points, (1e-9, 3e-8, 2e-8), strict=True):
        p.residual = r
    assert noise_note(points[:1], 1e-8, 1e-11) is None
    note = noise_note(points, 1e-8, 1e-11)
    assert note.startswith("note: 2 points were") and "3.0e-08" in note and "--rtol (now 1e-11)" in note
    assert noise_note(points[:2], 1e-8, 1e-11).startswith("note: 1 point was accepted")


def test_find_orbit_tightens_the_integration_where_newton_stalls_at_its_noise():
    """rtol = 1e-8 leaves the period map's noise (~1e-7 at N = 6) above tol = 1e-9: Newton
    on plain periods stalls there, and find_orbit goes on from where it stopped at a 100x
    tighter integration, which it reports in the result's options; the orbit is the tight
    one's. (Dense Newton works on the variational integration's own map, which it solves
    to 5e-12 at rtol = 1e-8: nothing to tighten.)"""
    params = small(n_links=6, sperm_number=2.5, m0_fraction=0.05, polarity="opposite")
    loose = find_orbit(params, options=SolverOptions(rtol=1e-8, atol=1e-8), tol=1e-9, method="krylov")
    assert loose.options.rtol == pytest.approx(1e-10) and loose.residual <= 1e-9
    tight = find_orbit(params, method="krylov")
    assert abs(loose.drift - tight.drift) <= 1e-8
    assert np.max(np.abs(loose.theta - tight.theta)) <= 1e-7
