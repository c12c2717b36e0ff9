"""The step-out curve: a filament's mean turning rate in a rotating field, either side of step-out.

The figure of ``magfil orbit --step-out --figure`` and of ``docs/scripts/step_out_curve.py``:
each slip branch (:class:`~magfil.orbit.slip.SlipBranch`) as points of its turning rate over
the field's against the parameter followed, the synchronous gait beyond its step-out as a
thick line at rate 1 and the step-out itself as a dotted line. For a branch in the Mason
number the rigid rod's curve (Adler: ``1 - sqrt(1 - (12 m)^2)``, then 1) is drawn beside it,
with ``m`` the net moment of the filament's end magnets.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..orbit.gait import SYMBOLS
from .style import use_agg


def net_moment_fraction(params) -> float:
    """The net moment of the end magnets over the Mason number's: 1 for same polarity,
    ``|1 - 2 M0|`` for opposite (docs/bifurcations.md, the rigid rod's step-out)."""
    return 1.0 if params.polarity == "same" else abs(1.0 - 2.0 * params.m0_fraction)


def draw_step_out(ax, branches) -> None:
    """Draw ``branches`` (``(label, SlipBranch)`` pairs, all in the same parameter) on ``ax``."""
    for k, (label, branch) in enumerate(branches):
        colour = f"C{k}"
        w = branch.orbits[0].params.built_field().frequency
        rate = np.array([o.rotation_rate for o in branch.orbits]) / w
        ax.plot(branch.values, rate, "o-", color=colour, ms=3.5, lw=1, label=f"{label}: slipping gait")
        ax.axvline(branch.step_out, color=colour, ls=":", lw=1)
    # the range of the points and step-outs, and a quarter of it more beyond step-out
    ends = np.concatenate([np.concatenate([b.values, [b.step_out]]) for _, b in branches])
    span = float(np.ptp(ends)) or 1.0
    rising = branches[0][1].values[-1] > branches[0][1].values[0]
    lo = float(ends.min()) - (0.05 if rising else 0.25) * span
    hi = float(ends.max()) + (0.25 if rising else 0.05) * span
    # synchronous beyond step-out, at rate 1: the longest line first, so each shows from its own start
    order = sorted(range(len(branches)), key=lambda k: branches[k][1].step_out, reverse=not rising)
    for k in order:
        branch = branches[k][1]
        beyond = hi if rising else lo
        synchronous = "synchronous gait (rate 1)" if k == order[0] else None
        ax.plot([branch.step_out, beyond], [1.0, 1.0], "-", color=f"C{k}", lw=3, label=synchronous)
    parameter = branches[0][1].parameter
    if parameter == "mason_number":
        net = net_moment_fraction(branches[0][1].orbits[0].params)
        mn = np.linspace(lo, hi, 400)
        x = np.clip(12 * net * mn, 0.0, None)
        ax.plot(
            mn,
            np.where(x < 1, 1 - np.sqrt(np.clip(1 - x**2, 0, None)), 1.0),
            "k-",
            lw=1,
            label="rigid rod (Adler)",
        )
    ax.set_xlim(lo, hi)
    ax.set_ylim(0.0, 1.05)
    ax.set_xlabel(SYMBOLS.get(parameter, parameter))
    ax.set_ylabel("mean turning rate / field's rate")
    ax.legend(loc="best", fontsize=8)


def write_step_out_figure(branches, path, title: str | None = None) -> Path:
    """:func:`draw_step_out` into ``path`` (``.png``, ``.pdf`` or ``.svg``)."""
    plt = use_agg()
    fig, ax = plt.subplots(figsize=(6.4, 4.2), constrained_layout=True)
    draw_step_out(ax, branches)
    if title:
        ax.set_title(title, fontsize=10)
    path = Path(path)
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path
