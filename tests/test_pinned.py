"""Pinned physics: the production path against a table made by an independent route.

``tests/data/pinned_reference.json`` was computed once by ``docs/scripts/pinned_reference.py``,
which imports nothing of magfil: the paper's eqs. (1)-(8) assembled densely, every load
written out from §2.1-2.3, integrated by scipy's Radau at rtol = atol = 1e-11, D from the
positions at 24 T and 25 T. ``tests/data/pinned_production.json`` fingerprints the production
path at the same points under :data:`~magfil.model.version.MODEL_VERSION`
(``docs/scripts/pinned_production.py``). ``docs/pinned.md`` lists the physics mutations
these tests were seen to catch.
"""

from __future__ import annotations

import json
import math
from functools import cache
from pathlib import Path

import numpy as np
import pytest

from magfil import FilamentParams, simulate
from magfil.model import FilamentModel, geometry
from magfil.model.version import MODEL_VERSION
from magfil.observables import classify_mode, end_alignment, last_cycle_angles
from magfil.params import SolverOptions

DATA = Path(__file__).parent / "data"
REFERENCE = json.loads((DATA / "pinned_reference.json").read_text())
PRODUCTION = json.loads((DATA / "pinned_production.json").read_text())
PARAM_KEYS = ("sperm_number", "m0_fraction", "polarity", "n_links", "mason_number", "drag_ratio")
DEFAULT_TOL = 1e-5  # production at its default tolerance against the reference (issue #7)
TIGHT_TOL = 5e-8  # production at rtol = atol = 1e-10 against the reference (measured: docs/pinned.md)


def _params(point) -> FilamentParams:
    return FilamentParams(**{k: point[k] for k in PARAM_KEYS})


def _id(point) -> str:
    p = point
    return f"Sp{p['sperm_number']}-M0{p['m0_fraction']}-{p['polarity']}-N{p['n_links']}-Mn{p['mason_number']}-g{p['drag_ratio']}"


@cache
def _run(index: int, tight: bool = False):
    options = SolverOptions(rtol=1e-10, atol=1e-10) if tight else SolverOptions()
    return simulate(_params(REFERENCE["points"][index]), options=options)


POINTS = list(enumerate(REFERENCE["points"]))


def test_the_table_spans_what_it_must_pin():
    pts = REFERENCE["points"]
    assert len(pts) >= 12
    assert {p["polarity"] for p in pts} == {"same", "opposite"}
    assert {0.0, 0.05, 0.1, 0.3, 0.5, 0.7} <= {p["m0_fraction"] for p in pts}
    assert {20, 100} <= {p["n_links"] for p in pts}
    assert any(p["mason_number"] != 1.0 for p in pts) and any(p["drag_ratio"] != 2.0 for p in pts)
    assert REFERENCE["rtol"] <= 1e-10 and REFERENCE["periods"] == 25
    modes = {q["mode"] for q in PRODUCTION["points"]}
    assert {"forward", "backward", "horseshoe"} <= modes
    assert [[q[k] for k in PARAM_KEYS] for q in PRODUCTION["points"]] == [
        [p[k] for k in PARAM_KEYS] for p in pts
    ]


@pytest.mark.parametrize(("index", "point"), POINTS, ids=[_id(p) for _, p in POINTS])
def test_default_D_agrees_with_the_independent_reference(index, point):
    assert abs(_run(index).displacement_per_cycle() - point["D"]) <= DEFAULT_TOL


@pytest.mark.parametrize(("index", "point"), POINTS, ids=[_id(p) for _, p in POINTS])
def test_tight_D_agrees_with_the_independent_reference_to_its_tolerance(index, point):
    # Both routes converged: what is left is the reference's own error (~1e3 x 1e-11 from
    # its position estimator) plus production's at rtol 1e-10.
    assert abs(_run(index, tight=True).displacement_per_cycle() - point["D"]) <= TIGHT_TOL


def test_the_fingerprint_belongs_to_this_model_version():
    assert PRODUCTION["model_version"] == MODEL_VERSION, (
        "tests/data/pinned_production.json was made for another MODEL_VERSION: "
        "rerun python docs/scripts/pinned_production.py"
    )


