"""The extreme but valid corners of issue #4: Sp = 0.3 or 12, N = 2 or 1000, M0 = 0 or 1,
Mn = 0.01 or 100, both polarities - each extreme against the defaults plus the pairs most
likely to be hard - finish with a finite, sane D within a wall-time budget and a bounded
number of right-hand-side evaluations. A few extremes are also checked against what the
physics says they must do. ``docs/supported.md`` tabulates the same cases at 25 periods.
"""

from __future__ import annotations

import numpy as np
import pytest

from magfil import FilamentParams
from magfil.errors import SolverError
from magfil.params import SolverOptions
from magfil.simulation import simulate

BASE = {"sperm_number": 2.5}  # everything else at its default: N = 100, Mn = 1, M0 = 0
# A generous budget: it exists so that a regression hangs no test run; no case comes near.
BUDGET = SolverOptions(max_wall_seconds=120.0)
NFEV_PER_PERIOD = 4000  # the hardest case below needs ~1000 right-hand sides per period

CASES = {
    "Sp=0.3": {"sperm_number": 0.3},
    "Sp=12": {"sperm_number": 12.0},
    "N=2": {"n_links": 2},
    "M0=1 same": {"m0_fraction": 1.0},
    "M0=1 opposite": {"m0_fraction": 1.0, "polarity": "opposite"},
    "M0=0 opposite": {"m0_fraction": 0.0, "polarity": "opposite"},
    "Mn=0.01": {"mason_number": 0.01},
    "Mn=100": {"mason_number": 100.0},
    # pairs
    "Sp=0.3 Mn=100": {"sperm_number": 0.3, "mason_number": 100.0},
    "Sp=12 Mn=100": {"sperm_number": 12.0, "mason_number": 100.0},
    "Sp=12 Mn=0.01": {"sperm_number": 12.0, "mason_number": 0.01},
    "Sp=0.3 N=2": {"sperm_number": 0.3, "n_links": 2},
    "Sp=12 N=2": {"sperm_number": 12.0, "n_links": 2},
    "N=2 Mn=100": {"n_links": 2, "mason_number": 100.0},
    "Sp=12 M0=1 opposite": {"sperm_number": 12.0, "m0_fraction": 1.0, "polarity": "opposite"},
    "Sp=0.3 M0=1 same": {"sperm_number": 0.3, "m0_fraction": 1.0},
    "M0=1 opposite Mn=100": {"m0_fraction": 1.0, "polarity": "opposite", "mason_number": 100.0},
    "M0=0.5 opposite Mn=100": {"m0_fraction": 0.5, "polarity": "opposite", "mason_number": 100.0},
}
SLOW_CASES = {
    "N=1000": {"n_links": 1000},
    "N=1000 Sp=12 Mn=100": {"n_links": 1000, "sperm_number": 12.0, "mason_number": 100.0},
}


def params_of(case: dict) -> FilamentParams:
    return FilamentParams(**{**BASE, **case})


def check_extreme(case: dict, periods: int):
    """Run one corner: a finite, sane D, or a SolverError that says what happened."""
    params = params_of(case)
    try:
        r = simulate(params, periods=periods, samples_per_period=8, options=BUDGET)
    except SolverError as exc:  # allowed by the issue, but no case here is known to fail
        message = str(exc)
        assert "at t = " in message and "parameters" in message and "\n" not in message
        pytest.fail(f"{case} now fails: {message}")
    D = r.displacement_per_cycle()
    assert np.isfinite(D) and abs(D) < 1.0, D
    assert np.isfinite(r.midpoint).all() and np.isfinite(r.states).all()
    assert r.nfev < NFEV_PER_PERIOD * periods, r.nfev
    return r


@pytest.mark.parametrize("case", list(CASES.values()), ids=list(CASES))
def test_each_extreme_finishes_with_a_sane_D(case):
    check_extreme(case, periods=4)


@pytest.mark.slow
@pytest.mark.parametrize("case", list(CASES.values()), ids=list(CASES))
def test_each_extreme_finishes_over_the_seed_protocol(case):
    check_extreme(case, periods=25)


@pytest.mark.slow
@pytest.mark.parametrize("case", list(SLOW_CASES.values()), ids=list(SLOW_CASES))
def test_a_thousand_links_finish(case):
    check_extreme(case, periods=3)


