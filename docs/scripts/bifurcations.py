"""Branches of gaits in Sp and their bifurcations: the numbers and figure of docs/bifurcations.md.

Solves, for each case (polarity, M0) at Mn = 1, gamma = 2, N links: the periodic gaits
``P(theta) = theta`` of the filament (seed §2) continued in Sp by pseudo-arclength
(magfil.orbit), from Sp = 1 upwards and from the gait that the straight start falls onto at
Sp = 3.5 in both directions (if no branch so far passes through it), with their folds, branch points, period doublings and tori.

Run: ``python docs/scripts/bifurcations.py [--links 10] [--cases opposite:0.05,same:0]``
(about 4 minutes per case at N = 10 on one core; ``--plot-only`` redraws the figure from
the branch files of an interrupted run). Prints the Markdown table of
docs/bifurcations.md, writes each branch to ``--data`` (NetCDF) and the figure
``docs/bifurcations.png``.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from magfil import FilamentParams  # noqa: E402
from magfil.orbit import find_orbit  # noqa: E402
from magfil.orbit.continuation import Continuation  # noqa: E402
from magfil.orbit.gait import ORBIT_OPTIONS, ORBIT_TOL, gait_family  # noqa: E402
from magfil.orbit.storage import save_branch  # noqa: E402

SP_RANGE = (1.0, 6.0)
SECOND_START = 3.5  # where a second start (from the straight filament) catches coexisting gaits
MAX_POINTS = 300  # per branch
SWITCH_AMPLITUDE = 1e-2  # distance along the critical eigenvector of a switched branch's first point
MARKERS = {"fold": "o", "branch_point": "s", "period_doubling": "D", "torus": "^"}


def continue_case(polarity: str, m0: float, n: int, data: Path):
    """Branches of one case: from Sp = 1 up, off its branch points and period doublings,
    and from the straight start's gait at Sp = SECOND_START both ways."""
    base = FilamentParams(sperm_number=SP_RANGE[0], m0_fraction=m0, polarity=polarity, n_links=n)
    family = gait_family(base, "sperm_number", ORBIT_OPTIONS)
    runs = []

    def continuation() -> Continuation:
        return Continuation(family, options=ORBIT_OPTIONS, tol=ORBIT_TOL, step=0.05, max_step=0.2)

    def record(label: str, cont: Continuation, first, start: float) -> None:
        t0 = time.perf_counter()
        branch = cont.run(first, SP_RANGE, max_points=MAX_POINTS)
        wall = time.perf_counter() - t0 + start
        slug = label.replace(" ", "_").replace("=", "")
        meta = {"params": base.to_dict(), "parameter": "sperm_number", "label": label}
        save_branch(
            data / f"{polarity}_M0-{m0:g}_N{n}_{slug}.nc", branch.points, branch.bifurcations, meta, 6
        )
        runs.append((label, branch, wall))
        report(polarity, m0, label, branch, wall)

    def from_orbit(sp: float, direction: int) -> None:
        t0 = time.perf_counter()
        cont = continuation()
        orbit = find_orbit(base.replace(sperm_number=sp))
        first = cont.start(orbit.theta, sp, direction)
        record(f"from Sp={sp:g} {'up' if direction > 0 else 'down'}", cont, first, time.perf_counter() - t0)

    from_orbit(SP_RANGE[0], +1)
    for bif in runs[0][1].bifurcations:
        if bif.kind in ("branch_point", "period_doubling"):
            t0 = time.perf_counter()
            cont, first = continuation().switch_branch(bif, SWITCH_AMPLITUDE)  # one of a mirror pair
            record(f"off {bif.kind} at Sp={bif.parameter:.4f}", cont, first, time.perf_counter() - t0)
    # The straight start's gait at SECOND_START: continued only if no branch so far has it.
    second = find_orbit(base.replace(sperm_number=SECOND_START))
    if not any(_passes(branch, SECOND_START, second.drift) for _, branch, _ in runs):
        from_orbit(SECOND_START, -1)
        from_orbit(SECOND_START, +1)
    return runs


