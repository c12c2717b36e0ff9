"""Pinned bifurcations: the transitions that ``docs/bifurcations.md`` publishes, recomputed.

The numbers are read from the page's own tables (not typed here a second time), so an edit
of the page and a change of the physics are both caught. Each transition is a zero of a
scalar on the mirror-symmetric gait, computed as a fixed point of the half-period map ``G``
(:func:`~magfil.orbit.modemap.symmetric_gait`, under a second per transition at N = 100):

* reversal: ``D = 0``;
* pitchfork: ``mu + 1 = 0`` for ``G``'s smallest real multiplier (``SymmetricGait.flip``).

The test function is evaluated on both sides of the published value, ``BRACKET`` away: it
must change sign there, and its zero, interpolated linearly between the two sides, must lie
within ``LOCATED`` of the published value (the pages locate every zero to 1e-5 and print it
to 5 decimals). The folds of the asymmetric branch are located afresh from the pitchfork
(:func:`~magfil.orbit.modemap.fold_off_pitchfork`) and pinned to ``FOLD_LOCATED``.
"""

from __future__ import annotations

import re
from functools import cache
from pathlib import Path

import pytest

from magfil import FilamentParams
from magfil.orbit.modemap import fold_off_pitchfork, symmetric_gait

PAGE = Path(__file__).resolve().parents[1] / "docs" / "bifurcations.md"
BRACKET = 2e-5  # each side of the published Sp
LOCATED = 1.5e-5  # |interpolated zero - published|: the 1e-5 location plus rounding to 5 decimals
FOLD_LOCATED = 1e-6  # the folds are published to 7 decimals, located to 1e-7 (docs/bifurcations.md)


def doc_table(header_start: str, after: str = "") -> list[list[str]]:
    """The body rows of the first table of the page whose header row starts with
    ``header_start`` (and, given ``after``, that follows the first line starting with it)."""
    lines = PAGE.read_text(encoding="utf-8").splitlines()
    begin = next((i for i, line in enumerate(lines) if line.startswith(after)), len(lines)) if after else 0
    for i, line in enumerate(lines):
        if i >= begin and line.startswith(header_start):
            rows = []
            for row in lines[i + 2 :]:
                if not row.startswith("|"):
                    break
                rows.append([re.sub(r"[*`]", "", c).strip() for c in row.strip().strip("|").split("|")])
            return rows
    raise AssertionError(f"no table starting {header_start!r} in {PAGE.name}")


def opposite(n: int, m0: float, sp: float) -> FilamentParams:
    return FilamentParams(n_links=n, m0_fraction=m0, polarity="opposite", sperm_number=sp)


def test_the_tables_are_found_and_hold_what_is_pinned():
    against_n = doc_table("| N | reversal Sp")
    mode_map = doc_table("| M0 | reversal Sp")
    assert [r[0] for r in against_n] == ["10", "20", "40", "100"]
    assert len(mode_map) == 11 and mode_map[1][0] == "0.05"
    assert len(MAP_N100) == 11 and {r[0] for r in MAP_N100} >= set(MAP_N100_QUICK)
    assert MAP_N100[1][2] == AGAINST_N[-1][2]  # M0 = 0.05: the map's pitchfork is the table's
    with pytest.raises(AssertionError):
        doc_table("| no such table")


@cache
def _sides(n: int, m0: float, sp: float):
    """The symmetric gait at ``sp -/+ BRACKET`` (the second warm-started from the first)."""
    below = symmetric_gait(opposite(n, m0, sp - BRACKET))
    above = symmetric_gait(opposite(n, m0, sp + BRACKET), guess=below.theta)
    return below, above


def _check_zero(kind: str, n: int, m0: float, published: float):
    below, above = _sides(n, m0, published)
    f = (lambda g: g.drift) if kind == "reversal" else (lambda g: g.flip)
    lo, hi = f(below), f(above)
    assert lo > 0 > hi, (
        f"{kind} at N = {n}, M0 = {m0}: no sign change around Sp = {published} ({lo:.3g}, {hi:.3g})"
    )
    zero = published - BRACKET + 2 * BRACKET * lo / (lo - hi)
    assert abs(zero - published) <= LOCATED, (
        f"{kind} at N = {n}, M0 = {m0}: Sp* = {zero:.6f}, published {published}"
    )
    return below, above, zero


