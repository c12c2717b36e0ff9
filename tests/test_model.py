"""The physics pieces and the two mobility formulations, at single states.

Every check compares against something computed another way: an energy gradient, a 3-D
cross product, the paper's dense balance equations, the drag law's own force formula,
finite differences, or a symmetry of the system.
"""

import dataclasses

import numpy as np
import pytest

from magfil.model import EndMagnets, FilamentModel, HeavingEnd, NoField, elastic, geometry
from magfil.model.drag import ResistiveForceTheory
from magfil.params import FilamentParams


def random_state(n, rng, bend=0.4):
    theta = np.cumsum(bend * rng.standard_normal(n)) / np.sqrt(n)
    return geometry.pack(rng.standard_normal(2), theta)


CASES = [
    dict(sperm_number=2.5, m0_fraction=0.0, polarity="same"),
    dict(sperm_number=1.3, m0_fraction=0.3, polarity="same"),
    dict(sperm_number=3.0, m0_fraction=0.1, polarity="opposite", drag_ratio=1.7),
]


@pytest.fixture(params=range(len(CASES)), ids=lambda i: f"case{i}")
def model_and_state(request):
    rng = np.random.default_rng(request.param)
    params = FilamentParams(n_links=17, **CASES[request.param])
    return FilamentModel.from_params(params), random_state(17, rng), 0.37 + request.param


# ------------------------------------------------------------------ geometry
def test_pack_unpack_roundtrip_and_straight_nodes():
    y = geometry.straight(8, angle=0.3, origin=(1.0, -2.0))
    origin, theta = geometry.unpack(y)
    assert np.allclose(origin, [1.0, -2.0]) and np.allclose(theta, 0.3)
    nodes = geometry.nodes(y)
    assert nodes.shape == (9, 2)
    np.testing.assert_allclose(nodes[-1], [1 + np.cos(0.3), -2 + np.sin(0.3)], atol=1e-14)
    # links have length 1/N
    np.testing.assert_allclose(np.linalg.norm(np.diff(nodes, axis=0), axis=1), 1 / 8)


@pytest.mark.parametrize("n", [6, 7])
def test_midpoint_is_half_arclength(n):
    rng = np.random.default_rng(n)
    y = random_state(n, rng, bend=2.0)
    nodes = geometry.nodes(y)
    seg = np.linalg.norm(np.diff(nodes, axis=0), axis=1)
    s_nodes = np.concatenate([[0], np.cumsum(seg)])
    # piecewise-linear interpolation of the nodes at s = 1/2, done independently
    mid = np.array([np.interp(0.5, s_nodes, nodes[:, k]) for k in range(2)])
    np.testing.assert_allclose(geometry.point_at(y, 0.5), mid, atol=1e-14)


