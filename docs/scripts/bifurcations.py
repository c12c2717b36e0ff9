"""Branches of gaits in Sp and their bifurcations: the numbers and figure of docs/bifurcations.md.

Solves, for each case (polarity, M0) at Mn = 1, gamma = 2, N links: the periodic gaits
``P(theta) = theta`` of the filament (seed §2) continued in Sp by pseudo-arclength
(magfil.orbit), from Sp = 1 upwards and from the gait that the straight start falls onto at
Sp = 3.5 in both directions (if no branch so far passes through it), with their folds, branch points, period doublings and tori.

Then the hysteresis test by time-stepping: ``simulate`` swept up and then down in Sp over
the whole range (``--sweep-step``) and finely (``--fine-step``) across each pair of nearby
bifurcations (a subcritical pitchfork and its fold), each run ``--periods`` periods from the
previous run's final state; the sweeps are drawn on the branches (with an inset on the fine
window) and the Sp where up and down disagree are printed.

Run: ``python docs/scripts/bifurcations.py [--links 20] [--cases opposite:0.05,same:0]``
(N = 10: ~4 minutes per case on one core; N = 20 with ``--method krylov``, the default:
~10-20 minutes per case; ``--plot-only`` redraws the figure from the branch files of an
interrupted run, without the sweeps). Prints the Markdown table of docs/bifurcations.md,
writes each branch to ``--data`` (NetCDF) and the figure ``docs/bifurcations.png``.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from magfil import FilamentParams  # noqa: E402
from magfil.figures.branches import MARKERS, SWEEP_STYLE, draw_branches  # noqa: E402
from magfil.orbit import find_orbit  # noqa: E402
from magfil.orbit.continuation import Continuation  # noqa: E402
from magfil.orbit.gait import ORBIT_OPTIONS, ORBIT_TOL, gait_family  # noqa: E402
from magfil.orbit.hysteresis import SweepStep, disagreements, sweep_up_down  # noqa: E402
from magfil.orbit.storage import save_branch  # noqa: E402

SP_RANGE = (1.0, 6.0)
SECOND_START = 3.5  # where a second start (from the straight filament) catches coexisting gaits
MAX_POINTS = 300  # per branch
SWITCH_AMPLITUDE = 1e-2  # distance along the critical eigenvector of a switched branch's first point


def continue_case(polarity: str, m0: float, n: int, data: Path, method: str = "krylov"):
    """Branches of one case: from Sp = 1 up, off its branch points and period doublings,
    and from the straight start's gait at Sp = SECOND_START both ways."""
    base = FilamentParams(sperm_number=SP_RANGE[0], m0_fraction=m0, polarity=polarity, n_links=n)
    family = gait_family(base, "sperm_number", ORBIT_OPTIONS)
    runs = []

    def continuation() -> Continuation:
        scale = np.sqrt(n / 10)  # arclength in (theta, Sp): |theta| grows as sqrt(N)
        return Continuation(
            family,
            options=ORBIT_OPTIONS,
            tol=ORBIT_TOL,
            step=0.05 * scale,
            max_step=0.2 * scale,
            method=method,
        )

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


def sweep(polarity: str, m0: float, n: int, sps, periods: int):
    """Time-stepping up then down the grid ``sps``, each run from the previous final state."""
    base = FilamentParams(sperm_number=float(sps[0]), m0_fraction=m0, polarity=polarity, n_links=n)
    return sweep_up_down(base, sps, periods=periods)


def sweep_grid(runs, step: float, fine: float):
    """The whole range at ``step``, plus ``fine`` steps across each close pair of bifurcations."""
    grid = list(np.arange(SP_RANGE[0], SP_RANGE[1] + 1e-9, step))
    sites = sorted(
        b.parameter for _, br, _ in runs for b in br.bifurcations if b.kind in ("fold", "branch_point")
    )
    windows, paired = [], set()
    for a, b in zip(sites, sites[1:], strict=False):
        if 0 < b - a < 0.05:
            width = max(2.0 * (b - a), 10 * fine)
            windows.append((a - width, b + width))
            grid += list(np.arange(a - width, b + width + 1e-12, fine))
            paired |= {a, b}
    for s in sites:  # a lone transition (a supercritical pitchfork): its steep side, finely
        if s not in paired:
            windows.append((s - 20 * fine, s + 20 * fine))
            grid += list(np.arange(s - 20 * fine, s + 20 * fine + 1e-12, fine))
    return np.unique(np.round(grid, 6)), windows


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
    """Whether the branch crosses ``sp`` with ``D`` there.

    D is interpolated quadratically through the crossing segment and its neighbour (the
    branch's steps reach 0.6 in Sp at N = 100, where a linear interpolation is off by more
    than ``tol``: it once missed the mirror twin of a continued branch, which was then
    continued again). A mirror twin has the same D, so it counts as the same branch.
    """
    p, d = branch.parameter, branch.observable
    for i in range(len(p) - 1):
        if (p[i] - sp) * (p[i + 1] - sp) <= 0 and p[i] != p[i + 1]:
            nodes = [i - 1, i, i + 1] if i > 0 else [i, i + 1, i + 2]
            nodes = [j for j in nodes if j < len(p)]
            x, y = p[nodes], d[nodes]
            if len(set(x)) < len(x):  # a turning point in the triple: linear on the segment
                x, y = p[i : i + 2], d[i : i + 2]
            value = np.polyval(np.polyfit(x, y, len(x) - 1), sp)
            if abs(value - D) < tol:
                return True
    return False