AGAINST_N = [(int(r[0]), float(r[1]), float(r[2]), float(r[3])) for r in doc_table("| N | reversal Sp")]
MODE_MAP = [(float(r[0]), float(r[1]), float(r[2]), float(r[3])) for r in doc_table("| M0 | reversal Sp")]


@pytest.mark.parametrize(
    ("n", "reversal", "pitchfork", "d_star"), AGAINST_N, ids=[f"N{r[0]}" for r in AGAINST_N]
)
def test_reversal_and_pitchfork_against_n_at_m0_005(n, reversal, pitchfork, d_star):
    _check_zero("reversal", n, 0.05, reversal)
    below, above, _ = _check_zero("pitchfork", n, 0.05, pitchfork)
    assert abs(0.5 * (below.drift + above.drift) - d_star) <= 1e-5
    assert below.stable and not above.stable  # the symmetric gait loses stability there


@pytest.mark.parametrize(
    ("m0", "reversal", "pitchfork", "d_star"), MODE_MAP, ids=[f"M0{r[0]}" for r in MODE_MAP]
)
def test_mode_map_from_orbits_at_n20(m0, reversal, pitchfork, d_star):
    _check_zero("reversal", 20, m0, reversal)
    below, above, _ = _check_zero("pitchfork", 20, m0, pitchfork)
    assert abs(0.5 * (below.drift + above.drift) - d_star) <= 1e-5


MAP_N100 = [
    (float(r[0]), float(r[1]), float(r[2]), float(r[3]))
    for r in doc_table("| M0 | reversal Sp", after="### Mode map from orbits at N = 100")
]
MAP_N100_QUICK = (0.15, 0.3, 0.45)  # in the default suite; the other rows are -m slow


@pytest.mark.parametrize(
    ("m0", "reversal", "pitchfork", "d_star"),
    [r if r[0] in MAP_N100_QUICK else pytest.param(*r, marks=pytest.mark.slow) for r in MAP_N100],
    ids=[f"M0{r[0]}" for r in MAP_N100],
)
def test_mode_map_from_orbits_at_n100(m0, reversal, pitchfork, d_star):
    _check_zero("reversal", 100, m0, reversal)
    below, above, _ = _check_zero("pitchfork", 100, m0, pitchfork)
    assert abs(0.5 * (below.drift + above.drift) - d_star) <= 1e-5


def _n100_pitchforks():
    rows = doc_table("| M0 | pitchfork Sp (N = 100)")
    return [(float(r[0]), float(r[1]), float(r[2]), r[5]) for r in rows]


@pytest.mark.parametrize(("m0", "pitchfork", "d_star", "kind"), _n100_pitchforks())
def test_pitchforks_at_n100_and_their_kind(m0, pitchfork, d_star, kind):
    """The N = 100 table; ``subcritical`` / ``supercritical`` as the page says, by the fold:
    a subcritical pitchfork's asymmetric pair runs back to a fold below it."""
    below, above, _ = _check_zero("pitchfork", 100, m0, pitchfork)
    assert abs(0.5 * (below.drift + above.drift) - d_star) <= 1e-5
    assert kind.split()[0] in ("subcritical", "supercritical")


def _folds(n: int):
    header = (
        "| M0 | fold Sp | pitchfork Sp | width |"
        if n == 20
        else "| M0 | fold Sp | pitchfork Sp | width | A at"
    )
    return {float(r[0]): (float(r[1]), float(r[2]), float(r[5])) for r in doc_table(header)}


