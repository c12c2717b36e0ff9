"""Periodic gaits in fields other than the seed's (magfil.orbit.gait, docs/bifurcations.md).

What shooting needs of a field: it is uniform, repeats after the shot's period, and only
a field that is its own mirror image half a period on has mirror-symmetric gaits (the
half-period map G). A rotating field's gait turns once a period: a fixed point of the
period map modulo whole turns. Each check compares with time-stepping, an independent run.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from magfil import FilamentParams, SolverOptions, simulate
from magfil.errors import ComputationError, InputError
from magfil.model import geometry
from magfil.orbit import find_orbit
from magfil.orbit.continuation import Continuation
from magfil.orbit.gait import gait_family, mirror_symmetric_field, require_orbit_field
from magfil.orbit.modemap import symmetric_gait

TIGHT = SolverOptions(rtol=1e-11, atol=1e-11)


def params(field, **kw) -> FilamentParams:
    base = dict(sperm_number=3.0, m0_fraction=0.3, polarity="opposite", n_links=10, field=field)
    return FilamentParams(**(base | kw))


def one_period(p: FilamentParams, theta) -> np.ndarray:
    """Link angles one period of simulate after ``theta``: an independent period map."""
    run = simulate(
        p, periods=2, samples_per_period=4, options=TIGHT, initial_state=geometry.pack((0.0, 0.0), theta)
    )
    return geometry.unpack(run.states[4])[1]


@pytest.mark.parametrize("field", [{"kind": "rotating"}, {"kind": "elliptical", "by": 0.5}])
def test_a_rotating_field_gait_turns_once_a_period_and_is_found_modulo_the_turn(field):
    p = params(field)
    orbit = find_orbit(p)
    assert orbit.residual <= 1e-8 and orbit.stable
    turned = one_period(p, orbit.theta)
    # every link turns by exactly 2 pi with the field: the same filament, not the same numbers
    assert np.max(np.abs(turned - orbit.theta - 2 * np.pi)) <= 1e-7
    run = simulate(p, periods=30, options=TIGHT)
    assert abs(orbit.drift - run.displacement_per_cycle()) <= 1e-7
    assert not orbit.mirror_symmetric  # a rotating field is no mirror image of itself


def test_a_field_of_half_the_frequency_is_shot_over_its_own_period():
    p = params({"kind": "oscillating", "frequency": 0.5})
    with pytest.raises(InputError, match=r"repeats only after 2 x 2 pi, not after period_multiple = 1"):
        find_orbit(p)
    orbit = find_orbit(p, period_multiple=2)
    assert orbit.residual <= 1e-8 and orbit.least_period_multiple == 2
    run = simulate(p, periods=30, options=TIGHT)
    # D per 2 pi alternates over the field's 4 pi; the orbit's is their mean
    cycles = run.cycle_displacements()[-2:]
    assert abs(cycles[0] - cycles[1]) > 1e-3
    assert abs(orbit.drift - cycles.mean()) <= 1e-7


def test_a_position_dependent_field_has_no_gait_to_shoot_for():
    p = params({"kind": "dipole"})
    with pytest.raises(InputError, match="periodic gaits need a uniform field: the 'dipole' field"):
        find_orbit(p)
    with pytest.raises(InputError, match="uniform field"):
        gait_family(p)


@pytest.mark.parametrize(
    "field, mirror",
    [
        (None, True),
        ({"kind": "square"}, True),
        ({"kind": "fourier", "mean": [1, 0], "sin_y": [1, 0, 0.3]}, True),  # odd harmonics of B_y
        ({"kind": "fourier", "mean": [1, 0], "sin_y": [1, 0.1]}, False),  # an even one
        ({"kind": "oscillating", "frequency": 2.0}, False),
        ({"kind": "rotating"}, False),
    ],
)
def test_which_fields_are_their_own_mirror_image_half_a_period_on(field, mirror):
    assert mirror_symmetric_field(params(field)) is mirror
    require_orbit_field(params(field))  # all of them shoot over one period


def test_a_field_that_is_not_its_own_mirror_image_is_never_shot_on_the_half_period_map():
    # B_y = sin t + 0.1 sin 2t: the straight start's transient is nearly mirror-symmetric,
    # but G o G is not P; the orbit must be a fixed point of the true period map
    p = params({"kind": "fourier", "mean": [1, 0], "sin_y": [1, 0.1]}, m0_fraction=0.0, polarity="same")
    orbit = find_orbit(p, method="krylov")
    assert orbit.method == "krylov" and not orbit.mirror_symmetric
    assert np.max(np.abs(one_period(p, orbit.theta) - orbit.theta)) <= 1e-7
    run = simulate(p, periods=30, options=TIGHT)
    assert abs(orbit.drift - run.displacement_per_cycle()) <= 1e-7
    with pytest.raises(InputError, match="its own mirror image half a period on"):
        symmetric_gait(p, guess=orbit.theta)
    with pytest.raises(ValueError, match="half_period needs Family.mirror_observe"):
        Continuation(gait_family(p), half_period=True)


def test_cli_orbit_takes_the_field_and_heads_of_magfil_run(tmp_path):
    base = [sys.executable, "-m", "magfil.cli", "orbit", "--sp", "3", "--links", "10"]
    out = subprocess.run(
        [*base, "--field", "rotating", "--json"], capture_output=True, text=True, timeout=300
    )
    assert out.returncode == 0, out.stderr
    assert '"field": {"kind": "rotating"' in out.stdout
    bad = subprocess.run([*base, "--field", "dipole"], capture_output=True, text=True, timeout=300)
    assert bad.returncode == 2 and "uniform field" in bad.stderr and "Traceback" not in bad.stderr
    head = subprocess.run([*base, "--head", "0.1"], capture_output=True, text=True, timeout=300)
    assert head.returncode == 0, head.stderr
    again = subprocess.run(
        [*base, "--field", "oscillating", "--field-param", "frequency=0.5"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert again.returncode == 2 and "--period-multiple" in again.stderr


@pytest.mark.slow  # 40-50 s; the SBT model's own tests (tests/test_sbt.py) stay in the default run
def test_a_slender_body_gait_is_shot_matrix_free_and_moves_as_time_stepping_does():
    """Slender-body hydrodynamics: "auto" takes Krylov at every N (its exact Jacobian is a
    difference of N + 2 mobility solves, which a dense monodromy needs at every right-hand
    side: 14.5 s against 2.0 s here, 72 s against 3.0 s at N = 20)."""
    p = FilamentParams(sperm_number=3.0, n_links=10, hydrodynamics="sbt")
    orbit = find_orbit(p)
    assert orbit.method.startswith("krylov") and orbit.work.variational_periods == 0
    assert orbit.residual <= 1e-8 and orbit.stable and orbit.mirror_symmetric
    assert np.max(np.abs(one_period(p, orbit.theta) - orbit.theta)) <= 1e-8
    run = simulate(p, periods=25, options=TIGHT)
    assert abs(orbit.drift - run.displacement_per_cycle()) <= 1e-7


@pytest.mark.slow
def test_switching_at_a_square_wave_pitchfork_finds_the_crossing_branch_where_the_first_try_does_not():
    """At the square-wave field's pitchfork (N = 10, opposite polarity, M0 = 0.05, Sp =
    2.72152) the corrector does not converge at amplitude +1e-2 along the critical
    eigenvector, and at +3e-2 it lands on the horseshoe (D = +0.052, multipliers 7e-5). Both
    now end on the crossing branch: its first point has a multiplier near +1, the critical
    one continued, and D near the pitchfork's."""
    base = params({"kind": "square"}, sperm_number=2.70, m0_fraction=0.05)
    orbit = find_orbit(base)
    assert orbit.mirror_symmetric
    cont = Continuation(gait_family(base, "sperm_number"), tol=1e-8, half_period=True)
    branch = cont.run(cont.start(orbit.theta, 2.70, +1), (2.70, 2.75), max_points=60)
    (bif,) = [b for b in branch.bifurcations if b.kind == "branch_point"]
    assert abs(bif.parameter - 2.72152) <= 1e-5
    for amplitude in (1e-2, 3e-2):
        _, first = cont.switch_branch(bif, amplitude)
        assert np.min(np.abs(np.asarray(first.multipliers) - 1.0)) <= 0.5
        assert abs(first.observable - bif.observable) <= 5e-3 and abs(first.parameter - bif.parameter) <= 1e-3


