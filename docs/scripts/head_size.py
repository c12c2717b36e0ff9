"""Displacement per cycle D against the size of a spherical magnetic head (issue #8, item 4).

Equation: the seed's multi-link filament (eqs. 1-8) with a sphere of radius a (fraction of
L) rigidly attached at the right end - and, in the "both" column, one at the left end too,
of the same magnetic material (radius a (M0 / (1 - M0))**(1/3)) - each adding Stokes drag
6 pi mu a and 8 pi mu a**3 with mu / xi_perp = (ln(L/a_f) + 1/2) / (4 pi), L/a_f = 100
(``magfil.model.heads``; ``FilamentParams.head_radius``, ``left_head_radius``). N = 100, 25 periods, the seed's field, D of the last cycle.

Run: ``python docs/scripts/head_size.py`` (about 2-4 minutes on one core). Prints the
Markdown table of ``docs/heads.md`` and writes ``docs/head_size.png``.
"""

from __future__ import annotations

import sys
from pathlib import Path

from magfil import FilamentParams, classify_mode, simulate

CASES = [  # (label, params): the seed's three opposite-polarity modes and the same-polarity optimum
    ("forward, M0 = 0.05 opp., Sp = 1.7", dict(sperm_number=1.7, m0_fraction=0.05, polarity="opposite")),
    ("backward, M0 = 0.05 opp., Sp = 2.3", dict(sperm_number=2.3, m0_fraction=0.05, polarity="opposite")),
    ("horseshoe, M0 = 0.05 opp., Sp = 5", dict(sperm_number=5.0, m0_fraction=0.05, polarity="opposite")),
    ("same-polarity optimum, M0 = 0, Sp = 2.5", dict(sperm_number=2.5, m0_fraction=0.0, polarity="same")),
]
RADII = [0.0, 0.01, 0.02, 0.05, 0.1]  # a / L; 0 is the seed's point magnets
N_LINKS = 100
PERIODS = 25


def left_radius(a: float, m0: float) -> float:
    """Radius of a left head of the same material: volume proportional to the moment."""
    return a * (m0 / (1.0 - m0)) ** (1.0 / 3.0) if m0 > 0 else 0.0


def run(params: FilamentParams, right: float, left: float) -> tuple[float, str]:
    r = simulate(params.replace(head_radius=right, left_head_radius=left), periods=PERIODS)
    return r.displacement_per_cycle(), classify_mode(r)


def main(out_png: Path) -> None:
    rows = []
    for label, point in CASES:
        params = FilamentParams(n_links=N_LINKS, **point)
        for a in RADII:
            right = run(params, a, 0.0)
            both = run(params, a, left_radius(a, params.m0_fraction)) if a and params.m0_fraction else right
            rows.append((label, a, right, both))
            print(
                f"{label:42s} a={a:<5g} D={right[0]:+.5f} ({right[1]}) both={both[0]:+.5f} ({both[1]})",
                file=sys.stderr,
            )
    print("| case | a / L | D, right head | mode | D, both heads | mode |")
    print("|---|---|---|---|---|---|")
    for label, a, (d1, m1), (d2, m2) in rows:
        print(f"| {label} | {a:g} | {d1:+.5f} | {m1} | {d2:+.5f} | {m2} |")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.0, 4.0))
    for label, _ in CASES:
        sel = [r for r in rows if r[0] == label]
        line = ax.plot([r[1] for r in sel], [r[2][0] for r in sel], "o-", label=label)[0]
        if any(r[3] is not r[2] for r in sel):
            ax.plot([r[1] for r in sel], [r[3][0] for r in sel], "s--", color=line.get_color(), alpha=0.6)
    ax.axhline(0.0, color="0.6", lw=0.8)
    ax.axvspan(0.02, 0.1, color="0.9", zorder=0)
    ax.set_xlabel("head radius a / L  (shaded: realistic 0.02-0.1)")
    ax.set_ylabel("D per cycle (L)")
    ax.set_title("N = 100, L/a_f = 100; dashed: heads at both ends", fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out_png, dpi=120)


if __name__ == "__main__":
    main(Path(__file__).resolve().parents[1] / "head_size.png")
