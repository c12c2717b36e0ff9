"""Folds of periodic orbits and their two-parameter curves (magfil.orbit.fold).

Truth: the normal form of the degenerate pitchfork, ``x' = mu x + lambda x^3 - x^5``, whose
asymmetric equilibria fold at ``x^2 = lambda / 2``, ``mu = -lambda^2 / 4`` (closed form:
``mu + lambda x^2 - x^4 = 0`` and its ``x``-derivative vanish together), a fold curve that
ends tangentially on the pitchfork line ``mu = 0`` at ``lambda = 0``. It is driven as a
``2 pi``-periodic system with a forced slaved mode and a neutral drift, so the fixed points
of the period map are periodic orbits and the shooting sees a translation, as the filament's does.
"""

from __future__ import annotations

import numpy as np
import pytest

from magfil import SolverOptions
from magfil.errors import ComputationError
from magfil.orbit import PeriodicSystem
from magfil.orbit.continuation import Continuation, Family
from magfil.orbit.fold import degenerate_end, locate_fold, slope_in_q, trace_fold

TIGHT = SolverOptions(rtol=1e-11, atol=1e-11)


def normal_form(lam: float):
    """``(z, x, y)``: ``z`` neutral, ``x`` the degenerate pitchfork, ``y`` a forced slaved mode."""

    def system(mu: float) -> PeriodicSystem:
        def rhs(t, s):
            _, x, y = s
            return np.array([x + y, mu * x + lam * x**3 - x**5, -y + x**2 + 0.5 * np.cos(t)])

        def jac(t, s):
            _, x, _ = s
            return np.array([[0.0, 1.0, 1.0], [0.0, mu + 3 * lam * x**2 - 5 * x**4, 0.0], [0.0, 2 * x, -1.0]])

        return PeriodicSystem(rhs, jac, 3, n_neutral=1)

    return Continuation(Family(system, "mu"), options=TIGHT, tol=1e-10, method="dense")


def exact_fold(lam: float) -> tuple[float, float]:
    """``(x*, mu*)`` of the fold at ``lam > 0``."""
    return np.sqrt(lam / 2), -(lam**2) / 4


def orbit_y(x: float) -> float:
    """``y(0)`` on the periodic orbit at constant ``x``: ``y' = -y + x^2 + cos(t) / 2``."""
    return x**2 + 0.25  # the forced response 0.5 Re(e^{it} / (1 + i)) at t = 0


def test_locate_fold_finds_the_closed_form_fold_from_a_poor_guess():
    lam = 0.4
    x_star, mu_star = exact_fold(lam)
    # guess 6% off in x, 10% in mu, hyperplane normal 30 degrees off the true tangent
    u0 = np.array([0.94 * x_star, orbit_y(x_star)])
    # samples 0.05 apart: a parabola through them alone misplaces p* by 1.4e-7 (the cubic term)
    fold = locate_fold(normal_form(lam), u0, 0.9 * mu_star, np.array([1.0, 0.6]), spacing=0.05)
    assert abs(fold.parameter - mu_star) <= 1e-8
    # the reported orbit is the fold's along the branch too, not only in p (measured 3e-6)
    assert abs(fold.u[0] - x_star) <= 2e-5
    assert fold.error <= 1e-7
    assert fold.curvature > 0  # the branch lies at mu > mu* (mu'' = 4 lambda along x)
    # the tangent at the fold is the null vector of M - I: along x, with y slaved (dy = 2 x dx
    # at equilibrium in the mean; the forced part does not move with x)
    assert abs(fold.tangent[1] / fold.tangent[0] - 2 * x_star) <= 1e-2
    assert fold.samples <= 10


