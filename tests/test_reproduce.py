"""``magfil reproduce`` end to end on a tiny plan: every file, every claim line.

The tiny plan shrinks the grids, links and periods through the ``plan`` keyword,
but runs the same code path as ``magfil reproduce`` (sweeps, shape runs, thrust, figures,
claims, numerical checks, report). The real ``--quick`` run is marked slow.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

from magfil.reproduce import CLAIMS, QUICK, Evidence, evaluate, reproduce
from magfil.reproduce.claims import Compare, Rule, near

# The claims that `magfil reproduce --quick` confirms (✓), by id. A change that turns one of
# them into "partly" or ✗ fails the suite; a claim that starts to hold is added here.
QUICK_CONFIRMED = (
    "50pct antisym decay deteriorate dmax enh eps2 fig6 fwd_opt_0.05 fwd_opt_0.3 fwd_small "
    "horse_align horse_small limit local minus015 mirror_opp mirror_same monotone narrow onset "
    "opt opt_all positive rank similar stiff_limit stiff_shape stronger zero zero_only_fwd"
).split()

TINY = QUICK.scaled(
    name="tiny",
    n_links=10,
    sp_grid=(0.5, 1.0, 1.5, 2.0, 2.5, 3.5, 5.0),
    refine_points=1,
    refine_levels=1,
    fig5_sp=(1.0, 2.5),
    thrust_sp=(1.0, 3.0, 6.0),
    thrust_conv_sp=(3.0,),
    thrust_eps=(0.1, 0.05, 0.02),
    mirror_sp_same=(2.5,),
    mirror_sp_opposite=(2.0,),
    stiff_sp=(0.3, 0.5),
    check_links=12,
    max_probes=1,
    periods=4,
    shape_periods=2,
    shape_samples=12,
    shape_instants=3,
    thrust_links=10,
    thrust_periods=3,
    movies=False,
)

FIGURES = ("fig3", "fig4", "fig5", "fig6")
DATA = ("fig3a", "fig3_shapes", "fig4a", "fig4_shapes", "fig5_shapes", "fig6", "checks", "stiff")


def _claim_rows(text: str) -> list[str]:
    section = text.split("## Claims of", 1)[1].split("\n## ", 1)[0]
    return [line for line in section.splitlines() if re.match(r"^\| \d+ \|", line)]


def _check_folder(out, report):
    assert report == out / "REPRODUCTION.md"
    for stem in FIGURES:
        for ext in ("png", "pdf"):
            path = out / f"{stem}.{ext}"
            assert path.is_file() and path.stat().st_size > 1000, path
    for stem in DATA:
        path = out / f"{stem}.nc"
        assert path.is_file() and path.stat().st_size > 0, path
    text = report.read_text(encoding="utf-8")
    rows = _claim_rows(text)
    for needle in (
        "Sp ≈ 2.5",
        "D ≈ 0.1",
        "M0 = 0.5: zero net propulsion",
        "M0 = 0.7 mirrors M0 = 0.3",
        "forward optimum at Sp ≈ 2",
        "forward optimum at Sp ≈ 1",
        "slight enhancement",
        "D ≈ −0.15",
        "50 %",
        "forward → backward → horseshoe",
        "only the horseshoe mode",
        "turns by ≈ 180°",
        "D → 0 as Sp → 0",
        "Fig. 6",
        "falls monotonically",
    ):
        assert sum(needle in r for r in rows) == 1, needle
    for r in rows:
        assert r.rstrip(" |").split("|")[-1].strip() in ("✓", "✗", "partly", "n/a"), r
    assert "total wall time" in text and "magfil reproduce" in text
    explorer = out / "explorer.html"
    assert explorer.is_file() and "Bokeh" in explorer.read_text(encoding="utf-8")[:200_000]
    assert "[explorer.html](explorer.html)" in text
    return rows


def test_tiny_reproduce_writes_every_file_and_claim(tmp_path):
    out = tmp_path / "repro"
    report = reproduce(out, workers=1, movies=False, plan=TINY)
    rows = _check_folder(out, report)
    assert len(rows) >= 30
    claims = (out / "claims.json").read_text(encoding="utf-8")
    # Resumable: the sweep stores are reused, and the report is regenerated identically in shape.
    # On two workers the stages run side by side (Runs.together): the same claims, word for word.
    again = reproduce(out, workers=2, movies=False, plan=TINY)
    assert len(_claim_rows(again.read_text(encoding="utf-8"))) == len(rows)
    assert (out / "claims.json").read_text(encoding="utf-8") == claims


@pytest.fixture(scope="module")
def quick_claims(tmp_path_factory):
    """The claims of the real --quick plan (about a minute on 2 cores; no movies)."""
    out = tmp_path_factory.mktemp("quick")
    report = reproduce(out, quick=True, movies=False)
    return report, json.loads((out / "claims.json").read_text(encoding="utf-8"))


def test_the_quick_plan_confirms_every_claim_it_confirmed(quick_claims):
    report, claims = quick_claims
    verdicts = {c["id"]: c["verdict"] for c in claims}
    assert len(verdicts) == len(claims), "claim ids must be unique"
    turned = {cid: verdicts.get(cid, "missing") for cid in QUICK_CONFIRMED if verdicts.get(cid) != "✓"}
    assert not turned, f"claims that no longer hold in the --quick plan: {turned}"
    # The report's table says the same as claims.json.
    rows = _claim_rows(report.read_text(encoding="utf-8"))
    assert [r.split("|")[2].strip().strip("`") for r in rows] == [c["id"] for c in claims]
    assert [r.rstrip(" |").split("|")[-1].strip() for r in rows] == [c["verdict"] for c in claims]


@pytest.mark.slow
def test_quick_reproduce_cli(tmp_path):
    out = tmp_path / "quick"
    done = subprocess.run(
        [sys.executable, "-m", "magfil.cli", "reproduce", "--quick", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    rows = _check_folder(out, out / "REPRODUCTION.md")
    assert not any(r.rstrip(" |").endswith("n/a") for r in rows)
    assert any((out / "movies").glob("*.gif"))


COMMITTED = Path(__file__).resolve().parents[1] / "docs" / "reproduction"


def test_the_claim_table_gives_the_committed_verdicts_from_the_committed_data():
    """The declarative table, applied to the committed full run's NetCDF files, says what its claims.json says."""
    committed = json.loads((COMMITTED / "claims.json").read_text(encoding="utf-8"))
    claims = evaluate(Evidence.from_folder(COMMITTED))
    assert [c.id for c in claims] == [c["id"] for c in committed] == [s.id for s in CLAIMS]
    for got, ref in zip(claims, committed, strict=True):
        assert (got.verdict, got.ours, got.paper, got.section) == (
            ref["verdict"],
            ref["ours"],
            ref["paper"],
            ref["section"],
        ), got.id


