"""Issue #8, the open model: typed pieces, named fields, any magnetisation, heads.

Independent truths used: the seed's numbers recorded before the refactor (bit for bit), a
rigid rod's rotation in a rotating field (phase lag below step-out, Adler's slip rate above
it), the rod-plus-sphere rotational resistance in closed form, the power balance, finite
differences of the loads, and the dense reference solve against the O(N) recursion.
"""

import dataclasses
import json
import math

import numpy as np
import pytest

from magfil import FilamentParams, SolverOptions, simulate
from magfil.errors import InputError
from magfil.model import (
    EndMagnets,
    FilamentModel,
    HeadedDrag,
    LinkMoment,
    LinkMoments,
    MagnetisedSegment,
    PinnedEnd,
    ResistiveForceTheory,
    SphereHead,
    geometry,
    make_field,
)
from magfil.model import heads as heads_module
from magfil.model.fields import PAPER_FIELD, DipoleField, SquareField
from magfil.params import FieldSpec

# D after 5 periods, recorded on branch main with D by 64-node quadrature; the issue #8 merge
# left D bit for bit as it was on main before it (checked at 26ee7c2 with 32 nodes); tests/test_pinned.py pins the paper's physics at 25
# periods against an independent route.
PAPER_POINTS = [
    (dict(sperm_number=2.5, n_links=20), 0.10141435296869784),
    (dict(sperm_number=1.7, m0_fraction=0.05, polarity="opposite", n_links=20), 0.08594510026079118),
    (dict(sperm_number=2.3, m0_fraction=0.05, polarity="opposite", n_links=20), -0.11241916709222423),
]


def bent_state(n, seed=0):
    rng = np.random.default_rng(seed)
    return geometry.pack(rng.normal(scale=0.1, size=2), np.cumsum(rng.normal(scale=0.3, size=n)) / np.sqrt(n))


def fd_jacobian(fun, y, h=1e-6):
    return np.stack([(fun(y + h * e) - fun(y - h * e)) / (2 * h) for e in np.eye(y.size)], axis=-1)


# ------------------------------------------------------------------ the paper does not move
@pytest.mark.parametrize(("point", "recorded"), PAPER_POINTS)
def test_paper_displacements_are_unchanged(point, recorded):
    D = simulate(FilamentParams(**point), periods=5).displacement_per_cycle()
    assert abs(D - recorded) <= 1e-12


def test_the_general_pieces_reproduce_the_paper_model_bit_for_bit():
    p = FilamentParams(sperm_number=2.3, m0_fraction=0.05, polarity="opposite", n_links=16)
    paper = FilamentModel.from_params(p)
    moments = LinkMoments((LinkMoment(0, p.left_moment, 0.0), LinkMoment(-1, p.right_moment, 1.0)))
    general = dataclasses.replace(paper, field=make_field("oscillating", bx=1.0, by=1.0), sources=(moments,))
    no_heads = dataclasses.replace(paper, drag=HeadedDrag(ResistiveForceTheory(p.drag_ratio)))
    for seed in range(3):
        y, t = bent_state(16, seed), 0.7 + seed
        assert np.array_equal(general.rhs(t, y), paper.rhs(t, y))
        assert np.array_equal(general.jacobian(t, y), paper.jacobian(t, y))
        # a head-less HeadedDrag goes through the block recursion: same numbers to round-off
        np.testing.assert_allclose(no_heads.rhs(t, y), paper.rhs(t, y), rtol=1e-12, atol=1e-13)
        np.testing.assert_allclose(no_heads.jacobian(t, y), paper.jacobian(t, y), rtol=1e-10, atol=1e-11)


# ------------------------------------------------------------------ typed extension points
class _TorqueOnly:
    def torques(self, t, y, field):
        return np.zeros(geometry.unpack(y)[1].shape[0])

    def forces(self, t, y, field):
        return np.zeros((geometry.unpack(y)[1].shape[0], 2))