def report(polarity: str, m0: float, label: str, branch, wall: float) -> None:
    """Markdown rows of the bifurcations of one branch, and a comment on the branch."""
    for b in branch.bifurcations:
        mu = b.multiplier
        print(
            f"| {polarity} | {m0:g} | {label} | {b.kind} | {b.parameter:.5f} | "
            f"{b.observable:+.5f} | {mu.real:+.4f}{mu.imag:+.4f}i |"
        )
    stable = branch.stable
    res = np.nanmax([p.residual for p in branch.points])
    print(
        f"<!-- {polarity} {m0:g} {label}: {len(branch.points)} points, {int(stable.sum())} stable, "
        f"Sp {branch.parameter.min():.5f}..{branch.parameter.max():.5f}, max residual {res:.1e}, "
        f"{wall:.0f} s; stopped: {branch.stop_reason} -->",
        flush=True,
    )


def _load_cases(data: Path, cases: str, n: int) -> dict:
    """The branches written by earlier runs, as ``{(polarity, M0): [(label, branch, wall)]}``."""
    from magfil.orbit.continuation import Branch
    from magfil.orbit.storage import load_branch

    out = {}
    for item in cases.split(","):
        polarity, m0 = item.split(":")
        runs = []
        for path in sorted(
            data.glob(f"{polarity}_M0-{float(m0):g}_N{n}_*.nc"), key=lambda p: p.stat().st_mtime
        ):
            points, bifurcations, meta = load_branch(path)
            runs.append(
                (meta["label"], Branch("sperm_number", 1, tuple(points), tuple(bifurcations), None), 0.0)
            )
        out[(polarity, float(m0))] = runs
    return out


def _passes(branch, sp: float, D: float, tol: float = 1e-4) -> bool:
    """Whether the branch crosses ``sp`` with ``D`` there (linear interpolation)."""
    p, d = branch.parameter, branch.observable
    for i in range(len(p) - 1):
        if (p[i] - sp) * (p[i + 1] - sp) <= 0 and p[i] != p[i + 1]:
            w = (sp - p[i]) / (p[i + 1] - p[i])
            if abs(d[i] + w * (d[i + 1] - d[i]) - D) < tol:
                return True
    return False


def plot(cases, n: int, path: Path) -> None:
    fig, axes = plt.subplots(1, len(cases), figsize=(5.2 * len(cases), 4.0), squeeze=False)
    for ax, ((polarity, m0), runs) in zip(axes[0], cases.items(), strict=True):
        for k, (label, branch, _) in enumerate(runs):
            sp, D, stable = branch.parameter, branch.observable, branch.stable
            colour = f"C{k}"
            ax.plot([], [], "-", color=colour, label=label)
            for i in range(len(sp) - 1):
                style = "-" if stable[i] and stable[i + 1] else "--"
                ax.plot(sp[i : i + 2], D[i : i + 2], style, color=colour, lw=1.4)
            for b in branch.bifurcations:
                ax.plot(b.parameter, b.observable, MARKERS[b.kind], color="k", mfc="none", ms=7)
        for kind, marker in MARKERS.items():
            ax.plot([], [], marker, color="k", mfc="none", label=kind.replace("_", " "))
        ax.plot([], [], "-", color="0.4", label="stable")
        ax.plot([], [], "--", color="0.4", label="unstable")
        ax.axhline(0, color="0.8", lw=0.8)
        ax.set_xlim(*SP_RANGE)
        ax.set_xlabel("Sp")
        ax.set_ylabel("D per field period")
        ax.set_title(f"{polarity} polarity, M0 = {m0:g}, N = {n}")
        ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--links", type=int, default=10)
    ap.add_argument("--cases", default="opposite:0.05,same:0")
    ap.add_argument("--data", default="/tmp/magfil-bifurcations")
    ap.add_argument("--figure", default=str(Path(__file__).resolve().parents[1] / "bifurcations.png"))
    ap.add_argument("--plot-only", action="store_true", help="plot the branches already in --data")
    args = ap.parse_args()
    data = Path(args.data)
    if args.plot_only:
        plot(_load_cases(data, args.cases, args.links), args.links, Path(args.figure))
        print(f"figure: {args.figure}")
        return
    data.mkdir(parents=True, exist_ok=True)
    cases = {}
    print(f"N = {args.links}, rtol = atol = {ORBIT_OPTIONS.rtol:g}, residual <= {ORBIT_TOL:g}\n")
    print("| polarity | M0 | start | kind | Sp | D | critical multiplier |")
    print("|---|---|---|---|---|---|---|")
    for item in args.cases.split(","):
        polarity, m0 = item.split(":")
        runs = continue_case(polarity, float(m0), args.links, data)
        cases[(polarity, float(m0))] = runs
    plot(cases, args.links, Path(args.figure))
    print(f"\nfigure: {args.figure}")


if __name__ == "__main__":
    main()
