"""The non-local slender body (magfil.model.sbt) against independent truths.

* the compiled mobility against a literal double quadrature of the regularised Stokeslet;
* the regularisation delta = sqrt(e) a against Keller-Rubinow's local operator;
* a rigid straight rod against the slender-cylinder asymptotics (Batchelor 1970, Cox 1970);
* two distant rods: the pair's resistance tends to the isolated rods' plus the Stokeslet
  interaction (first reflection), the error falling as 1 / d**2;
* the joint-force solve against the dense solve of seed eqs. 5-7 on R = A^T M^-1 A;
* the power balance; D's convergence in N; the Newton matrices; inputs and the CLI.
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
from scipy.integrate import quad

from magfil import cli
from magfil.errors import InputError
from magfil.groups import viscosity_over_xi_perp
from magfil.model import FilamentModel, HeavingEnd, NoField, geometry
from magfil.model import sbt_kernels as kern
from magfil.model.sbt import (
    REGULARISATION,
    SlenderBody,
    closest_approach,
    max_links,
    reference_mobility,
    slender_drag_ratio,
)
from magfil.params import FilamentParams
from magfil.simulation import simulate

RNG = np.random.default_rng(20261214)


def _wavy(n: int, spread: float = 0.4) -> np.ndarray:
    return np.cumsum(RNG.normal(0.0, spread, n))


# ------------------------------------------------------------------ the mobility itself
@pytest.mark.parametrize(("n", "eps"), [(5, 0.05), (6, 0.01), (16, 0.02), (40, 0.02)])
def test_mobility_matches_literal_quadrature(n, eps):
    """Closed-form inner integrals, panels, far-field Gauss and the symmetry fill-in against
    a brute-force double Gauss rule of the kernel (near pairs at N = 5, 6; far at 16)."""
    theta = _wavy(n)
    fast = SlenderBody(eps).mobility(theta)
    ref = reference_mobility(theta, eps)
    assert np.abs(fast - ref).max() < 1e-6 * np.abs(ref).max()


def test_mobility_is_symmetric_positive_when_links_are_shorter_than_the_blob():
    """N = 100 at eps = 0.01: links (0.01) shorter than delta (0.0165); Keller-Rubinow's
    unregularised operator is indefinite at that scale, the regularised one is not."""
    M = SlenderBody(0.01).mobility(_wavy(100, 0.1))
    assert np.array_equal(M, M.T)
    assert np.linalg.eigvalsh(M).min() > 0


def test_regularisation_reproduces_keller_rubinow_local_operator():
    """int S_delta over a line A = B = 1/2 either side: across ln(4AB/delta^2) + 2 must be
    L + 1 and along 2 ln(4AB/delta^2) must be 2L - 2, L = ln(4AB/a^2) (Keller & Rubinow
    1976), when delta = sqrt(e) a (eq. R1); checked by scipy.quad on the kernel."""
    a = 1e-4
    delta = REGULARISATION * a
    across = quad(
        lambda x: (x * x + 2 * delta**2) / (x * x + delta**2) ** 1.5, -0.5, 0.5, points=[0], limit=200
    )[0]
    along = quad(
        lambda x: (2 * x * x + 2 * delta**2) / (x * x + delta**2) ** 1.5, -0.5, 0.5, points=[0], limit=200
    )[0]
    big_l = math.log(4 * 0.25 / a**2)
    assert across == pytest.approx(big_l + 1, rel=1e-6)
    assert along == pytest.approx(2 * big_l - 2, rel=1e-6)


def _rigid_rod_resistance(n: int, eps: float) -> np.ndarray:
    """``(3, 3)`` resistance of a straight rod along x to (U_x, U_y, Omega about its centre),
    divided by mu (so in units of mu L, mu L, mu L**3)."""
    R = SlenderBody(eps).resistance(np.zeros(n))
    x = np.arange(n) / n - 0.5  # left nodes relative to the centre
    B = np.zeros((n, 3, 3))
    B[:, 0, 0] = B[:, 1, 1] = B[:, 2, 2] = 1.0
    B[:, 1, 2] = x  # v_i = U + Omega z x (x_i - c)
    B = B.reshape(3 * n, 3)
    return B.T @ R @ B / viscosity_over_xi_perp(1.0 / eps)


def test_rigid_rod_against_slender_cylinder_asymptotics():
    """Along 2 pi/(ln(L/a) + ln2 - 3/2), across 4 pi/(ln(L/a) + ln2 - 1/2), rotation
    pi/(3 (ln(L/a) + ln2 - 11/6)) (Batchelor 1970; Cox 1970). These are exact to
    O(1/ln(L/a)^2) relative: the error times ln^2 must stay bounded and the error fall."""
    errors = []
    for eps in (1e-3, 1e-4, 1e-6):
        lg = math.log(1 / eps)
        exact = (
            2 * math.pi / (lg + math.log(2) - 1.5),
            4 * math.pi / (lg + math.log(2) - 0.5),
            math.pi / (3 * (lg + math.log(2) - 11 / 6)),
        )
        R = _rigid_rod_resistance(24, eps)
        err = np.array([R[k, k] / exact[k] - 1 for k in range(3)])
        assert np.abs(R[0, 2]) < 1e-9 and np.abs(R[0, 1]) < 1e-9  # symmetry of a straight rod
        assert np.all(np.abs(err) * lg**2 < 0.8), (eps, err)
        errors.append(np.abs(err))
    assert np.all(np.diff(np.array(errors), axis=0) < 0)
    assert errors[-1].max() < 2.5e-3


# docs/hydrodynamics.md's table: relative deviation in % (along, across, rotation), N = 24
ROD_TABLE = {
    1e-2: (1.99, 1.97, 5.10),
    1e-3: (0.67, 0.57, 1.22),
    1e-4: (0.31, 0.28, 0.54),
    1e-6: (0.11, 0.11, 0.20),
}


@pytest.mark.parametrize("eps", sorted(ROD_TABLE))
def test_rod_table_of_the_docs(eps):
    lg = math.log(1 / eps)
    exact = (
        2 * math.pi / (lg + math.log(2) - 1.5),
        4 * math.pi / (lg + math.log(2) - 0.5),
        math.pi / (3 * (lg + math.log(2) - 11 / 6)),
    )
    R = _rigid_rod_resistance(24, eps)
    for k in range(3):
        assert 100 * (R[k, k] / exact[k] - 1) == pytest.approx(ROD_TABLE[eps][k], abs=0.006)


def _rod_pair_resistance(d: float, n: int = 10, eps: float = 0.005) -> tuple[np.ndarray, np.ndarray]:
    """Two rods of length 1/2 along x, the second ``d`` above the first: the pair's rigid
    ``(6, 6)`` resistance and one isolated rod's ``(3, 3)``, by the segment kernel."""
    ell = 0.5 / n
    xs = np.concatenate([np.arange(n) * ell, np.arange(n) * ell])
    ys = np.concatenate([np.zeros(n), np.full(n, d)])
    th = np.zeros(2 * n)
    delta, inv8 = REGULARISATION * eps, 1.0
    M = kern.segments_mobility(xs, ys, th, ell, delta, inv8, np.empty((6 * n, 6 * n)))
    B = np.zeros((2 * n, 3, 6))
    for k in range(2):
        rel = (np.arange(n) + 0.5) * ell - 0.25  # centre of each link relative to the rod's
        B[k * n : (k + 1) * n, 0, 3 * k] = 1
        B[k * n : (k + 1) * n, 1, 3 * k + 1] = 1
        B[k * n : (k + 1) * n, 1, 3 * k + 2] = rel
        B[k * n : (k + 1) * n, 2, 3 * k + 2] = 1
    B = B.reshape(6 * n, 6)
    pair = B.T @ np.linalg.solve(M, B)
    single = B[: 3 * n, :3].T @ np.linalg.solve(M[: 3 * n, : 3 * n], B[: 3 * n, :3])
    return pair, single