def test_a_source_without_jacobians_is_refused_with_one_message():
    with pytest.raises(InputError, match="torque_jacobian, force_jacobian") as info:
        FilamentModel(n_links=4, spring_constant=1.0, sources=(_TorqueOnly(),))
    assert "load source _TorqueOnly lacks" in str(info.value)


def test_pieces_lacking_members_are_refused():
    with pytest.raises(InputError, match="field object lacks uniform, __call__, gradient, hessian"):
        FilamentModel(n_links=4, spring_constant=1.0, field=object())
    with pytest.raises(InputError, match="end condition object lacks left_velocity"):
        FilamentModel(n_links=4, spring_constant=1.0, left_end=object())
    with pytest.raises(InputError, match="hydrodynamics object lacks local, resistance"):
        FilamentModel(n_links=4, spring_constant=1.0, drag=object())


def test_a_dipole_cannot_be_declared_uniform():
    with pytest.raises(TypeError):
        DipoleField(uniform=True)

    @dataclasses.dataclass(frozen=True)
    class Lying(DipoleField):
        uniform = True  # claims uniformity, has a gradient

        def value(self, t):
            return (1.0, 0.0)

    with pytest.raises(InputError, match="declares uniform = True but its gradient is not zero"):
        FilamentModel(n_links=4, spring_constant=1.0, field=Lying())


# ------------------------------------------------------------------ exact load Jacobians
def dipole_model(n=10, sources=None):
    p = FilamentParams(sperm_number=2.0, m0_fraction=0.3, polarity="opposite", n_links=n)
    field = make_field("dipole", position=[-0.6, 0.4], m_static=[0.3, 0.1], m_oscillating=[0.05, -0.2])
    model = FilamentModel.from_params(p)
    return dataclasses.replace(model, field=field, sources=sources or model.sources)


@pytest.mark.parametrize(
    "source",
    [
        EndMagnets(left=-0.3, right=0.7),
        LinkMoments((LinkMoment(3, 0.4, 0.25), LinkMoment(-1, -0.2, 1.3))),
        MagnetisedSegment(0.55, 1.0, 0.8, profile=lambda s: 1 + s),
    ],
)
def test_magnet_load_jacobians_are_exact_in_a_dipole_field(source):
    model = dipole_model(sources=(source,))
    y, t = bent_state(10, 4), 0.9
    for exact, fun in (
        (source.torque_jacobian(t, y, model.field), lambda z: source.torques(t, z, model.field)),
        (source.force_jacobian(t, y, model.field), lambda z: source.forces(t, z, model.field)),
    ):
        fd = fd_jacobian(fun, y)
        assert np.abs(exact).max() > 1e-3
        np.testing.assert_allclose(exact, fd, rtol=1e-7, atol=1e-8 * np.abs(exact).max())


def test_model_jacobian_in_a_dipole_field_matches_the_dense_reference():
    model = dipole_model()
    y, t = bent_state(10, 2), 1.1
    J = model.jacobian(t, y)
    fd = fd_jacobian(lambda z: model.rhs_dense(t, z), y)
    np.testing.assert_allclose(J, fd, rtol=1e-7, atol=1e-8 * np.abs(J).max())


# ------------------------------------------------------------------ fields by name
def test_fieldspec_round_trips_and_the_seed_keeps_its_dict():
    p = FilamentParams(sperm_number=2.0)
    assert "field" not in p.to_dict()  # old readers and old sweep hashes see no change
    assert FilamentParams(sperm_number=2.0, field={"kind": "oscillating"}) == p
    q = FilamentParams(sperm_number=2.0, field={"kind": "dipole", "position": [-5, 1]})
    back = FilamentParams.from_dict(json.loads(json.dumps(q.to_dict())))
    assert back == q and hash(back) == hash(q)
    assert back.to_dict()["field"] == {"kind": "dipole", "position": [-5.0, 1.0]}
    with pytest.raises(InputError, match="unknown 'rotating' field key"):
        FieldSpec.of("rotating", speed=2)
    with pytest.raises(InputError, match="field kind must be one of"):
        FieldSpec.of("spiral")
    with pytest.raises(InputError, match="frequency must be > 0"):
        FieldSpec.of("rotating", frequency=0)


