"""``magfil design``: physical units -> groups (checked by hand), scaling laws, CLI errors."""

from __future__ import annotations

import json
import math
import re
import shutil
import subprocess
import sys
from types import SimpleNamespace

import numpy as np
import pytest

from magfil import cli
from magfil.design import RunSettings, design_from_inputs, frequency_sweep, solve, summarize
from magfil.design.study import sign_changes
from magfil.errors import ComputationError
from magfil.params import FilamentParams
from magfil.simulation import simulate

MAGFIL = shutil.which("magfil")

# The example of the issue and of docs/design.md.
EXAMPLE = {
    "length": "10mm",
    "radius": "0.3mm",
    "modulus": "3MPa",
    "viscosity": "10Pa*s",
    "moments": "3.4e-4 A*m^2, 3.0e-3 A*m^2",
    "polarity": "opposite",
    "field": "10mT",
    "freq": "0.05-2Hz",
}
EXAMPLE_FLAGS = [x for k, v in EXAMPLE.items() for x in ("--" + k, v)]
FAST = RunSettings(n_links=12, periods=3, workers=1)  # cheap runs: the checks are relations


def run(*args):
    cmd = [MAGFIL] if MAGFIL else [sys.executable, "-m", "magfil.cli"]
    return subprocess.run([*cmd, *args], capture_output=True, text=True, timeout=120)


def _hand_groups(f):
    """Sp and Mn of EXAMPLE at ``f`` Hz by hand, in plain SI floats (seed eq. 1 and §2.3)."""
    L, a, E, mu = 10e-3, 0.3e-3, 3e6, 10.0
    m_total, b = 3.4e-4 + 3.0e-3, 10e-3
    xi_perp = 4 * math.pi * mu / (math.log(L / a) + 0.5)  # 31.3645 Pa s
    A = E * math.pi * a**4 / 4  # 1.90852e-8 N m^2
    w = 2 * math.pi * f
    return L * (xi_perp * w / A) ** 0.25, m_total * b / (L**3 * xi_perp * w)


def test_example_groups_match_a_hand_computation():
    design = design_from_inputs(EXAMPLE)
    rows = design.groups()
    assert [r["f"] for r in rows][0::11] == [0.05, 2.0] and len(rows) == 12
    for r in rows:
        sp, mn = _hand_groups(r["f"])
        assert r["Sp"] == pytest.approx(sp, rel=1e-12) and r["Mn"] == pytest.approx(mn, rel=1e-12)
    # The numbers quoted in docs/design.md, to the digits shown there.
    assert (round(rows[0]["Sp"], 3), round(rows[-1]["Sp"], 3)) == (1.507, 3.791)
    assert (round(rows[0]["Mn"], 3), round(rows[-1]["Mn"], 4)) == (3.390, 0.0847)
    assert rows[0]["M0"] == pytest.approx(3.4e-4 / 3.34e-3)
    ln = math.log(100 / 3)  # L/a = 33.3
    assert rows[0]["gamma"] == pytest.approx(2 * (ln - 0.5) / (ln + 0.5))  # 1.5008, not 2


def test_paper_gamma_flag_and_frequency_spacing():
    paper = design_from_inputs(
        EXAMPLE | {"gamma": "paper", "freq": "1-3Hz", "points": 3, "spacing": "linear"}
    )
    assert paper.drag_ratio == 2.0 and paper.frequencies == (1.0, 2.0, 3.0)
    log = design_from_inputs(EXAMPLE | {"freq": "0.1-10Hz", "points": 3})
    assert log.frequencies == pytest.approx((0.1, 1.0, 10.0))


def test_alternative_inputs_give_the_same_groups():
    base = design_from_inputs(EXAMPLE | {"freq": "1Hz"})
    A = 3e6 * math.pi * (0.3e-3) ** 4 / 4
    other = design_from_inputs(
        {k: v for k, v in EXAMPLE.items() if k not in ("modulus", "viscosity", "moments")}
        | {
            "freq": "1000 mHz",
            "bending_stiffness": f"{A * 1e6!r} N*mm^2",  # 1 N*m^2 = 1e6 N*mm^2
            "drag": f"{base.xi_perp} Pa*s, {base.xi_par} N*s/m^2",
            # m = B_r V / mu_0: volumes that carry the same moments at B_r = 1.2 T
            "magnet_volumes": f"{3.4e-4 * 4e-7 * math.pi / 1.2 * 1e9} mm^3, {3.0e-3 * 4e-7 * math.pi / 1.2 * 1e9} mm^3",
            "remanence": "1.2 T",
        }
    )
    for key in ("Sp", "Mn", "M0", "gamma"):
        assert other.groups()[0][key] == pytest.approx(base.groups()[0][key], rel=1e-8)


