"""A pitchfork's normal-form coefficient and the degenerate pitchfork (magfil.orbit.criticality).

Truth: the normal form ``x' = mu x + lambda x^3 - x^5`` (driven as a ``2 pi``-periodic
system, as in tests/test_orbit_fold.py), whose asymmetric equilibria lie on
``mu = -lambda x^2 + x^4``: ``c2 = -lambda``, ``c4 = 1`` exactly, the pitchfork at
``mu = 0``, stable below it; subcritical for ``lambda > 0``, and the degenerate pitchfork at
``lambda = 0``. Then the filament (N = 10), where the symmetry acts nonlinearly (half a
period on, mirrored), checked against its Floquet multipliers and its fold.
"""

from __future__ import annotations

import numpy as np
import pytest

from magfil import FilamentParams
from magfil.errors import ComputationError
from magfil.orbit.criticality import degenerate_pitchfork, pitchfork_criticality
from test_orbit_fold import normal_form, orbit_y

PITCHFORK = np.array([0.0, orbit_y(0.0)])  # (x, y(0)) on the symmetric orbit x = 0
CRITICAL = np.array([1.0, 0.0])  # M = diag(1, e^{-2 pi}) there
SYMMETRIC_TANGENT = np.array([0.0, 0.0, 1.0])  # x = 0 for every mu


def criticality(lam: float, spacing: float = 0.05, **kw):
    return pitchfork_criticality(
        normal_form(lam).correct, PITCHFORK, 0.0, CRITICAL, SYMMETRIC_TANGENT, -1, spacing, **kw
    )


@pytest.mark.parametrize("lam", [0.4, -0.3])
def test_the_normal_forms_coefficients_and_kind(lam):
    crit = criticality(lam)
    assert crit.coefficient == pytest.approx(-lam, abs=1e-7)
    assert crit.quartic == pytest.approx(1.0, abs=1e-5)
    assert abs(crit.parameter) <= 1e-9  # the pitchfork, from the pair alone
    assert crit.error <= 1e-6
    assert crit.kind == ("subcritical" if lam > 0 else "supercritical")
    # the samples lie where asked, both sides, on the pair mu = -lam x^2 + x^4
    assert np.allclose(np.abs(crit.amplitudes), np.tile(0.05 * np.arange(1, 5), 2), atol=1e-12)
    s = crit.amplitudes
    assert np.allclose(crit.parameters, -lam * s**2 + s**4, atol=1e-9)
    assert crit.corrector_solves == 8


def test_a_leaning_critical_vector_rescales_c2_but_keeps_its_sign():
    """``c2`` is the coefficient in ``s``, the coordinate along the critical direction: one
    leaning on ``y`` (1, 0.3) measures ``s = x / sqrt(1.09) + O(x^2)``, so ``c2 = -1.09 lambda``
    to O(s^2); its sign (the kind) and its zero do not move, nor does the coefficient per
    squared amplitude, which is measured on the pair's orbits themselves."""
    lean = pitchfork_criticality(
        normal_form(0.4).correct, PITCHFORK, 0.0, np.array([1.0, 0.3]), SYMMETRIC_TANGENT, -1, 0.05
    )
    assert lean.coefficient == pytest.approx(-1.09 * 0.4, rel=1e-2)
    assert lean.kind == "subcritical"
    # per squared amplitude (half the distance between the pair's orbits): -lambda again
    fine = pitchfork_criticality(
        normal_form(0.4).correct, PITCHFORK, 0.0, np.array([1.0, 0.3]), SYMMETRIC_TANGENT, -1, 0.01
    )
    assert fine.scale == pytest.approx(1 / np.sqrt(1.09), rel=1e-4)
    assert fine.amplitude_coefficient == pytest.approx(-0.4, rel=2e-5)


def test_a_leaning_tangent_changes_c2_but_not_the_amplitude_coefficient():
    """The hyperplanes' normal is the critical vector made orthogonal to the tangent given:
    with a tangent leaning on ``x`` (0.5, 0, 1) it is (0.8, 0, -0.4) / |.|, so
    ``s = x sqrt(0.8) + O(x^2)``, ``c2 = -1.25 lambda``, and ``scale = sqrt(0.8)``; the
    coefficient per squared amplitude (``A = |x|`` here) is ``-lambda`` either way.
    The ``O(x^2)`` (the parameter in the normal) puts ``s^6`` terms in the even part, which
    the fit error states: at spacing 0.05 c2 is off by 1.5e-3 (stated 1.4e-3), at 0.01 by
    3.3e-6."""

    def lean(spacing):
        tangent = np.array([0.5, 0.0, 1.0])
        return pitchfork_criticality(normal_form(0.4).correct, PITCHFORK, 0.0, CRITICAL, tangent, -1, spacing)

    fine, coarse = lean(0.01), lean(0.05)
    assert fine.scale == pytest.approx(np.sqrt(0.8), rel=1e-5)
    assert fine.coefficient == pytest.approx(-1.25 * 0.4, rel=2e-5)
    assert fine.amplitude_coefficient == pytest.approx(-0.4, rel=2e-5)
    assert abs(coarse.coefficient + 0.5) <= 1.5 * coarse.error
    assert criticality(0.4).scale == pytest.approx(1.0, abs=1e-12) and fine.kind == "subcritical"


def test_the_degenerate_pitchfork_is_the_zero_of_c2():
    calls = []

    def at(lam):
        calls.append(lam)
        return criticality(lam)

    found = degenerate_pitchfork(at, [0.3, 0.2, -0.1])
    assert abs(found.q) <= 1e-7
    assert abs(found.parameter) <= 1e-9
    assert found.bracket[0] <= found.q <= found.bracket[1]
    assert found.error <= 1e-5
    assert len(calls) <= 6  # c2 is linear in lambda: regula falsi lands on the first secant


def test_no_sign_change_is_one_clear_error():
    with pytest.raises(ComputationError, match="keeps its sign"):
        degenerate_pitchfork(lambda lam: criticality(lam), [0.3, 0.2])