def test_distant_parts_tend_to_local_drag_plus_stokeslet_interaction():
    """R_pair -> [[R0, -R0 G R0], [-R0 G R0, R0]] with G the Stokeslet between the rod
    centres (I/d + d d/d^3)/(8 pi mu): first reflection; the error falls as 1/d^2."""
    errs_off, errs_diag = [], []
    for d in (2.0, 4.0, 8.0, 16.0):
        pair, r0 = _rod_pair_resistance(d)
        G = np.zeros((3, 3))
        G[:2, :2] = (np.eye(2) + np.outer([0, 1], [0, 1])) / d  # 8 pi mu = 1 (inv8 = 1)
        predicted = -r0 @ G @ r0
        errs_off.append(np.abs(pair[:2, 3:5] - predicted[:2, :2]).max() / np.abs(predicted[:2, :2]).max())
        errs_diag.append(np.abs(pair[:3, :3] - r0).max() / np.abs(r0).max())
    ratios = np.array(errs_off[:-1]) / np.array(errs_off[1:])
    assert np.all((ratios > 3.0) & (ratios < 5.5)), (errs_off, ratios)  # ~ 1/d^2
    assert errs_off[-1] < 2e-3 and errs_diag[-1] < 1e-4
    assert np.all(np.diff(errs_diag) < 0)


