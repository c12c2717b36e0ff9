"""CVODE with compiled callbacks (magfil.native) against the same CVODE through scikit-sundae."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from magfil import FilamentModel, FilamentParams, SolverOptions, native, simulate
from magfil.errors import SolverError
from magfil.integrate import integrate
from magfil.model import HeavingEnd, geometry
from magfil.model.fields import make_field
from magfil.orbit import find_orbit
from magfil.orbit.gait import ORBIT_OPTIONS, filament_system
from magfil.orbit.shooting import PeriodMap
from magfil.simulation import sample_times

pytestmark = pytest.mark.skipif(not native.available(), reason="SUNDIALS' libraries not found")


@pytest.mark.parametrize(
    "params",
    [
        FilamentParams(sperm_number=2.5, m0_fraction=0.0, n_links=40),
        FilamentParams(sperm_number=2.2, m0_fraction=0.1, polarity="opposite", n_links=70),  # magfil.dense_lu
        FilamentParams(sperm_number=3.0, m0_fraction=0.2, polarity="opposite", n_links=15, mason_number=2.0),
        FilamentParams(
            sperm_number=2.0, n_links=12, field={"kind": "oscillating", "frequency": 2.0, "phase": 0.3}
        ),
    ],
)
def test_native_run_is_the_scikit_sundae_run_step_for_step(params):
    model = FilamentModel.from_params(params)
    options = SolverOptions()
    assert native.supported(model, options, params.n_links + 2)
    t = sample_times(3, 20)
    y0 = geometry.straight(params.n_links)
    ours = native.integrate_model(model, y0, t, options)
    assert (params.n_links + 2 >= native.LU_FROM_SIZE) == (
        native._solver_slots() is not None and params.n_links == 70
    )
    ref = integrate(model.rhs, y0, t, options, jac=model.jacobian)
    assert (ours.nfev, ours.njev) == (ref.nfev, ref.njev)
    np.testing.assert_array_equal(ours.y, ref.y)


def test_unsupported_pieces_and_options_keep_scikit_sundae():
    params = FilamentParams(sperm_number=2.5, n_links=20)
    model = FilamentModel.from_params(params)
    assert not native.supported(dataclasses.replace(model, left_end=HeavingEnd(0.1)), SolverOptions(), 22)
    assert not native.supported(dataclasses.replace(model, field=make_field("rotating")), SolverOptions(), 22)
    assert not native.supported(model, SolverOptions(max_wall_seconds=10.0), 22)
    assert not native.supported(model, SolverOptions(method="BDF"), 22)
    assert not native.supported(model, SolverOptions(), 400)  # the LAPACK (or banded) sizes


def test_native_failure_is_a_solver_error_with_the_point():
    params = FilamentParams(sperm_number=2.0, n_links=10)
    with pytest.raises(SolverError, match=r"CVODE stopped at t = .*too much work.*parameters"):
        simulate(params, periods=2, options=SolverOptions(max_steps=1))


def test_the_filament_period_map_runs_compiled_and_equals_the_python_callbacks(monkeypatch):
    from magfil.orbit.gait import ORBIT_OPTIONS, filament_system
    from magfil.orbit.shooting import PeriodMap

    calls = []
    compiled = native.integrate_model
    monkeypatch.setattr(native, "integrate_model", lambda *a: calls.append(1) or compiled(*a))

    params = FilamentParams(sperm_number=3.0, m0_fraction=0.05, polarity="opposite", n_links=12)
    system = filament_system(params)
    y0 = geometry.pack(np.zeros(2), 0.3 * np.sin(np.linspace(0.0, 3.0, params.n_links)))
    fast = PeriodMap(system, ORBIT_OPTIONS)
    plain = PeriodMap(dataclasses.replace(system, integrator=None), ORBIT_OPTIONS)
    np.testing.assert_array_equal(fast.flow(y0), plain.flow(y0))
    assert (fast.work.nfev, fast.work.njev) == (plain.work.nfev, plain.work.njev) and fast.work.nfev > 0
    assert len(calls) == 1  # the fast map went through the compiled callbacks, the plain one not


# ---------------------------------------------------------------- the variational equation
def _central_monodromy(system, u, eps=1e-4):
    """The shape monodromy by central differences of plain tight periods (no variational)."""
    pmap = PeriodMap(system, SolverOptions(rtol=1e-12, atol=1e-12))
    columns = []
    for j in range(u.size):
        e = np.zeros(u.size)
        e[j] = eps
        columns.append((pmap(u + e) - pmap(u - e)) / (2 * eps))
    return np.array(columns).T


@pytest.mark.parametrize("n_links", [10, 16])
def test_compiled_variational_monodromy_equals_the_python_callbacks_and_central_differences(
    n_links, monkeypatch
):
    """N = 10: 132 unknowns, CVODE's dense Newton matrix diag(J, ..., J); N = 16: 306, past
    BANDED_FROM_SIZE, the GMRES conduit with one LU for the 17 blocks. The compiled run and
    the Python callbacks' take other steps (the products' round-off differs), so they agree
    to the integration's error (measured 1.2e-9 and 3.5e-10), and both with central
    differences of plain periods to theirs."""
    calls = []
    compiled_run = native.integrate_variational
    monkeypatch.setattr(native, "integrate_variational", lambda *a: calls.append(1) or compiled_run(*a))
    params = FilamentParams(sperm_number=5.0, n_links=n_links)  # leading multiplier ~0.6
    theta = find_orbit(params).theta
    calls.clear()
    system = filament_system(params)
    compiled = PeriodMap(system, ORBIT_OPTIONS)
    python = PeriodMap(dataclasses.replace(system, variational=None), ORBIT_OPTIONS)
    image, M = compiled.monodromy(theta)
    python_image, python_M = python.monodromy(theta)
    assert len(calls) == 1  # the compiled run served the first, not the second
    assert np.max(np.abs(M - python_M)) <= 1e-8
    assert np.max(np.abs(image - python_image)) <= 1e-8  # measured 1.3e-9 at N = 10
    assert np.max(np.abs(M - _central_monodromy(system, theta))) <= 1e-6
    assert np.max(np.abs(M)) > 0.05  # not a vanishing matrix compared
    # the Jacobians it evaluated are counted (CVODE's for the dense matrix, the conduit's own)
    assert 0.8 * python.work.njev <= compiled.work.njev <= 1.25 * python.work.njev


def test_compiled_variational_product_at_n100_equals_the_python_callbacks():
    """One direction at N = 100 (204 unknowns: the conduit), as Arnoldi's exact products."""
    params = FilamentParams(sperm_number=3.0, m0_fraction=0.05, polarity="opposite", n_links=100)
    system = filament_system(params)
    u = 0.3 * np.sin(np.linspace(0.0, 3.0, params.n_links))
    v = np.cos(np.linspace(0.0, 5.0, params.n_links))
    compiled = PeriodMap(system, ORBIT_OPTIONS).jvp(u, v)
    python = PeriodMap(dataclasses.replace(system, variational=None), ORBIT_OPTIONS).jvp(u, v)
    assert np.max(np.abs(compiled - python)) <= 1e-8 * np.max(np.abs(python))
    plain, e = PeriodMap(system, SolverOptions(rtol=1e-12, atol=1e-12)), 1e-4 / np.linalg.norm(v)
    central = (plain(u + e * v) - plain(u - e * v)) / (2 * e)
    # the differences' own error, per unit of |v| (2.2e-7 absolute, |v| = 7.1, measured)
    assert np.max(np.abs(compiled - central)) <= 1e-7 * np.linalg.norm(v)
    assert np.max(np.abs(compiled)) > 1e-5  # a product that is not lost in that error (4.6e-5)


