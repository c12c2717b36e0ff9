"""Time integration: limits, symmetries, balances along trajectories, convergence, storage."""

import dataclasses

import numpy as np
import pytest
from scipy.integrate import solve_ivp, trapezoid

from magfil.integrate import integrate
from magfil.model import FilamentModel, NoField, geometry
from magfil.model.elastic import elastic_energy
from magfil.params import FilamentParams, SolverOptions
from magfil.simulation import SimulationResult, simulate

TIGHT = SolverOptions(rtol=1e-9, atol=1e-9)


# ----------------------------------------------------------------- the integrator alone
@pytest.mark.parametrize("method", ["cvode", "BDF"])
def test_integrator_on_stiff_linear_problem(method):
    """dy/dt = A y + sin t with eigenvalues -1 and -1e6: compare with the exact solution."""
    lam = np.array([-1.0, -1e6])
    t = np.linspace(0, 10, 11)
    y0 = np.array([1.0, 1.0])

    def exact(t):
        t = np.asarray(t)[:, None]
        particular = -(lam * np.sin(t) + np.cos(t)) / (1 + lam**2)  # y_p(0) = -1 / (1 + l^2)
        return (y0 + 1 / (1 + lam**2)) * np.exp(lam * t) + particular

    out = integrate(
        lambda t, y: lam * y + np.sin(t),
        y0,
        t,
        SolverOptions(rtol=1e-8, atol=1e-10, method=method),
        jac=lambda t, y: np.diag(lam),
    )
    np.testing.assert_allclose(out.y, exact(t), rtol=1e-5, atol=1e-8)
    assert out.nfev < 5000


# ----------------------------------------------------------------- physical limits
def _orientation(result):
    nd = result.nodes
    return np.unwrap(np.arctan2(nd[:, -1, 1] - nd[:, 0, 1], nd[:, -1, 0] - nd[:, 0, 0]))


def _rigid_rod_angle(effective_moment, times):
    """A rigid rod in RFT turns about its centre against the drag L^3 xi_perp / 12 (= 1/12):
    theta' = 12 (Mn_L +- Mn_0) (cos theta sin t - sin theta)."""
    sol = solve_ivp(
        lambda t, th: 12 * effective_moment * (np.cos(th) * np.sin(t) - np.sin(th)),
        (0, times[-1]),
        [0.0],
        t_eval=times,
        rtol=1e-11,
        atol=1e-12,
    )
    return sol.y[0]


@pytest.mark.parametrize("polarity", ["same", "opposite"])
def test_stiff_filament_follows_the_rigid_rod_with_sp4_error(polarity):
    errors = []
    for sp in (0.2, 0.4):
        p = FilamentParams(sperm_number=sp, m0_fraction=0.3, polarity=polarity, n_links=20)
        r = simulate(p, periods=2, samples_per_period=40, options=TIGHT)
        rod = _rigid_rod_angle(p.left_moment + p.right_moment, r.times)
        assert np.abs(rod).max() > 0.5  # the rod really turns
        errors.append(np.abs(_orientation(r) - rod).max())
    assert errors[0] < 1e-3
    slope = np.log(errors[1] / errors[0]) / np.log(2.0)
    assert 3.6 < slope < 4.4  # deformation, hence the error, scales as Sp^4


def test_bent_filament_relaxes_to_straight_without_field():
    n = 20
    model = FilamentModel(n_links=n, spring_constant=n / 3.0**4, field=NoField())
    s = (np.arange(n) + 0.5) / n
    y0 = geometry.pack((0.0, 0.0), 1.5 * np.cos(np.pi * s))
    t = np.linspace(0, 4, 81)
    out = integrate(model.rhs, y0, t, TIGHT, jac=model.jacobian)
    energy = elastic_energy(geometry.unpack(out.y)[1], model.spring_constant)
    relaxing = energy[:-1] > 1e-12 * energy[0]
    assert relaxing.sum() > 10
    assert np.all(np.diff(energy)[relaxing] < 0)  # dissipative: the energy only falls
    assert energy[-1] < 1e-6 * energy[0]
    theta = geometry.unpack(out.y[-1])[1]
    assert np.ptp(theta) < 1e-3
    # the bend is symmetric about the midpoint, so the filament straightens along e_x
    assert abs(theta.mean()) < 1e-8


def test_energy_budget_along_a_trajectory():
    """Work of the magnets = dissipated energy + change of elastic energy, over 2 periods."""
    p = FilamentParams(sperm_number=2.5, m0_fraction=0.2, polarity="opposite", n_links=20)
    r = simulate(p, periods=2, samples_per_period=400, options=TIGHT)
    model = FilamentModel.from_params(p)
    # skip the first period: the end links snap toward the field on the fast elastic time
    # scale right after the straight start, which no output grid resolves
    k = r.cycle_index(1)
    times, states = r.times[k:], r.states[k:]
    rates = [model.power_balance(t, y) for t, y in zip(times, states, strict=True)]
    work = trapezoid([q["input"] for q in rates], times)
    dissipated = trapezoid([q["dissipation"] for q in rates], times)
    dE = elastic_energy(r.angles[-1], p.spring_constant) - elastic_energy(r.angles[k], p.spring_constant)
    assert work == pytest.approx(dissipated + dE, rel=1e-4)