# ------------------------------------------------------------------ the balance solve
def _sbt_model(n: int, eps: float = 0.02, **kw) -> FilamentModel:
    p = FilamentParams(
        sperm_number=2.3,
        m0_fraction=0.05,
        polarity="opposite",
        n_links=n,
        hydrodynamics="sbt",
        slenderness=eps,
        **kw,
    )
    return FilamentModel.from_params(p)


@pytest.mark.parametrize("heaving", [False, True])
def test_joint_force_solve_matches_dense_equations(heaving):
    """The joint-force solve (no inverse of M) against seed eqs. 5-7 on R = A^T M^-1 A."""
    model = _sbt_model(12)
    if heaving:
        model = dataclasses.replace(model, left_end=HeavingEnd(amplitude=0.1))
    y = np.concatenate([[0.1, -0.2], _wavy(12)])
    fast, dense = model.rhs(0.7, y), model.rhs_dense(0.7, y)
    assert np.abs(fast - dense).max() < 1e-10 * np.abs(dense).max()


def test_power_balance_of_the_fast_solve():
    """Magnetic power = dissipation (q . R q, R from the dense resistance) + elastic rate,
    with the velocities of the compiled solve, at states of a run and a wavy one."""
    model = _sbt_model(10)
    states = simulate(model_params(model), periods=2, samples_per_period=4, model=model).states[3::2]
    for y in [*states, np.concatenate([[0, 0], _wavy(10)])]:
        v1, omega = geometry.unpack(model.rhs(1.0, y))
        theta = geometry.unpack(y)[1]
        vel = (
            v1
            + np.concatenate([[[0, 0]], np.cumsum(omega[:, None] * geometry.normals(theta) / 10, axis=0)])[
                :-1
            ]
        )
        q = np.concatenate([vel, omega[:, None]], axis=1).ravel()
        dissipation = q @ model.drag.resistance(theta) @ q
        magnetic = model.source_torques(1.0, y) @ omega
        elastic = model.spring_constant * np.diff(theta) @ np.diff(omega)
        assert magnetic == pytest.approx(dissipation + elastic, rel=1e-9, abs=1e-12)
        pb = model.power_balance(1.0, y)
        assert pb["input"] == pytest.approx(pb["dissipation"] + pb["elastic_rate"], rel=1e-9, abs=1e-12)


def model_params(model: FilamentModel) -> FilamentParams:
    return FilamentParams(
        sperm_number=(model.n_links / model.spring_constant) ** 0.25,
        m0_fraction=0.05,
        polarity="opposite",
        n_links=model.n_links,
        hydrodynamics="sbt",
        slenderness=model.drag.slenderness,
    )


def test_frozen_newton_matrix_is_the_stiff_part_of_the_jacobian():
    """The frozen matrix leaves out only the shape derivative of the hydrodynamics, which
    multiplies the velocities: at rest (straight, no field) it is the exact Jacobian; on
    a run, where velocities are O(1) and the stiffness O(N / Sp^4), a small share of it."""
    model = _sbt_model(10)
    rest = dataclasses.replace(model, field=NoField())
    y = geometry.straight(10)
    exact = dataclasses.replace(rest, drag=SlenderBody(0.02, "difference")).jacobian(0.3, y)
    assert np.abs(rest.jacobian(0.3, y) - exact).max() < 1e-6 * np.abs(exact).max()
    run = simulate(model_params(model), periods=2, samples_per_period=4, model=model)
    diff = dataclasses.replace(model, drag=SlenderBody(0.02, "difference"))
    for t, y in zip(run.times[4::2], run.states[4::2], strict=True):
        Jf, Jd = model.jacobian(t, y), diff.jacobian(t, y)
        assert np.abs(Jf - Jd).max() < 0.02 * np.abs(Jd).max()
        # ... and it is the frozen matrix the model uses, not differences again
        assert np.abs(Jf - Jd).max() > 1e-7 * np.abs(Jd).max()


def test_newton_matrices_give_the_same_d_with_less_work():
    model = _sbt_model(10)
    p = model_params(model)
    frozen = simulate(p, periods=3, model=model)
    diff = simulate(p, periods=3, model=dataclasses.replace(model, drag=SlenderBody(0.02, "difference")))
    assert frozen.displacement_per_cycle() == pytest.approx(diff.displacement_per_cycle(), abs=2e-6)
    assert frozen.nfev < diff.nfev + 2 * 12 * diff.njev