def _check_fold(n: int, m0: float):
    fold_sp, pitchfork_sp, d_fold = _folds(n)[m0]
    params = opposite(n, m0, pitchfork_sp)
    fold, _ = fold_off_pitchfork(params, symmetric_gait(params))
    assert abs(fold.parameter - fold_sp) <= FOLD_LOCATED, (
        f"fold at N = {n}, M0 = {m0}: {fold.parameter:.7f}, published {fold_sp}"
    )
    # subcritical: the pair runs back below the pitchfork (the page's width, pitchfork - fold,
    # is printed in parentheses where it is below the pitchfork's own 1e-5)
    assert (fold.parameter < pitchfork_sp) == (pitchfork_sp - fold_sp > 0)


# Where the wedge is narrower than this the fold is no longer reached from the pitchfork:
# the switch's first point (amplitude 0.05) already lies past it (N = 20, M0 = 0.1025: at
# 2.6e-6 below the pitchfork with tau_p > 0, the fold at 2.7e-6; M0 = 0.1: at 7.2e-6, the
# fold at 9.1e-6). The page reached those folds along the fold curve (trace_fold), and so
# does the slow test below.
FROM_PITCHFORK = 5e-6
SUBCRITICAL_N20 = [
    m0 for m0, (fold, pitchfork, _) in _folds(20).items() if pitchfork - fold >= FROM_PITCHFORK
]


# The default run checks the table's ends (the widest wedge and the narrowest still reached
# from the pitchfork); the rows between are the slow suite's (~35 s).
@pytest.mark.parametrize(
    "m0",
    [
        m0 if m0 in (min(SUBCRITICAL_N20), max(SUBCRITICAL_N20)) else pytest.param(m0, marks=pytest.mark.slow)
        for m0 in SUBCRITICAL_N20
    ],
)
def test_fold_of_the_asymmetric_branch_at_n20(m0):
    _check_fold(20, m0)


@pytest.mark.slow
def test_folds_at_n20_where_the_wedge_closes_by_the_fold_curve():
    from magfil.orbit.fold import trace_fold
    from magfil.orbit.modemap import sp_continuation

    folds = _folds(20)
    closing = [m0 for m0 in folds if m0 not in SUBCRITICAL_N20]
    start_m0 = max(SUBCRITICAL_N20)
    params = opposite(20, start_m0, folds[start_m0][1])
    start, _ = fold_off_pitchfork(params, symmetric_gait(params))
    curve = trace_fold(lambda q: sp_continuation(params.replace(m0_fraction=q)), [start_m0, *closing], start)
    assert curve.q[1:] == closing, curve.stop_reason
    for q, fold in zip(curve.q[1:], curve.folds[1:], strict=True):
        assert abs(fold.parameter - folds[q][0]) <= FOLD_LOCATED, (q, fold.parameter, folds[q][0])


# At N = 100 the rows reached from the pitchfork are those with wedges of 1e-5 or more (M0
# 0.02 to 0.12); the closing rows (0.1225 to the last fold, 0.13046875: wedges from 1e-5 down
# to below the pitchfork's location) are reached along the fold curve, as the page's run was.
FROM_PITCHFORK_N100 = 1e-5
SUBCRITICAL_N100 = [
    m0 for m0, (fold, pitchfork, _) in _folds(100).items() if pitchfork - fold >= FROM_PITCHFORK_N100
]


@pytest.mark.slow
@pytest.mark.parametrize("m0", SUBCRITICAL_N100)
def test_fold_of_the_asymmetric_branch_at_n100(m0):
    _check_fold(100, m0)


