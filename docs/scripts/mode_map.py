"""The mode map of opposite polarity from orbits: reversal and pitchfork curves in (Sp, M0).

Traces, on the mirror-symmetric gait (a fixed point of the half-period map G,
magfil.orbit.modemap), the two curves that divide the seed's Fig. 5 plane:

* reversal - D = 0 (forward above, backward below in Sp; a smooth zero, no bifurcation);
* pitchfork - a multiplier of G through -1 (P through +1): the symmetric gait loses
  stability to a pair of asymmetric (horseshoe) gaits.

Each curve is continued in M0 by its test function (trace_zero); every point is located to
1e-5 in Sp. Two parts:

* ``--links 10,20,40,100`` - both transitions at ``--m0`` (default 0.05) against N, with a
  first-order extrapolation in 1/N from the two largest N;
* ``--map-links 20`` - both curves over M0 in ``--m0-range`` (default 0.02:0.45) at that N,
  drawn to ``--figure`` (default ``docs/mode_map.png``) with, if
  ``docs/scripts/fold_curve.py`` has written ``output/fold_curve_n{N}.json``, the fold curve of the asymmetric gait (the bistable wedge
  between it and the pitchfork) and its end, the degenerate pitchfork.

Run: ``python docs/scripts/mode_map.py [--links 10,20,40,100] [--map-links 20] [--skip-map]``
(minutes per N on one core). Prints Markdown tables.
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
from magfil.orbit.modemap import symmetric_test, trace_zero  # noqa: E402

# Where to look for each zero at M0 = 0.05 (N = 10 puts them at 2.155 and 2.408).
WINDOWS = {"reversal": (1.95, 2.35), "pitchfork": (2.25, 2.5)}
SCAN = 0.02  # step of the first bracket scan in Sp
FIGURE = Path(__file__).resolve().parents[1] / "mode_map.png"


def base(n: int, m0: float) -> FilamentParams:
    return FilamentParams(sperm_number=2.0, m0_fraction=m0, polarity="opposite", n_links=n)


def against_n(links, m0: float) -> None:
    print(f"### Transitions of the symmetric gait at M0 = {m0:g} against N\n")
    print(
        "| N | reversal Sp (D = 0) | pitchfork Sp (G: mu = -1) | D at the pitchfork | evaluations | wall s |"
    )
    print("|---|---|---|---|---|---|")
    found = {}
    for n in links:
        start = time.perf_counter()
        row, evals = {}, 0
        for kind, window in WINDOWS.items():
            curve = trace_zero(symmetric_test(kind, base(n, m0)), [m0], window, scan_step=SCAN)
            if not curve.p:
                print(f"<!-- N = {n} {kind}: {curve.stop_reason} -->")
                row[kind] = (float("nan"), float("nan"))
                continue
            row[kind] = (curve.p[0], curve.states[0].drift)
            evals += curve.evaluations[0]
        found[n] = row
        print(
            f"| {n} | {row['reversal'][0]:.5f} | {row['pitchfork'][0]:.5f} | {row['pitchfork'][1]:+.5f} "
            f"| {evals} | {time.perf_counter() - start:.0f} |",
            flush=True,
        )
    if len(links) >= 2:
        a, b = links[-2], links[-1]
        for kind in WINDOWS:
            pa, pb = found[a][kind][0], found[b][kind][0]
            # S(N) = S_inf + c / N through the two largest N
            c = (pa - pb) / (1 / a - 1 / b)
            print(
                f"\n{kind}: first-order extrapolation from N = {a}, {b}: Sp -> {pb - c / b:.4f} "
                f"(N = {b} is {c / b:+.4f} from it)"
            )
    print()


def trace_map(n: int, m0_range: tuple[float, float], m0: float, step: float):
    """Both curves at N = n, from M0 = m0 up to m0_range[1] and down to m0_range[0]."""
    curves = {}
    for kind, window in WINDOWS.items():
        up = np.arange(m0, m0_range[1] + 1e-12, step)
        down = np.arange(m0, m0_range[0] - 1e-12, -step / 2)
        start = time.perf_counter()

        def show(curve, kind=kind):  # progress: an interrupted run still leaves its points
            print(f"<!-- {kind}: M0 = {curve.q[-1]:.5g}, Sp = {curve.p[-1]:.5f} -->", flush=True)

        c_up = trace_zero(symmetric_test(kind, base(n, m0)), up, window, scan_step=SCAN, on_point=show)
        c_down = trace_zero(symmetric_test(kind, base(n, m0)), down, window, scan_step=SCAN, on_point=show)
        q = c_down.q[::-1] + c_up.q[1:]
        p = c_down.p[::-1] + c_up.p[1:]
        d = [s.drift for s in c_down.states[::-1] + c_up.states[1:]]
        curves[kind] = (np.array(q), np.array(p), np.array(d))
        print(
            f"<!-- N = {n} {kind}: {len(q)} points in {time.perf_counter() - start:.0f} s; "
            f"up: {c_up.stop_reason}; down: {c_down.stop_reason} -->",
            flush=True,
        )
    print(f"### The curves at N = {n}\n")
    print("| M0 | reversal Sp | pitchfork Sp | D at the pitchfork |")
    print("|---|---|---|---|")
    qs = sorted(set(np.round(curves["reversal"][0], 6)) | set(np.round(curves["pitchfork"][0], 6)))
    for q in qs:
        cells = []
        for kind in WINDOWS:
            cq, cp, cd = curves[kind]
            hit = np.flatnonzero(np.isclose(cq, q, atol=1e-9))
            cells.append(f"{cp[hit[0]]:.5f}" if hit.size else "-")
        cq, cp, cd = curves["pitchfork"]
        hit = np.flatnonzero(np.isclose(cq, q, atol=1e-9))
        cells.append(f"{cd[hit[0]]:+.5f}" if hit.size else "-")
        print(f"| {q:.5g} | {' | '.join(cells)} |")
    return curves


def curves_from(path: Path):
    """The curves of a run's output file, from its progress lines (``<!-- kind: M0 = q, Sp = p -->``)."""
    import re

    points = {kind: {} for kind in WINDOWS}
    for kind, q, p in re.findall(r"<!-- (\w+): M0 = ([0-9.]+), Sp = ([0-9.]+) -->", path.read_text()):
        points[kind][float(q)] = float(p)
    curves = {}
    for kind, pts in points.items():
        q = np.array(sorted(pts))
        curves[kind] = (q, np.array([pts[x] for x in q]), np.full(q.size, np.nan))
    return curves