@pytest.mark.slow
def test_d_converges_in_n():
    """D at N = 10, 20, 40 (eps = 1/100): successive differences shrink at least 2x."""
    ds = []
    for n in (10, 20, 40):
        p = FilamentParams(sperm_number=2.3, n_links=n, hydrodynamics="sbt", slenderness=0.01)
        ds.append(simulate(p, periods=4).displacement_per_cycle())
    assert abs(ds[2] - ds[1]) < 0.5 * abs(ds[1] - ds[0])


@pytest.mark.slow
def test_d_tends_to_rft_of_the_slenderness_as_one_over_log():
    """Slender-body theory is RFT plus O(1/ln(1/eps)): D_sbt / D_rft(gamma(eps)) - 1 times
    ln(1/eps) stays O(1) (measured 3.18, 2.81, 2.71, 2.62 at eps = 1e-2, 1e-3, 1e-4, 1e-6)
    while the difference itself falls (Sp = 1.1, M0 = 0, N = 20, 6 periods)."""
    scaled, rel = [], []
    for eps in (1e-2, 1e-4, 1e-6):
        sbt = FilamentParams(sperm_number=1.1, n_links=20, hydrodynamics="sbt", slenderness=eps)
        rft = FilamentParams(sperm_number=1.1, n_links=20, drag_ratio=slender_drag_ratio(eps))
        d_s = simulate(sbt, periods=6, samples_per_period=8).displacement_per_cycle()
        d_r = simulate(rft, periods=6, samples_per_period=8).displacement_per_cycle()
        rel.append(d_s / d_r - 1)
        scaled.append(rel[-1] * math.log(1 / eps))
    assert np.all(np.diff(rel) < 0) and rel[-1] < 0.25
    assert np.all((np.array(scaled) > 2.0) & (np.array(scaled) < 3.5)) and np.all(np.diff(scaled) < 0)


# ------------------------------------------------------------------ contact, inputs, CLI
def test_closest_approach_and_contact_warning():
    n = 40
    assert closest_approach(geometry.straight(n), 0.1) == pytest.approx(0.1, rel=1e-9)
    # a hairpin: 19 links along +x, two up (2 l = 0.05), 19 back
    theta = np.concatenate([np.zeros(19), np.full(2, np.pi / 2), np.full(19, np.pi)])
    hairpin = geometry.pack(np.zeros(2), theta)
    assert closest_approach(hairpin, 0.1) == pytest.approx(0.05, rel=1e-9)
    with pytest.warns(RuntimeWarning, match="radii"):
        report = SlenderBody(0.02).run_report(hairpin[None, :])  # 0.05 L = 2.5 radii
    assert report["min_self_distance"] == pytest.approx(0.05) and "contact_warning" in report
    assert "contact_warning" not in SlenderBody(0.01).run_report(hairpin[None, :])  # 5 radii
    # a smooth filament does not warn however thick: non-adjacent is 8 radii apart
    for eps in (0.01, 1 / 30, 0.1):
        bent = geometry.pack(np.zeros(2), np.linspace(0, np.pi, 20))  # a half circle
        assert "contact_warning" not in SlenderBody(eps).run_report(bent[None, :])


def test_links_shorter_than_half_the_blob_are_refused():
    assert max_links(0.01) == 121 and max_links(1 / 30) == 36
    FilamentParams(sperm_number=2, hydrodynamics="sbt", slenderness=0.01, n_links=121)
    with pytest.raises(InputError, match="n_links = 122"):
        FilamentParams(sperm_number=2, hydrodynamics="sbt", slenderness=0.01, n_links=122)
    with pytest.raises(InputError, match="at most 36"):
        SlenderBody(1 / 30).mobility_solve(np.zeros(40), np.zeros(40))


