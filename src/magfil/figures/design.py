"""Speed against frequency of a ``magfil design`` result, markers coloured by mode."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .branches import MARKERS, PITCHFORK_FACES, stability_runs
from .style import MODE_POINT_COLORS, use_agg

SPEED_UNIT = 1e-3  # m/s per plotted unit: speeds are drawn in mm/s


def plot_design(ds, summary: dict, path: str | Path, title: str | None = None, gaits=None) -> Path:
    """Write the figure of ``ds`` (from :func:`magfil.design.frequency_sweep`) to ``path``.

    Speeds in mm/s against ``f`` on a log axis; a dotted line at ``U = 0``; reversal
    frequencies (``summary["reversals"]``) as vertical dashed lines. With ``gaits`` (a
    :class:`~magfil.design.gaits.DesignGaits`), its branches beneath the points, stable
    parts solid and unstable ones dashed, its transitions marked as on the branch figures
    (a pitchfork that ``--criticality`` classified filled: black subcritical, grey
    supercritical), and its windows of two stable gaits shaded.
    """
    plt = use_agg()
    f = ds["frequency"].values
    U = ds["speed"].values / SPEED_UNIT
    modes = [
        str(m) if s == "ok" else str(s) for m, s in zip(ds["mode"].values, ds["status"].values, strict=True)
    ]
    fig, ax = plt.subplots(figsize=(4.8, 3.2), constrained_layout=True)
    ax.plot(f, U, color="0.6", lw=0.8, zorder=1)
    for mode in dict.fromkeys(modes):
        sel = np.array([m == mode for m in modes])
        ax.scatter(f[sel], U[sel], s=22, color=MODE_POINT_COLORS.get(mode, "k"), label=mode, zorder=2)
    ax.axhline(0.0, color="k", lw=0.6, ls=":")
    if gaits is not None:
        _draw_gaits(ax, gaits, json.loads(ds.attrs["design"])["length"])
    for i, fr in enumerate(summary.get("reversals", [])):
        ax.axvline(fr, color="k", lw=0.7, ls="--", label="reversal" if i == 0 else None)
    if len(f) > 1 and f[-1] / f[0] > 3:
        ax.set_xscale("log")
    ax.set_xlabel("field frequency $f$ (Hz)")
    ax.set_ylabel("speed $U = D L f$ (mm/s)")
    if title:
        ax.set_title(title)
    ax.legend(frameon=False)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=150)
    plt.close(fig)
    return path


def _draw_gaits(ax, gaits, length: float) -> None:
    """The continued branches (speed against f: stable solid, unstable dashed, a segment
    stable where both its ends are, as :func:`~magfil.figures.branches.stability_runs` has it)
    and the windows of two stable gaits (shaded)."""
    for i, w in enumerate(gaits.coexistence):
        ax.axvspan(w.f_lo, w.f_hi, color="0.88", lw=0, zorder=0, label="two stable gaits" if i == 0 else None)
    drawn = {True: False, False: False}
    for _, branch in gaits.branches:
        f = np.exp(branch.parameter)
        U = branch.observable * length * f / SPEED_UNIT
        for seg, stable in stability_runs(branch.stable):
            label = None if drawn[stable] else ("stable gait" if stable else "unstable gait")
            drawn[stable] = True
            ax.plot(f[seg], U[seg], color="C0", lw=1.0, ls="-" if stable else "--", zorder=1, label=label)
    labelled = set()
    for t in gaits.transitions:
        face = PITCHFORK_FACES.get(t.criticality, "none")
        name = f"pitchfork, {t.criticality}" if face != "none" else t.kind.replace("_", " ")
        ax.plot(
            t.frequency, t.speed / SPEED_UNIT, MARKERS.get(t.kind, "*"), color="k", mfc=face, ms=7,
            zorder=4, label=None if name in labelled else name,
        )  # fmt: skip
        labelled.add(name)