def test_variational_equation_outside_the_compiled_pieces_keeps_the_python_callbacks():
    model = FilamentModel.from_params(FilamentParams(sperm_number=5.0, n_links=16))
    assert native.variational_supported(model, ORBIT_OPTIONS, 18 * 17)
    assert not native.variational_supported(model, ORBIT_OPTIONS.replace(method="BDF"), 18 * 17)
    # a dense matrix past LAPACK_FROM_SIZE, and the banded solver: integrate's own choices
    assert not native.variational_supported(model, ORBIT_OPTIONS.replace(linear_solver="dense"), 18 * 17)
    assert not native.variational_supported(model, ORBIT_OPTIONS.replace(linear_solver="banded"), 18 * 17)
    sbt = filament_system(FilamentParams(sperm_number=5.0, n_links=10, hydrodynamics="sbt"))
    assert sbt.variational(np.zeros(12 * 11), 11, np.array([0.0, 1.0, 2.0]), ORBIT_OPTIONS) is None


def test_compiled_variational_failure_is_a_solver_error():
    system = filament_system(FilamentParams(sperm_number=5.0, n_links=16))
    pmap = PeriodMap(system, ORBIT_OPTIONS.replace(max_steps=3))
    with pytest.raises(SolverError, match=r"CVODE stopped at t = .*too much work"):
        pmap.monodromy(0.1 * np.ones(16))