@pytest.mark.parametrize(("offset", "spacing"), [(2.5e-3, 1.5e-4), (3e-3, 2e-4)])
def test_locate_fold_walks_to_a_fold_whose_p_is_within_tol_far_from_it(offset, spacing):
    """A fold flat on the samples' scale: from a start ``offset`` before the fold along the
    branch, with samples ``spacing`` apart, every step the parabolas allow (two spacings)
    changes p by less than tol, so p looks converged long before the samples reach the
    fold. The walk goes on to the fold and doubles its reach while the parabolas keep
    pointing beyond it. (Bounding |p - p*| by the step instead of the vertex's distance
    once reported the start's own sample: mu 5e-6 off with a bound of 2.5e-9, x 2.4e-3.)"""
    lam = 0.4
    x_star, mu_star = exact_fold(lam)
    x0 = x_star - offset
    u0 = np.array([x0, orbit_y(x0)])
    fold = locate_fold(
        normal_form(lam), u0, -lam * x0**2 + x0**4, np.array([1.0, 2 * x_star]), spacing=spacing
    )
    assert abs(fold.parameter - mu_star) <= 1e-9 and fold.error <= 1e-7
    assert abs(fold.u[0] - x_star) <= 1e-5 and fold.offset <= 1e-5
    assert fold.samples <= 14


def test_the_first_prediction_in_q_is_the_branch_moving_at_fixed_a():
    """slope_in_q at the lambda = 0.4 fold: along the hyperplane a = w . u the shape stays
    put (x is fixed to first order, y is slaved to x alone) and mu = -lambda x^2 + x^4
    moves by -x*^2 = -lambda / 2 per unit lambda (closed form)."""
    lam = 0.4
    x_star, mu_star = exact_fold(lam)
    fold = locate_fold(normal_form(lam), np.array([x_star, orbit_y(x_star)]), mu_star, np.array([1.0, 0.9]))
    slope = slope_in_q(normal_form, lam, fold, towards=0.3)
    assert abs(slope[-1] + lam / 2) <= 1e-4  # measured 2.9e-6
    assert np.max(np.abs(slope[:-1])) <= 1e-4  # measured 9e-7


def test_trace_fold_follows_the_closed_form_curve_to_the_degenerate_pitchfork():
    lams = [0.4, 0.3, 0.2, 0.1, 0.05]
    x_star, mu_star = exact_fold(lams[0])
    start = locate_fold(
        normal_form(lams[0]), np.array([x_star, orbit_y(x_star)]), mu_star, np.array([1.0, 0.9])
    )
    curve = trace_fold(normal_form, lams, start)
    assert curve.q == lams, curve.stop_reason
    for lam, fold in zip(curve.q, curve.folds, strict=True):
        x, mu = exact_fold(lam)
        assert abs(fold.parameter - mu) <= 1e-8
        assert abs(fold.u[0] - x) <= 2e-5  # measured 3e-6 at most
    # where the fold curve meets the pitchfork line mu = 0: lambda* = 0 from x*^2 ~ lambda
    amplitude = [abs(f.u[0]) for f in curve.folds]
    q_star, spread = degenerate_end(curve.q, amplitude)
    assert abs(q_star) <= 5e-3 and spread <= 1e-2
    # ... and it meets it tangentially: mu* = -lambda^2 / 4 -> 0 quadratically
    ratio = np.array(curve.p) / np.array(curve.q) ** 2
    np.testing.assert_allclose(ratio, -0.25, atol=1e-5)


def test_a_refused_fold_is_retried_closer_and_the_refusals_end_the_trace():
    """``accept`` refusing a fold: the step is halved as for a failure, and the trace goes
    on from the fold found closer (here a refusal at 0.2, once); refused ``max_halvings + 1``
    times in a row, the trace stops with the refusal as its reason."""
    lams = [0.4, 0.3, 0.2, 0.1]
    x_star, mu_star = exact_fold(lams[0])
    start = locate_fold(
        normal_form(lams[0]), np.array([x_star, orbit_y(x_star)]), mu_star, np.array([1.0, 0.9])
    )
    seen = []

    def once(q, fold):
        seen.append(q)
        return not (q == 0.2 and seen.count(0.2) == 1)

    curve = trace_fold(normal_form, lams, start, accept=once)
    assert curve.q == [0.4, 0.3, 0.25, 0.2, 0.1], curve.stop_reason
    assert abs(curve.folds[2].parameter - exact_fold(0.25)[1]) <= 1e-8
    stopped = trace_fold(normal_form, lams, start, max_halvings=2, accept=lambda q, f: q >= 0.3)
    assert stopped.q == [0.4, 0.3] and "was refused" in stopped.stop_reason
    assert stopped.stop_reason.startswith("at q = 0.275")  # 0.2, then 0.25 and 0.275