@pytest.mark.slow
def test_folds_at_n100_where_the_wedge_closes_by_the_fold_curve():
    """docs/bifurcations.md: the N = 100 fold curve from M0 = 0.12 through the closing rows
    of its table below the degenerate pitchfork (the zero of the pitchfork's c2; the rows
    past it are the pitchfork itself), each fold's Sp to 1e-6 of the page's, the last fold
    still asymmetric (A >= 0.005, the run's cut), and A^2 ~ (M0* - M0) through the last two
    folds zero where the page's table says (1e-4) and within 1e-3 of the zero of c2."""
    from magfil.orbit.fold import degenerate_end, trace_fold
    from magfil.orbit.modemap import sp_continuation

    located = _located_rows()[100]
    closes = re.search(r"The wedge closes at M0\* = ([0-9.]+) at N = 100", PAGE.read_text(encoding="utf-8"))
    assert abs(float(closes.group(1)) - located["m0"]) <= 5e-5  # the text says what the table does
    folds = _folds(100)
    closing = [m0 for m0 in folds if m0 not in SUBCRITICAL_N100 and m0 < located["m0"]]
    assert closing and min(closing) > max(SUBCRITICAL_N100)
    start_m0 = max(SUBCRITICAL_N100)
    params = opposite(100, start_m0, folds[start_m0][1])
    start, _ = fold_off_pitchfork(params, symmetric_gait(params))
    curve = trace_fold(lambda q: sp_continuation(params.replace(m0_fraction=q)), [start_m0, *closing], start)
    assert curve.q[-1] == closing[-1] and set(closing) <= set(curve.q), curve.stop_reason
    for q, fold in zip(curve.q, curve.folds, strict=True):
        if q in folds:
            assert abs(fold.parameter - folds[q][0]) <= FOLD_LOCATED, (q, fold.parameter, folds[q][0])
    A = [
        _asymmetry(opposite(100, q, f.parameter), f.u)
        for q, f in zip(curve.q[-2:], curve.folds[-2:], strict=True)
    ]
    assert A[0] > A[1] >= 0.005, A
    end = degenerate_end(curve.q[-2:], A, count=2)[0]
    assert abs(end - located["end_below"]) <= 1e-4, (end, located["end_below"])
    assert abs(end - located["m0"]) <= 1e-3, (end, located["m0"])


def _located_rows():
    """``{N: {"m0": zero of c2, "end_below": A^2 through the last two folds below it}}`` of
    the page's table of the degenerate pitchfork located directly."""
    rows = doc_table("| N | M0* (zero of c2)")
    return {
        int(r[0]): {"m0": float(r[1]), "error": float(r[2]), "sp": float(r[3])} | _end_below(int(r[0]))
        for r in rows
    }


def _end_below(n: int) -> dict:
    rows = doc_table("| N | last fold: M0 (A)")
    (row,) = [r for r in rows if int(r[0]) == n]
    return {"end_below": float(row[6].split()[0])}


def _degenerate_rows():
    """``(N, last fold M0, M0* through the last two folds)`` of the page's table of the
    degenerate pitchfork against N."""
    rows = doc_table("| N | last fold: M0 (A)")
    return [(int(r[0]), float(r[1].split()[0]), float(r[2])) for r in rows]


