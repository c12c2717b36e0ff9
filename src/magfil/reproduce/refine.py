"""Figs. 3(a) and 4(a): the coarse grid of both polarities, then points where they matter.

The coarse grid is one sweep per polarity (``M0 = 0`` once for both); each level of
refinement bisects every bracket of a sign or mode change of the opposite-polarity curves
and, over the first levels, closes in on every extremum (:func:`curves`). All points go
through the shared point store of :class:`~magfil.reproduce.runs.Runs`.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from .plan import PAPER_M0, REFINE_OPPOSITE_M0, REFINE_SAME_M0
from .runs import Runs, as_table, concat, curve, select


def new_points(candidates: Iterable[float], existing: np.ndarray) -> list[float]:
    """The candidates not yet sampled (to 1e-6), rounded to 5 decimals, sorted."""
    out: list[float] = []
    for sp in candidates:
        sp = float(round(sp, 5))
        if sp > 0 and not np.isclose(existing, sp, atol=1e-6).any() and not np.isclose(out, sp).any():
            out.append(sp)
    return sorted(out)


def brackets(sp: np.ndarray, D: np.ndarray, mode: np.ndarray) -> list[tuple[float, float]]:
    """Adjacent samples between which the mode or the sign of ``D`` changes."""
    out = []
    for i in range(sp.size - 1):
        if mode[i] != mode[i + 1] or np.sign(D[i]) != np.sign(D[i + 1]):
            out.append((float(sp[i]), float(sp[i + 1])))
    return out


def around(sp: np.ndarray, i: int, k: int) -> list[float]:
    """``k`` points on each side of sample ``i``, up to its neighbours."""
    lo = sp[max(i - 1, 0)]
    hi = sp[min(i + 1, sp.size - 1)]
    return list(np.linspace(lo, sp[i], k + 2)[1:-1]) + list(np.linspace(sp[i], hi, k + 2)[1:-1])


def _optimum_points(same, k: int) -> list[dict]:
    """Fig. 3(a): a local grid around each same-polarity curve's optimum."""
    out = []
    for m0 in REFINE_SAME_M0:
        sp, D, _ = curve(same, m0)
        if sp.size >= 3:
            out += [
                dict(polarity="same", m0_fraction=m0, sperm_number=s)
                for s in new_points(around(sp, int(np.argmax(D)), k), sp)
            ]
    return out


def _bracket_points(opp, k: int, extrema: bool) -> list[dict]:
    """Fig. 4(a): points inside every sign and mode change (and, if ``extrema``, around the extrema)."""
    out = []
    for m0 in REFINE_OPPOSITE_M0:
        sp, D, mode = curve(opp, m0)
        if sp.size < 3:
            continue
        cand: list[float] = []
        for a, b in brackets(sp, D, mode):
            cand += list(np.linspace(a, b, k + 2)[1:-1])
        if extrema:
            fwd = np.flatnonzero(mode == "forward")
            if fwd.size:
                cand += around(sp, int(fwd[np.argmax(D[fwd])]), k)
            cand += around(sp, int(np.argmin(D)), k)
        out += [dict(polarity="opposite", m0_fraction=m0, sperm_number=s) for s in new_points(cand, sp)]
    return out


def _coarse(runs: Runs):
    """The coarse grid of both polarities, as one dataset ``(polarity, m0_fraction, sperm_number)``.

    ``M0 = 0`` has no left magnet, so its polarity means nothing: its opposite-polarity
    points are the same-polarity ones (bit for bit, ``tests/test_reproduce.py``), computed
    once and entered under both polarities.
    """
    import xarray as xr

    plan = runs.plan
    sp = plan.sp_grid
    same = runs.sweep(
        "coarse-same",
        grid={"polarity": ["same"], "m0_fraction": PAPER_M0, "sperm_number": sp},
        shapes=plan.explorer,
    )
    magnets = [m for m in PAPER_M0 if m != 0.0]
    opp = runs.sweep(
        "coarse-opposite",
        grid={"polarity": ["opposite"], "m0_fraction": magnets, "sperm_number": sp},
        shapes=plan.explorer,
    )
    if 0.0 in PAPER_M0:
        zero = same.sel(m0_fraction=[0.0]).assign_coords(polarity=np.array(["opposite"], dtype=object))
        opp = xr.concat([zero, opp], dim="m0_fraction", data_vars="all", coords="different", compat="equals")
    coarse = xr.concat([same, opp], dim="polarity", data_vars="all", coords="different", compat="equals")
    coarse.attrs = dict(same.attrs)
    return coarse


def curves(runs: Runs):
    """Figs. 3(a) and 4(a): the coarse grid of both polarities, then the refinements.

    The coarse grid keeps each point's gait (it is also the explorer's grid). Each level of
    refinement puts ``plan.refine_points`` points inside every bracket of a sign or mode
    change of the opposite polarity (one point: bisection, so that the points go where the
    mode changes) and, for the first ``plan.refine_extrema_levels`` levels, the same number
    on each side of every curve's extrema (the same-polarity optima, the opposite-polarity
    forward optimum and minimum), closing in on them. Returns ``(same, opposite, coarse)``:
    two curve tables and the coarse sweep dataset.
    """
    plan = runs.plan
    coarse = _coarse(runs)
    table = as_table(coarse, "coarse")
    same, opp = select(table, "same"), select(table, "opposite")
    for level in range(1, plan.refine_levels + 1):
        extrema = level <= plan.refine_extrema_levels
        todo = _bracket_points(opp, plan.refine_points, extrema)
        todo += _optimum_points(same, plan.refine_points) if extrema else []
        if not todo:
            break
        refined = as_table(runs.sweep(f"refine{level}", path=todo), f"refine-{level}")
        optimum = _restage(select(refined, "same"), "refine-optimum")
        if optimum.sizes["point"]:
            same = concat([same, optimum])
            zero = optimum.isel(point=np.flatnonzero(optimum["m0_fraction"].values == 0.0))
            if zero.sizes["point"]:  # M0 = 0 serves both polarities (see _coarse)
                zero["polarity"] = ("point", np.full(zero.sizes["point"], "opposite"))
                opp = concat([opp, zero])
        if (refined["polarity"].values == "opposite").any():
            opp = concat([opp, select(refined, "opposite")])
    same.attrs["polarity"], opp.attrs["polarity"] = "same", "opposite"
    return concat([same]), concat([opp]), coarse


def _restage(table, stage: str):
    table["stage"] = ("point", np.full(table.sizes["point"], stage))
    return table