def draw(curves, n: int, figure: Path = FIGURE) -> None:
    fig, ax = plt.subplots(figsize=(6.0, 4.2), constrained_layout=True)
    q_r, p_r, _ = curves["reversal"]
    q_p, p_p, _ = curves["pitchfork"]
    ax.plot(p_r, q_r, "-", color="tab:blue", label="reversal: D = 0 on the symmetric gait")
    ax.plot(p_p, q_p, "-", color="tab:red", label="pitchfork: symmetric gait loses stability")
    ax.fill_betweenx(q_p, p_p, 6.0, color="tab:red", alpha=0.08)
    ax.set_xlim(1.0, 4.0)
    ax.set_ylim(0.0, 0.5)
    ax.set_xlabel("Sp")
    ax.set_ylabel("M0 (opposite polarity)")
    ax.text(1.1, 0.03, "forward\n(symmetric)", fontsize=9)
    if q_r.size:  # between the curves, above the wedge's end
        k = int(np.argmin(np.abs(q_r - 0.2)))
        ax.text(p_r[k] + 0.02, q_r[k], "backward\n(symmetric)", fontsize=9, va="bottom")
    ax.text(3.0, 0.3, "asymmetric pair\n(horseshoe)", fontsize=9)
    folds = FIGURE.parent / "scripts" / "output" / f"fold_curve_n{n}.json"
    if folds.exists():  # written by fold_curve.py: the other edge of the bistable wedge
        record = json.loads(folds.read_text())
        # the end: the zero of the pitchfork's cubic coefficient where degenerate_pitchfork.py
        # has it for this N (the fold trace's last folds past it are the pitchfork itself),
        # else the fold trace's own, through its last two folds
        q_star, how = record.get("degenerate_m0_last2", record["degenerate_m0"]), "A^2"
        located = FIGURE.parent / "scripts" / "output" / "degenerate_pitchfork.json"
        if located.exists():
            for r in json.loads(located.read_text())["rows"]:
                if r["links"] == n:
                    q_star, how = r["degenerate_m0"], "c2 = 0"
        rows = [r for r in record["rows"] if r["m0"] < q_star]
        q_f = np.array([r["m0"] for r in rows])
        p_f = np.array([r["fold"] for r in rows])
        # the wedge's other edge: the fold run's own pitchforks (to 1e-7), not this map's
        p_pf = np.array([r["pitchfork"] for r in rows])
        p_pf = np.where(np.isfinite(p_pf), p_pf, np.interp(q_f, q_p, p_p))
        ax.fill_betweenx(q_f, p_f, p_pf, color="tab:purple", alpha=0.6, lw=0)
        ax.plot(
            p_f, q_f, "-", color="tab:purple", lw=0.8, label="fold of the asymmetric gait (bistable wedge)"
        )
        ax.plot(
            np.interp(q_star, q_p, p_p),
            q_star,
            "*",
            color="k",
            ms=9,
            label=f"degenerate pitchfork ({how}), M0 = {q_star:.4f}",
        )
        width = float(np.max(p_pf - p_f))
        ax.annotate(
            f"bistable wedge\n(at most {width:.4f} wide in Sp)",
            (p_f[0], q_f[0]),
            xytext=(2.6, 0.1),
            fontsize=8,
            arrowprops=dict(arrowstyle="->", lw=0.7),
        )
    ax.set_title(f"Mode map from orbits, N = {n}")
    ax.legend(loc="upper right", fontsize=8)
    fig.savefig(figure, dpi=130)
    print(f"\nfigure -> {figure}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--links", default="10,20,40,100")
    ap.add_argument("--m0", type=float, default=0.05)
    ap.add_argument("--map-links", type=int, default=20)
    ap.add_argument("--m0-range", default="0.02:0.45")
    ap.add_argument("--m0-step", type=float, default=0.025)
    ap.add_argument("--skip-map", action="store_true")
    ap.add_argument(
        "--replot-from",
        type=Path,
        help="redraw the map from a run's output (its progress lines, Sp to 5 decimals) instead of tracing it",
    )
    ap.add_argument(
        "--figure", type=Path, default=FIGURE, help="the map's figure (default docs/mode_map.png)"
    )
    args = ap.parse_args()
    if args.replot_from:
        draw(curves_from(args.replot_from), args.map_links, args.figure)
        return
    links = [int(x) for x in args.links.split(",") if x]
    if links:
        against_n(links, args.m0)
    if not args.skip_map:
        lo, hi = (float(x) for x in args.m0_range.split(":"))
        draw(trace_map(args.map_links, (lo, hi), args.m0, args.m0_step), args.map_links, args.figure)


if __name__ == "__main__":
    main()