def test_a_thousand_links_take_the_same_steps_as_a_hundred():
    """N = 1000 for the first 0.3 time units: about the work of N = 100 (the step size is set
    by the field and the elastic relaxation, not by the discretisation), so it cannot hang."""
    t_eval = np.linspace(0.0, 0.3, 3)
    from magfil.integrate import integrate
    from magfil.model import FilamentModel, geometry

    counts = {}
    for n in (100, 1000):
        model = FilamentModel.from_params(params_of({"n_links": n}))
        out = integrate(model.rhs, geometry.straight(n), t_eval, BUDGET, jac=model.jacobian)
        assert np.isfinite(out.y).all()
        counts[n] = out.nfev
    assert counts[1000] < 2 * counts[100], counts


# ------------------------------------------------------------------ physics of the corners
def test_the_left_magnet_is_the_mirror_of_the_right_one():
    """M0 = 1 with the moment along t_1 is M0 = 0 read from the other end (s -> 1 - s flips
    the tangent, so m -> -m, and a rotation by pi undoes B -> -B): D(1) = -D(0)."""
    D = {}
    for m0 in (0.0, 1.0):
        p = FilamentParams(sperm_number=2.5, m0_fraction=m0, n_links=20)
        D[m0] = simulate(p, periods=6, options=BUDGET).displacement_per_cycle()
    assert abs(D[0.0]) > 1e-2
    np.testing.assert_allclose(D[1.0], -D[0.0], rtol=1e-4)


def test_a_weak_field_barely_moves_the_filament():
    """Mn = 0.01: a tenth of the bending of Mn = 1 or less, and D - second order in the
    deflection - well under a tenth; halving Mn cuts D by more than 3 (-> 4 as Mn -> 0)."""
    D, bend = {}, {}
    for mn in (0.005, 0.01, 1.0):
        p = FilamentParams(sperm_number=2.5, mason_number=mn, n_links=20)
        r = simulate(p, periods=6, samples_per_period=8, options=BUDGET)
        D[mn] = r.displacement_per_cycle()
        bend[mn] = np.abs(r.angles[:, -1] - r.angles[:, 0]).max()
    assert abs(D[0.01]) < 0.1 * abs(D[1.0])
    assert bend[0.01] < 0.25 * bend[1.0]
    assert 3.0 < D[0.01] / D[0.005] < 4.2


def test_isotropic_drag_cannot_swim():
    """gamma = 1: the force density is -xi u everywhere and the magnets exert no net force, so
    int u ds = 0 and the centroid cannot move, however much the filament bends."""
    p = FilamentParams(sperm_number=2.5, n_links=20, drag_ratio=1.0)
    r = simulate(p, periods=6, samples_per_period=8, options=BUDGET)
    nodes = r.nodes
    centroid = 0.5 * (nodes[:, 1:] + nodes[:, :-1]).mean(axis=1)  # (T, 2), links of equal length
    per_cycle = np.diff(centroid[:: r.samples_per_period], axis=0)
    assert np.abs(per_cycle).max() < 1e-4  # tolerance level; D = 0.1 at gamma = 2
    assert np.abs(r.angles[:, -1] - r.angles[:, 0]).max() > 0.1


def test_two_links_work_and_swim():
    r = check_extreme({"n_links": 2}, periods=6)
    assert r.states.shape[1] == 4
    assert r.displacement_per_cycle() != 0.0


# ------------------------------------------------------------------ the wall-time budget
def test_the_wall_time_budget_stops_cvode_and_scipy_with_a_clear_message():
    p = FilamentParams(sperm_number=2.5, n_links=20)
    for method in ("cvode", "BDF"):
        opts = SolverOptions(method=method, max_wall_seconds=1e-3)
        with pytest.raises(
            SolverError, match=r"exceeded the wall-time budget of 0\.001 s at t = \S+ of 157\.08"
        ):
            simulate(p, periods=25, options=opts)


def test_a_non_finite_derivative_stops_the_integrator_at_once():
    from magfil.integrate import integrate

    calls = []

    def rhs(t, y):
        calls.append(t)
        return -y if t < 1.0 else np.full_like(y, np.nan)

    for method in ("cvode", "Radau"):
        calls.clear()
        with pytest.raises(SolverError, match="right-hand side is not finite"):
            integrate(rhs, np.ones(3), np.linspace(0.0, 2.0, 5), SolverOptions(method=method))
        assert len(calls) < 500  # not max_steps of step-size cuts
