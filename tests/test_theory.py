"""Continuum small-amplitude theory and the heaved multi-link filament (seed Appendix A).

Independent truths used here: a finite-difference solution of the same boundary value
problem, a second basis (power series) for the same closed form, the
rigid-rod, small-Sp and semi-infinite (large-Sp) analytic limits, the fourth-order
convergence of the multi-link model in ``N``, the ``eps**2`` scaling of the nonlinear
correction, and the force balance between the fluid and the driver.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy import sparse
from scipy.sparse.linalg import spsolve

from magfil import theory
from magfil.cli import main
from magfil.integrate import integrate
from magfil.model import nodes, straight
from magfil.params import SolverOptions
from magfil.theory import continuum_shape, continuum_thrust
from magfil.thrust import heaving_forces, heaving_model, heaving_thrust, heaving_thrust_curve


# ------------------------------------------------------------------ continuum shape
def _finite_difference_shape(sp: float, m: int) -> np.ndarray:
    """h'''' = -i Sp^4 h, h(0) = -i, h''(0) = h''(1) = h'''(1) = 0, on ``m + 1`` nodes.

    Second-order central differences with one ghost node left of ``s = 0`` and two right of
    ``s = 1``; the unknowns are ``h_{-1} .. h_{m+2}`` (column ``j + 1``). Returns ``(m + 1,)``.
    """
    d = 1.0 / m
    a = sparse.lil_matrix((m + 4, m + 4), dtype=complex)
    b = np.zeros(m + 4, dtype=complex)
    for row, j in enumerate(range(1, m + 1)):  # the equation at nodes 1..m
        for k, c in zip(range(-2, 3), (1.0, -4.0, 6.0, -4.0, 1.0), strict=True):
            a[row, j + k + 1] += c / d**4
        a[row, j + 1] += 1j * sp**4
    a[m, 1], b[m] = 1.0, -1j  # h(0) = -i
    for k, c in zip((-1, 0, 1), (1.0, -2.0, 1.0), strict=True):
        a[m + 1, k + 1] += c  # h''(0) = 0
        a[m + 2, m + k + 1] += c  # h''(1) = 0
    for k, c in zip((-2, -1, 1, 2), (-1.0, 2.0, -2.0, 1.0), strict=True):
        a[m + 3, m + k + 1] += c  # h'''(1) = 0
    return spsolve(a.tocsc(), b)[1 : m + 2]


@pytest.mark.parametrize("sp", [0.7, 3.0, 10.0])
def test_shape_matches_finite_difference_solution(sp):
    # Richardson extrapolation of the O(d^2) scheme on 200 and 400 intervals, at 101 nodes.
    coarse = _finite_difference_shape(sp, 200)[::2]
    fine = _finite_difference_shape(sp, 400)[::4]
    reference = (4.0 * fine - coarse) / 3.0
    h = continuum_shape(np.linspace(0.0, 1.0, 101), sp)
    assert np.max(np.abs(fine - h)) < 3e-5  # the scheme itself, before extrapolation
    assert np.max(np.abs(reference - h)) < 3e-6


@pytest.mark.parametrize("sp", [0.9, 1.3, 2.0])
def test_series_and_exponential_bases_agree(sp, monkeypatch):
    s = np.linspace(0.0, 1.0, 11)
    for p in range(4):
        exponential = continuum_shape(s, sp, derivative=p)
        monkeypatch.setattr(theory, "_SERIES_BELOW", 10.0)
        series = continuum_shape(s, sp, derivative=p)
        monkeypatch.setattr(theory, "_SERIES_BELOW", 1.0)
        assert np.allclose(series, exponential, rtol=0, atol=1e-11)


@pytest.mark.parametrize("sp", [0.5, 4.0, 20.0])
def test_shape_satisfies_equation_and_boundary_conditions(sp):
    s = np.linspace(0.0, 1.0, 17)
    h = continuum_shape(s, sp)
    h4 = continuum_shape(s, sp, derivative=4)
    assert np.allclose(h4, -1j * sp**4 * h, rtol=1e-10, atol=1e-10 * sp**4)
    assert continuum_shape(0.0, sp) == pytest.approx(-1j, abs=1e-12)
    for s_end, p in ((0.0, 2), (1.0, 2), (1.0, 3)):
        assert abs(continuum_shape(s_end, sp, derivative=p)) < 1e-11 * sp**p


def test_rigid_rod_limit_pivots_about_two_thirds():
    # Sp -> 0: a rigid rod with a torque-free pivot turns about s = 2/3 (h = -i (1 - 3s/2)).
    s = np.linspace(0.0, 1.0, 11)
    assert np.allclose(continuum_shape(s, 1e-3), -1j * (1.0 - 1.5 * s), atol=1e-10)


# ----------------------------------------------------------------- continuum thrust
@pytest.mark.parametrize("sp", [0.5, 2.0, 4.0, 12.0])
def test_thrust_boundary_form_equals_integral_of_force_density(sp):
    # F_p / eps^2 = -(1 - 1/gamma)/2 int Im[h' conj h] ds, by quadrature on a fine grid.
    x, w = np.polynomial.legendre.leggauss(200)
    s, w = 0.5 * (x + 1.0), 0.5 * w
    density = np.imag(continuum_shape(s, sp, derivative=1) * np.conj(continuum_shape(s, sp)))
    assert continuum_thrust(sp) == pytest.approx(-0.25 * w @ density, rel=1e-10)


def test_thrust_vanishes_as_sp_goes_to_zero():
    assert abs(continuum_thrust(1e-2)) < 1e-10
    assert abs(continuum_thrust(1e-3)) < 1e-14


@pytest.mark.parametrize("gamma", [2.0, 5.0])
def test_small_sp_power_law(gamma):
    sp = np.array([0.05, 0.1, 0.2, 0.3])
    f = np.array([continuum_thrust(x, drag_ratio=gamma) for x in sp])
    slope = np.polyfit(np.log(sp), np.log(f), 1)[0]
    assert slope == pytest.approx(4.0, abs=1e-3)
    # leading coefficient from the regular expansion in Sp**4 (docs/theory.md)
    assert f[0] / sp[0] ** 4 == pytest.approx(11.0 * (1.0 - 1.0 / gamma) / 6720.0, rel=1e-6)


def test_large_sp_limit_is_the_semi_infinite_filament():
    for gamma in (2.0, 3.0):
        expected = (1.0 - 1.0 / gamma) / (4.0 * math.sqrt(2.0))
        assert continuum_thrust(60.0, drag_ratio=gamma) == pytest.approx(expected, rel=1e-10)


def test_isotropic_drag_gives_no_thrust():
    assert continuum_thrust(3.0, drag_ratio=1.0) == 0.0


@pytest.mark.parametrize("bad", [0.0, -1.0, math.inf, math.nan, "3"])
def test_theory_rejects_bad_sp(bad):
    with pytest.raises(ValueError, match="^sp must"):
        continuum_thrust(bad)


# ------------------------------------------------------------ multi-link vs theory
@pytest.mark.parametrize("sp", [1.0, 3.0, 6.0])
def test_multilink_thrust_matches_theory_at_small_amplitude(sp):
    num = heaving_thrust(sp, amplitude=0.01, n_links=50, periods=10)
    assert num == pytest.approx(continuum_thrust(sp), rel=5e-3)


@pytest.mark.parametrize("sp", [2.0, 4.0])
def test_amplitude_correction_shrinks_like_eps_squared(sp):
    theory_value = continuum_thrust(sp)
    err = {eps: abs(heaving_thrust(sp, amplitude=eps) / theory_value - 1.0) for eps in (0.1, 0.02)}
    assert err[0.02] < err[0.1]
    # F_p / eps^2 = F2 + O(eps^2): a factor 5 in eps is a factor ~25 in the correction
    assert 15.0 < err[0.1] / err[0.02] < 35.0


def test_multilink_thrust_converges_at_fourth_order_in_n():
    theory_value = continuum_thrust(3.0)
    links = np.array([4, 8, 16])
    err = [abs(heaving_thrust(3.0, amplitude=1e-3, n_links=n) / theory_value - 1.0) for n in links]
    order = -np.polyfit(np.log(links), np.log(err), 1)[0]
    assert order == pytest.approx(4.0, abs=0.3)


def test_multilink_shape_follows_continuum_shape():
    sp, eps, n = 3.0, 1e-3, 50
    model = heaving_model(sp, amplitude=eps, n_links=n)
    t = np.linspace(9 * 2 * np.pi, 10 * 2 * np.pi, 17)
    options = SolverOptions(rtol=1e-9, atol=1e-9 * eps)
    res = integrate(model.rhs, straight(n), np.concatenate([[0.0], t]), options, jac=model.jacobian)
    y_nodes = nodes(res.y[1:])[..., 1]  # (T, N+1)
    h = continuum_shape(np.linspace(0.0, 1.0, n + 1), sp)
    expected = eps * np.real(h[None, :] * np.exp(1j * t)[:, None])
    assert np.max(np.abs(y_nodes - expected)) < 1e-3 * eps


def test_hydrodynamic_force_balances_driver_reaction():
    _, hydro, reaction = heaving_forces(4.0, amplitude=0.1, n_links=30, periods=4)
    assert np.allclose(hydro, -reaction, rtol=0, atol=1e-14)
    thrust_from_reaction = reaction[:, 0].mean() / 0.1**2
    assert heaving_thrust(4.0, amplitude=0.1, n_links=30, periods=4) == pytest.approx(
        thrust_from_reaction, rel=1e-12
    )


def test_thrust_curve_matches_single_calls():
    curve = heaving_thrust_curve([2.0, 3.0], amplitude=0.05, n_links=20, periods=3)
    assert curve.shape == (2,)
    assert curve[1] == pytest.approx(heaving_thrust(3.0, amplitude=0.05, n_links=20, periods=3))


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"sp": 0.0}, "sp"),
        ({"sp": -2.0}, "sp"),
        ({"amplitude": 0.0}, "amplitude"),
        ({"n_links": 1}, "n_links"),
        ({"n_links": 10.5}, "n_links"),
        ({"periods": 1}, "periods"),
        ({"drag_ratio": -1.0}, "drag_ratio"),
    ],
)
def test_heaving_thrust_rejects_bad_arguments(kwargs, name):
    args = {"sp": 3.0} | kwargs
    with pytest.raises(ValueError, match=f"^{name} must"):
        heaving_thrust(**args)


# ------------------------------------------------------------------------------ CLI
def test_cli_thrust_json(capsys):
    assert main(["thrust", "--sp", "3", "--json"]) == 0
    out = capsys.readouterr().out.strip().splitlines()
    assert len(out) == 1
    payload = json.loads(out[0])
    assert {"thrust", "theory"} <= payload.keys()
    assert payload["thrust"] == pytest.approx(payload["theory"], rel=0.05)


@pytest.mark.parametrize("argv", [["--sp", "-1"], ["--sp", "3", "--eps", "0"]])
def test_cli_thrust_bad_input(argv, capsys):
    assert main(["thrust", *argv]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert len(captured.err.strip().splitlines()) == 1
