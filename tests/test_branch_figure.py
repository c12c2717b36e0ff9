"""The branch figure (magfil.figures.branches), the resumable sweep behind it and
``magfil continue --figure``."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
from types import SimpleNamespace

import numpy as np
import pytest

from magfil import FilamentParams
from magfil.orbit.hysteresis import load_sweep, save_sweep, sweep_up_down


def test_stability_runs_split_where_a_segment_changes_stability():
    """A segment is stable only if both its ends are: one unstable point dashes both of
    its segments; consecutive runs share their end point."""
    from magfil.figures.branches import stability_runs

    runs = stability_runs([True, True, False, True, True, True])
    assert [(r.start, r.stop, s) for r, s in runs] == [(0, 2, True), (1, 4, False), (3, 6, True)]
    assert stability_runs([False, False]) == [(slice(0, 2), False)]
    assert stability_runs([True]) == []


def test_draw_branches_dashes_exactly_the_unstable_part_and_marks_the_bifurcations():
    from magfil.figures.branches import draw_branches
    from magfil.figures.style import use_agg
    from magfil.orbit.hysteresis import SweepStep

    plt = use_agg()
    sp = np.linspace(1.0, 2.0, 6)
    branch = SimpleNamespace(
        parameter=sp,
        observable=sp**2,
        stable=np.array([True, True, True, False, False, False]),
        bifurcations=[SimpleNamespace(kind="branch_point", parameter=1.5, observable=2.25)],
    )
    sweep = [SweepStep("up", 1.0, 1.0, 0.0), SweepStep("down", 1.0, 1.01, 0.0)]
    fig, ax = plt.subplots()
    draw_branches(ax, [("a branch", branch)], sweep)
    drawn = [line for line in ax.lines if len(line.get_xdata()) > 1 and line.get_color() == "C0"]
    solid = [line for line in drawn if line.get_linestyle() == "-"]
    dashed = [line for line in drawn if line.get_linestyle() == "--"]
    assert [list(line.get_xdata()) for line in solid] == [list(sp[:3])]
    assert [list(line.get_xdata()) for line in dashed] == [list(sp[2:])]
    marks = [line for line in ax.lines if line.get_marker() == "s" and len(line.get_xdata()) == 1]
    assert [(m.get_xdata()[0], m.get_ydata()[0]) for m in marks] == [(1.5, 2.25)]
    labels = ax.get_legend_handles_labels()[1]
    assert {"simulate, swept up", "simulate, swept down", "a branch", "branch point"} <= set(labels)
    assert "fold" not in labels  # only the kinds that are there
    plt.close(fig)


def test_a_classified_pitchfork_is_filled_by_its_kind():
    """``magfil continue --criticality``: black for subcritical, grey for supercritical, each
    in the legend as a pitchfork of that kind; an unclassified branch point stays open."""
    from magfil.figures.branches import draw_branches
    from magfil.figures.style import use_agg

    plt = use_agg()
    sp = np.linspace(1.0, 2.0, 4)
    kinds = [("subcritical", 1.2), ("supercritical", 1.5), ("", 1.8)]
    branch = SimpleNamespace(
        parameter=sp,
        observable=sp,
        stable=np.ones(4, bool),
        bifurcations=[
            SimpleNamespace(kind="branch_point", parameter=p, observable=p, criticality=c) for c, p in kinds
        ],
    )
    fig, ax = plt.subplots()
    draw_branches(ax, [("a branch", branch)])
    marks = {
        line.get_xdata()[0]: line.get_markerfacecolor()
        for line in ax.lines
        if line.get_marker() == "s" and len(line.get_xdata()) == 1
    }
    assert marks == {1.2: "k", 1.5: "0.65", 1.8: "none"}
    labels = ax.get_legend_handles_labels()[1]
    assert {"pitchfork, subcritical", "pitchfork, supercritical", "branch point"} <= set(labels)
    plt.close(fig)


def test_a_sweep_resumed_from_its_file_gives_the_uninterrupted_sweep(tmp_path):
    """Stopped after 3 of its 4 runs and resumed from what save_sweep kept, the sweep ends
    as the one run through: each run starts from the state the previous one ended in."""
    params = FilamentParams(sperm_number=2.0, n_links=6)
    values, meta = [2.0, 3.0], {"values": [2.0, 3.0], "periods": 3}
    whole = sweep_up_down(params, values, periods=3)
    path = tmp_path / "sweep.json"

    class Stop(Exception):
        pass

    kept = []

    def on_step(step, state):
        kept.append(step)
        save_sweep(path, kept, state, meta)
        if len(kept) == 3:
            raise Stop

    with pytest.raises(Stop):
        sweep_up_down(params, values, periods=3, on_step=on_step)
    done, state = load_sweep(path, meta)
    assert len(done) == 3 and state.shape == (8,)
    resumed = sweep_up_down(params, values, periods=3, done=done, state=state)
    assert [(s.direction, s.value) for s in resumed] == [(s.direction, s.value) for s in whole]
    assert np.allclose([s.drift for s in resumed], [s.drift for s in whole], rtol=0, atol=1e-12)
    assert load_sweep(path, meta | {"periods": 4}) == ([], None)  # another sweep's file: not reused
    assert load_sweep(tmp_path / "absent.json", meta) == ([], None)


MAGFIL = shutil.which("magfil")


def cli(*args, cwd=None):
    cmd = [MAGFIL] if MAGFIL else [sys.executable, "-m", "magfil.cli"]
    return subprocess.run([*cmd, *args], capture_output=True, text=True, timeout=300, cwd=cwd)


def test_cli_continue_draws_the_branch_with_its_sweep_and_reuses_the_sweep(tmp_path):
    import matplotlib.image

    out, figure = tmp_path / "branch.nc", tmp_path / "branch.png"
    args = ("continue", "--sp", "3:3.3", "--links", "6", "--out", str(out), "--no-progress")
    args += ("--rtol", "1e-9", "--tol", "1e-7", "--step", "0.1", "--max-points", "3")
    args += ("--figure", str(figure), "--sweep-points", "3", "--sweep-periods", "4")
    first = cli(*args)
    assert first.returncode == 0, first.stderr
    assert f"figure -> {figure} (6 sweep runs of 4 periods, 6 run now, 0 from" in first.stdout
    image = matplotlib.image.imread(figure)
    assert image.ndim == 3 and image.shape[0] > 100
    kept = json.loads((tmp_path / "branch_sweep.json").read_text())
    assert [s["value"] for s in kept["steps"]] == [3.0, 3.15, 3.3, 3.3, 3.15, 3.0]
    again = cli(*args)
    assert again.returncode == 0 and "0 run now, 6 from" in again.stdout, again.stderr


@pytest.mark.parametrize(
    "extra, words",
    [
        (("--figure", "branch.gif"), "--figure branch.gif must end in one of .png, .pdf, .svg"),
        (("--figure", "b.png", "--sweep-points", "-1"), "--sweep-points"),
        (("--figure", "b.png", "--sweep-periods", "1"), "--sweep-periods"),
        (("--max-spectral-radius", "-3"), "--max-spectral-radius"),
    ],
)
def test_cli_bad_figure_options_exit_2_with_one_line_before_any_work(tmp_path, extra, words):
    out = cli("continue", "--sp", "3:3.3", "--links", "6", "--out", "b.nc", *extra, cwd=tmp_path)
    assert out.returncode == 2 and words in out.stderr and out.stderr.count("\n") == 1
    assert not (tmp_path / "b.nc").exists()


def test_cli_continue_switch_follows_the_branch_born_at_the_pitchfork_and_resumes_both(tmp_path):
    """N = 8, M0 = 0.05, opposite polarity: the symmetric gait's branch point at Sp = 2.4209
    and, off it, the asymmetric branch, which turns at a fold below it (subcritical, as at
    N = 20 and 100: docs/bifurcations.md). Each branch has its own file, and both resume."""
    from magfil.orbit.storage import load_branch

    out = tmp_path / "b.nc"
    args = ("continue", "--m0", "0.05", "--polarity", "opposite", "--sp", "2.415:2.43", "--links", "8")
    args += ("--out", str(out), "--switch", "--step", "0.1", "--no-progress")
    first = cli(*args, "--max-points", "12")
    assert first.returncode == 0, first.stderr
    points, bifurcations, meta = load_branch(out)
    (bp,) = [b for b in bifurcations if b.kind == "branch_point"]
    assert bp.parameter == pytest.approx(2.42085, abs=1e-4) and bp.eigenvector is not None
    other, other_bifs, other_meta = load_branch(tmp_path / "b_switch1.nc")
    assert other_meta["switched_at"] == {"kind": "branch_point", "sperm_number": bp.parameter}
    assert other_meta["half_period"] is False and other_meta["period_multiple"] == 1
    assert abs(other[0].parameter - bp.parameter) <= 1e-3  # it starts at the branch point ...
    assert abs(other[0].observable - bp.observable) <= 0.05
    (fold,) = [b for b in other_bifs if b.kind == "fold"]
    assert fold.parameter < bp.parameter - 1e-4  # ... and turns below it: subcritical
    assert first.stdout.count("(0 resumed)") == 2
    # a real multiplier is printed as a real number, near 1 at both
    printed = re.findall(r"^  (branch_point|fold) .* multiplier (\S+)$", first.stdout, re.M)
    assert sorted(kind for kind, _ in printed) == ["branch_point", "fold"], first.stdout
    assert all(abs(float(mu) - 1.0) <= 1e-2 for _, mu in printed), printed
    again = cli(*args, "--max-points", "13")
    assert again.returncode == 0 and again.stdout.count("(12 resumed)") == 2, again.stdout + again.stderr
    assert len(load_branch(tmp_path / "b_switch1.nc")[0]) == 13


def test_cli_continue_keeps_the_branch_and_draws_the_figure_where_a_switch_cannot_start(
    tmp_path, monkeypatch, capsys
):
    """A branch to switch to that cannot be started is one line on stderr and exit 1; the
    branch continued so far is kept, and the figure is drawn with it."""
    from magfil.cli import main
    from magfil.orbit.continuation import Continuation, ContinuationError
    from magfil.orbit.storage import load_branch

    def refuse(self, bif, amplitude=1e-2, toward=None):
        raise ContinuationError(
            f"no orbit of the other branch converged near sperm_number = {bif.parameter:g}."
        )

    monkeypatch.setattr(Continuation, "switch_branch", refuse)
    out, figure = tmp_path / "b.nc", tmp_path / "b.png"
    args = ["continue", "--m0", "0.05", "--polarity", "opposite", "--sp", "2.415:2.43", "--links", "8"]
    args += ["--out", str(out), "--switch", "--step", "0.1", "--no-progress", "--max-points", "12"]
    code = main([*args, "--figure", str(figure), "--sweep-points", "0"])
    err = capsys.readouterr().err
    assert code == 1
    assert (
        "off the branch point at Sp = 2.4208" in err and "not switched: no orbit of the other branch" in err
    )
    assert "1 of the branches to switch to could not be started" in err
    assert figure.stat().st_size > 0 and len(load_branch(out)[0]) == 12
    assert not (tmp_path / "b_switch1.nc").exists()


def test_cli_continue_from_a_guess_follows_the_gait_the_straight_start_does_not_reach(tmp_path):
    """N = 8, M0 = 0.05, opposite polarity, Sp = 2.4208: inside the bistable window (fold
    2.420666, pitchfork 2.420854) the straight start falls onto the asymmetric gait (D =
    -0.099); --guess with the symmetric gait of Sp = 2.41 continues the symmetric one (D =
    -0.1646), on G, through its pitchfork. A file of one start does not resume the other."""
    from magfil.orbit.storage import load_branch

    saved = tmp_path / "symmetric.json"
    common = ("--m0", "0.05", "--polarity", "opposite", "--links", "8")
    made = cli("orbit", "--sp", "2.41", *common, "--save", str(saved))
    assert made.returncode == 0, made.stderr
    args = ("continue", "--sp", "2.4208:2.425", *common, "--max-points", "3", "--no-progress")
    guessed = cli(*args, "--guess", str(saved), "--out", str(tmp_path / "g.nc"))
    straight = cli(*args, "--out", str(tmp_path / "s.nc"))
    assert guessed.returncode == 0 and straight.returncode == 0, guessed.stderr + straight.stderr
    g, g_bifs, g_meta = load_branch(tmp_path / "g.nc")
    s, _, s_meta = load_branch(tmp_path / "s.nc")
    assert g_meta["half_period"] and not s_meta["half_period"]  # symmetric: on G
    assert abs(g[0].observable + 0.16457) <= 1e-4 and abs(s[0].observable + 0.09904) <= 1e-4
    assert [b.kind for b in g_bifs] == ["branch_point"] and abs(g_bifs[0].parameter - 2.420854) <= 1e-5
    other = cli(*args, "--out", str(tmp_path / "g.nc"))  # the guessed file, without the guess
    assert other.returncode == 2 and "differs in guess" in other.stderr


# 50-70 s; its step through the symmetric branch is checked in the default run, independent
# of where a CPU's round-off puts the steps, from that run's three points
# (tests/test_orbit_fold.py::test_a_step_through_the_symmetric_branch_onto_the_mirror_twin_is_the_pitchfork)
@pytest.mark.slow
def test_cli_continue_from_an_asymmetric_gait_stops_at_the_pitchfork_and_switches_to_the_symmetric_one(
    tmp_path,
):
    """N = 8, M0 = 0.05, opposite polarity, down from Sp = 2.425 (the straight start's
    asymmetric gait): the branch turns at its fold (2.420666) and meets the symmetric gait at
    its pitchfork, where along the asymmetric orbits the parameter turns too. That had been
    reported as a second fold, and the branch had run on as its own mirror twin, back to its
    start. It is now the branch point the symmetric branch has there (2.42085, found from
    that side by the switch test above), the branch stops, and --switch continues the
    symmetric branch, on G, both ways: to the end of the range and back to its start."""
    from magfil.orbit.storage import load_branch

    out = tmp_path / "b.nc"
    args = ("continue", "--m0", "0.05", "--polarity", "opposite", "--sp", "2.425:2.418", "--links", "8")
    page = tmp_path / "b.html"
    done = cli(*args, "--out", str(out), "--switch", "--no-progress", "--explore", str(page))
    assert done.returncode == 0, done.stderr
    assert f"wrote {page} (the explorer of 3 branch(es))" in done.stdout and page.stat().st_size > 1e6
    points, bifurcations, meta = load_branch(out)
    assert [b.kind for b in bifurcations] == ["fold", "branch_point"], bifurcations
    fold, bp = bifurcations
    assert abs(fold.parameter - 2.420666) <= 1e-5 and bp.meets == "mirror-symmetric"
    assert bp.parameter == pytest.approx(2.42085, abs=1e-5) and abs(bp.observable + 0.16460) <= 1e-4
    assert "met the mirror-symmetric branch at its pitchfork" in done.stdout
    assert not meta["half_period"] and min(p.parameter for p in points) > 2.4205  # no twin run back
    symmetric, _, s_meta = load_branch(tmp_path / "b_switch1.nc")
    assert s_meta["half_period"] and s_meta["switched_at"]["kind"] == "branch_point"
    assert abs(symmetric[0].observable - bp.observable) <= 1e-4 and symmetric[-1].parameter == 2.418
    assert all(p.stable for p in symmetric)  # below a subcritical pitchfork the symmetric gait is stable
    # and back up from the pitchfork to the start of the range, where it is unstable
    up, _, u_meta = load_branch(tmp_path / "b_switch2.nc")
    assert u_meta["half_period"] and u_meta["toward"] == 2.425 and s_meta["toward"] == 2.418
    assert abs(up[0].observable - bp.observable) <= 1e-4 and up[-1].parameter == 2.425
    assert all(p.parameter >= bp.parameter - 1e-6 for p in up) and not any(p.stable for p in up[1:])
    assert "(the mirror-symmetric branch, towards Sp = 2.425)" in done.stdout
