"""D against the continued parameter: branches of gaits, their stability and bifurcations.

The figure of ``magfil continue --figure`` and of ``docs/scripts/bifurcations.py``: each
branch as a line, solid where it is stable and dashed where it is not (a segment is solid
only if both its ends are stable), its bifurcation points marked by kind (a pitchfork
classified by ``magfil continue --criticality`` filled: black if subcritical, grey if
supercritical), and - on top -
the time-stepping sweep's points (:func:`magfil.orbit.sweep_up_down`), up and down.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .style import use_agg

# marker of each bifurcation kind (magfil.orbit.bifurcations)
MARKERS = {"fold": "o", "branch_point": "s", "period_doubling": "D", "torus": "^"}
# face of a pitchfork that magfil continue --criticality classified (open: not classified)
PITCHFORK_FACES = {"subcritical": "k", "supercritical": "0.65"}
SWEEP_STYLE = {"up": ("^", "C2"), "down": ("v", "C3")}  # marker and colour of a sweep direction


def stability_runs(stable) -> list[tuple[slice, bool]]:
    """``(points, stable)`` of the maximal runs of segments drawn alike: a segment between
    points ``i`` and ``i + 1`` is stable only if both are; consecutive runs share a point."""
    stable = np.asarray(stable, dtype=bool)
    if stable.size < 2:
        return []
    segment = stable[:-1] & stable[1:]
    runs, begin = [], 0
    for i in range(1, segment.size + 1):
        if i == segment.size or segment[i] != segment[begin]:
            runs.append((slice(begin, i + 1), bool(segment[begin])))
            begin = i
    return runs


def draw_branches(ax, branches, sweep=(), colours=None) -> None:
    """Draw ``branches`` (``(label, branch)`` pairs, ``branch`` with ``parameter``,
    ``observable``, ``stable`` and ``bifurcations``, e.g. a
    :class:`~magfil.orbit.continuation.Branch`) and the sweep's steps
    (:class:`~magfil.orbit.hysteresis.SweepStep`) on ``ax``, with a legend of what is there."""
    for direction, (marker, colour) in SWEEP_STYLE.items():
        pts = [(s.value, s.drift) for s in sweep if s.direction == direction]
        if pts:
            ax.plot(
                *zip(*pts, strict=True), marker, color=colour, ms=3.5, mfc="none", ls="none",
                label=f"simulate, swept {direction}", zorder=3,
            )  # fmt: skip
    kinds, classified = set(), set()
    for k, (label, branch) in enumerate(branches):
        colour = colours[k] if colours else f"C{k}"
        x, y = np.asarray(branch.parameter), np.asarray(branch.observable)
        ax.plot([], [], "-", color=colour, label=label)
        for points, stable in stability_runs(branch.stable):
            ax.plot(x[points], y[points], "-" if stable else "--", color=colour, lw=1.4, zorder=2)
        if x.size == 1:
            ax.plot(x, y, "o" if branch.stable[0] else "x", color=colour, ms=3)
        for b in branch.bifurcations:
            face = PITCHFORK_FACES.get(getattr(b, "criticality", ""), "none")
            ax.plot(b.parameter, b.observable, MARKERS[b.kind], color="k", mfc=face, ms=7, zorder=4)
            if face == "none":
                kinds.add(b.kind)
            else:
                classified.add(b.criticality)
    for kind in (k for k in MARKERS if k in kinds):
        ax.plot([], [], MARKERS[kind], color="k", mfc="none", label=kind.replace("_", " "))
    for kind in (k for k in PITCHFORK_FACES if k in classified):
        ax.plot(
            [], [], MARKERS["branch_point"], color="k", mfc=PITCHFORK_FACES[kind], label=f"pitchfork, {kind}"
        )
    ax.plot([], [], "-", color="0.4", label="stable")
    ax.plot([], [], "--", color="0.4", label="unstable")
    ax.axhline(0, color="0.8", lw=0.8, zorder=0)


def plot_branch_figure(path, branches, sweep=(), parameter: str = "sperm_number", title: str = "") -> Path:
    """Write the figure of :func:`draw_branches` to ``path`` (PNG, PDF, SVG by its suffix)."""
    from ..orbit.gait import SYMBOLS

    plt = use_agg()
    fig, ax = plt.subplots(figsize=(6.0, 4.6), constrained_layout=True)
    draw_branches(ax, branches, sweep)
    ax.set_xlabel(SYMBOLS.get(parameter, parameter))
    ax.set_ylabel("D per field period")
    if title:
        ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7, loc="best", frameon=False)
    path = Path(path)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