def test_conduit_callbacks_solve_each_block_then_return_the_krylov_vector_over_c():
    """The compiled conduit's contract (integrate._krylov_options): after a setup at gamma_s,
    the first preconditioner solve is (I - gamma_s J)^-1 r block by block; after jtimes has
    recorded v, the next returns v / c with c = 2 / (1 + gamma / gamma_s)."""
    import ctypes

    model = FilamentModel.from_params(FilamentParams(sperm_number=5.0, n_links=6))
    m, blocks = 8, 3
    params = native.variational_parameters(model, blocks)
    c, vp, d, i = native._CALLS, ctypes.c_void_p, ctypes.c_double, ctypes.c_int
    setup = ctypes.CFUNCTYPE(i, d, vp, vp, i, vp, d, vp)(native._variational_psetup_c.address)
    solve = ctypes.CFUNCTYPE(i, d, vp, vp, vp, vp, d, d, i, vp)(native._variational_psolve_c.address)
    jtimes = ctypes.CFUNCTYPE(i, vp, vp, d, vp, vp, vp, vp)(native._variational_jtimes_c.address)
    ctx = vp()
    assert c["ctx_create"](0, ctypes.byref(ctx)) == 0
    vectors = [c["nv_new"](m * blocks, ctx) for _ in range(3)]
    try:
        z, r, out = (np.ctypeslib.as_array(c["nv_data"](v), shape=(m * blocks,)) for v in vectors)
        rng = np.random.default_rng(2)
        z[:] = 0.0
        z[2:m] = 0.4 * rng.standard_normal(m - 2)
        r[:] = rng.standard_normal(m * blocks)
        t, gamma_s, gamma = 0.7, 0.05, 0.08
        jcur = ctypes.c_int(0)
        user = params.ctypes.data
        assert setup(t, vectors[0], None, 0, ctypes.byref(jcur), gamma_s, user) == 0 and jcur.value == 1
        assert solve(t, vectors[0], None, vectors[1], vectors[2], gamma, 0.0, 1, user) == 0
        J = model.jacobian(t, z[:m])
        for b in range(blocks):
            expected = np.linalg.solve(np.eye(m) - gamma_s * J, r[b * m : (b + 1) * m])
            np.testing.assert_allclose(out[b * m : (b + 1) * m], expected, rtol=1e-12, atol=1e-12)
        krylov = r.copy()
        assert jtimes(vectors[1], vectors[2], t, vectors[0], None, user, None) == 0
        assert not out.any()  # jtimes leaves the product zero: it is never used
        assert solve(t, vectors[0], None, vectors[2], vectors[2], gamma, 0.0, 1, user) == 0
        np.testing.assert_allclose(out, krylov * 0.5 * (1.0 + gamma / gamma_s), rtol=1e-15)
        # with jok the Jacobian of the last setup is kept and not counted again
        assert setup(t, vectors[0], None, 1, ctypes.byref(jcur), gamma, user) == 0 and jcur.value == 0
    finally:
        for v in vectors:
            c["nv_free"](v)
        c["ctx_free"](ctypes.byref(ctx))
