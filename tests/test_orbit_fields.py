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
from magfil.errors import InputError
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