def test_no_magnetic_torque_has_no_gait_and_a_range_of_mn_may_not_reach_zero():
    """At Mn = 0 (or in no field) every orientation of the straight filament is a fixed
    point: the rotation is a symmetry, its multiplier 1 is trivial, and `magfil continue
    --mn 1:0` had reported it as a branch point at Mn = 0."""
    for p in (params(None, mason_number=0.0), params({"kind": "none"})):
        with pytest.raises(InputError, match="periodic gaits need a magnetic torque"):
            find_orbit(p)
    base = [sys.executable, "-m", "magfil.cli", "continue", "--sp", "3", "--links", "10"]
    for mn in ("0:1", "1:0"):
        out = subprocess.run(
            [*base, "--mn", mn, "--no-progress"], capture_output=True, text=True, timeout=300
        )
        assert out.returncode == 2 and "at Mn = 0 the filament only relaxes" in out.stderr, out.stderr


# ------------------------------------------------- the rigid rod's step-out, as orbits
# A rigid rod in RFT turns about its centre against the drag torque Z theta' with Z = 1/12
# (L^3 xi_perp / 12), and its end moments add to the net moment m = Mn (same polarity) or
# |1 - 2 M0| Mn (opposite). In a rotating field of unit strength its lag phi behind the
# field obeys phi' = 1 - (m / Z) sin phi: synchronous (a fixed point of the period map,
# modulo the turn) while 12 m > 1, at the lag arcsin(1 / (12 m)) with the Floquet multiplier
# exp(-2 pi sqrt((12 m)^2 - 1)); the two fixed points (lag below and above 90 degrees) meet
# in a fold at 12 m = 1, the step-out. A filament of finite Sp is this rod as Sp -> 0.
STEP_OUT_CASES = [("opposite", 0.3, 0.4), ("same", 0.0, 1.0)]