def plot(cases, n: int, path: Path, sweeps=None) -> None:
    sweeps = sweeps or {}
    fig, axes = plt.subplots(1, len(cases), figsize=(5.2 * len(cases), 5.2), squeeze=False)
    for ax, ((polarity, m0), runs) in zip(axes[0], cases.items(), strict=True):
        rows, windows = sweeps.get((polarity, m0), ([], []))
        if windows:  # the hysteresis window, too narrow to see on the whole range
            inset = ax.inset_axes([0.55, 0.08, 0.42, 0.38])
            lo, hi = windows[0]
            inset.set_xlim(lo, hi)
            inset.tick_params(labelsize=6)
            for direction, (marker, colour) in SWEEP_STYLE.items():
                pts = [(sp, D) for d, sp, D in rows if d == direction]
                if pts:
                    inset.plot(*zip(*pts, strict=True), marker, color=colour, ms=3.5, mfc="none", ls="none")
            for _label, branch, _ in runs:
                sp, D = branch.parameter, branch.observable
                keep = (sp >= windows[0][0]) & (sp <= windows[0][1])
                if keep.any():
                    inset.plot(sp[keep], D[keep], "-", color="0.3", lw=0.8)
                for b in branch.bifurcations:
                    inset.plot(b.parameter, b.observable, MARKERS[b.kind], color="k", mfc="none", ms=5)
            inset.set_ylim(*_span([D for _, sp, D in rows if windows[0][0] <= sp <= windows[0][1]]))
        sweep = [SweepStep(d, sp, D, float("nan")) for d, sp, D in rows]
        draw_branches(ax, [(label, branch) for label, branch, _ in runs], sweep)
        ax.set_xlim(*SP_RANGE)
        ax.set_xlabel("Sp")
        ax.set_ylabel("D per field period")
        ax.set_title(f"{polarity} polarity, M0 = {m0:g}, N = {n}")
        ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def _sweep_path(data: Path, polarity: str, m0: float, n: int) -> Path:
    return data / f"{polarity}_M0-{m0:g}_N{n}_sweep.json"


def _span(values):
    lo, hi = (min(values), max(values)) if values else (-1.0, 1.0)
    pad = 0.1 * max(hi - lo, 1e-3)
    return lo - pad, hi + pad


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--links", type=int, default=20)
    ap.add_argument("--method", default="krylov", help="dense or krylov (Newton-Picard, difference products)")
    ap.add_argument("--periods", type=int, default=40, help="simulate periods per sweep point")
    ap.add_argument("--sweep-step", type=float, default=0.1)
    ap.add_argument("--fine-step", type=float, default=5e-4)
    ap.add_argument("--cases", default="opposite:0.05,same:0")
    ap.add_argument("--data", default="/tmp/magfil-bifurcations")
    ap.add_argument("--figure", default=str(Path(__file__).resolve().parents[1] / "bifurcations.png"))
    ap.add_argument("--plot-only", action="store_true", help="plot the branches already in --data")
    args = ap.parse_args()
    data = Path(args.data)
    if args.plot_only:
        sweeps = {}
        for key in (cases := _load_cases(data, args.cases, args.links)):
            path = _sweep_path(data, *key, args.links)
            if path.exists():
                record = json.loads(path.read_text())
                sweeps[key] = ([tuple(r) for r in record["rows"]], [tuple(w) for w in record["windows"]])
        plot(cases, args.links, Path(args.figure), sweeps)
        print(f"figure: {args.figure}")
        return
    data.mkdir(parents=True, exist_ok=True)
    cases, sweeps = {}, {}
    print(
        f"N = {args.links}, method {args.method}, rtol = atol = {ORBIT_OPTIONS.rtol:g}, residual <= {ORBIT_TOL:g}\n"
    )
    print("| polarity | M0 | start | kind | Sp | D | critical multiplier |")
    print("|---|---|---|---|---|---|---|")
    for item in args.cases.split(","):
        polarity, m0 = item.split(":")
        t0 = time.perf_counter()
        runs = continue_case(polarity, float(m0), args.links, data, args.method)
        cases[(polarity, float(m0))] = runs
        grid, windows = sweep_grid(runs, args.sweep_step, args.fine_step)
        steps = sweep(polarity, float(m0), args.links, grid, args.periods)
        rows = [(s.direction, s.value, s.drift) for s in steps]
        sweeps[(polarity, float(m0))] = (rows, windows)
        _sweep_path(data, polarity, float(m0), args.links).write_text(
            json.dumps({"rows": rows, "windows": [list(map(float, w)) for w in windows]})
        )
        loop = disagreements(steps)  # Sp where up and down end on different gaits
        where = ", ".join(f"{sp:.4f} (up {u:+.4f}, down {d:+.4f})" for sp, u, d in loop) or "none"
        print(
            f"<!-- {polarity} {m0}: sweep of {len(grid)} Sp up and down, {args.periods} periods each; "
            f"up and down disagree at: {where}; case {time.perf_counter() - t0:.0f} s -->",
            flush=True,
        )
    plot(cases, args.links, Path(args.figure), sweeps)
    print(f"\nfigure: {args.figure}")


if __name__ == "__main__":
    main()