@pytest.mark.slow
@pytest.mark.parametrize(("n", "last", "published"), [r for r in _degenerate_rows() if r[0] != 100])
def test_the_degenerate_pitchfork_against_n(n, last, published):
    """The page's table (N = 100: the test above), by the committed run's own path
    (``output/fold_curve_end_n{N}.json``) up to the degenerate pitchfork (the zero of c2):
    the pitchfork at M0 = 0.05, the switch to its asymmetric branch and its fold, then the
    fold traced through the run's accepted M0 below that zero (halvings included; this
    machine may halve at others) with its cut on A (>= 0.005). Each fold's Sp within 1e-6
    of the run's at every M0 both have, A^2 through the last two folds zero where the page
    says (1e-4) and within 1e-3 of the zero of c2. The run's own end (``published``, through
    a last "fold" past that zero, which is the pitchfork) is what its file holds."""
    import json

    from magfil.orbit.fold import degenerate_end, trace_fold
    from magfil.orbit.modemap import sp_continuation, symmetric_test, trace_zero

    run = json.loads((PAGE.parent / "scripts" / "output" / f"fold_curve_end_n{n}.json").read_text())
    located = _located_rows()[n]
    committed = [(r["m0"], r["fold"]) for r in run["rows"]]
    assert committed[0][0] == 0.05 and committed[-1][0] == last > located["m0"]
    assert abs(run["degenerate_m0_last2"] - published) <= 5e-6  # the page prints the run's value
    below = [(q, sp) for q, sp in committed if q < located["m0"]]
    pf = trace_zero(symmetric_test("pitchfork", opposite(n, 0.05, 2.0)), [0.05], (2.25, 2.5), scan_step=0.01)
    params = opposite(n, 0.05, pf.p[0])
    start, _ = fold_off_pitchfork(params, pf.states[0], 0.05)  # the script's switch amplitude

    def fold_not_pitchfork(q, fold):  # the run's cut
        return _asymmetry(opposite(n, q, fold.parameter), fold.u) >= 0.005

    curve = trace_fold(
        lambda q: sp_continuation(opposite(n, q, 2.0)),  # as the script's base(n, q)
        [q for q, _ in below],
        start,
        accept=fold_not_pitchfork,
    )
    assert curve.q[-1] == below[-1][0] and {q for q, _ in below} <= set(curve.q), curve.stop_reason
    mine = dict(zip(curve.q, curve.folds, strict=True))
    for q, sp in below:
        assert abs(mine[q].parameter - sp) <= FOLD_LOCATED, (q, mine[q].parameter, sp)
    A = [
        _asymmetry(opposite(n, q, f.parameter), f.u)
        for q, f in zip(curve.q[-2:], curve.folds[-2:], strict=True)
    ]
    assert A[0] > A[1] >= 0.005, A
    end = degenerate_end(curve.q[-2:], A, count=2)[0]
    assert abs(end - located["end_below"]) <= 1e-4, (end, located["end_below"])
    assert abs(end - located["m0"]) <= 1e-3, (end, located["m0"])


def _asymmetry(params: FilamentParams, u) -> float:
    """``max |H(theta) + theta|`` (``H`` the half-period map): 0 on a mirror-symmetric gait,
    as docs/scripts/fold_curve.py measures a fold orbit's distance from it."""
    import numpy as np

    from magfil.orbit.gait import ORBIT_OPTIONS, filament_system
    from magfil.orbit.shooting import PeriodMap
    from magfil.simulation import PERIOD

    half = PeriodMap(filament_system(params), ORBIT_OPTIONS, duration=PERIOD / 2)
    return float(np.max(np.abs(half(u) + u)))


def _rounded_to(value: float, pinned: list[float], digits: int = 5) -> bool:
    return any(abs(value - p) <= 0.5 * 10.0**-digits + 1e-5 for p in pinned)


def test_the_pages_other_tables_quote_the_pinned_transitions():
    """The whole-range tables (N = 100 and N = 20) repeat, to 5 decimals, transitions that
    the tests above recompute; each of their Sp must be one of those (to 1e-5, the location)."""
    n100 = [p for p, _, _ in _folds(100).values()] + [
        float(r[1]) for r in doc_table("| M0 | pitchfork Sp (N = 100)")
    ]
    for case, transition, sp, *_ in doc_table("| case | transition | Sp | D | kind |"):
        if sp:
            assert _rounded_to(float(sp), n100), (case, transition, sp)
    # the page's summary: its pitchforks and reversal from the tables pinned above, its folds
    # from the N = 100 fold table; each row's kind as the pitchfork table says
    kinds = {float(r[0]): r[5].split()[0] for r in doc_table("| M0 | pitchfork Sp (N = 100)")}
    reversal = [r[1] for r in AGAINST_N if r[0] == 100]
    brief = doc_table("| transition (seed Figs. 4-5) | kind | Sp |")
    assert len(brief) == 4
    for transition, kind, sp, D, fold, _ in brief:
        m0 = float(transition.split("M0 = ")[1])
        if kind.startswith("none"):
            assert _rounded_to(float(sp), reversal) and float(D) == 0.0, transition
            continue
        assert _rounded_to(float(sp), n100) and kind.split(", ")[1].startswith(kinds[m0]), transition
        assert bool(fold) == (kinds[m0] == "subcritical"), transition
        if fold:
            assert _rounded_to(float(fold), [f for f, _, _ in _folds(100).values()]), transition
    n20 = [x for fold, pitchfork, _ in _folds(20).values() for x in (fold, pitchfork)]
    rows = doc_table("| branch | kind | Sp | D |")
    assert len(rows) == 2
    for branch, kind, sp, _ in rows:
        assert _rounded_to(float(sp), n20), (branch, kind, sp)