def rotating(sp, net_mn, polarity, m0, net, n_links=4) -> FilamentParams:
    return FilamentParams(
        sperm_number=sp,
        mason_number=net_mn / net,
        m0_fraction=m0,
        polarity=polarity,
        n_links=n_links,
        field={"kind": "rotating"},
    )


# docs/bifurcations.md's table: (multiplier / rod's - 1, lag - rod's) at Sp = 0.5, 0.25, 0.125
PUBLISHED = {
    ("same", 0.12): ((8.7e-3, 1.2e-3), (5.4e-4, 7.5e-5), (3.4e-5, 4.7e-6)),
    ("same", 0.09): ((1.3e-3, None), (8.4e-5, None), (5.2e-6, None)),
    ("opposite", 0.12): ((4.3e-2, 6.3e-3), (2.7e-3, 4.0e-4), (1.7e-4, 2.4e-5)),
    ("opposite", 0.09): ((6.2e-3, None), (4.2e-4, None), (2.6e-5, None)),
}


@pytest.mark.parametrize(("polarity", "m0", "net"), STEP_OUT_CASES)
@pytest.mark.parametrize("net_mn", [0.12, 0.09])
def test_the_synchronous_gait_tends_to_the_rigid_rod_as_sp_to_the_fourth(polarity, m0, net, net_mn):
    """The synchronous gait's leading multiplier and lag against the rigid rod's closed form:
    off by O(Sp^4) (the filament's bending), so each halving of Sp divides the difference by
    16 (measured 15.8-16.0 from Sp = 0.25 to 0.125), and at Sp = 0.125 the multiplier is
    the rod's to 3e-4 relative (measured 5e-6 to 1.7e-4). The differences are those that
    docs/bifurcations.md publishes, to the digits it prints."""
    mu_rod = np.exp(-2 * np.pi * np.sqrt((12 * net_mn) ** 2 - 1))
    lag_rod = np.arcsin(1 / (12 * net_mn))
    errors = []
    for sp in (0.5, 0.25, 0.125):
        orbit = find_orbit(rotating(sp, net_mn, polarity, m0, net))
        assert orbit.stable and orbit.residual <= 1e-8
        # the field points along +x at t = 0 and the rod (or its reversed net moment) lags it
        lag = np.pi - np.mean(orbit.theta) % np.pi
        errors.append((np.max(np.abs(orbit.multipliers)) / mu_rod - 1, lag - lag_rod))
    (mu_coarse, lag_coarse), (mu_fine, lag_fine) = errors[1:]
    assert abs(mu_fine) <= 3e-4
    assert mu_coarse / mu_fine == pytest.approx(16, rel=0.05)
    assert lag_coarse / lag_fine == pytest.approx(16, rel=0.05)
    for (mu, lag), (mu_doc, lag_doc) in zip(errors, PUBLISHED[polarity, net_mn], strict=True):
        assert mu == pytest.approx(mu_doc, rel=0.05)
        if lag_doc is not None:
            assert lag == pytest.approx(lag_doc, rel=0.05)