def test_a_stricter_rule_changes_the_verdict():
    """The rules are what decides: tighten one and the claim stops holding."""
    ev = Evidence.from_folder(COMMITTED)
    spec = next(s for s in CLAIMS if s.id == "opt")
    assert evaluate(ev, (spec,))[0].verdict == "✓"
    strict = type(spec)(spec.id, spec.section, spec.paper, spec.quantity, Rule((near("Sp*", 2.5, 0.01),)))
    assert evaluate(ev, (strict,))[0].verdict == "✗"


@pytest.mark.parametrize(
    "test, values, passed",
    [
        (Compare("x", "<", 1.0), {"x": 0.5}, True),
        (Compare("x", "<", "y"), {"x": 2.0, "y": 1.0}, False),
        (Compare("x", ">", 0.0), {"x": [1.0, -1.0]}, False),
        (Compare("x", ">", 0.0, every=False), {"x": [1.0, -1.0]}, True),
        (near("x", -0.15, 0.02), {"x": -0.14}, True),
        (near("x", -0.15, 0.02), {"x": -0.12}, False),
        (Compare("m", "==", "forward"), {"m": ["forward", "forward"]}, True),
        (Compare("x", "<", 1.0), {"x": float("nan")}, False),
    ],
)
def test_rule_comparisons(test, values, passed):
    assert test(values) is passed


def test_rule_verdicts():
    rule = Rule((Compare("x", "<", 1.0),), (Compare("x", "<", 2.0),))
    assert [rule.verdict({"x": v}) for v in (0.5, 1.5, 2.5)] == ["✓", "partly", "✗"]
    assert Rule((Compare("x", "<", 1.0),)).verdict({"x": 1.5}) == "✗"


def test_without_a_left_magnet_polarity_means_nothing():
    """Why the reproduction computes M0 = 0 once for both polarities: the runs agree bit for bit."""
    from magfil import FilamentParams, simulate

    runs = [
        simulate(FilamentParams(sperm_number=2.5, m0_fraction=0.0, polarity=pol, n_links=10), periods=2)
        for pol in ("same", "opposite")
    ]
    assert (runs[0].states == runs[1].states).all()
    flipped = simulate(
        FilamentParams(sperm_number=2.5, m0_fraction=0.05, polarity="opposite", n_links=10), periods=2
    )
    assert not (flipped.states == runs[1].states).all()


def test_runs_map_runs_equal_tasks_once_costliest_first_and_keeps_the_order(tmp_path):
    from magfil.reproduce.runs import Runs

    runs = Runs(tmp_path, TINY, workers=1)
    calls = []

    def fn(t):
        calls.append(t)
        return 10 * t

    assert runs.map(fn, [3, 1, 3, 2, 1], cost=[1, 5, 1, 2, 5], dedupe=True) == [30, 10, 30, 20, 10]
    assert calls == [1, 2, 3]  # each distinct task once, the costliest first
    calls.clear()
    assert runs.map(fn, [3, 3]) == [30, 30] and calls == [3, 3]  # no dedupe unless asked


def test_side_stages_share_the_pool_with_a_narrower_window(tmp_path):
    from magfil.reproduce.runs import Runs

    runs = Runs(tmp_path, TINY, workers=2)
    try:
        side = runs.beside()
        assert side.backend.executor is runs.backend.executor
        assert side.backend.max_in_flight < runs.backend.max_in_flight and not side.backend.owns
        assert runs.together(lambda: side.map(abs, [-1, -2, 3]), lambda: runs.map(abs, [-4])) == [
            [1, 2, 3],
            [4],
        ]
    finally:
        runs.close()