# ----------------------------------------------------------------- symmetries of D
def test_same_polarity_half_and_half_does_not_swim():
    p = FilamentParams(sperm_number=2.5, m0_fraction=0.5, n_links=20)
    r = simulate(p, periods=25, options=TIGHT)
    reference = simulate(p.replace(m0_fraction=0.0), periods=25, options=TIGHT)
    assert abs(reference.displacement_per_cycle()) > 0.05
    # the shape is antisymmetric about the midpoint at every sample (seed §3.1) ...
    np.testing.assert_allclose(r.angles, r.angles[:, ::-1], atol=1e-10)
    # ... so the midpoint's x-velocity vanishes to round-off at every sampled shape ...
    model = FilamentModel.from_params(p)
    for t, y in zip(r.times[3::25], r.states[3::25], strict=True):
        origin, theta = geometry.unpack(y)
        vel, _, _ = model.state_velocities(t, geometry.pack(origin, 0.5 * (theta + theta[::-1])))
        assert np.abs(vel).max() > 1e-3
        assert abs(vel[10, 0]) < 1e-12 * np.abs(vel).max()
    # ... so D, the integral of that velocity, vanishes to round-off, while the difference
    # of sampled positions carries the integration error of the left end (convergence.md).
    assert abs(r.displacement_per_cycle()) < 1e-12
    assert abs(r.displacement_per_cycle(estimator="positions")) < 1e-6


def test_same_polarity_m0_and_one_minus_m0_swim_opposite_ways():
    base = FilamentParams(sperm_number=2.0, m0_fraction=0.3, n_links=20)
    d1 = simulate(base, options=TIGHT).displacement_per_cycle()
    d2 = simulate(base.replace(m0_fraction=0.7), options=TIGHT).displacement_per_cycle()
    assert abs(d1) > 0.005
    assert d2 == pytest.approx(-d1, abs=1e-7)


# ----------------------------------------------------------------- accuracy and work
def test_displacement_converges_with_tolerance_and_links():
    p = FilamentParams(sperm_number=2.5, n_links=25)
    loose = simulate(p).displacement_per_cycle()
    tight = simulate(p, options=TIGHT).displacement_per_cycle()
    assert abs(loose - tight) < 1e-5  # the default tolerance is good to 1e-5 in D
    d = {n: simulate(p.replace(n_links=n), options=TIGHT).displacement_per_cycle() for n in (25, 50, 100)}
    e1, e2 = abs(d[25] - d[50]), abs(d[50] - d[100])
    assert e2 < e1 / 1.7  # first order in 1/N (docs/convergence.md gives the observed order)
    assert abs(d[100] - d[50]) < 3e-3


def test_default_run_work_is_bounded():
    r = simulate(FilamentParams(sperm_number=2.5), samples_per_period=10)
    assert r.nfev < 20_000
    assert r.njev < 300


def test_fast_and_dense_paths_give_the_same_trajectory():
    p = FilamentParams(sperm_number=2.0, m0_fraction=0.1, polarity="opposite", n_links=12)
    model = FilamentModel.from_params(p)
    t = np.linspace(0, 2 * np.pi, 9)
    fast = integrate(model.rhs, geometry.straight(12), t, TIGHT, jac=model.jacobian)
    dense = integrate(model.rhs_dense, geometry.straight(12), t, dataclasses.replace(TIGHT, method="BDF"))
    np.testing.assert_allclose(fast.y, dense.y, atol=1e-6)


# ----------------------------------------------------------------- the seed's claims
def test_single_magnet_optimum_is_about_a_tenth():
    d = simulate(FilamentParams(sperm_number=2.5), samples_per_period=10).displacement_per_cycle()
    assert 0.08 < d < 0.12  # seed §3.1: D ~ 0.1 near Sp ~ 2.5 for M0 = 0


def test_opposite_polarity_swims_backward_somewhere():
    ds = [
        simulate(
            FilamentParams(sperm_number=sp, m0_fraction=0.1, polarity="opposite", n_links=50),
            samples_per_period=10,
        ).displacement_per_cycle()
        for sp in (1.5, 1.8, 2.1, 2.5)
    ]
    assert min(ds) < -0.02  # seed §3.2: the backward mode for M0 = 0.1