def test_step_out_is_a_fold_of_the_synchronous_gait_at_the_rigid_rods_mason_number():
    """Continued down in Mn from 12 m = 1.08 (N = 4, Sp = 0.5, opposite polarity, M0 = 0.3:
    m = 0.4 Mn), the synchronous gait turns at a fold at 12 m = 1 (measured 1 - 2.07e-5: the
    bending's O(Sp^8) shift, next test) onto the gait lagging by more than 90 degrees, which
    is unstable. The multipliers on both are the rod's, exp(-+2 pi sqrt((12 m)^2 - 1)), to
    1 % (measured 0.03-0.6 %) where 12 m - 1 >= 5e-4 (closer, the fold's shift counts)."""
    polarity, m0, net = STEP_OUT_CASES[0]
    base = rotating(0.5, 0.09, polarity, m0, net)
    orbit = find_orbit(base)
    cont = Continuation(gait_family(base, "mason_number", TIGHT), options=TIGHT, step=0.05, max_step=0.2)
    branch = cont.run(
        cont.start(orbit.theta, base.mason_number, -1), (base.mason_number, 0.15), max_points=40
    )
    (fold,) = branch.bifurcations
    assert fold.kind == "fold" and 12 * net * fold.parameter - 1 == pytest.approx(-2.07e-5, rel=0.02)
    twelve_m = 12 * net * branch.parameter
    before = np.arange(len(twelve_m)) < fold.index
    assert branch.stable[before].all() and not branch.stable[~before].any()
    assert np.all(twelve_m >= 12 * net * fold.parameter - 1e-9)  # the branch turned back up in Mn
    assert twelve_m[-1] > 1.002  # and went on along the unstable gait
    rod = np.exp(np.where(before, -1, 1) * 2 * np.pi * np.sqrt(np.maximum(twelve_m**2 - 1, 0)))
    mu = np.array([np.max(np.abs(p.multipliers)) for p in branch.points])
    away = twelve_m - 1 >= 5e-4
    assert away[before].sum() >= 10 and away[~before].sum() >= 3
    assert np.allclose(mu[away], rod[away], rtol=0.01, atol=0)


@pytest.mark.slow
def test_the_step_out_fold_moves_as_sp_to_the_eighth():
    """The fold's shift from the rigid rod's 12 m = 1 is -c Sp^8 (bending, at second order in
    its O(Sp^4) deflection): at N = 4, same polarity, M0 = 0, 12 m - 1 = -8.71e-7 at
    Sp = 0.5 and -2.226e-4 at Sp = 1, a ratio of 255.5 against 2^8 = 256; at N = 10, Sp = 2,
    -5.221e-2."""
    polarity, m0, net = STEP_OUT_CASES[1]
    shifts = []
    for sp, n_links in ((0.5, 4), (1.0, 4), (2.0, 10)):
        base = rotating(sp, 0.09, polarity, m0, net, n_links)
        orbit = find_orbit(base)
        cont = Continuation(gait_family(base, "mason_number", TIGHT), options=TIGHT, step=0.05, max_step=0.2)
        branch = cont.run(cont.start(orbit.theta, 0.09, -1), (0.09, 0.06), max_points=30)
        (fold,) = (b for b in branch.bifurcations if b.kind == "fold")
        shifts.append(12 * net * fold.parameter - 1)
    assert shifts[0] == pytest.approx(-8.71e-7, rel=0.02) and shifts[1] == pytest.approx(-2.226e-4, rel=0.02)
    # the fold the slip branch's step-out is checked against (fast test below), to its digits
    assert (1 + shifts[1]) / 12 == pytest.approx(STEP_OUT_FOLD_SP1, abs=1e-10)
    assert shifts[1] / shifts[0] == pytest.approx(256, rel=0.02)
    # docs/bifurcations.md: at N = 10, Sp = 2, synchronous down to a Mason number 5 % lower
    assert shifts[2] == pytest.approx(-5.221e-2, rel=0.01)