def test_a_sample_that_does_not_converge_names_the_spacing():
    def never(X, row, offset):
        return None

    with pytest.raises(ComputationError, match="smaller spacing than 0.05"):
        pitchfork_criticality(never, PITCHFORK, 0.0, CRITICAL, SYMMETRIC_TANGENT, -1, 0.05)


# ---- the spacing checked (check=True): the samples at half the spacing too


def counted(correct):
    calls = []

    def wrapped(X, row, offset):
        calls.append(offset)
        return correct(X, row, offset)

    return wrapped, calls


def test_the_check_takes_the_fine_fit_where_the_coarse_one_is_truncated():
    """The leaning tangent (0.5, 0, 1): ``c2 = -0.5`` as ``s -> 0``, with ``s^6`` terms that
    put the fit at 0.05 off by 1.5e-3. The check fits 0.025 too (12 samples, those at 0.05
    and 0.1 shared), sees the coarse fit error 12x the fine one's (truncation: x16 per
    halving), and takes the fine fit, 12x closer; its error, the larger of its fit error and
    the change over 2^4 - 1, is the true one to 2 % (measured: 1.21e-4 stated, the fit error,
    against 9.5e-5 from the change; 1.23e-4 true)."""
    tangent = np.array([0.5, 0.0, 1.0])
    correct, calls = counted(normal_form(0.4).correct)
    plain = pitchfork_criticality(correct, PITCHFORK, 0.0, CRITICAL, tangent, -1, 0.05)
    assert len(calls) == 8
    checked = pitchfork_criticality(correct, PITCHFORK, 0.0, CRITICAL, tangent, -1, 0.05, check=True)
    assert len(calls) == 8 + 12
    assert checked.spacing == 0.025 and checked.other.spacing == 0.05
    # the same samples (corrected from other predictions, to the corrector's 1e-10)
    assert checked.other.coefficient == pytest.approx(plain.coefficient, rel=1e-7)
    assert np.allclose(np.abs(checked.amplitudes), np.tile(0.025 * np.arange(1, 5), 2), atol=1e-12)
    true_plain, true_checked = abs(plain.coefficient + 0.5), abs(checked.coefficient + 0.5)
    assert true_checked <= true_plain / 10
    assert checked.error == pytest.approx(true_checked, rel=0.1)
    assert checked.spacing_change == pytest.approx(abs(checked.other.coefficient - checked.coefficient))
    assert checked.error >= checked.spacing_change / 15
    assert np.isnan(plain.spacing_change) and plain.other is None and plain.fit_error == plain.error


def exact_pair(lam: float, noise: float = 0.0, rng=None):
    """A corrector on the normal form's asymmetric pair in closed form, ``mu = -lam x^2 + x^4``
    (hyperplanes ``x = const``: the critical vector and symmetric tangent above), with noise
    of ``noise`` in each sample's ``mu``."""

    def correct(X, row, offset):
        assert np.allclose(row, [1.0, 0.0, 0.0])
        x = X[0] + offset
        mu = -lam * x**2 + x**4 + (noise * rng.standard_normal() if noise else 0.0)
        return np.array([x, orbit_y(x), mu]), 0

    return correct


def test_the_check_states_an_error_that_covers_the_samples_noise():
    """Noise of 1e-6 in each sample's p (the filament's samples scatter at ~1e-11 in p against
    ``c2 s^2`` = 2.5e-8), 400 seeded runs: the fit error alone covers the true c2 in 80 %
    of them (321), the checked error (mostly the coarse fit, its error at least the two
    spacings' change) in 92.5 % (370), at 1.75x the plain error (median). Without the noise both give c2 to round-off."""
    exact = pitchfork_criticality(
        exact_pair(0.4), PITCHFORK, 0.0, CRITICAL, SYMMETRIC_TANGENT, -1, 0.05, check=True
    )
    assert exact.coefficient == pytest.approx(-0.4, abs=1e-10) and exact.error <= 1e-10
    covered, ratios = {False: 0, True: 0}, []
    for seed in range(400):
        crit = {}
        for check in (False, True):
            noisy = exact_pair(0.4, 1e-6, np.random.default_rng(seed))
            crit[check] = pitchfork_criticality(
                noisy, PITCHFORK, 0.0, CRITICAL, SYMMETRIC_TANGENT, -1, 0.05, check=check
            )
            covered[check] += abs(crit[check].coefficient + 0.4) <= crit[check].error
        checked = crit[True]
        if checked.spacing == 0.05:  # the coarse fit: its error at least the change
            assert checked.error >= checked.spacing_change
        ratios.append(checked.error / crit[False].error)
    assert covered[True] >= 0.9 * 400 and covered[False] <= 0.85 * 400, covered
    assert 1.3 <= np.median(ratios) <= 2.5


def test_the_check_falls_back_to_the_fine_fit_where_the_coarse_samples_fail():
    """Past ``s = 0.1`` the corrector fails (a fold within reach): unchecked that is an error
    naming the spacing; checked, the fine fit alone, unchecked, is returned."""
    cont = normal_form(0.4)

    def near(X, row, offset):
        out = cont.correct(X, row, offset)
        return None if abs(row @ (out[0] - np.array([*PITCHFORK, 0.0]))) > 0.11 else out

    with pytest.raises(ComputationError, match="smaller spacing than 0.05"):
        pitchfork_criticality(near, PITCHFORK, 0.0, CRITICAL, SYMMETRIC_TANGENT, -1, 0.05)
    crit = pitchfork_criticality(near, PITCHFORK, 0.0, CRITICAL, SYMMETRIC_TANGENT, -1, 0.05, check=True)
    assert crit.spacing == 0.025 and crit.other is None and np.isnan(crit.spacing_change)
    assert crit.coefficient == pytest.approx(-0.4, abs=1e-7)


# ---- the filament, N = 10, opposite polarity (docs/bifurcations.md, *The degenerate pitchfork*)