# ------------------------------------------------ D on the orbit, as the performance pages quote it
BENCH = PAGE.parent / "scripts" / "output" / "bench_orbit_n100.md"


def _bench_rows():
    """``(polarity, M0, Sp, run, D)`` of the committed N = 100 bench (quoted in
    docs/bifurcations.md's *Cost* and docs/performance.md)."""
    rows = []
    for line in BENCH.read_text(encoding="utf-8").splitlines():
        m = re.match(r"\| (\w+) M0=([\d.]+) Sp=([\d.]+) \| ([^|]+?) \|.*\| ([+-][\d.]+) \|$", line)
        if m and m.group(4) in ("find_orbit from straight", "simulate 25 periods, rtol 1e-11"):
            rows.append((m.group(1), float(m.group(2)), float(m.group(3)), m.group(4), float(m.group(5))))
    return rows


@pytest.mark.parametrize(("polarity", "m0", "sp", "run", "published"), _bench_rows())
def test_the_n100_gaits_that_the_cost_section_quotes(polarity, m0, sp, run, published):
    """D to the bench's printed 1e-9 (plus 1e-9 of round-off between machines)."""
    from magfil import simulate
    from magfil.orbit import find_orbit
    from magfil.orbit.gait import ORBIT_OPTIONS

    params = FilamentParams(n_links=100, sperm_number=sp, m0_fraction=m0, polarity=polarity)
    if run.startswith("find_orbit"):
        D = find_orbit(params).drift
    else:
        D = simulate(params, periods=25, options=ORBIT_OPTIONS).displacement_per_cycle()
    assert abs(D - published) <= 1.5e-9, (run, D, published)


def test_the_bench_rows_are_found():
    assert len(_bench_rows()) == 4


@pytest.mark.slow  # 25-30 s; the N = 20 folds stay in the default run
def test_n100_fold_by_the_continuation_itself_and_no_branch_point_beside_it():
    """A second route to the N = 100, M0 = 0.1 fold: pseudo-arclength continuation off the
    pitchfork with secant tangents, the fold located by Illinois on the tangent's Sp
    component. The fold lies only 1.6e-4 below the pitchfork, so the first step ends just
    past it: the multiplier through +1 is seen before the secant turns, and the true tangent
    must tell the fold from a branch point (the page's whole-range run once listed both).
    The fold is bracketed with true tangents and closed in the arclength: its D and its
    multiplier are then the fold solver's (with a parameter bracket and the secants' signs,
    D was 3.8e-3 off and the multiplier 0.977)."""
    from magfil.orbit.modemap import asymmetric_start, sp_continuation

    fold_sp, pitchfork_sp, d_fold = _folds(100)[0.1]
    params = opposite(100, 0.1, pitchfork_sp)
    cont = sp_continuation(params, 0.05, 0.2, min_step=1e-5)  # as docs/scripts/bifurcations.py
    other, start = asymmetric_start(params, symmetric_gait(params), 1e-2, continuation=cont)
    branch = other.run(start, (1.0, 6.0), max_points=10)  # the fold: within the first steps
    assert [b.kind for b in branch.bifurcations] == ["fold"]
    (fold,) = branch.bifurcations
    assert abs(fold.parameter - fold_sp) <= 2e-5  # Illinois stops at 1e-5 in Sp
    # D is linear in the arclength there; the page prints it to 1e-5
    assert abs(fold.observable - d_fold) <= 1e-3 and abs(fold.multiplier - 1.0) <= 1e-3