def test_inputs():
    assert (
        FilamentParams(sperm_number=2).to_dict() == FilamentParams(sperm_number=2, slenderness=0.01).to_dict()
    )
    assert "hydrodynamics" not in FilamentParams(sperm_number=2).to_dict()
    p = FilamentParams(sperm_number=2, hydrodynamics="sbt", slenderness=0.02, n_links=20)
    assert FilamentParams.from_dict(p.to_dict()) == p
    for bad, match in [
        ({"hydrodynamics": "stokes"}, "hydrodynamics"),
        ({"hydrodynamics": "sbt", "slenderness": 0.5}, "slenderness"),
        ({"hydrodynamics": "sbt", "drag_ratio": 1.6}, "drag_ratio"),
        ({"hydrodynamics": "sbt", "head_radius": 0.05}, "head_radius"),
    ]:
        with pytest.raises(InputError, match=match):
            FilamentParams(sperm_number=2, **bad)
    with pytest.raises(InputError, match="non-local"):
        SlenderBody().link_blocks(np.zeros(3))
    assert slender_drag_ratio(0.01) == pytest.approx(2 * (math.log(100) - 0.5) / (math.log(100) + 0.5))
    assert (round(slender_drag_ratio(0.01), 3), round(slender_drag_ratio(1 / 30), 3)) == (
        1.608,
        1.487,
    )  # model.md


def test_cli_run_json(capsys):
    argv = ["run", "--hydro", "sbt", "--sp", "2.3", "--m0", "0.05", "--polarity", "opposite"]
    assert cli.main([*argv, "--links", "8", "--periods", "2", "--samples", "4", "--json"]) == 0
    payload = json.loads(capsys.readouterr().out)
    assert payload["hydrodynamics"] == "sbt" and payload["slenderness"] == 0.01
    assert (
        math.isfinite(payload["D"]) and 0 < payload["min_self_distance"] <= 1 / 8 + 1e-12
    )  # links of 1/8 here
    assert cli.main(["run", "--hydro", "sbt", "--sp", "2", "--slenderness", "0.3"]) == 2
    err = capsys.readouterr().err
    assert "slenderness" in err and "Traceback" not in err


def test_sweep_config_takes_the_hydrodynamics():
    from magfil.sweep.config import SweepConfig

    config = SweepConfig.from_dict(
        {
            "name": "sbt",
            "periods": 2,
            "grid": {"sperm_number": [2.0, 2.5], "slenderness": [0.01, 1 / 30]},
            "fixed": {"n_links": 6, "hydrodynamics": "sbt"},
        }
    )
    points = config.points()
    assert len(points) == 4 and {p.params.hydrodynamics for p in points} == {"sbt"}
    assert {p.params.slenderness for p in points} == {0.01, 1 / 30}
    with pytest.raises(InputError, match="slenderness"):
        SweepConfig.from_dict({"name": "x", "grid": {"sperm_number": [2.0]}, "fixed": {"slenderness": 2.0}})


def test_orbit_system_uses_an_exact_derivative():
    """Shooting integrates the variational equations: the slender body's orbit system must
    not use the approximate (frozen) Newton matrix."""
    from magfil.orbit.gait import filament_system

    p = FilamentParams(sperm_number=2.0, n_links=6, hydrodynamics="sbt")
    system = filament_system(p)
    y = np.concatenate([[0, 0], 0.2 * np.sin(np.arange(6.0))])
    diff = dataclasses.replace(FilamentModel.from_params(p), drag=SlenderBody(0.01, "difference"))
    assert np.array_equal(system.jacobian(0.4, y), diff.jacobian(0.4, y))


def test_pruned_closest_approach_equals_every_pair_checked():
    """The pruning (warm start, skip far pairs) must not change the minimum."""
    rng = np.random.default_rng(3)
    n, min_arc = 40, 0.1
    states = np.zeros((30, n + 2))
    for t in range(30):  # curled shapes: a spiral of random pitch, with noise
        states[t, 2:] = rng.uniform(4.0, 9.0) * np.linspace(0.0, 1.0, n) + 0.2 * rng.standard_normal(n)
    ell = 1.0 / n
    brute = np.empty(30)
    for t, y in enumerate(states):
        x = np.concatenate([[0.0], np.cumsum(ell * np.cos(y[2:]))])
        z = np.concatenate([[0.0], np.cumsum(ell * np.sin(y[2:]))])
        best = np.inf
        for k in range(n + 1):
            for j in range(n):
                if max(j - k, k - j - 1) * ell < min_arc - 1e-12:
                    continue
                ex, ey = x[j + 1] - x[j], z[j + 1] - z[j]
                u = min(1.0, max(0.0, ((x[k] - x[j]) * ex + (z[k] - z[j]) * ey) / ell**2))
                best = min(best, math.hypot(x[k] - x[j] - u * ex, z[k] - z[j] - u * ey))
        brute[t] = best
    np.testing.assert_allclose(closest_approach(states, min_arc), brute.min(), rtol=1e-12)
    from magfil.model.sbt_kernels import min_self_distance

    np.testing.assert_allclose(min_self_distance(states, min_arc), brute, rtol=1e-12)