def test_fourier_with_one_harmonic_is_the_seed_field():
    fourier = make_field("fourier", mean=[1.0, 0.0], sin_y=[1.0])
    for t in np.linspace(0, 7, 29):
        assert fourier.value(t) == PAPER_FIELD.value(t)
    p = FilamentParams(sperm_number=2.5, n_links=20)
    q = p.replace(field={"kind": "fourier", "mean": [1.0, 0.0], "sin_y": [1.0]})
    assert simulate(q, periods=3).displacement_per_cycle() == simulate(p, periods=3).displacement_per_cycle()


def test_oscillating_with_general_amplitudes():
    f = make_field("oscillating", bx=0.5, by=2.0, frequency=3.0)
    assert f.value(0.4) == pytest.approx((0.5, 2.0 * math.sin(1.2)), abs=1e-15)
    assert make_field("oscillating") == PAPER_FIELD


def test_square_field_tends_to_a_square_wave():
    t = np.linspace(0.0, 2 * np.pi, 4001)[:-1]
    target = np.sign(np.sin(t))
    errors = []
    for delta in (0.1, 0.01):
        f = SquareField(sharpness=delta)
        by = np.array([f.value(s)[1] for s in t])
        assert by.max() == pytest.approx(1.0, abs=1e-3)
        errors.append(np.mean(np.abs(by - target)))
    assert errors[1] < 0.15 * errors[0]  # L1 error ~ delta
    f = SquareField(sharpness=0.05)
    r = f.rise_time()  # -0.8 -> +0.8 about t = 0
    assert f.value(-r / 2)[1] == pytest.approx(-0.8, rel=1e-12)
    assert f.value(r / 2)[1] == pytest.approx(0.8, rel=1e-12)
    assert r == pytest.approx(2 * math.atanh(0.8) * 0.05, rel=1e-3)  # small-delta estimate


# ------------------------------------------------------------------ rotating field, rigid rod
def rod_angle(result):
    """Unwrapped angle of the (rigid) rod, from its end-to-end vector."""
    nodes = result.nodes
    d = nodes[:, -1] - nodes[:, 0]
    return np.unwrap(np.arctan2(d[:, 1], d[:, 0]))


def rigid_rod_run(mason, drag=None, periods=6, samples=40):
    p = FilamentParams(sperm_number=0.1, mason_number=mason, n_links=4, field={"kind": "rotating"})
    model = FilamentModel.from_params(p)
    if drag is not None:
        model = dataclasses.replace(model, drag=drag)
    return simulate(p, periods=periods, samples_per_period=samples, model=model)


def test_rigid_rod_turns_synchronously_with_the_phase_lag():
    """Z theta' = Mn sin(t - theta) with Z = 1/12: below step-out (Mn > 1/12) the rod lags
    the field by arcsin(1 / (12 Mn)); Mn = 1/6 gives pi/6."""
    r = rigid_rod_run(1 / 6)
    lag = r.times - rod_angle(r)
    assert abs(lag[-1] - math.pi / 6) < 1e-4


def test_rigid_rod_slips_above_step_out_at_the_adler_rate():
    """Above step-out, phi' = 1 - 12 Mn sin(phi) is periodic with T_s = 2 pi / sqrt(1 - (12 Mn)**2),
    and the rod's mean rate is 1 - sqrt(1 - (12 Mn)**2). Mn = sqrt(3)/24: T_s = 4 pi, rate 1/2."""
    r = rigid_rod_run(math.sqrt(3) / 24, periods=8)
    theta = rod_angle(r)
    k = 2 * 40  # samples in T_s = 2 periods
    rate = (theta[-1] - theta[-1 - k]) / (r.times[-1] - r.times[-1 - k])
    assert abs(rate - 0.5) < 1e-4


def rod_with_sphere(a, aspect=100.0):
    """Closed form for a straight rod of length 1 with a sphere at s = 1 + a turning force-free:
    s0 from zero net normal force, Z the rotational resistance about s0."""
    mu = (math.log(aspect) + 0.5) / (4 * math.pi)
    zt, zr = 6 * math.pi * a * mu, 8 * math.pi * a**3 * mu
    s0 = (0.5 + zt * (1 + a)) / (1 + zt)
    return (1 - s0) ** 3 / 3 + s0**3 / 3 + zt * (1 + a - s0) ** 2 + zr