def test_scaling_the_physics_as_the_groups_demand_leaves_D_unchanged():
    """L, a -> lam L, lam a; mu -> kap mu; f -> nu f; E -> kap nu E; m -> lam^3 kap nu m: same groups."""
    lam, kap, nu = 3.0, 0.2, 5.0
    base = design_from_inputs(EXAMPLE | {"freq": "0.3-1Hz", "points": 2})
    scaled = design_from_inputs(
        {
            "length": f"{10 * lam} mm",
            "radius": f"{0.3 * lam} mm",
            "modulus": f"{3 * kap * nu} MPa",
            "viscosity": f"{10 * kap} Pa*s",
            "moments": f"{3.4e-4 * lam**3 * kap * nu} A*m^2, {3.0e-3 * lam**3 * kap * nu} A*m^2",
            "polarity": "opposite",
            "field": "10 mT",
            "freq": f"{0.3 * nu}-{1 * nu} Hz",
            "points": 2,
        }
    )
    for r0, r1 in zip(base.groups(), scaled.groups(), strict=True):
        for key in ("Sp", "Mn", "M0", "gamma"):
            assert r1[key] == pytest.approx(r0[key], rel=1e-12)
    d0, d1 = frequency_sweep(base, FAST), frequency_sweep(scaled, FAST)
    np.testing.assert_allclose(d1["D"].values, d0["D"].values, rtol=1e-6, atol=1e-9)
    # U = D L f: the speed scales as lam * nu.
    np.testing.assert_allclose(d1["speed"].values, lam * nu * d0["speed"].values, rtol=1e-6)
    # Scaling the length alone changes the groups (the check above can fail).
    alone = design_from_inputs(EXAMPLE | {"freq": "0.3-1Hz", "points": 2, "length": "30mm"})
    assert alone.groups()[0]["Sp"] > 2 * base.groups()[0]["Sp"]


def test_design_point_is_the_direct_simulation():
    design = design_from_inputs(EXAMPLE | {"freq": "0.5Hz"})
    ds = frequency_sweep(design, FAST)
    g = design.groups()[0]
    params = FilamentParams(
        sperm_number=g["Sp"],
        mason_number=g["Mn"],
        m0_fraction=g["M0"],
        polarity="opposite",
        n_links=12,
        drag_ratio=g["gamma"],
    )
    D = simulate(params, periods=3, samples_per_period=48).displacement_per_cycle()
    assert float(ds["D"][0]) == pytest.approx(D, abs=1e-12)
    assert float(ds["speed"][0]) == pytest.approx(D * 0.01 * 0.5, rel=1e-12)  # U = D L f
    assert ds["shape_x"].shape == (1, 24, 33)


def test_sign_changes_interpolate_in_log_frequency():
    f = np.array([1.0, 10.0, 100.0])
    assert sign_changes(f, np.array([1.0, -1.0, -1.0])) == pytest.approx([10**0.5])
    assert sign_changes(f, np.array([1.0, 2.0, 3.0])) == []
    assert sign_changes(f, np.array([-1.0, 1.0, -3.0]), log=False) == pytest.approx([5.5, 10 + 90 / 4])


def test_summary_on_a_made_up_dataset():
    import xarray as xr

    f = np.array([0.1, 0.2, 0.4, 0.8])
    ds = xr.Dataset(
        {
            "D": ("frequency", [0.01, 0.02, -0.01, -0.03]),
            "speed": ("frequency", [1e-5, 4e-5, -4e-5, -2.4e-4]),
            "mode": ("frequency", np.array(["forward", "forward", "backward", "backward"], dtype=object)),
        },
        coords={"frequency": f},
    )
    s = summarize(ds)
    assert s["fastest_forward"]["f"] == 0.2 and s["fastest_backward"]["f"] == 0.8
    assert s["reversals"] == pytest.approx([0.2 * 2 ** (2 / 3)]) and s["reversal_brackets"] == [[0.2, 0.4]]
    # Round-off around D = 0 (magnets too weak) is no swimming and no reversal.
    still = ds.assign(
        D=("frequency", [2e-18, -3e-17, 1e-6, -5e-5]), speed=("frequency", [1e-21, -1e-20, 0, 0])
    )
    s = summarize(still)
    assert s["fastest_forward"] is None and s["fastest_backward"] is None and s["reversals"] == []