def test_locate_fold_on_a_branch_without_a_fold_is_a_computation_error():
    # lambda < 0: supercritical, x^2 = ... has no fold; p(a) = -lam x^2 + x^4 is monotone for x > 0
    cont = normal_form(-0.2)
    x = 0.5
    mu = 0.2 * x**2 + x**4
    with pytest.raises(ComputationError):
        locate_fold(cont, np.array([x, orbit_y(x)]), mu, np.array([1.0, 1.0]), spacing=0.02, maxiter=8)


@pytest.mark.slow
def test_filament_fold_is_where_the_continuation_turns_and_a_multiplier_is_one():
    """N = 10, opposite polarity, M0 = 0.05: the asymmetric gait's fold by two routes.

    Route 1: pseudo-arclength continuation off the pitchfork, the fold located by Illinois
    on the tangent's Sp component (Continuation.locate). Route 2: locate_fold, the extremum
    of Sp along a hyperplane coordinate. They share the corrector only. At the fold the
    period map has a multiplier +1 (to 2e-3 by Arnoldi on forward difference products, to
    how well the fold is placed from the dense monodromy of the variational equation), and
    the continuation reports it from exact products.
    """
    from magfil import FilamentParams
    from magfil.orbit.fold import slope_in_q
    from magfil.orbit.gait import ORBIT_OPTIONS, filament_system, gait_family
    from magfil.orbit.modemap import (
        asymmetric_start,
        mirror_twin,
        sp_continuation,
        steadier_twin,
        symmetric_test,
        trace_zero,
    )
    from magfil.orbit.shooting import PeriodMap, arnoldi_multipliers

    params = FilamentParams(sperm_number=2.4, m0_fraction=0.05, polarity="opposite", n_links=10)
    pitch = trace_zero(symmetric_test("pitchfork", params), [0.05], (2.38, 2.44), scan_step=0.02)
    sp_star, gait = pitch.p[0], pitch.states[0]
    other, first = asymmetric_start(params.replace(sperm_number=sp_star), gait, 0.05)
    found, tangents = [], []

    def stop(point, bifs):
        tangents.append(point.tangent[:-1])  # the branch's direction: the hyperplane normal
        found.extend(b for b in bifs if b.kind == "fold")
        if found:
            raise StopIteration

    with pytest.raises(StopIteration):
        other.run(first, (sp_star - 0.2, sp_star + 0.05), max_points=40, on_point=stop)
    by_continuation = found[0]
    fold = locate_fold(other, by_continuation.u, by_continuation.parameter, tangents[-1])
    assert fold.parameter < sp_star  # subcritical: the fold lies below the pitchfork
    assert abs(fold.parameter - by_continuation.parameter) <= 2e-5  # Illinois stops at 1e-5
    pmap = PeriodMap(filament_system(params.replace(sperm_number=fold.parameter)), ORBIT_OPTIONS)
    Pu = pmap(fold.u)
    mu, _ = arnoldi_multipliers(lambda v: pmap.jvp_fd(fold.u, v, Pu), fold.u.size, 3)
    assert np.min(np.abs(mu - 1.0)) <= 2e-3
    # The extremum of Sp along the branch is where M - I is singular: to how well the fold
    # is placed along the branch, where the multiplier moves linearly (dmu/da ~ 3). That is
    # fixed by the orbits' residual (1e-8), which leaves Sp(a) noisy at ~1e-9 and so the
    # vertex uncertain by ~sqrt(2e-9 / Sp'') ~ 4e-5 in a: measured 1.1e-6 and 9.9e-5 in two
    # runs whose continuation paths differed.
    _, M = pmap.monodromy(fold.u)
    assert np.min(np.abs(np.linalg.eigvals(M) - 1.0)) <= 5e-4
    # the continuation reports the critical multiplier at its fold from exact products: the
    # dense monodromy's there to Arnoldi's own convergence (it stops once the leading Ritz
    # values move by < 1e-5 between dimensions): measured 1.4e-10 and 9.3e-8 in two runs,
    # against 2.2e-6 from centred difference products
    at_fold = PeriodMap(
        filament_system(params.replace(sperm_number=by_continuation.parameter)), ORBIT_OPTIONS
    )
    exact = np.linalg.eigvals(at_fold.monodromy(by_continuation.u)[1])
    assert abs(by_continuation.multiplier - exact[np.argmin(np.abs(exact - 1.0))]) <= 1e-6
    # the mirror twin (the same orbit half a period on, mirrored) folds at the same Sp with
    # the same D (measured 6e-11 and 2.4e-5: D is linear along the branch, Sp quadratic)
    twin = mirror_twin(other, fold)
    family = gait_family(params)
    assert abs(twin.parameter - fold.parameter) <= 1e-9
    assert np.max(np.abs(twin.u - fold.u)) > 0.1  # another state at t = 0
    D, D_twin = (family.observable(f.parameter, f.u, 1) for f in (fold, twin))
    assert abs(D_twin - D) <= 1e-4 and abs(D) > 0.05
    # one fold curve: both twins give the same dSp*/dM0 (at fixed a, which at a fold is
    # the fold's own move; to the forward difference's ~1e-2), and the trace starts on the
    # twin whose state moves the less
    at = lambda q: sp_continuation(params.replace(m0_fraction=q))  # noqa: E731
    slopes = [slope_in_q(at, 0.05, f, 0.055) for f in (fold, twin)]
    assert slopes[0][-1] < 0 and abs(slopes[1][-1] / slopes[0][-1] - 1.0) <= 0.05
    chosen, twin_again, *speeds = steadier_twin(at, 0.05, fold, 0.055)
    # (its twin located again, through another continuation object: 5e-5 apart in one run)
    assert speeds == pytest.approx([np.linalg.norm(s[:-1]) for s in slopes], rel=1e-3)
    assert chosen is (twin_again if speeds[1] < speeds[0] else fold)