@pytest.mark.parametrize("a", [0.05, 0.1])
def test_rigid_rod_with_a_head_against_the_closed_form(a):
    Z = rod_with_sphere(a)
    drag = HeadedDrag(heads=(SphereHead("right", a),))
    sync = rigid_rod_run(2 * Z, drag=drag)  # lag arcsin(Z / Mn) = pi/6
    assert abs((sync.times - rod_angle(sync))[-1] - math.pi / 6) < 1e-4
    slip = rigid_rod_run(Z * math.sqrt(3) / 2, drag=drag, periods=8)  # T_s = 4 pi, rate 1/2
    theta = rod_angle(slip)
    assert abs((theta[-1] - theta[-81]) / (4 * math.pi) - 0.5) < 1e-4


# ------------------------------------------------------------------ heads
def headed_model(p, right=0.0, left=0.0, field=None):
    model = heads_module.headed_model(p, right=right, left=left)
    return model if field is None else dataclasses.replace(model, field=field)


def test_heads_fast_path_matches_dense_and_is_exact():
    p = FilamentParams(sperm_number=2.0, m0_fraction=0.3, polarity="opposite", n_links=10)
    field = make_field("dipole", position=[-0.6, 0.4], m_static=[0.3, 0.1], m_oscillating=[0.05, -0.2])
    model = headed_model(p, right=0.08, left=0.05, field=field)
    y, t = bent_state(10, 5), 0.4
    np.testing.assert_allclose(model.rhs(t, y), model.rhs_dense(t, y), rtol=1e-11, atol=1e-12)
    J = model.jacobian(t, y)
    np.testing.assert_allclose(
        J, fd_jacobian(lambda z: model.rhs_dense(t, z), y), rtol=1e-7, atol=1e-8 * abs(J).max()
    )
    pb = model.power_balance(t, y)
    assert pb["input"] == pytest.approx(pb["dissipation"] + pb["elastic_rate"], rel=1e-10)
    F = model.hydrodynamic_force(t, y) + model.source_forces(t, y).sum(axis=0)
    np.testing.assert_allclose(F, 0.0, atol=1e-12)


def test_a_vanishing_head_recovers_the_point_magnets():
    """D(a) -> D(point magnets) linearly in the head radius a (the drag 6 pi mu a is linear)."""
    p = FilamentParams(sperm_number=2.3, m0_fraction=0.05, polarity="opposite", n_links=20)
    D0 = simulate(p, periods=4).displacement_per_cycle()
    dD = [
        simulate(p, periods=4, model=headed_model(p, right=a)).displacement_per_cycle() - D0
        for a in (1e-4, 1e-3)
    ]
    assert abs(dD[0]) < 5e-3 * abs(D0)
    assert 8 < dD[1] / dD[0] < 12


# ------------------------------------------------------------------ magnetisation, ends
def test_magnetised_end_segment_in_a_uniform_field():
    """On a straight filament in a uniform field, a segment's torque is its moment x B
    whatever the profile, and it sits on the links that the segment covers."""
    y = geometry.straight(10, angle=0.3)
    for moment in (0.7, -0.7):
        seg = MagnetisedSegment(0.75, 1.0, moment, profile=lambda s: s**2)
        tau = seg.torques(0.5, y, PAPER_FIELD)
        bx, by = PAPER_FIELD.value(0.5)
        assert tau.sum() == pytest.approx(moment * (math.cos(0.3) * by - math.sin(0.3) * bx), rel=1e-12)
        assert np.all(tau[:7] == 0) and np.all(tau[8:] != 0)