@pytest.mark.parametrize(("index", "point"), POINTS, ids=[_id(p) for _, p in POINTS])
def test_production_D_and_mode_are_those_pinned_for_this_model_version(index, point):
    pinned = PRODUCTION["points"][index]
    result = _run(index)
    moved = result.displacement_per_cycle() - pinned["D"]
    assert abs(moved) <= PRODUCTION["fingerprint_tol"], (
        f"D moved by {moved:.3g} at {_id(point)}: the physics changed. If on purpose, bump "
        "MODEL_VERSION (src/magfil/model/version.py) and rerun docs/scripts/pinned_production.py"
    )
    assert classify_mode(result) == pinned["mode"]
    assert end_alignment(last_cycle_angles(result)) == pytest.approx(pinned["end_alignment"], abs=1e-6)


# ---------------------------------------------------------------- the paper's formulas
@pytest.mark.parametrize("n", [2, 20, 100, 333])
@pytest.mark.parametrize("sp", [0.7, 2.5, 6.0])
def test_spring_constant_is_A_N_over_L(n, sp):
    # k = A N / L (seed §2.1); in units of L^3 xi_perp omega: N / Sp^4 with Sp^4 = L^4 xi omega / A.
    A = 1.0 / sp**4
    model = FilamentModel.from_params(FilamentParams(sperm_number=sp, n_links=n))
    assert model.spring_constant == pytest.approx(A * n, rel=1e-14)


@pytest.mark.parametrize("polarity", ["same", "opposite"])
@pytest.mark.parametrize(("m0", "mn"), [(0.0, 1.0), (0.3, 1.0), (0.7, 2.5), (1.0, 0.4)])
def test_the_two_moments_and_the_links_they_act_on(polarity, m0, mn):
    n = 12
    rng = np.random.default_rng(7)
    theta = rng.uniform(-np.pi, np.pi, n)
    y = geometry.pack(np.array([0.2, -0.1]), theta)
    model = FilamentModel.from_params(
        FilamentParams(sperm_number=2.0, m0_fraction=m0, polarity=polarity, mason_number=mn, n_links=n)
    )
    for t in (0.0, 0.9, 4.0):
        tau = model.source_torques(t, y)
        # m_L = m_L t(s = L), m_0 = +-m_0 t(s = 0), B = (1, sin t): T = m x B (seed §2.2)
        sign = 1.0 if polarity == "same" else -1.0
        right = mn * (1.0 - m0) * (math.cos(theta[-1]) * math.sin(t) - math.sin(theta[-1]))
        left = sign * mn * m0 * (math.cos(theta[0]) * math.sin(t) - math.sin(theta[0]))
        assert tau[-1] == pytest.approx(right, abs=1e-13)
        assert tau[0] == pytest.approx(left, abs=1e-13)
        assert np.all(tau[1:-1] == 0.0)


def test_the_default_protocol_is_D_after_24_periods_of_the_midpoint():
    # The paper's D (§3.1) is the midpoint's x(25 T) - x(24 T); with the default 25 periods
    # the default estimator must give the positions' value on the same run (equal in exact
    # arithmetic).
    index = next(i for i, p in POINTS if abs(p["D"]) > 0.05)  # a point far from stationary
    result = _run(index, tight=True)
    assert result.periods == 25
    x = result.midpoint[:, 0]
    spp = result.samples_per_period
    by_positions = x[25 * spp] - x[24 * spp]
    assert result.displacement_per_cycle() == pytest.approx(by_positions, abs=2e-8)
    # (Another cycle differs from this one by the transient left, 1e-9 to 1e-6 here: the
    # fingerprint test above, at 1e-8, is the one that sees D read off the wrong cycle.)


def test_the_midpoint_is_the_centre_of_the_filament_and_moves_at_its_velocity():
    # Straight start from the origin along +x: the centre s = 1/2 is at (1/2, 0).
    params = FilamentParams(sperm_number=2.5, m0_fraction=0.3, polarity="opposite", n_links=21)
    result = simulate(
        params, periods=2, samples_per_period=2000, options=SolverOptions(rtol=1e-10, atol=1e-10)
    )
    np.testing.assert_allclose(result.midpoint[0], [0.5, 0.0], atol=1e-15)
    nodes = result.nodes
    half = 0.5 * (nodes[:, 10] + nodes[:, 11])  # the middle of link 11 of 21 is s = 1/2
    np.testing.assert_allclose(result.midpoint, half, atol=1e-14)
    # d/dt of the sampled midpoint (central differences, h = T / 2000) is its velocity, over
    # the second period (the first instants after the straight start are faster than h).
    dt = result.times[1] - result.times[0]
    rate = (result.midpoint[2:] - result.midpoint[:-2]) / (2 * dt)
    second = slice(2000, None)
    np.testing.assert_allclose(
        rate[second], result.midpoint_velocity[1:-1][second], atol=2e-4 * np.abs(rate[second]).max()
    )