def test_a_step_through_the_symmetric_branch_onto_the_mirror_twin_is_the_pitchfork():
    """An asymmetric branch that passes its pitchfork within one step and, in the same step,
    the twin's own fold shows no fold at all (the parameter's tangent has the same sign at
    both ends), only a multiplier back inside the unit circle. Three points of the N = 8,
    M0 = 0.05 branch (tests/data/twin_step.json, from a run on another CPU that had gone on
    as its twin back to Sp = 2.425) where that happened: the step 32 -> 33 is found to pass
    through the symmetric branch (twin(u) - u turns round) and the pitchfork is located on
    it at Sp = 2.420854, D = -0.1646 (found from the symmetric side: 2.42085); the step
    31 -> 32, on one side, is not."""
    import json
    from pathlib import Path

    from magfil import FilamentParams
    from magfil.orbit.continuation import BranchPoint
    from magfil.orbit.gait import gait_family

    data = json.loads((Path(__file__).parent / "data" / "twin_step.json").read_text())
    p31, p32, p33 = (
        BranchPoint(
            d["parameter"],
            np.array(d["u"]),
            np.array(d["tangent"]),
            np.array(d["multipliers_real"]) + 1j * np.array(d["multipliers_imag"]),
            d["observable"],
            d["iterations"],
            d["step"],
            residual=d["residual"],
            rtol=d["rtol"],
        )
        for d in data["points"]
    )
    options = SolverOptions(rtol=1e-13, atol=1e-13)
    base = FilamentParams(sperm_number=2.425, m0_fraction=0.05, polarity="opposite", n_links=8)
    cont = Continuation(gait_family(base, "sperm_number", options), options=options, method="dense")
    assert cont.detect(p32, p33) == ["branch_point"]  # no fold: the tangent's p keeps its sign
    met = cont._through_its_twin(p32, p33, 33)
    assert met is not None and met.kind == "branch_point" and met.meets == "mirror-symmetric"
    assert met.parameter == pytest.approx(2.420854, abs=2e-6) and met.observable == pytest.approx(
        -0.1646, abs=2e-4
    )
    assert abs(met.multiplier - 1) < 1e-3
    assert cont._through_its_twin(p31, p32, 32) is None