def test_a_pinned_end_stays_put_and_the_pin_does_no_work():
    p = FilamentParams(sperm_number=2.0, n_links=12)
    model = dataclasses.replace(FilamentModel.from_params(p), left_end=PinnedEnd())
    r = simulate(p, periods=2, model=model, options=SolverOptions(rtol=1e-8, atol=1e-8))
    assert np.abs(r.nodes[:, 0]).max() == 0.0
    y, t = r.states[-7], r.times[-7]
    pb = model.power_balance(t, y)
    assert pb["input"] == pytest.approx(pb["dissipation"] + pb["elastic_rate"], rel=1e-10)
    assert np.abs(model.state_velocities(t, y)[0][1:]).max() > 1e-2  # the rest moves


# ------------------------------------------------------------------ the CLI and sweep configs
def test_cli_runs_a_named_field(capsys):
    from magfil import cli

    argv = ["run", "--field", "rotating", "--field-param", "frequency=1.5", "--sp", "2", "--links", "10"]
    assert cli.main([*argv, "--periods", "2", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["params"]["field"] == {"kind": "rotating", "frequency": 1.5}
    assert cli.main(["run", "--field", "rotating", "--field-param", "speed=2", "--sp", "2"]) == 2
    assert "unknown 'rotating' field key(s) 'speed'" in capsys.readouterr().err
    # a VALUE meant as JSON but not valid is said so, not read as a string character by character
    assert cli.main(["run", "--field", "fourier", "--field-param", "sin_y=[1,x]", "--sp", "2"]) == 2
    err = capsys.readouterr().err
    assert "--field-param sin_y=[1,x]: VALUE is not valid JSON" in err and err.count("\n") == 1


def test_sweep_config_with_a_dipole_field(tmp_path):
    from magfil.sweep import SweepConfig
    from magfil.sweep.store import point_key

    dipole = {
        "kind": "dipole",
        "position": [-100.0, 0.0],
        "m_static": [5e5, 0.0],
        "m_oscillating": [0.0, -1e6],
    }
    data = {"grid": {"sperm_number": [2.0, 2.5]}, "fixed": {"n_links": 10}, "field": dipole, "periods": 2}
    cfg = SweepConfig.from_dict(data, base_dir=tmp_path)
    assert all(pt.params.field == FieldSpec.from_dict(dipole) for pt in cfg.points())
    assert SweepConfig.from_dict(cfg.to_dict()).points() == cfg.points()
    plain = SweepConfig.from_dict({k: v for k, v in data.items() if k != "field"})
    assert point_key(cfg.points()[0].params, 2, 50, cfg.solver) != point_key(
        plain.points()[0].params, 2, 50, cfg.solver
    )
    with pytest.raises(ValueError, match="field: unknown 'dipole' field key"):
        SweepConfig.from_dict({**data, "field": {**dipole, "strength": 1}})
    r = simulate(cfg.points()[0].params, periods=2)
    assert np.isfinite(r.displacement_per_cycle())


def test_a_faster_stronger_field_is_the_seed_problem_at_rescaled_groups():
    """B = 1.5 (1, sin 2t) at (Sp, Mn) is the seed's field at (Sp 2**(1/4), 1.5 Mn / 2) in the
    time t' = 2t: one 2 pi window of the first run holds the last two cycles of the second."""
    from magfil.groups import field_groups

    p = FilamentParams(
        sperm_number=2.0, n_links=16, field={"kind": "oscillating", "bx": 1.5, "by": 1.5, "frequency": 2.0}
    )
    sp, mn = field_groups(2.0, 1.0, amplitude=1.5, frequency=2.0)
    tight = SolverOptions(rtol=1e-9, atol=1e-9)
    fast = simulate(p, periods=3, options=tight).displacement_per_cycle(estimator="positions")
    ref = simulate(FilamentParams(sperm_number=sp, mason_number=mn, n_links=16), periods=6, options=tight)
    assert fast == pytest.approx(ref.cycle_displacements("positions")[-2:].sum(), rel=1e-6, abs=1e-9)


# ------------------------------------------------------------------ Python fields, non-local drag
def test_python_callables_are_fields():
    from magfil.model.fields import CallableField

    p = FilamentParams(sperm_number=2.5, n_links=12)
    paper = FilamentModel.from_params(p)
    uniform = dataclasses.replace(paper, field=CallableField(lambda t: (1.0, math.sin(t))))
    y, t = bent_state(12, 6), 0.8
    assert np.array_equal(uniform.rhs(t, y), paper.rhs(t, y))
    assert np.array_equal(uniform.jacobian(t, y), paper.jacobian(t, y))
    dipole = DipoleField(position=(-0.6, 0.4), m_static=(0.3, 0.1), m_oscillating=(0.05, -0.2))
    spatial = CallableField(dipole, dipole.gradient)  # Hessian by differences of the gradient
    a = dataclasses.replace(paper, field=dipole)
    b = dataclasses.replace(paper, field=spatial)
    np.testing.assert_allclose(b.rhs(t, y), a.rhs(t, y), rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(
        b.jacobian(t, y), a.jacobian(t, y), rtol=1e-7, atol=1e-8 * abs(a.jacobian(t, y)).max()
    )


@dataclasses.dataclass(frozen=True)
class _DenseRFT:
    """RFT declared non-local: the model must take the dense path with its resistance."""

    local = False

    def resistance(self, theta):
        return ResistiveForceTheory().resistance(theta)

    def link_blocks(self, theta):
        raise AssertionError("a non-local model's blocks must not be used")

    def link_dissipation(self, theta, v, omega):
        q = np.concatenate([v, omega[:, None]], axis=1).ravel()
        return (q * (self.resistance(theta) @ q)).reshape(-1, 3).sum(axis=1)


def test_a_non_local_hydrodynamics_takes_the_dense_path():
    p = FilamentParams(sperm_number=2.0, m0_fraction=0.2, polarity="opposite", n_links=10)
    paper = FilamentModel.from_params(p)
    dense = dataclasses.replace(paper, drag=_DenseRFT())
    y, t = bent_state(10, 7), 0.3
    np.testing.assert_allclose(dense.rhs(t, y), paper.rhs(t, y), rtol=1e-11, atol=1e-12)
    J = paper.jacobian(t, y)
    np.testing.assert_allclose(dense.jacobian(t, y), J, rtol=1e-5, atol=1e-6 * abs(J).max())
    pb = dense.power_balance(t, y)
    assert pb["input"] == pytest.approx(pb["dissipation"] + pb["elastic_rate"], rel=1e-10)


def test_a_run_with_a_named_field_saves_and_loads(tmp_path):
    from magfil import SimulationResult

    p = FilamentParams(sperm_number=2.0, n_links=8, field={"kind": "square", "sharpness": 0.1})
    r = simulate(p, periods=2, samples_per_period=8)
    back = SimulationResult.load(r.save(tmp_path / "run.nc"))
    assert back.params == p and back.params.field.build() == SquareField(sharpness=0.1)


def test_heads_are_parameters_too(capsys):
    from magfil import cli
    from magfil.sweep import SweepConfig
    from magfil.sweep.store import point_key

    p = FilamentParams(sperm_number=2.3, m0_fraction=0.05, polarity="opposite", n_links=12, head_radius=0.05)
    assert p.to_dict()["head_radius"] == 0.05 and "left_head_radius" not in p.to_dict()
    assert FilamentParams.from_dict(json.loads(json.dumps(p.to_dict()))) == p
    y, t = bent_state(12, 8), 0.6
    by_hand = heads_module.headed_model(p.replace(head_radius=0.0), right=0.05)
    assert np.array_equal(FilamentModel.from_params(p).rhs(t, y), by_hand.rhs(t, y))
    with pytest.raises(InputError, match="head_radius must be >= 0"):
        p.replace(head_radius=-0.1)
    cfg = SweepConfig.from_dict({"grid": {"sperm_number": [2.3], "head_radius": [0.0, 0.05]}, "periods": 2})
    plain = FilamentParams(sperm_number=2.3)
    assert point_key(cfg.points()[0].params, 2, 50, cfg.solver) == point_key(plain, 2, 50, cfg.solver)
    assert cli.main(["run", "--sp", "2", "--links", "8", "--periods", "2", "--head", "0.05", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["params"]["head_radius"] == 0.05
