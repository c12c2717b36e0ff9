"""Where the symmetric gait's pitchfork turns from subcritical to supercritical, at each N.

Opposite polarity, Mn = 1, gamma = 2. At each M0 the pitchfork of the mirror-symmetric gait
is located in Sp (magfil.orbit.modemap, ``mu + 1`` of the half-period map) and its cubic
normal-form coefficient ``c2`` is measured from the asymmetric pair itself
(magfil.orbit.criticality: ``Sp(s) = Sp* + c2 s^2 + c4 s^4`` along the critical vector,
eight orbits at ``|s| <= 0.005``, corrected to 1e-12 at rtol 1e-13). ``c2 < 0``: the pair opens
towards the stable side, subcritical (a bistable wedge); ``c2 > 0``: supercritical. The
degenerate pitchfork ``M0*`` is the zero of ``c2(M0)`` (regula falsi, Illinois). Beside it,
the fold curve's own end from docs/scripts/fold_curve.py (``A^2`` through its last two
folds), read from its output files, and ``M0*(N) = M0*_inf - c / N`` through each pair of N.

Run: ``python docs/scripts/degenerate_pitchfork.py [--links 10,20,40,100]`` (about 6 minutes
on one core, most of it at N = 100). Writes ``docs/scripts/output/degenerate_pitchfork.json``
and ``.md`` and the figure ``docs/degenerate_pitchfork.png``.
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

from magfil import FilamentParams  # noqa: E402
from magfil.orbit.modemap import degenerate_pitchfork_in  # noqa: E402

HERE = Path(__file__).resolve().parent
# per N: the M0 at which c2 is first evaluated (a sign change among them), and the Sp window
# scanned for the first pitchfork
START = {
    10: ([0.07, 0.0725, 0.075], (2.10, 2.20)),
    20: ([0.1, 0.1025, 0.105, 0.1075], (1.85, 1.95)),
    40: ([0.115, 0.12, 0.125], (1.76, 1.84)),
    100: ([0.125, 0.13, 0.135], (1.72, 1.80)),
}


def trace_end(n: int):
    """``(last fold's M0, M0* by A^2 through the last two folds)`` of fold_curve.py's run."""
    name = f"fold_curve_end_n{n}.json" if n != 100 else "fold_curve_n100.json"
    path = HERE / "output" / name
    if not path.exists():
        return None, None
    run = json.loads(path.read_text())
    return run["rows"][-1]["m0"], run.get("degenerate_m0_last2")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--links", default="10,20,40,100")
    ap.add_argument("--figure", type=Path, default=HERE.parent / "degenerate_pitchfork.png")
    args = ap.parse_args()
    rows, lines = [], []
    for n in (int(x) for x in args.links.split(",")):
        q_values, window = START[n]
        base = FilamentParams(n_links=n, m0_fraction=q_values[0], polarity="opposite", sperm_number=2.0)
        t0 = time.perf_counter()
        evaluated = []

        def show(q, crit, evaluated=evaluated, t0=t0, n=n):
            evaluated.append(
                {
                    "m0": q,
                    "pitchfork": crit.parameter,
                    "c2": crit.coefficient,
                    "c2_error": crit.error,
                    "c4": crit.quartic,
                    "kind": crit.kind,
                }
            )
            print(
                f"  N = {n}, M0 = {q:.7f}: Sp* {crit.parameter:.8f}, c2 {crit.coefficient:+.4e} "
                f"({crit.error:.1e}), c4 {crit.quartic:+.3g}, {crit.kind} ({time.perf_counter() - t0:.0f} s)",
                flush=True,
            )

        found = degenerate_pitchfork_in(base, q_values, window, on_point=show)
        last_fold, trace = trace_end(n)
        rows.append(
            {
                "links": n,
                "degenerate_m0": found.q,
                "error": found.error,
                "sp": found.parameter,
                "evaluations": evaluated,
                "seconds": time.perf_counter() - t0,
                "fold_trace_last_fold": last_fold,
                "fold_trace_end": trace,
            }
        )
        print(f"N = {n}: M0* = {found.q:.6f} +- {found.error:.1e}, Sp* = {found.parameter:.6f}", flush=True)

    lines.append(
        "| N | M0* (zero of c2) | its error | Sp there | c2 evaluations | s | fold trace: last fold | its A^2 end |"
    )
    lines.append("|---|---|---|---|---|---|---|---|")
    for r in rows:
        last = "" if r["fold_trace_last_fold"] is None else f"{r['fold_trace_last_fold']:g}"
        end = "" if r["fold_trace_end"] is None else f"{r['fold_trace_end']:.5f}"
        lines.append(
            f"| {r['links']} | {r['degenerate_m0']:.6f} | {r['error']:.1e} | {r['sp']:.6f} | "
            f"{len(r['evaluations'])} | {r['seconds']:.0f} | {last} | {end} |"
        )
    lines.append("")
    lines.append("| N pair | c | M0*_inf |")
    lines.append("|---|---|---|")
    extrapolations = []
    for a, b in zip(rows, rows[1:], strict=False):
        c = (b["degenerate_m0"] - a["degenerate_m0"]) / (1 / a["links"] - 1 / b["links"])
        inf = b["degenerate_m0"] + c / b["links"]
        extrapolations.append({"links": [a["links"], b["links"]], "c": c, "m0_inf": inf})
        lines.append(f"| {a['links']}, {b['links']} | {c:.4f} | {inf:.5f} |")
    table = "\n".join(lines)
    print(table)
    out = HERE / "output" / "degenerate_pitchfork"
    out.with_suffix(".json").write_text(
        json.dumps({"rows": rows, "extrapolations": extrapolations}, indent=1) + "\n"
    )
    out.with_suffix(".md").write_text(
        f"`python docs/scripts/degenerate_pitchfork.py --links {args.links}`\n\n{table}\n"
    )

    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    for r in rows:
        pts = sorted((e["m0"], e["c2"]) for e in r["evaluations"])
        ax.plot([p[0] for p in pts], [p[1] for p in pts], "o-", ms=3, label=f"N = {r['links']}")
        ax.plot([r["degenerate_m0"]], [0.0], "k*", ms=8)
    ax.axhline(0.0, color="0.6", lw=0.8)
    ax.set_xlabel("M0")
    ax.set_ylabel("c2 (Sp = Sp* + c2 s^2 + ...)")
    ax.set_title("The pitchfork's cubic coefficient: subcritical below 0, supercritical above")
    ax.legend(frameon=False)
    fig.tight_layout()
    fig.savefig(args.figure, dpi=110)
    print(f"figure: {args.figure}")


if __name__ == "__main__":
    main()