# ------------------------------------------------------------------ elastic and magnetic torques
def test_spring_torques_are_minus_energy_gradient():
    rng = np.random.default_rng(1)
    theta = rng.standard_normal(9)
    k = 3.7
    h = 1e-6
    grad = np.array(
        [
            (elastic.elastic_energy(theta + h * e, k) - elastic.elastic_energy(theta - h * e, k)) / (2 * h)
            for e in np.eye(9)
        ]
    )
    np.testing.assert_allclose(elastic.joint_torques(theta, k), -grad, rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(elastic.joint_torque_derivative(9, k) @ theta, elastic.joint_torques(theta, k))


@pytest.mark.parametrize("polarity", ["same", "opposite"])
def test_magnet_torques_are_m_cross_b(polarity):
    params = FilamentParams(sperm_number=2, m0_fraction=0.3, polarity=polarity, mason_number=1.7, n_links=5)
    model = FilamentModel.from_params(params)
    y = random_state(5, np.random.default_rng(2), bend=2.0)
    t = 1.1
    _, theta = geometry.unpack(y)
    b = np.array([1.0, np.sin(t), 0.0])
    sign = 1 if polarity == "same" else -1
    m_left = sign * 1.7 * 0.3 * np.array([np.cos(theta[0]), np.sin(theta[0]), 0.0])
    m_right = 1.7 * 0.7 * np.array([np.cos(theta[-1]), np.sin(theta[-1]), 0.0])
    tau = model.source_torques(t, y)
    assert tau[0] == pytest.approx(np.cross(m_left, b)[2], rel=1e-12)
    assert tau[-1] == pytest.approx(np.cross(m_right, b)[2], rel=1e-12)
    assert np.all(tau[1:-1] == 0)


# ------------------------------------------------------------------ mobility
def test_fast_path_matches_dense_reference(model_and_state):
    model, y, t = model_and_state
    fast, dense = model.rhs(t, y), model.rhs_dense(t, y)
    np.testing.assert_allclose(fast, dense, rtol=1e-10, atol=1e-10 * np.abs(dense).max())


def test_fast_path_matches_dense_with_heaving_end(model_and_state):
    model, y, t = model_and_state
    heaved = dataclasses.replace(model, left_end=HeavingEnd(0.1), sources=(), field=NoField())
    fast, dense = heaved.rhs(t, y), heaved.rhs_dense(t, y)
    np.testing.assert_allclose(fast[:2], [0.0, 0.1 * np.cos(t)], atol=1e-15)
    np.testing.assert_allclose(fast, dense, rtol=1e-10, atol=1e-10 * np.abs(dense).max())


def test_velocities_satisfy_the_seed_balances(model_and_state):
    """Seed eqs. 5-7, evaluated with the drag law's own force/torque integrals."""
    model, y, t = model_and_state
    _, theta = geometry.unpack(y)
    n = model.n_links
    vel, omega, _ = model.state_velocities(t, y)
    F, T = model.drag.link_force_torque(theta, vel[:-1], omega, 1.0 / n)
    x = geometry.nodes(y)
    tau = model.applied_torques(t, y)
    scale = np.abs(tau).max()
    np.testing.assert_allclose(F.sum(axis=0), 0.0, atol=1e-12 * scale)  # eq. 5
    for p in range(n):  # p = 0: eq. 6 about x_1; p >= 1: eq. 7 right of joint p
        r = x[p:n] - x[p]
        moment = T[p:] + r[:, 0] * F[p:, 1] - r[:, 1] * F[p:, 0]
        assert abs(moment.sum() + tau[p:].sum()) < 1e-11 * scale


def test_link_velocities_follow_the_chain(model_and_state):
    """Node velocities are the time derivative of the nodes (eq. 2), checked by finite differences."""
    model, y, t = model_and_state
    vel, _, _ = model.state_velocities(t, y)
    ydot = model.rhs(t, y)
    h = 1e-5 / np.abs(ydot).max()
    fd = (geometry.nodes(y + h * ydot) - geometry.nodes(y - h * ydot)) / (2 * h)
    np.testing.assert_allclose(vel, fd, rtol=1e-6, atol=1e-6 * np.abs(vel).max())


def test_jacobian_matches_finite_differences(model_and_state):
    model, y, t = model_and_state
    J = model.jacobian(t, y)
    h = 1e-6
    fd = np.column_stack(
        [(model.rhs_dense(t, y + h * e) - model.rhs_dense(t, y - h * e)) / (2 * h) for e in np.eye(y.size)]
    )
    np.testing.assert_allclose(J, fd, rtol=1e-5, atol=1e-6 * np.abs(J).max())
    assert np.all(J[:, :2] == 0)  # a uniform field: translation changes nothing


def test_power_of_magnets_equals_dissipation_plus_elastic_rate(model_and_state):
    model, y, t = model_and_state
    pb = model.power_balance(t, y)
    assert pb["dissipation"] > 0
    scale = pb["dissipation"] + abs(pb["elastic_rate"])
    assert pb["input"] == pytest.approx(pb["dissipation"] + pb["elastic_rate"], abs=1e-10 * scale)
    # the elastic rate is dE/dt along the computed motion (finite differences of E)
    ydot = model.rhs(t, y)
    h = 1e-5 / np.abs(ydot).max()
    k = model.spring_constant
    dE = (
        elastic.elastic_energy(geometry.unpack(y + h * ydot)[1], k)
        - elastic.elastic_energy(geometry.unpack(y - h * ydot)[1], k)
    ) / (2 * h)
    assert pb["elastic_rate"] == pytest.approx(dE, rel=1e-5, abs=1e-8 * scale)


def test_left_right_mirror_symmetry_is_exact():
    """M0 <-> 1 - M0 (same polarity) is the same system seen after relabelling s -> 1 - s and
    rotating by pi (seed §3.1). The velocities must map exactly onto each other."""
    n = 12
    rng = np.random.default_rng(5)
    y = random_state(n, rng, bend=2.0)
    t = 0.9
    a = FilamentModel.from_params(FilamentParams(sperm_number=2.0, m0_fraction=0.3, n_links=n))
    b = FilamentModel.from_params(FilamentParams(sperm_number=2.0, m0_fraction=0.7, n_links=n))
    x = geometry.nodes(y)
    _, theta = geometry.unpack(y)
    # relabel (theta -> reversed + pi) then rotate by pi (theta + pi): angles just reverse,
    # and the new left end is minus the old right end.
    y_mirror = geometry.pack(-x[-1], theta[::-1])
    vel_a, omega_a, _ = a.state_velocities(t, y)
    vel_b, omega_b, _ = b.state_velocities(t, y_mirror)
    np.testing.assert_allclose(omega_b, omega_a[::-1], rtol=1e-11, atol=1e-12)
    np.testing.assert_allclose(vel_b, -vel_a[::-1], rtol=1e-11, atol=1e-12)


def test_straight_filament_in_no_field_stays_put():
    model = FilamentModel(n_links=10, spring_constant=5.0, field=NoField())
    y = geometry.straight(10, angle=0.4, origin=(0.3, 0.2))
    assert np.all(model.rhs(0.0, y) == 0.0)


def test_drag_dissipation_is_positive_definite():
    drag = ResistiveForceTheory(2.0)
    rng = np.random.default_rng(3)
    theta = rng.standard_normal(50)
    v = rng.standard_normal((50, 2))
    w = rng.standard_normal(50)
    d = drag.link_dissipation(theta, v, w, 0.02)
    assert np.all(d > 0)
    f, T = drag.link_force_torque(theta, v, w, 0.02)
    # rate of work by the fluid on a rigid link = F.v + T omega (exact for a straight link)
    np.testing.assert_allclose(-(np.einsum("ij,ij->i", f, v) + T * w), d, rtol=1e-12)


def test_end_magnets_torque_jacobian():
    magnets = EndMagnets(left=-0.3, right=0.7)
    field_model = FilamentModel.from_params(FilamentParams(sperm_number=2, n_links=6))
    y = random_state(6, np.random.default_rng(9), bend=1.0)
    h = 1e-7
    fd = np.column_stack(
        [
            (
                magnets.torques(0.5, y + h * e, field_model.field)
                - magnets.torques(0.5, y - h * e, field_model.field)
            )
            / (2 * h)
            for e in np.eye(8)
        ]
    )
    np.testing.assert_allclose(magnets.torque_jacobian(0.5, y, field_model.field), fd, atol=1e-8)


def test_public_mobility_jacobian_matches_the_model_kernel(model_and_state):
    """``mobility.fast_jacobian`` with the numpy spring derivative equals the model's fused
    kernel, whose spring derivative is a separate compiled loop."""
    from magfil.model import mobility

    model, y, t = model_and_state
    _, theta = geometry.unpack(y)
    dtau = model.source_torque_jacobian(t, y)
    dtau[:, 2:] += elastic.joint_torque_derivative(model.n_links, model.spring_constant)
    J = mobility.fast_jacobian(
        theta, model.drag.xi_perp, model.drag.xi_par, model.applied_torques(t, y), dtau
    )
    np.testing.assert_allclose(J, model.jacobian(t, y), rtol=1e-12, atol=1e-12 * np.abs(J).max())