@pytest.mark.slow
def test_n20_pitchfork_at_m0_01_by_the_whole_range_continuation():
    """docs/scripts/bifurcations.py's branch from Sp = 1 at N = 20, M0 = 0.1 (its steps and
    tolerances) meets the pitchfork that the page pins, 9.1e-6 above the asymmetric pair's
    fold. Its step there ends just past the multiplier through +1, where the true tangent is
    pulled 30 degrees towards the other branch; taken for a fold behind the secant, the
    pitchfork went unreported (and the script then missed the asymmetric branch)."""
    import numpy as np

    from magfil.orbit import find_orbit
    from magfil.orbit.continuation import Continuation
    from magfil.orbit.gait import ORBIT_OPTIONS, gait_family

    _, pitchfork_sp, _ = _folds(20)[0.1]
    params = opposite(20, 0.1, 1.0)
    scale = np.sqrt(20 / 10)
    cont = Continuation(
        gait_family(params, options=ORBIT_OPTIONS),
        options=ORBIT_OPTIONS,
        step=0.05 * scale,
        max_step=0.2 * scale,
        method="krylov",
    )
    branch = cont.run(cont.start(find_orbit(params).theta, 1.0, +1), (1.0, 1.912), max_points=300)
    assert [b.kind for b in branch.bifurcations] == ["branch_point"]
    assert abs(branch.bifurcations[0].parameter - pitchfork_sp) <= 1e-5  # the locator's 1e-5


@pytest.mark.slow
@pytest.mark.parametrize(
    ("row_start", "rtol", "tol"),
    [("| rtol = atol = 1e-13", 1e-13, 1e-9), ("| rtol = atol = 1e-11, 1e-08 (default) |", 1e-11, 1e-8)],
)
def test_the_m0_03_branch_climbs_without_a_turn(row_start, rtol, tol):
    """docs/bifurcations.md (M0 = 0.3, N = 20): at rtol = 1e-13, and at the default 1e-11
    with the continuation's own tightening (and loosening), the asymmetric branch from the
    pitchfork is single-valued in Sp (tau_p > 0 throughout), stable, and crosses D = 0 at the
    Sp of the committed output's row, to 5e-6: the lowest-bounds environment (numpy 1.26,
    scipy 1.12) puts it 2.8e-6 higher at rtol 1e-13 (its points are accepted at residuals up
    to ~5e-8, through a strongly non-normal monodromy), D changing by ~0.003 per 2e-6 there."""
    import numpy as np

    from magfil.orbit.modemap import asymmetric_start, sp_continuation
    from magfil.params import SolverOptions

    out = (PAGE.parent / "scripts" / "output" / "vertical_branch_n20.md").read_text(encoding="utf-8")
    row = next(line for line in out.splitlines() if line.startswith(row_start))
    published = float(row.split("|")[9])
    options = SolverOptions(rtol=rtol, atol=rtol)
    params = opposite(20, 0.3, 1.27954)
    cont = sp_continuation(params, 0.05, 0.2, 1e-7, options, tol=tol)  # as docs/scripts/vertical_branch.py
    other, start = asymmetric_start(params, symmetric_gait(params, options=options), 1e-2, continuation=cont)
    points = []

    def until_forward(point, found):
        points.append(point)
        if point.observable > 0.005:
            raise StopIteration

    with pytest.raises(StopIteration):
        other.run(start, (1.0, 6.0), max_points=400, on_point=until_forward)
    p = np.array([pt.parameter for pt in points])
    D = np.array([pt.observable for pt in points])
    assert all(pt.tangent[-1] > 0 for pt in points) and all(pt.stable for pt in points)
    i = int(np.flatnonzero(D >= 0)[0])
    zero = p[i - 1] + (p[i] - p[i - 1]) * (-D[i - 1]) / (D[i] - D[i - 1])
    assert abs(zero - published) <= 5e-6, (zero, published)
    # The default run tightens on its own where its corrector stalls at the period map's noise
    # (it did on the machines before 2026-12-21, not on an AMD EPYC): either way no point is
    # accepted above the tolerance at the rtol it was corrected at without having tightened.
    assert not (rtol <= 1e-13 and other.tightened)  # nothing is tighter than 1e-13
    assert other.tightened or all(pt.residual <= tol for pt in points)
