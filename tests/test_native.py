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