def test_solve_for_m0_meets_the_target_in_a_direct_simulation(tmp_path):
    design = design_from_inputs(EXAMPLE | {"freq": "1Hz"})
    settings = RunSettings(n_links=12, periods=3, workers=1, cache=tmp_path)
    target = -0.1e-3  # m/s, backward
    sol = solve(design, "m0", (0.0, 0.5), 1.0, target, settings)
    assert 0 < sol.value < 0.5 and sol.evaluations < 20
    g = sol.design.groups()[0]
    assert g["M0"] == pytest.approx(sol.value) and g["Mn"] == pytest.approx(design.groups()[0]["Mn"])
    params = FilamentParams(g["Sp"], g["Mn"], g["M0"], "opposite", 12, g["gamma"])
    D = simulate(params, periods=3, samples_per_period=48).displacement_per_cycle()
    # Brent stops within 1e-3 of the bracket in M0; the speed there is within a small margin of the target.
    assert D * 0.01 * 1.0 == pytest.approx(target, abs=0.02e-3)
    with pytest.raises(ValueError, match="does not reach"):
        solve(design, "m0", (0.0, 0.5), 1.0, 1.0, settings)  # 1 m/s is out of reach


def test_cli_json_out_and_figure(tmp_path, capsys):
    out, fig = tmp_path / "d.nc", tmp_path / "d.png"
    argv = ["design", *EXAMPLE_FLAGS, "--points", "3", "--links", "12", "--periods", "3", "--processes", "1"]
    argv += ["--cache", str(tmp_path / "cache"), "--json", "--out", str(out), "--figure", str(fig)]
    assert cli.main(argv) == 0
    payload = json.loads(capsys.readouterr().out)
    assert [round(r["Sp"], 3) for r in payload["rows"]] == [1.507, 2.390, 3.791]
    assert {"fastest_forward", "fastest_backward", "reversals"} <= set(payload["summary"])
    assert payload["design"]["drag_ratio"] == pytest.approx(1.5008, abs=1e-4)
    assert fig.stat().st_size > 1000
    from magfil.sweep import open_results

    ds = open_results(out)
    assert ds["speed"].attrs["units"] == "m/s" and ds.sizes["frequency"] == 3
    # A rerun reads every point from the cache: no record is rewritten.
    store = tmp_path / "cache"
    before = {p.name: p.stat().st_mtime_ns for p in store.iterdir()}
    assert len(before) == 3
    assert cli.main(argv) == 0
    assert json.loads(capsys.readouterr().out)["rows"] == payload["rows"]
    assert {p.name: p.stat().st_mtime_ns for p in store.iterdir()} == before


def test_toml_inputs_and_flags_override(tmp_path, capsys):
    toml = tmp_path / "d.toml"
    lines = [f'{k} = "{v}"' for k, v in EXAMPLE.items()] + ["points = 2"]
    toml.write_text("\n".join(lines) + "\n")
    assert cli.main(["design", "--config", str(toml), "--groups-only", "--json", "--field", "20mT"]) == 0
    payload = json.loads(capsys.readouterr().out)
    assert payload["groups"][0]["Mn"] == pytest.approx(2 * _hand_groups(0.05)[1])