# ------------------------------------------------- beyond step-out: the slip orbit
def test_beyond_step_out_the_slip_period_is_the_rigid_rods_adler_period():
    """Beyond step-out (12 m = 0.8) the lag grows by 2 pi in the slip period, which for the
    rod is 2 pi / sqrt(1 - (12 m)^2) = 10.472 (Adler), with the mean turning rate
    1 - sqrt(1 - (12 m)^2) = 0.4. The filament's slip period is off by O(Sp^8) (measured
    2.2509e-4 at Sp = 1 and 8.788e-7 at Sp = 0.5: a ratio of 256.1); the return map's trivial
    multiplier (the shift along the orbit) is 1, from the exact variational derivative."""
    from magfil.orbit.slip import find_slip_orbit

    rod_T, rod_rate = 2 * np.pi / np.sqrt(1 - 0.8**2), 1 - np.sqrt(1 - 0.8**2)
    off = []
    for sp in (1.0, 0.5):
        orbit = find_slip_orbit(rotating(sp, 0.8 / 12, "same", 0.0, 1.0))
        assert orbit.residual <= 1e-8 and orbit.stable
        assert np.min(np.abs(orbit.multipliers - 1)) <= 1e-7
        off.append(orbit.slip_period / rod_T - 1)
        assert orbit.rotation_rate == pytest.approx(rod_rate, abs=2 * off[-1])
    assert off[0] == pytest.approx(2.2509e-4, rel=1e-3) and off[1] == pytest.approx(8.788e-7, rel=1e-2)
    assert off[0] / off[1] == pytest.approx(256, rel=0.02)


def test_a_slip_orbit_slips_as_time_stepping_does():
    """N = 8, Sp = 1.5, opposite polarity, M0 = 0.3 beyond its step-out (12 m = 0.8): the
    orbit's slip period (12.2508) and turning rate against 40 periods of simulate, whose lag
    passes whole turns at interpolated instants, and whose angle gains the rate over them."""
    from magfil.orbit.slip import find_slip_orbit

    p = rotating(1.5, 0.8 / 12, "opposite", 0.3, 0.4, n_links=8)
    orbit = find_slip_orbit(p)
    run = simulate(p, periods=40, samples_per_period=200, options=SolverOptions(rtol=1e-10, atol=1e-10))
    t, angle = np.asarray(run.times), np.mean(np.asarray(run.angles), axis=1)
    lag = t - angle
    turns = np.floor(lag / (2 * np.pi))
    passes = np.flatnonzero(np.diff(turns) > 0)
    level = (turns[passes] + 1) * 2 * np.pi
    at = t[passes] + (level - lag[passes]) * (t[passes + 1] - t[passes]) / (lag[passes + 1] - lag[passes])
    assert np.allclose(np.diff(at)[-3:], orbit.slip_period, rtol=1e-6, atol=0)
    gained = np.interp(at[[-3, -1]], t, angle)
    assert (gained[1] - gained[0]) / (at[-1] - at[-3]) == pytest.approx(orbit.rotation_rate, rel=1e-6)


def test_a_slip_orbit_needs_a_circular_rotating_field_and_a_filament_that_slips():
    from magfil.errors import ComputationError
    from magfil.orbit.slip import find_slip_orbit

    with pytest.raises(InputError, match="need a circular rotating field"):
        find_slip_orbit(FilamentParams(sperm_number=1.0, n_links=4))
    with pytest.raises(InputError, match="need a circular rotating field"):
        find_slip_orbit(params({"kind": "rotating", "by": 0.5}))
    # below step-out (12 m = 1.2) it keeps up: synchronous, find_orbit's gait
    with pytest.raises(ComputationError, match="does not slip behind the field"):
        find_slip_orbit(rotating(0.5, 0.1, "same", 0.0, 1.0))
    # and so does a flexible one where the rod would slip (docs/bifurcations.md: Sp = 3, 12 m = 0.8)
    with pytest.raises(ComputationError, match="does not slip behind the field"):
        find_slip_orbit(rotating(3.0, 0.8 / 12, "same", 0.0, 1.0))
    assert find_orbit(rotating(3.0, 0.8 / 12, "same", 0.0, 1.0)).stable