def _pitchfork(m0: float, mn: float = 1.0, window=(2.1, 2.2)):
    from magfil.orbit.modemap import symmetric_test, trace_zero

    base = FilamentParams(n_links=10, m0_fraction=m0, mason_number=mn, polarity="opposite", sperm_number=2.0)
    return trace_zero(symmetric_test("pitchfork", base), [m0], window, scan_step=0.01).states[0]


# either side of the degenerate pitchfork in M0 at Mn = 1 (M0* = 0.073551) and in Mn at
# M0 = 0.05 (Mn* = 1.5214, docs/scripts/degenerate_pitchfork_mn.py)
KIND_CASES = [
    (0.0725, 1.0, (2.1, 2.2), "subcritical"),
    (0.075, 1.0, (2.1, 2.2), "supercritical"),
    pytest.param(0.05, 1.5, (2.1, 2.2), "subcritical", marks=pytest.mark.slow),
    pytest.param(0.05, 1.6, (2.05, 2.15), "supercritical", marks=pytest.mark.slow),
]


@pytest.mark.parametrize("m0, mn, window, kind", KIND_CASES)
def test_the_filaments_pitchfork_opens_as_its_multipliers_say(m0, mn, window, kind):
    """The kind from c2 against the Floquet multipliers of the asymmetric orbits themselves:
    a subcritical pair is unstable (its multiplier nearest 1 above 1), a supercritical one
    stable. The multipliers from the dense variational monodromy (exact to ~1e-9; the
    multiplier is 1 + O(c2 s^2), ~1e-7 here)."""
    from magfil.orbit import find_orbit
    from magfil.orbit.modemap import CRITICALITY_OPTIONS
    from magfil.orbit.modemap import pitchfork_criticality as filament_criticality

    gait = _pitchfork(m0, mn, window)
    crit = filament_criticality(gait)
    assert crit.kind == kind
    assert crit.error <= 0.05 * abs(crit.coefficient)
    # p* from the pair against the pitchfork's test function (located to 1e-5)
    assert abs(crit.parameter - gait.params.sperm_number) <= 1e-5
    # the symmetry's nonlinear action: the odd part is O(s^3) (the smallest pair's, ~1e-10,
    # is left out: it is within 1e-11 of the samples' noise)
    cubic = (crit.odd / crit.amplitudes[:4] ** 3)[1:]
    assert np.ptp(cubic) <= 0.1 * np.max(np.abs(cubic)), cubic
    # the largest sample's orbit, solved afresh at its Sp: not mirror-symmetric, and its
    # multiplier nearest 1 on the side of 1 that the kind says
    k = int(np.argmax(crit.amplitudes))
    params = gait.params.replace(sperm_number=float(crit.parameters[k]))
    orbit = find_orbit(params, guess=crit.states[k][:-1], method="dense", options=CRITICALITY_OPTIONS)
    assert np.max(np.abs(orbit.theta - crit.states[k][:-1])) <= 1e-6
    mu = orbit.multipliers[np.argmin(np.abs(orbit.multipliers - 1.0))].real
    assert (mu > 1.0) == (kind == "subcritical"), mu


def test_one_pitchfork_crossed_in_m0_and_in_sp():
    """N = 10, M0 = 0.05: the pitchfork of the symmetric gait at Sp* = 2.4083, classified by
    crossing it in Sp and in M0. The kind is the same (which side of the pitchfork curve the
    pair lies on, which side the symmetric gait is stable on). The coefficients per squared
    amplitude, ``dp = a_p A^2`` and ``dq = a_q A^2`` on the same pair, are related by the
    curve ``Sp*(M0)`` alone: ``a_q = -a_p / (dSp*/dM0)``, the slope from the pitchfork
    located in Sp at M0 +- 5e-4. Measured: off by 2.4e-6 with the newest dependencies, 1.8e-4
    at CI's lowest bounds; each coefficient reproduces to ~2.5e-4 at N = 10 (c2 from the same
    pitchfork located four ways: -5.6262e-2 to -5.6276e-2), so 1e-3 is allowed. ``c2`` itself
    is off the relation by the factor 3.7 the two tangents' hyperplanes put on ``s``."""
    from magfil.orbit.modemap import pitchfork_criticality as filament_criticality
    from magfil.orbit.modemap import symmetric_test, trace_zero

    h = 5e-4
    base = FilamentParams(n_links=10, m0_fraction=0.05, polarity="opposite", sperm_number=2.4)
    curve = trace_zero(
        symmetric_test("pitchfork", base), [0.05 - h, 0.05, 0.05 + h], (2.3, 2.5), scan_step=0.01
    )
    slope = (curve.p[2] - curve.p[0]) / (2 * h)
    gait = curve.states[1]
    in_sp = filament_criticality(gait)
    in_m0 = filament_criticality(gait, parameter="m0_fraction")
    assert in_sp.kind == in_m0.kind == "subcritical"
    assert abs(in_m0.parameter - 0.05) <= 1e-6  # the pitchfork, located from the pair in M0
    assert in_m0.amplitude_coefficient == pytest.approx(-in_sp.amplitude_coefficient / slope, rel=1e-3)
    assert abs(in_m0.coefficient / (-in_sp.coefficient / slope) - 1) > 1  # s is not the same