# ----------------------------------------------------------------- results
def test_result_roundtrip_netcdf(tmp_path):
    r = simulate(
        FilamentParams(sperm_number=2.0, n_links=10, m0_fraction=0.2, polarity="opposite"),
        periods=3,
        samples_per_period=8,
    )
    path = r.save(tmp_path / "run.nc")
    back = SimulationResult.load(path)
    assert back.params == r.params and back.options == r.options
    np.testing.assert_array_equal(back.states, r.states)
    assert back.displacement_per_cycle() == r.displacement_per_cycle()
    assert back.nfev == r.nfev and back.version == r.version


def test_displacement_cycle_bounds():
    r = simulate(FilamentParams(sperm_number=2.0, n_links=10), periods=3, samples_per_period=8)
    assert r.cycle_displacements().shape == (3,)
    assert r.cycle_displacements()[1] == r.displacement_per_cycle(cycle=1)
    with pytest.raises(ValueError, match="cycle"):
        r.displacement_per_cycle(cycle=3)


def test_velocity_estimator_of_d_is_robust_to_tolerance():
    """D from the integrated midpoint velocity equals the position difference at a tight
    tolerance, and already at the default tolerance, where positions carry step noise."""
    p = FilamentParams(sperm_number=2.0, m0_fraction=0.3, n_links=50)
    tight = simulate(p, options=SolverOptions(rtol=1e-10, atol=1e-10))
    reference = tight.displacement_per_cycle(estimator="positions")
    assert tight.displacement_per_cycle() == pytest.approx(reference, abs=1e-7)
    default = simulate(p)
    assert abs(default.displacement_per_cycle() - reference) < 1e-6
    assert default.nfev < tight.nfev


@pytest.mark.parametrize("n", [20, 21])
def test_midpoint_velocity_is_the_rate_of_the_midpoint(n):
    """The stored velocity of s = 1/2 equals the finite-difference rate of the midpoint
    position along the motion, for even N (a node) and odd N (inside the middle link)."""
    p = FilamentParams(sperm_number=2.0, m0_fraction=0.2, polarity="opposite", n_links=n)
    r = simulate(p, periods=2)
    model = FilamentModel.from_params(p)
    for k in (13, 40, 77):
        t, y = r.times[k], r.states[k]
        ydot = model.rhs(t, y)
        h = 1e-6
        fd = (geometry.point_at(y + h * ydot, 0.5) - geometry.point_at(y - h * ydot, 0.5)) / (2 * h)
        np.testing.assert_allclose(r.midpoint_velocity[k], fd, rtol=1e-6, atol=1e-9)


@pytest.mark.parametrize(
    ("sp", "m0", "polarity"), [(2.5, 0.0, "same"), (2.3, 0.05, "opposite"), (5.0, 0.05, "opposite")]
)
def test_D_does_not_depend_on_the_output_sampling(sp, m0, polarity):
    # D comes from quadrature nodes of its own (docs/convergence.md): 5, 20 and 50 samples
    # per period give D within 1e-6 of each other at the default tolerance (issue #7).
    params = FilamentParams(sperm_number=sp, m0_fraction=m0, polarity=polarity, n_links=30)
    ds = [simulate(params, periods=6, samples_per_period=s).displacement_per_cycle() for s in (5, 20, 50)]
    assert max(ds) - min(ds) <= 1e-6
    # ... and it is the cycle's displacement: the positions of a tight run agree.
    tight = simulate(params, periods=6, samples_per_period=5, options=SolverOptions(rtol=1e-11, atol=1e-11))
    assert abs(ds[0] - tight.displacement_per_cycle(estimator="positions")) < 2e-5


def test_a_field_with_high_harmonics_falls_back_to_the_positions():
    # A smoothed square wave has harmonics no fixed quadrature resolves: the check rule
    # sees it and D comes from the positions, which agree with a tight run's.
    from magfil.params import FieldSpec

    p = FilamentParams(
        sperm_number=2.0,
        n_links=12,
        field=FieldSpec(
            "fourier",
            {
                "mean": [1.0, 0.0],
                "sin_y": [
                    (8 / np.pi**2) * (-1) ** (k // 2) / (k + 1) ** 2 if k % 2 == 0 else 0.0
                    for k in range(199)
                ],
            },
        ),
    )
    r = simulate(p, periods=3, samples_per_period=5)
    assert "D_estimator_note" in r.attrs
    assert r.displacement_per_cycle() == r.displacement_per_cycle(estimator="positions")
    tight = simulate(p, periods=3, samples_per_period=5, options=SolverOptions(rtol=1e-10, atol=1e-10))
    assert abs(r.displacement_per_cycle() - tight.displacement_per_cycle(estimator="positions")) < 1e-5
    # The paper's field is resolved: no note, and D is the quadrature's.
    smooth = simulate(FilamentParams(sperm_number=2.0, n_links=12), periods=3, samples_per_period=5)
    assert "D_estimator_note" not in smooth.attrs
    assert smooth.displacement_per_cycle() != smooth.displacement_per_cycle(estimator="positions")