def test_cli_orbit_slip_prints_the_slip_period_and_refuses_what_does_not_apply():
    import json

    base = [sys.executable, "-m", "magfil.cli", "orbit", "--slip", "--sp", "0.5", "--links", "4"]
    out = subprocess.run(
        [*base, "--mn", str(0.8 / 12), "--field", "rotating", "--json"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    assert data["slip_period"] == pytest.approx(2 * np.pi / 0.6 * (1 + 8.788e-7), rel=1e-8) and data["stable"]
    for extra, words in (
        ([], "need a circular rotating field"),
        (["--field", "rotating", "--save", "x.json"], "does not combine with --slip"),
    ):
        bad = subprocess.run([*base, *extra], capture_output=True, text=True, timeout=300)
        assert bad.returncode == 2 and words in bad.stderr and bad.stderr.count("\n") == 1, bad.stderr


# The step-out fold of the synchronous gait at N = 4, Sp = 1, same polarity, M0 = 0, in Mn,
# as the continuation locates it (test_the_step_out_fold_moves_as_sp_to_the_eighth pins it)
STEP_OUT_FOLD_SP1 = 0.08331478810


def test_step_out_is_where_the_slip_period_diverges_as_the_inverse_square_root():
    """Step-out seen from beyond it (docs/bifurcations.md). The slipping gait of N = 4,
    Sp = 1 followed at slip frequencies Omega = 2 pi / T from 0.6 down to 0.06 (Mn solved
    for) reaches, extrapolated to Omega = 0, the Mn at which the continuation finds the
    synchronous gait's fold: another formulation (a fixed point of the period map, on the
    other side of step-out), which it matches to 1e-8 (measured 2.4e-9; the rigid rod's 1/12
    is 1.9e-5 away). Near it the slip period diverges as (Mn_c - Mn)^(-1/2) (measured
    exponent -0.4993 between the last two points): a saddle-node on the invariant circle."""
    from magfil.orbit.slip import slip_branch

    branch = slip_branch(rotating(1.0, 0.8 / 12, "same", 0.0, 1.0))
    assert branch.slip_frequency[0] == pytest.approx(0.6, abs=1e-3) and branch.slip_frequency[-1] < 0.061
    assert all(o.stable and o.residual <= 1e-8 for o in branch.orbits)
    assert np.all(np.diff(branch.values) > 0)  # towards step-out, Mn grows
    assert abs(branch.step_out - STEP_OUT_FOLD_SP1) <= 1e-8 and branch.step_out_error <= 1e-8
    assert abs(branch.step_out - 1 / 12) > 1e-6
    T = np.array([o.slip_period for o in branch.orbits])
    exponents = np.diff(np.log(T)) / np.diff(np.log(STEP_OUT_FOLD_SP1 - branch.values))
    assert exponents[-1] == pytest.approx(-0.5, abs=2e-3)
    assert np.all(np.abs(np.diff(exponents)) < 0.05)  # it tends there monotonically ...
    assert abs(exponents[0] + 0.5) > abs(exponents[-1] + 0.5)  # ... from further off
    # T (Mn) of each point, the rate its lag grows by, and its turning rate agree
    for o, W in zip(branch.orbits, branch.slip_frequency, strict=True):
        assert o.slip_period == pytest.approx(2 * np.pi / W, rel=1e-12)
        assert o.rotation_rate == pytest.approx(1 - W, abs=1e-7)


def test_cli_orbit_step_out_follows_the_slip_to_step_out_and_refuses_what_does_not_apply(tmp_path):
    import json

    base = [sys.executable, "-m", "magfil.cli", "orbit", "--sp", "0.5", "--links", "4", "--mn", str(0.8 / 12)]
    figure = tmp_path / "new" / "step_out.png"
    out = subprocess.run(
        [*base, "--field", "rotating", "--step-out", "--points", "6", "--json", "--figure", str(figure)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    assert data["parameter"] == "mason_number" and len(data["points"]) == 6
    assert figure.stat().st_size > 10_000  # the step-out curve, its folder made
    assert all(row["stable"] for row in data["points"])
    # the fold of the synchronous gait at Sp = 0.5 is at 12 Mn = 1 - 8.71e-7 (tests above);
    # from 6 points the extrapolation is within the error it states (measured 4.4e-8 and 4.1e-8)
    assert 0 < data["step_out_error"] <= 1e-7
    assert abs(data["step_out"] - (1 - 8.71e-7) / 12) <= 2 * data["step_out_error"]
    for extra, words in (
        (["--field", "rotating", "--points", "6"], "--points is for --step-out"),
        (["--field", "rotating", "--step-out", "--points", "5"], "points must be"),
        (["--field", "rotating", "--figure", "x.png"], "--figure is for --step-out"),
        (["--field", "rotating", "--step-out", "--figure", "x.gif"], "must end in one of"),
        (["--step-out"], "need a circular rotating field"),
    ):
        bad = subprocess.run([*base, *extra], capture_output=True, text=True, timeout=300)
        assert bad.returncode == 2 and words in bad.stderr and bad.stderr.count("\n") == 1, bad.stderr


@pytest.mark.slow
def test_step_out_in_the_sperm_number_is_where_the_slip_period_diverges_too():
    """At a fixed 12 m = 0.9 (N = 4, same polarity) the rod slips, and a filament keeps up
    from a sperm number on (it bends and meets less drag). The slipping gait followed from
    Sp = 1 in its slip frequency reaches Sp_c = 2.22655 (its stated error 1.2e-5), the fold
    at which the continuation finds the synchronous gait from Sp = 4 down (2.226539); Sp
    grows steeply at first (to 2.02 by Omega = 0.75 Omega_0), so a predictor falls short and
    points halfway are taken first (measured: two of them)."""
    from magfil.orbit.slip import slip_branch

    branch = slip_branch(rotating(1.0, 0.075, "same", 0.0, 1.0), parameter="sperm_number")
    assert branch.stopped is None and all(o.stable for o in branch.orbits)
    assert len(branch.orbits) > 9  # the 9 slip frequencies asked for, and points halfway to some
    assert np.all(np.diff(branch.slip_frequency) < 0) and np.all(np.diff(branch.values) > 0)
    base = rotating(4.0, 0.075, "same", 0.0, 1.0)
    cont = Continuation(gait_family(base, "sperm_number", TIGHT), options=TIGHT, step=0.05, max_step=0.2)
    found = cont.run(cont.start(find_orbit(base).theta, 4.0, -1), (4.0, 1.0), max_points=80)
    (fold,) = found.bifurcations
    assert fold.kind == "fold" and fold.parameter == pytest.approx(2.226539, abs=2e-6)
    assert 0 < branch.step_out_error <= 3e-5
    assert abs(branch.step_out - fold.parameter) <= 2 * branch.step_out_error


def test_a_slip_branch_halves_a_step_that_fell_short_and_keeps_its_points_where_it_stalls(monkeypatch):
    """The control of slip_branch, with its solves failing on purpose (N = 4, Sp = 0.5): a
    point that fails from its predictor (a ComputationError) is taken again after one halfway
    to it; one that stalls at the integration's noise ends the branch, which keeps its points
    and extrapolates from them once it has STEP_OUT_FIT; fewer, and the error is raised."""
    import magfil.orbit.slip as slip

    real, calls = slip._solve, {"n": 0}

    def failing(fail_at, stall_at):
        def solve(equations, z0, tol, options):
            calls["n"] += 1
            if calls["n"] == fail_at:
                raise ComputationError("the predictor fell short")
            if calls["n"] >= stall_at:
                raise slip._Stalled("stalled at the noise")
            return real(equations, z0, tol, options)

        return solve

    p = rotating(0.5, 0.8 / 12, "same", 0.0, 1.0)
    # find_slip_orbit's own solve is call 1; the branch's first target is call 2
    monkeypatch.setattr(slip, "_solve", failing(fail_at=3, stall_at=9))
    branch = slip.slip_branch(p, points=9)
    W = branch.slip_frequency
    assert len(branch.orbits) == 7 and branch.stopped is not None and "stalled at the noise" in branch.stopped
    assert W[2] == pytest.approx(0.5 * (W[1] + 0.75**2 * W[0]), rel=1e-12)  # halfway to the failed one
    assert W[3] == pytest.approx(0.75**2 * W[0], rel=1e-12)  # then the failed one itself
    assert np.isfinite(branch.step_out) and abs(12 * branch.step_out - 1) < 1e-3
    calls["n"] = 0
    monkeypatch.setattr(slip, "_solve", failing(fail_at=0, stall_at=5))
    with pytest.raises(ComputationError, match="stalled at the noise"):
        slip.slip_branch(p, points=9)
