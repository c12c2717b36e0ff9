"""The look of the seed paper's figures: one marker and colour per ``M0``, shared fonts.

Seed Figs. 3(a) and 4(a): black circles ``M0 = 0``, blue squares ``0.05``, red upward
triangles ``0.1``, green downward triangles ``0.3``, grey diamonds ``0.5``. Fractions above
one half (the mirror cases of §3) reuse the style of ``1 - M0`` with a dashed line.

Importing this module does not import matplotlib; :func:`use_agg` does, and selects the
non-interactive Agg backend (figure code calls it, never ``import magfil``).
"""

from __future__ import annotations

from dataclasses import dataclass

PAPER_M0 = (0.0, 0.05, 0.1, 0.3, 0.5)  # the magnetic fractions of seed Figs. 3-5
FONT_SIZE = 9  # points, body text of labels and ticks
TITLE_SIZE = 9  # points, panel titles
SHAPE_CMAP = "Greys"  # light -> dark as time proceeds through the cycle
TRAJECTORY_COLOR = "red"  # midpoint trajectory over 10 cycles (seed Figs. 3-5)
START_LINE_COLOR = "black"  # vertical line at the initial midpoint
MODE_COLORS = {  # background of the mode map of Fig. 4(a)
    "forward": "#cfe8cf",
    "backward": "#f4c7c3",
    "horseshoe": "#d9d9d9",
    "stationary": "#ffffff",
    "failed": "#ffff99",
}

MODE_POINT_COLORS = {  # markers coloured by mode (magfil design's figure, the explorer)
    "forward": "#2ca02c",
    "backward": "#d62728",
    "horseshoe": "#7f7f7f",
    "stationary": "#1f77b4",
    "failed": "#bcbd22",
    "missing": "#bcbd22",
}


@dataclass(frozen=True)
class CurveStyle:
    """Marker, colour and legend label of one ``M0`` curve."""

    marker: str
    color: str
    label: str
    linestyle: str = "-"


_BY_M0 = {
    0.0: ("o", "black"),
    0.05: ("s", "tab:blue"),
    0.1: ("^", "tab:red"),
    0.3: ("v", "tab:green"),
    0.5: ("D", "grey"),
}


def m0_style(m0: float) -> CurveStyle:
    """The paper's style for fraction ``m0``; unknown fractions get a neutral purple star.

    >>> m0_style(0.05).marker
    's'
    """
    mirrored = m0 > 0.5 + 1e-12
    key = round(1.0 - m0, 6) if mirrored else round(m0, 6)
    marker, color = _BY_M0.get(key, ("*", "tab:purple"))
    return CurveStyle(marker, color, f"$M_0 = {m0:g}$", "--" if mirrored else "-")


def use_agg():
    """Select matplotlib's Agg backend and the shared rc settings; returns ``pyplot``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plt.rcParams.update(
        {
            "font.size": FONT_SIZE,
            "axes.titlesize": TITLE_SIZE,
            "axes.labelsize": FONT_SIZE,
            "legend.fontsize": FONT_SIZE - 1,
            "xtick.labelsize": FONT_SIZE - 1,
            "ytick.labelsize": FONT_SIZE - 1,
            "font.family": "serif",
            "mathtext.fontset": "dejavuserif",
            "axes.linewidth": 0.8,
            "lines.linewidth": 1.0,
            "lines.markersize": 4.5,
            "savefig.dpi": 200,
            "figure.dpi": 100,
        }
    )
    return plt