def test_cli_continue_classifies_the_pitchforks_it_located(tmp_path, capsys, monkeypatch):
    """``magfil continue --criticality`` (N = 10, across the pitchfork at Sp = 2.4083): the
    kind and c2 of ``magfil orbit --pitchfork``, stored in the branch file and printed; added
    to a file written without it; a classification that fails is one line, exit 1, the
    branch kept, and the same command classifies it."""
    import magfil.orbit.modemap as modemap
    from magfil import cli
    from magfil.orbit.storage import load_branch

    out = tmp_path / "branch.nc"
    argv = [
        "continue", "--m0", "0.05", "--polarity", "opposite", "--sp", "2.406:2.410", "--links", "10",
        "--step", "0.005", "--max-step", "0.01", "--no-progress", "--out", str(out),
    ]  # fmt: skip
    assert cli.main(argv) == 0
    (b,) = load_branch(out)[1]
    assert b.kind == "branch_point" and b.criticality == "" and np.isnan(b.c2)
    capsys.readouterr()

    def fails(*args, **kwargs):
        raise ComputationError("the asymmetric orbit at s = 0.005 off the pitchfork did not converge")

    monkeypatch.setattr(modemap, "_sampler", fails)
    assert cli.main([*argv, "--criticality"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and "not classified: the asymmetric orbit" in err[0] and "tries them again" in err[1]
    points, (b,), _ = load_branch(out)
    assert len(points) == 7 and b.criticality == ""
    monkeypatch.undo()

    assert cli.main([*argv, "--criticality"]) == 0
    text = capsys.readouterr().out
    points, (b,), _ = load_branch(out)
    assert len(points) == 7  # resumed, not continued again
    # the pitchfork as magfil orbit --pitchfork locates it (the test function, to 1e-7; the
    # continuation's to 1e-5): c2 moves by less than its own reproducibility
    base = FilamentParams(n_links=10, m0_fraction=0.05, polarity="opposite", sperm_number=2.4)
    located = modemap.trace_zero(
        modemap.symmetric_test("pitchfork", base), [0.05], (2.4, 2.42), scan_step=0.01
    )
    assert abs(located.p[0] - b.parameter) <= 1e-5
    direct = modemap.pitchfork_criticality(located.states[0])
    assert b.criticality == direct.kind == "subcritical"
    assert b.c2 == pytest.approx(direct.coefficient, rel=1e-3)
    assert b.amplitude_coefficient == pytest.approx(direct.amplitude_coefficient, rel=1e-3)
    assert b.c2_error <= 1e-3 * abs(b.c2)
    assert f"subcritical (c2 = {b.c2:+.4e}" in text
    assert np.isnan(b.c2_spacing_change)
    # --check-spacing classifies again a pitchfork classified without it, and says so
    assert cli.main([*argv, "--criticality", "--check-spacing"]) == 0
    text = capsys.readouterr().out
    points, (checked,), _ = load_branch(out)
    assert len(points) == 7 and checked.criticality == "subcritical"
    assert checked.c2 == pytest.approx(b.c2, rel=1e-3) and checked.c2_spacing_change > 0
    assert checked.c2_error >= checked.c2_spacing_change  # noise-limited at N = 10 (see above)
    assert "spacing checked" in text and not checked.c2_precise
    # --precise classifies again a pitchfork classified without it, and keeps that it was
    assert cli.main([*argv, "--criticality", "--precise"]) == 0
    capsys.readouterr()
    (precise,) = load_branch(out)[1]
    assert precise.c2_precise and precise.c2 == pytest.approx(b.c2, rel=1e-3)


def test_the_summary_says_where_the_kind_is_not_resolved():
    """A classified pitchfork's line: kind and c2; within 3 fit errors of 0 (N = 40, Mn =
    2.9 at the default spacing: c2 = 5.17e-3 +- 2.3e-3) it says the kind is not resolved."""
    from types import SimpleNamespace

    from magfil.commands.orbit import criticality_text

    def b(c2, error):
        return SimpleNamespace(criticality="supercritical", c2=c2, c2_error=error)

    assert criticality_text(b(5.17e-3, 2.3e-3)).endswith("the kind is not resolved")
    assert criticality_text(b(7.10e-3, 7.3e-5)) == "  supercritical (c2 = +7.1000e-03, fit error 7.3e-05)"
    assert criticality_text(SimpleNamespace(criticality="")) == ""


# ---- the page's numbers (docs/bifurcations.md, *The degenerate pitchfork, located directly*)


def _output():
    import json
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "docs" / "scripts" / "output" / "degenerate_pitchfork.json"
    return json.loads(path.read_text())


def test_the_pages_degenerate_pitchforks_are_the_scripts_output():
    """Both tables of the page against docs/scripts/degenerate_pitchfork.py's output file, the
    folds it says lie past M0* (above their pitchfork's Sp) against the fold traces' files,
    and the 1/N extrapolation the text quotes."""
    import re

    from test_pinned_bifurcations import PAGE, doc_table

    out = {r["links"]: r for r in _output()["rows"]}
    located = doc_table("| N | M0* (zero of c2)")
    against = {int(r[0]): r for r in doc_table("| N | last fold: M0 (A)")}
    assert [int(r[0]) for r in located] == sorted(out) == sorted(against) == [10, 20, 40, 100]
    for r in located:
        row = out[int(r[0])]
        assert float(r[1]) == round(row["degenerate_m0"], 6)
        assert float(r[2]) == pytest.approx(row["error"], rel=0.05)
        assert float(r[3]) == round(row["sp"], 6)
        assert float(against[int(r[0])][5]) == float(r[1])
        assert float(against[int(r[0])][6]) == round(row["fold_trace"]["end_below"], 5)
        # the first bracket's c2, as printed
        for cell in r[4].split(", "):
            m0, c2 = (float(x) for x in cell.split(": "))
            (e,) = [e for e in row["evaluations"] if e["m0"] == m0]
            assert c2 == pytest.approx(e["c2"], rel=0.01), (m0, c2, e["c2"])
        # the fold trace's last folds past M0*: c2 > 0 there is what makes them the pitchfork
        past = row["fold_trace"]["past"]
        assert past and all(q > row["degenerate_m0"] and above > 0 for q, above in past)
        assert float(against[int(r[0])][1].split()[0]) == row["fold_trace"]["last_fold"] == past[-1][0]
    text = PAGE.read_text(encoding="utf-8")
    for ex in _output()["extrapolations"]:
        a, b = ex["links"]
        assert f"{ex['m0_inf']:.4f}" in text and f"{ex['c']:.3f}" in text, ex
        assert ex["m0_inf"] == pytest.approx(0.137, abs=1e-3)
    assert re.search(r"M0\* = 0\.1304 at N = 100, 0\.1054 at\s+N = 20", text)


@pytest.mark.parametrize("n", [10, 20])
def test_the_trace_with_the_c2_check_ends_below_the_zero_of_c2(n):
    """``fold_curve.py --c2-check`` (output/fold_curve_end_c2_n{N}): every fold it kept lies
    below M0* (the zero of c2, degenerate_pitchfork.json), the supercritical extremum it
    refused is the one the page names, and the page's ends are the file's."""
    import json
    import re
    from pathlib import Path

    from test_pinned_bifurcations import PAGE

    out = Path(__file__).resolve().parents[1] / "docs" / "scripts" / "output"
    run = json.loads((out / f"fold_curve_end_c2_n{n}.json").read_text())
    star = {r["links"]: r["degenerate_m0"] for r in _output()["rows"]}[n]
    last = run["rows"][-1]["m0"]
    assert all(r["m0"] < star for r in run["rows"]) and star - last < 1e-4
    log = (out / f"fold_curve_end_c2_n{n}.md").read_text()
    refused = re.findall(r"M0 = ([0-9.]+): pitchfork Sp = [0-9.]+, c2 = (\+[0-9.e-]+) .*supercritical", log)
    assert refused and all(float(q) > star for q, _ in refused)
    text = " ".join(PAGE.read_text(encoding="utf-8").split())
    section = text[text.index("**The trace with a `c2` check**") :][:1500]
    assert f"c2 = {refused[0][1]}" in section and f"{last:.6g}" in section
    assert f"{run['degenerate_m0_last2']:.5f}" in section and f"{run['degenerate_m0']:.4f}" in section


@pytest.mark.slow
def test_the_degenerate_pitchfork_at_n10_is_where_the_page_puts_it():
    """The zero of c2 at N = 10 recomputed from the script's bracket (~1 minute), to the page's
    6 decimals plus the stated error."""
    from magfil.orbit.modemap import degenerate_pitchfork_in
    from test_pinned_bifurcations import doc_table

    (row,) = [r for r in doc_table("| N | M0* (zero of c2)") if r[0] == "10"]
    base = FilamentParams(n_links=10, m0_fraction=0.07, polarity="opposite", sperm_number=2.0)
    found = degenerate_pitchfork_in(base, [0.07, 0.0725, 0.075], (2.10, 2.20))
    assert abs(found.q - float(row[1])) <= 5e-7 + float(row[2]), (found.q, row[1])
    assert abs(found.parameter - float(row[3])) <= 1e-5


def test_cli_orbit_pitchfork_says_which_kind_and_refuses_what_does_not_apply(capsys):
    """``magfil orbit --pitchfork``: N = 10 either side of the degenerate pitchfork (M0* =
    0.0736, the page's), the same kind and c2 as the API; refusals one line, exit 2 (bad
    input) or 1 (no pitchfork in the window)."""
    import json

    from magfil import cli

    base = ["orbit", "--polarity", "opposite", "--links", "10", "--pitchfork", "0.02"]
    assert cli.main([*base, "--m0", "0.0725", "--sp", "2.14", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["kind"] == "subcritical" and data["stable_side"] == "below" and data["c2"] < 0
    assert abs(data["pitchfork"] - data["pitchfork_from_pair"]) <= 1e-5
    assert data["c2_error"] <= 0.05 * abs(data["c2"])
    assert cli.main([*base, "--m0", "0.075", "--sp", "2.12"]) == 0
    text = capsys.readouterr().out
    assert "supercritical" in text and "continuous" in text and "c2 = +4.2" in text
    refusals = [
        (
            ["orbit", "--polarity", "opposite", "--links", "6", "--sp", "1.5", "--pitchfork", "0.02"],
            1,
            "no pitchfork",
        ),
        (["orbit", "--sp", "2", "--links", "10", "--pitchfork", "-1"], 2, "--pitchfork must be > 0"),
        (["orbit", "--sp", "2", "--links", "10", "--pitchfork", "--slip"], 2, "--slip does not combine"),
        (
            ["orbit", "--sp", "2", "--links", "10", "--pitchfork", "--period-multiple", "2"],
            2,
            "period-multiple",
        ),
        (["orbit", "--sp", "2", "--links", "10", "--field", "rotating", "--pitchfork"], 2, "mirror image"),
        (
            ["orbit", "--sp", "2", "--links", "10", "--pitchfork", "--rtol", "1e-9"],
            2,
            "--rtol does not combine",
        ),
        (["orbit", "--sp", "2", "--links", "10", "--pitchfork", "--method", "dense"], 2, "--method does not"),
    ]
    for argv, code, words in refusals:
        assert cli.main(argv) == code, argv
        err = capsys.readouterr().err
        assert words in err and len(err.strip().splitlines()) == 1, err


def test_cli_orbit_pitchfork_in_m0_and_with_the_spacing_checked(capsys):
    """``--pitchfork-in m0``: the pitchfork at N = 10, Sp = 2.408258 located in M0 (at 0.05,
    where ``magfil continue`` put it in Sp) and crossed in M0, as the API does
    (``c2 = -1.3756e-2``); ``mn``: at Mn = 1; ``--check-spacing``: in Sp, the stated error covers the
    coefficient's reproducibility at N = 10 (~1.4e-5: -5.6262e-2 to -5.6276e-2 from four
    locations) where the fit error alone (6.8e-6) did not; both flags only with --pitchfork."""
    import json

    from magfil import cli

    base = ["orbit", "--polarity", "opposite", "--links", "10", "--pitchfork", "0.02", "--json"]
    assert cli.main([*base, "--sp", "2.408258", "--m0", "0.05", "--pitchfork-in", "m0"]) == 0
    in_m0 = json.loads(capsys.readouterr().out)
    assert in_m0["parameter"] == "m0_fraction" and abs(in_m0["pitchfork"] - 0.05) <= 1e-5
    assert in_m0["params"]["sperm_number"] == 2.408258
    assert in_m0["params"]["m0_fraction"] == pytest.approx(in_m0["pitchfork"], abs=1e-12)
    assert in_m0["kind"] == "subcritical" and in_m0["c2"] == pytest.approx(-1.3756e-2, rel=1e-3)
    assert in_m0["c2_other_spacing"] is None and in_m0["c2_error"] == in_m0["c2_fit_error"]
    # and in Mn at Sp = 2.408258, M0 = 0.05: the same pitchfork, at the seed's Mn = 1
    assert cli.main([*base, "--sp", "2.408258", "--m0", "0.05", "--pitchfork-in", "mn"]) == 0
    in_mn = json.loads(capsys.readouterr().out)
    assert in_mn["parameter"] == "mason_number" and abs(in_mn["pitchfork"] - 1.0) <= 1e-5
    assert in_mn["kind"] == "subcritical" and in_mn["c2"] < 0

    assert cli.main([*base, "--sp", "2.408", "--m0", "0.05", "--check-spacing"]) == 0
    checked = json.loads(capsys.readouterr().out)
    assert checked["parameter"] == "sperm_number" and checked["kind"] == "subcritical"
    assert checked["c2"] == pytest.approx(-5.627e-2, rel=1e-3)
    assert checked["c2_other_spacing"] == pytest.approx(checked["c2"], rel=2e-3)
    assert checked["c2_error"] >= abs(checked["c2_other_spacing"] - checked["c2"])  # the noise's
    assert checked["c2_error"] >= 1.4e-5 > checked["c2_fit_error"]
    assert cli.main([*base[:-1], "--sp", "2.408", "--m0", "0.05", "--check-spacing"]) == 0
    assert "at 0.000625 c2 = " in capsys.readouterr().out
    # --precise: the samples at 1e-13, rtol 3e-14 (measured -5.6273743e-2; the default's
    # locations spread by 2.5e-4)
    assert cli.main([*base, "--sp", "2.408", "--m0", "0.05", "--precise"]) == 0
    precise = json.loads(capsys.readouterr().out)
    assert precise["c2"] == pytest.approx(-5.62737e-2, rel=5e-4) and precise["kind"] == "subcritical"
    for argv, words in (
        (["orbit", "--sp", "2", "--links", "10", "--check-spacing"], "--check-spacing is for --pitchfork"),
        (
            ["orbit", "--sp", "2", "--links", "10", "--pitchfork-in", "m0"],
            "--pitchfork-in is for --pitchfork",
        ),
        (
            ["continue", "--sp", "2:3", "--links", "10", "--check-spacing"],
            "--check-spacing is for --criticality",
        ),
        (["orbit", "--sp", "2", "--links", "10", "--precise"], "--precise is for --pitchfork"),
        (["continue", "--sp", "2:3", "--links", "10", "--precise"], "--precise is for --criticality"),
    ):
        assert cli.main(argv) == 2, argv
        err = capsys.readouterr().err
        assert words in err and len(err.strip().splitlines()) == 1, err


def _kinds_n100():
    from test_pinned_bifurcations import doc_table

    rows = doc_table("| M0 | pitchfork Sp* (from the pair) | c2 |")
    return [(float(r[0]), float(r[1]), float(r[2]), float(r[3]), r[4], float(r[6])) for r in rows]


def test_the_pages_degenerate_pitchforks_in_mn_are_the_scripts_output():
    """The table of *The degenerate pitchfork in the Mason number* against
    docs/scripts/degenerate_pitchfork_mn.py's output, the runs at half the spacing and the
    spacing table (docs/scripts/criticality_spacing.py), and the extrapolations the text quotes."""
    import json
    import re
    from pathlib import Path

    from test_pinned_bifurcations import PAGE, doc_table

    path = (
        Path(__file__).resolve().parents[1] / "docs" / "scripts" / "output" / "degenerate_pitchfork_mn.json"
    )
    out = json.loads(path.read_text())
    rows = {r["links"]: r for r in out["rows"]}
    table = doc_table("| N | Mn* (zero of c2) |")
    assert [int(r[0]) for r in table] == sorted(rows) == [10, 20, 40, 100]
    for r in table:
        row = rows[int(r[0])]
        assert float(r[1]) == round(row["degenerate_mn"], 6) and float(r[3]) == round(row["sp"], 6)
        assert float(r[2]) == pytest.approx(row["error"], rel=0.05) and int(r[4]) == len(row["evaluations"])
        # the zero lies between a subcritical and a supercritical evaluation
        kinds = sorted((e["mn"], e["kind"]) for e in row["evaluations"])
        below = [mn for mn, kind in kinds if mn < row["degenerate_mn"]]
        assert below and all(kind == "subcritical" for mn, kind in kinds if mn in below)
    text = " ".join(PAGE.read_text(encoding="utf-8").split())
    section = text[text.index("**The degenerate pitchfork in the Mason number**") :][:6000]
    for e in out["extrapolations"]:
        assert f"{e['mn_inf']:.2f}" in section and f"{e['c']:.1f}" in section, e
    # near the zero at half the spacing (N = 40, 100), and the 1/N extrapolation through them
    fine = {}
    for n in (40, 100):
        (row,) = json.loads((path.parent / f"degenerate_pitchfork_mn_fine_n{n}.json").read_text())["rows"]
        assert row["links"] == n and abs(row["degenerate_mn"] - rows[n]["degenerate_mn"]) <= rows[n]["error"]
        assert f"{row['degenerate_mn']:.6f} +- {row['error']:.1e} at N = {n}" in section
        fine[n] = row["degenerate_mn"]
    points = [(20, rows[20]["degenerate_mn"]), (40, fine[40]), (100, fine[100])]
    for (n1, q1), (n2, q2) in zip(points, points[1:], strict=False):
        c = (q2 - q1) / (1 / n1 - 1 / n2)
        assert f"{q2 + c / n2:.2f}" in section and f"{c:.1f}" in section
    # the spacing table against the script's output
    log = (path.parent / "criticality_spacing.txt").read_text()
    measured = re.findall(
        r"spacing ([0-9.]+): c2 ([-+0-9.e]+) \(fit error ([0-9.e+-]+)\), c4 ([-+0-9.e]+)", log
    )
    assert len(measured) == 6
    for spacing, c2, error, c4 in measured[:3] + measured[4:]:
        assert re.search(
            rf"\| {spacing}( \(the default\))? \| {re.escape(c2)} \| {re.escape(error)} \| {re.escape(c4)} \|",
            section,
        )


@pytest.mark.slow
def test_the_degenerate_pitchfork_in_mn_at_n10_is_where_the_page_puts_it():
    """The zero of c2 in Mn at N = 10, M0 = 0.05, recomputed from the bracket (1.5, 1.6)
    (~30 s), to the page's 6 decimals plus the stated error."""
    from magfil.orbit.modemap import degenerate_pitchfork_in
    from test_pinned_bifurcations import doc_table

    (row,) = [r for r in doc_table("| N | Mn* (zero of c2) |") if r[0] == "10"]
    base = FilamentParams(
        n_links=10, m0_fraction=0.05, mason_number=1.5, polarity="opposite", sperm_number=2.0
    )
    found = degenerate_pitchfork_in(base, [1.5, 1.6], (2.1, 2.2), q_name="mason_number")
    assert abs(found.q - float(row[1])) <= 5e-7 + 2 * float(row[2]), (found.q, row[1])
    assert abs(found.parameter - float(row[3])) <= 1e-4


def test_the_pages_n100_example_is_its_table_row():
    import re

    from test_pinned_bifurcations import PAGE

    text = PAGE.read_text(encoding="utf-8")
    m = re.search(
        r"printed Sp\* = ([0-9.]+) \(([0-9.]+) from the pair\), D = [-0-9.]+, `c2 = ([-+0-9.e]+)`", text
    )
    sp, sp_pair, c2 = (float(x) for x in m.groups())
    (row,) = [r for r in _kinds_n100() if r[0] == 0.05]
    assert abs(sp - row[1]) <= 1e-7 and sp_pair == row[1] and c2 == row[2]
    assert [r[0] for r in _kinds_n100()] == [0.05, 0.1, 0.3]


def test_the_pages_amplitude_coefficients_are_the_runs_output():
    """The table's last column against the commands' JSON (output/pitchfork_kinds_n100.jsonl):
    the same pitchforks, kinds and ``a`` to the 4 digits printed."""
    import json
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "docs" / "scripts" / "output" / "pitchfork_kinds_n100.jsonl"
    runs = [json.loads(line) for line in path.read_text().splitlines()]
    assert len(runs) == len(_kinds_n100())
    for run, (m0, sp_pair, c2, _, kind, a) in zip(runs, _kinds_n100(), strict=True):
        assert run["params"]["m0_fraction"] == m0 and run["params"]["n_links"] == 100
        assert run["kind"] == kind and abs(run["pitchfork_from_pair"] - sp_pair) <= 1e-8
        assert float(f"{run['amplitude_coefficient']:.3e}") == a
        assert run["c2"] == pytest.approx(c2, rel=1e-3)


@pytest.mark.slow
@pytest.mark.parametrize(("m0", "sp_pair", "c2", "error", "kind", "a"), _kinds_n100())
def test_the_pages_n100_pitchforks_and_their_kinds(m0, sp_pair, c2, error, kind, a):
    """The page's kinds at N = 100 (~40 s each): the pitchfork located afresh near the pair's
    Sp*, and Sp* from its pair to 2e-8, and c2 and a to the fit error plus the 1e-3 relative
    that they move by from run to run (the page: five runs at M0 = 0.1, c2 1.3e-3 apart, a
    3.9e-4)."""
    from magfil.orbit.modemap import pitchfork_criticality as filament_criticality
    from magfil.orbit.modemap import symmetric_test, trace_zero

    base = FilamentParams(n_links=100, m0_fraction=m0, polarity="opposite", sperm_number=2.0)
    pf = trace_zero(
        symmetric_test("pitchfork", base), [m0], (sp_pair - 0.01, sp_pair + 0.01), scan_step=0.0025
    )
    assert abs(pf.p[0] - sp_pair) <= 1e-5
    crit = filament_criticality(pf.states[0])
    assert crit.kind == kind
    assert abs(crit.parameter - sp_pair) <= 2e-8
    assert abs(crit.coefficient - c2) <= 2 * error + 1.5e-3 * abs(c2), (crit.coefficient, c2)
    assert abs(crit.amplitude_coefficient - a) <= 2 * error * crit.scale**2 + 1e-3 * abs(a)


def test_the_pages_spacing_check_table_is_the_scripts_output():
    """*Checking the spacing*: each row's unchecked and checked c2 and errors, and the spacing
    taken, against docs/scripts/criticality_check.py's output; the checked value and error
    bear out what the text says of them (the truncated case takes half the spacing; the
    noisy case's two checked values agree within their errors)."""
    import re
    from pathlib import Path

    from test_pinned_bifurcations import doc_table

    log = (Path(__file__).parents[1] / "docs/scripts/output/criticality_check.txt").read_text()
    plain = re.findall(r"unchecked: c2 ([-+0-9.e]+) \(fit error ([0-9.e+-]+)\)", log)
    checked = re.findall(r" checked: c2 ([-+0-9.e]+) \(error ([0-9.e+-]+)\) at spacing ([0-9.]+)", log)
    rows = doc_table("| case | unchecked: c2 (fit error) |")
    assert len(plain) == len(checked) == len(rows) == 4
    for row, (c2, error), (c2c, errc, spacing) in zip(rows, plain, checked, strict=True):
        assert row[1] == f"{c2} ({error})" and row[2] == f"{c2c} ({errc}), {spacing}", row
    truncated, noisy, again, _ = (tuple(float(x) for x in c) for c in checked)
    assert truncated[2] == 0.000625 and abs(truncated[0] - 7.0960e-3) <= truncated[1]
    assert abs(noisy[0] - again[0]) <= noisy[1] + again[1]


@pytest.mark.slow
def test_the_check_takes_the_half_spacing_near_the_mn_zero_at_n40():
    """N = 40, M0 = 0.05, Mn = 2.9, where the default spacing truncates (c2 = +5.17e-3 +-
    2.3e-3 against +7.096e-3 +- 7.3e-5 at half of it): the check takes half the spacing by
    itself and states an error below 3e-4 (~15 s)."""
    from magfil.orbit.modemap import pitchfork_criticality as filament_criticality
    from magfil.orbit.modemap import symmetric_test, trace_zero

    base = FilamentParams(
        sperm_number=1.72, m0_fraction=0.05, mason_number=2.9, polarity="opposite", n_links=40
    )
    curve = trace_zero(
        symmetric_test("pitchfork", base, q_name="mason_number"), [2.9], (1.70, 1.74), scan_step=0.005
    )
    crit = filament_criticality(curve.states[0], check=True)
    assert crit.spacing == 0.000625 and crit.other.spacing == 0.00125
    assert crit.other.fit_error >= 4 * crit.fit_error
    assert crit.coefficient == pytest.approx(7.096e-3, abs=2e-5) and crit.error <= 3e-4
    assert crit.kind == "supercritical"


def test_the_commands_check_the_spacing_where_the_default_does_not_resolve_the_kind(monkeypatch):
    """``classified_pitchfork`` (what ``orbit --pitchfork``, ``continue --criticality`` and
    ``design --criticality`` classify with): at the default spacing, and checked only where
    that leaves ``c2`` within 3 fit errors of 0, or where asked."""
    from types import SimpleNamespace

    import magfil.orbit.modemap as modemap

    calls = []

    def fake(c2, error):
        def criticality(spacing, check):
            calls.append(check)
            return SimpleNamespace(
                coefficient=c2 if not check else 7.1e-3, error=error if not check else 1.3e-4
            )

        def sampler(gait, *args):  # the setup once, then the samples per call
            setups.append(gait)
            return criticality

        return sampler

    setups = []
    monkeypatch.setattr(modemap, "_sampler", fake(5.17e-3, 2.3e-3))  # N = 40, Mn = 2.9
    assert modemap.classified_pitchfork(None).coefficient == 7.1e-3 and calls == [False, True]
    assert len(setups) == 1  # the check reuses the first try's tangent, vector and corrector
    calls.clear()
    monkeypatch.setattr(modemap, "_sampler", fake(-5.627e-2, 1.3e-5))  # N = 10, resolved
    assert modemap.classified_pitchfork(None).coefficient == -5.627e-2 and calls == [False]
    calls.clear()
    assert modemap.classified_pitchfork(None, check=True).coefficient == 7.1e-3 and calls == [True]


@pytest.mark.slow
def test_cli_orbit_pitchfork_checks_the_spacing_by_itself_near_the_mn_zero(capsys):
    """N = 40, M0 = 0.05, Mn = 2.9 without --check-spacing: the default spacing leaves c2 =
    +5.17e-3 +- 2.3e-3 (not resolved), so the command checks it and prints +7.0960e-03 at
    half the spacing, supercritical (~20 s)."""
    from magfil import cli

    argv = ["orbit", "--pitchfork", "0.02", "--links", "40", "--mn", "2.9", "--m0", "0.05", "--sp", "1.72"]
    assert cli.main([*argv, "--polarity", "opposite"]) == 0
    out = capsys.readouterr().out
    assert "c2 = +7.09" in out and "at spacing 0.000625" in out and "the spacing checked" in out
    assert "supercritical" in out and "not resolved\n" not in out.replace("was not resolved)", "")


@pytest.mark.slow
def test_precise_samples_make_the_amplitude_coefficient_reproduce_at_n100():
    """N = 100, M0 = 0.1: the pitchfork located in two windows (1.5e-6 apart in Sp), each
    classified with ``precise=True``: ``a`` agrees to 1e-4 relative (measured 1.7e-5 for this
    pair; 1.2e-4 for these two at the default tolerances) and lies within 2e-4 of the page's
    precise values (1.8e-4 over six gaits); ``c2``, which depends on the tangent at each,
    differs by 6.4e-4 (~1 min)."""
    from magfil.orbit.modemap import pitchfork_criticality as filament_criticality
    from magfil.orbit.modemap import symmetric_test, trace_zero

    base = FilamentParams(sperm_number=1.89, m0_fraction=0.1, polarity="opposite", n_links=100)
    crit = []
    for window, step in (((1.8828, 1.9028), 0.0025), ((1.875, 1.915), 0.005)):
        curve = trace_zero(symmetric_test("pitchfork", base), [0.1], window, scan_step=step)
        crit.append(filament_criticality(curve.states[0], precise=True))
    a = [c.amplitude_coefficient for c in crit]
    assert a[0] == pytest.approx(a[1], rel=1e-4) and a[0] == pytest.approx(-1.95110e-3, rel=2e-4)
    assert all(c.kind == "subcritical" for c in crit)


def test_the_pages_precise_table_is_the_scripts_output():
    """*Tighter samples*: each row's c2 and a, default and precise, against
    docs/scripts/criticality_precise.py's output, and the spreads the text quotes."""
    import re
    from pathlib import Path

    from test_pinned_bifurcations import doc_table

    log = (Path(__file__).parents[1] / "docs/scripts/output/criticality_precise.txt").read_text()
    runs = re.findall(
        r"^  (.+?) (default|precise): c2 ([-+0-9.e]+) \(fit error [^)]*\), a ([-+0-9.e]+)", log, re.M
    )
    assert len(runs) == 10
    rows = doc_table("| gait (N = 100, M0 = 0.1) | c2, default |")
    assert len(rows) == 6
    cells = [c for row in rows for c in row[1:] if c]
    for _, _, c2, a in runs:
        assert f"{float(c2):.7e}" in cells and f"{float(a):.6e}" in cells, (c2, a)
    assert len(cells) == 2 * len(runs)
    spreads = dict(
        re.findall(r"^(default \(4\): a|precise \(6\): a) from .* spread ([0-9.e+-]+) relative", log, re.M)
    )
    text = (Path(__file__).parents[1] / "docs/bifurcations.md").read_text()
    section = text[text.index("**Tighter samples: `--precise`**") :][:4000]
    assert spreads == {"default (4): a": "6.7e-04", "precise (6): a": "1.8e-04"}
    assert "1.8e-4 relative over the six precise values" in section and "6.7e-4 over the four" in section