def test_weak_magnets_are_told_plainly(capsys):
    argv = ["design", *EXAMPLE_FLAGS, "--moments", "1e-6 A*m^2, 1e-6 A*m^2", "--groups-only"]
    assert cli.main(argv) == 0
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "too weak to bend or move this filament" in err


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (
            ["--viscosity", "3 m"],
            "--viscosity: error" if False else "viscosity needs a unit of Pa*s, got '3 m'.",
        ),
        (["--length", "10"], "length needs a unit of m, got '10' (a bare number)."),
        (["--field", "10 furlongz"], "--field (field) needs a unit of T, got '10 furlongz'"),
        (["--freq", "2-1Hz"], "frequency range must run from low to high"),
        (["--freq", "3 rad/s"], "frequency needs a unit of Hz"),
        (["--moments", "1 A*m^2"], "moments needs two quantities"),
        (["--bending-stiffness", "1e-8 N*m^2"], "give one of --modulus or --bending-stiffness, not both."),
        (["--radius", "3mm"], "resistive force theory (seed eq. 1) needs a slender filament"),
        (["--freq", "1e-9-1Hz"], "outside the supported"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(change, message, capsys):
    flags = dict(zip(EXAMPLE_FLAGS[0::2], EXAMPLE_FLAGS[1::2], strict=True))
    flags.update(zip(change[0::2], change[1::2], strict=True))
    assert cli.main(["design", *[x for kv in flags.items() for x in kv], "--groups-only"]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err.count("\n") == 1
    assert captured.err.startswith("magfil design: error: ") and message in captured.err


def test_the_installed_script_exits_2_without_a_traceback():
    flags = dict(zip(EXAMPLE_FLAGS[0::2], EXAMPLE_FLAGS[1::2], strict=True)) | {"--viscosity": "3 m"}
    out = run("design", *[x for kv in flags.items() for x in kv])
    assert out.returncode == 2 and "Traceback" not in out.stderr
    assert out.stderr == "magfil design: error: viscosity needs a unit of Pa*s, got '3 m'.\n"


def test_missing_quantities_name_the_flag(capsys, tmp_path):
    assert (
        cli.main(["design", "--length", "10mm", "--field", "10mT", "--freq", "1Hz", "--radius", "0.3mm"]) == 2
    )
    assert "--viscosity or --drag is required" in capsys.readouterr().err
    assert cli.main(["design", "--radius", "0.3mm"]) == 2
    assert "--length is required" in capsys.readouterr().err
    bad = tmp_path / "bad.toml"
    bad.write_text('lenght = "1mm"\n')
    assert cli.main(["design", "--config", str(bad)]) == 2
    assert "unknown key 'lenght'" in capsys.readouterr().err


def test_the_toml_example_is_the_issue_example(capsys):
    from pathlib import Path

    toml = Path(__file__).resolve().parents[1] / "examples" / "design" / "issue11.toml"
    assert cli.main(["design", "--config", str(toml), "--groups-only", "--json"]) == 0
    from_file = json.loads(capsys.readouterr().out)
    assert from_file["groups"] == design_from_inputs(EXAMPLE).groups()


# ---------------------------------------------------------------- the gaits as periodic orbits
def test_gaits_refuse_a_single_frequency_and_the_solve_mode(capsys):
    from magfil.design.gaits import design_gaits
    from magfil.errors import InputError

    with pytest.raises(InputError, match="over a frequency range"):
        design_gaits(design_from_inputs(EXAMPLE | {"freq": "0.5Hz"}), 10)
    code = cli.main(
        [
            "design",
            *EXAMPLE_FLAGS,
            "--gaits",
            "--solve",
            "m0",
            "--target-speed=0.1mm/s",
            "--at",
            "1Hz",
            "--within",
            "0-0.5",
        ]
    )
    assert code == 2 and "does not combine with --solve" in capsys.readouterr().err


def test_gaits_criticality_says_which_way_the_pitchfork_opens_in_frequency(capsys, monkeypatch, tmp_path):
    """``--gaits --criticality`` (N = 6, 0.375-0.39 Hz): the pitchfork of the backward,
    mirror-symmetric gait at 0.383 Hz, classified in ln f along the design's path through
    (Sp, Mn). Independent truths: the branch itself, whose asymmetric gaits turn back at a
    fold on the side the sign of c2 gives (at 0.3874 Hz, above), with the window of two
    stable gaits between; and the same pitchfork in the dimensionless model at that
    frequency's Mn, crossed in Sp instead, of the same kind. A classification that fails is
    named among what was not traced, and the exit is 1, the results still printed. The
    explorer page names the kind where it marks the pitchfork."""
    import magfil.orbit.modemap as modemap
    from magfil.design.gaits import params_at
    from magfil.orbit.modemap import pitchfork_criticality, symmetric_test, trace_zero

    argv = ["design", *EXAMPLE_FLAGS[:-2], "--freq", "0.375-0.39Hz", "--points", "2", "--links", "6"]
    page = tmp_path / "gaits.html"
    assert (
        cli.main([*argv, "--gaits", "--criticality", "--no-progress", "--json", "--explore", str(page)]) == 0
    )
    gaits = json.loads(capsys.readouterr().out)["gaits"]
    assert "pitchfork, subcritical (c2 = +1.2" in page.read_text()  # the page's hover text
    (pitchfork,) = [t for t in gaits["transitions"] if t["kind"] == "branch_point"]
    (fold,) = [t for t in gaits["transitions"] if t["kind"] == "fold"]
    assert pitchfork["criticality"] == "subcritical" and "criticality" not in fold
    assert pitchfork["amplitude_coefficient"] * pitchfork["c2"] > 0  # a = c2 scale^2
    assert abs(pitchfork["f"] - 0.383) <= 1e-4 and abs(fold["f"] - 0.3874) <= 1e-4
    # c2 > 0: the pair lies at ln f > ln f*, where the branch's fold is; the window between
    assert pitchfork["c2"] > 3 * pitchfork["c2_error"] and fold["f"] > pitchfork["f"]
    (window,) = gaits["coexistence"]
    assert window["f"] == pytest.approx([pitchfork["f"], fold["f"]], rel=1e-9)
    # the same pitchfork at fixed Mn, crossed in Sp: the same kind
    at = params_at(design_from_inputs(EXAMPLE | {"freq": "0.383Hz"}), pitchfork["f"], 6)
    curve = trace_zero(
        symmetric_test("pitchfork", at, q_name="mason_number"),
        [at.mason_number],
        (at.sperm_number - 0.01, at.sperm_number + 0.01),
        scan_step=0.005,
    )
    assert abs(curve.p[0] - pitchfork["Sp"]) <= 1e-4
    assert pitchfork_criticality(curve.states[0]).kind == "subcritical"

    # a classification that fails: named, counted, and the command's exit 1
    from magfil.design import gaits as gaits_module

    def fails(*args, **kwargs):
        raise ComputationError("the asymmetric orbit at s = 0.005 off the pitchfork did not converge")

    monkeypatch.setattr(modemap, "located_pitchfork_criticality", fails)
    t = gaits_module.Transition("branch_point", 0.383, 2.5, 0.44, -0.08, -3e-4, 1 + 0j, "b")
    out = gaits_module.DesignGaits(n_links=6, transitions=[t])
    bif = SimpleNamespace(parameter=math.log(0.383), u=None)
    gaits_module._classify(out, {0: bif}, lambda p: None, False)
    assert out.unclassified == ["the pitchfork at f = 0.383 Hz"]
    assert out.skipped == [
        "the pitchfork at f = 0.383 Hz not classified: the asymmetric orbit at s = 0.005 off the pitchfork did not converge"
    ]
    monkeypatch.setattr(gaits_module, "design_gaits", lambda *a, **k: out)
    assert cli.main([*argv, "--periods", "3", "--gaits", "--criticality", "--no-progress"]) == 1
    printed = capsys.readouterr().out
    assert (
        "not traced: the pitchfork at f = 0.383 Hz not classified" in printed and "results (N = 6" in printed
    )
    for extra, words in (
        (["--criticality"], "--criticality classifies the gaits' pitchforks: it needs --gaits."),
        (["--gaits", "--check-spacing"], "--check-spacing is for --criticality"),
        (["--gaits", "--precise"], "--precise is for --criticality"),
    ):
        assert cli.main([*argv, *extra]) == 2
        err = capsys.readouterr().err
        assert words in err and len(err.strip().splitlines()) == 1, err


def test_the_gaits_page_shows_the_branches_in_hz_with_each_gaits_speed(tmp_path, capsys):
    """--explore (with --gaits) writes the explorer page of the continued gaits: across, f in
    Hz; each point's speed U = D L f (here by hand, L = 10 mm); each gait simulated over a
    period from its orbit, with the orbit's D. Without --gaits it is refused before any run."""
    from magfil.design.gaits import design_gaits
    from magfil.figures.explorer import design_gaits_table

    narrow = EXAMPLE | {"freq": "0.40-0.42Hz", "points": 2}
    flags = [x for k, v in narrow.items() for x in ("--" + k, str(v))]
    assert cli.main(["design", *flags, "--explore", str(tmp_path / "no.html")]) == 2
    assert "it needs --gaits" in capsys.readouterr().err and not (tmp_path / "no.html").exists()
    design = design_from_inputs(narrow)
    gaits = design_gaits(design, 6)
    ((_, branch),) = gaits.branches
    table = design_gaits_table(gaits, design)
    cols = table["columns"]
    np.testing.assert_allclose(cols["f"], np.exp(branch.parameter), rtol=1e-12)
    np.testing.assert_allclose(cols["speed_mm_s"], branch.observable * 10.0 * cols["f"], rtol=1e-12)
    assert np.max(np.abs(cols["run_D"] - cols["D"])) <= 1e-6 and table["x_log"]
    page = tmp_path / "gaits.html"
    code = cli.main(["design", *flags, "--links", "6", "--periods", "3", "--gaits", "--explore", str(page)])
    assert code == 0 and f"wrote gaits page {page}" in capsys.readouterr().out
    assert '"bifurcations"' not in page.read_text() and page.stat().st_size > 1e6


@pytest.mark.slow
def test_the_example_design_has_two_stable_gaits_over_a_window_of_frequencies(capsys, tmp_path):
    """The example at N = 10 from 0.45 to 0.6 Hz: time-stepping from straight jumps from the
    horseshoe (forward) to backward between two frequencies; as orbits, the horseshoe's
    branch turns at a fold (0.52592 Hz) and meets the symmetric, backward gait at its
    pitchfork (0.46367 Hz), which is stable above it. Between the two, both are stable.
    The pitchfork is checked against the dimensionless model at that frequency's (Sp, Mn):
    G's flip multiplier passes -1 there at fixed Mn (modemap.symmetric_gait)."""
    from magfil.design.gaits import design_gaits, params_at
    from magfil.orbit.modemap import symmetric_gait

    design = design_from_inputs(EXAMPLE | {"freq": "0.45-0.6Hz"})
    gaits = design_gaits(design, 10, criticality=True)
    kinds = {t.kind: t for t in gaits.transitions}
    assert sorted(kinds) == ["branch_point", "fold"] and len(gaits.transitions) == 2
    pitchfork, fold = kinds["branch_point"], kinds["fold"]
    # subcritical in ln f (c2 > 0: towards the fold), as the window from it to the fold says
    assert pitchfork.criticality == "subcritical" and pitchfork.c2 > 3 * pitchfork.c2_error
    assert abs(pitchfork.frequency - 0.46367) <= 1e-5 and abs(fold.frequency - 0.52592) <= 1e-5
    (window,) = gaits.coexistence
    assert window.f_lo == pytest.approx(pitchfork.frequency, rel=1e-9)
    assert window.f_hi == pytest.approx(fold.frequency, rel=1e-9)
    (a0, a1), (b0, b1) = window.speeds
    assert a0 > 0 and b1 < 0  # forward or backward: the direction depends on the history
    # time-stepping from either gait inside the window stays on it: both are stable
    from magfil.model import geometry

    branches = dict(gaits.branches)
    for label in window.branches:
        b = branches[label]
        distance = np.where(b.stable, np.abs(b.parameter - math.log(0.5)), np.inf)
        k = int(np.argmin(distance))  # its stable orbit nearest 0.5 Hz, inside the window
        at_k = params_at(design, math.exp(b.parameter[k]), 10)
        run = simulate(at_k, periods=30, initial_state=geometry.pack((0.0, 0.0), b.points[k].u))
        assert abs(run.displacement_per_cycle() - b.points[k].observable) <= 1e-5, label
    # the same pitchfork in the dimensionless model, from the symmetric side at fixed Mn
    at = params_at(design, pitchfork.frequency, 10)
    flips = [symmetric_gait(at.replace(sperm_number=at.sperm_number + d)).flip for d in (-2e-5, 2e-5)]
    assert flips[0] * flips[1] < 0, flips  # flip = mu + 1 of G's smallest real multiplier
    code = cli.main(
        [
            "design",
            *EXAMPLE_FLAGS[:-2],
            "--freq",
            "0.45-0.6Hz",
            "--points",
            "3",
            "--links",
            "10",
            "--gaits",
            "--no-progress",
            "--out",
            str(tmp_path / "d.nc"),
            "--figure",
            str(tmp_path / "d.png"),
        ]
    )
    out = capsys.readouterr().out
    window = re.search(r"two stable gaits coexist for f in \[([0-9.]+), ([0-9.]+)\] Hz", out)
    assert code == 0 and window, out
    assert abs(float(window.group(1)) - 0.46367) <= 2e-5 and abs(float(window.group(2)) - 0.52592) <= 2e-5
    import xarray as xr

    with xr.open_dataset(tmp_path / "d.nc", engine="h5netcdf") as ds:  # the gaits kept with the results
        kept = json.loads(ds.attrs["gaits"])
    (kept_window,) = kept["coexistence"]
    assert abs(kept_window["f"][0] - 0.46367) <= 2e-5 and abs(kept_window["f"][1] - 0.52592) <= 2e-5
    assert (tmp_path / "d.png").stat().st_size > 0


def test_gaits_that_fail_leave_the_time_stepping_results_reported_and_written(tmp_path, monkeypatch, capsys):
    import magfil.design.gaits as gaits_module
    from magfil.errors import ComputationError

    def fail(*args, **kwargs):
        raise ComputationError("no periodic orbit converged near the guess at log_frequency = -1.")

    monkeypatch.setattr(gaits_module, "design_gaits", fail)
    out = tmp_path / "d.nc"
    args = ["design", *EXAMPLE_FLAGS[:-2], "--freq", "0.3-1Hz", "--points", "2", "--links", "12"]
    code = cli.main([*args, "--periods", "3", "--gaits", "--no-progress", "--out", str(out)])
    captured = capsys.readouterr()
    assert code == 1 and "the gaits were not continued: no periodic orbit converged" in captured.err
    assert "results (N = 12 links" in captured.out and out.stat().st_size > 0


@pytest.mark.slow
def test_the_published_gaits_of_the_example_at_the_default_resolution():
    """docs/design.md's table of the example's gaits, its N = 50 row, read from the page:
    the pitchfork and the fold recomputed over the whole range (about a minute), to the
    5 digits printed, and the window between them; the pitchfork's kind and c2 in ln f
    (--criticality) as the page prints them, to 1e-3."""
    from pathlib import Path

    from magfil.design.gaits import design_gaits

    page = (Path(__file__).resolve().parents[1] / "docs" / "design.md").read_text(encoding="utf-8")
    row = next(line for line in page.splitlines() if line.startswith("| 50 (default) |"))
    pitchfork_f, fold_f = (float(c.strip().split()[0]) for c in row.strip("|").split("|")[1:3])
    gaits = design_gaits(design_from_inputs(EXAMPLE), 50, criticality=True)
    kinds = {t.kind: t.frequency for t in gaits.transitions}
    # the pitchfork's kind and c2 in ln f, as --criticality prints them on the page
    (pitchfork,) = [t for t in gaits.transitions if t.kind == "branch_point"]
    printed = re.search(r"subcritical \(c2 = ([-+0-9.e]+) in ln f, error ([0-9.e+-]+)\)", page)
    assert pitchfork.criticality == "subcritical"
    assert pitchfork.c2 == pytest.approx(float(printed.group(1)), rel=1e-3)
    # half a unit of the last digit printed (5 decimals, 4 for the fold) plus the 1e-5 of a location
    assert abs(kinds["branch_point"] - pitchfork_f) <= 1.5e-5, (kinds, row)
    assert abs(kinds["fold"] - fold_f) <= 6e-5, (kinds, row)
    (window,) = gaits.coexistence
    assert window.f_lo == pytest.approx(kinds["branch_point"]) and window.f_hi == pytest.approx(kinds["fold"])


def test_the_design_figure_marks_the_transitions_and_fills_a_classified_pitchfork():
    """``--gaits --figure``: a fold open, a pitchfork filled by its kind (``--criticality``),
    at (f, U in mm/s), each kind once in the legend; an unclassified one stays open."""
    from magfil.design.gaits import DesignGaits, Transition
    from magfil.figures.design import _draw_gaits
    from magfil.figures.style import use_agg

    def t(kind, f, speed, criticality=""):
        return Transition(kind, f, 2.5, 0.4, 0.0, speed, 1 + 0j, "b", criticality=criticality)

    gaits = DesignGaits(
        n_links=6,
        transitions=[
            t("fold", 0.3874, -1.6e-4),
            t("branch_point", 0.383, -3.1e-4, "subcritical"),
            t("branch_point", 0.5, -2e-4),
        ],
    )
    plt = use_agg()
    fig, ax = plt.subplots()
    _draw_gaits(ax, gaits, 0.01)
    marks = {
        (
            line.get_marker(),
            round(line.get_xdata()[0], 4),
            round(line.get_ydata()[0], 3),
        ): line.get_markerfacecolor()
        for line in ax.lines
    }
    assert marks == {("o", 0.3874, -0.16): "none", ("s", 0.383, -0.31): "k", ("s", 0.5, -0.2): "none"}
    assert ax.get_legend_handles_labels()[1] == ["fold", "pitchfork, subcritical", "branch point"]
    plt.close(fig)
