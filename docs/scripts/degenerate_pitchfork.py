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
and ``.md`` and the figure ``docs/degenerate_pitchfork.png`` (``--replot``: only the tables and figure, from the JSON).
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
from magfil.orbit.fold import degenerate_end  # noqa: E402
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


def trace_against(n: int, q_star: float) -> dict:
    """What docs/scripts/fold_curve.py's run at ``n`` says beside ``q_star``: its last fold,
    its own end (``A^2`` through its last two folds), the folds past ``q_star`` (M0, fold Sp
    minus its pitchfork's), and ``A^2`` through its last two folds below ``q_star``."""
    name = f"fold_curve_end_n{n}.json" if n != 100 else "fold_curve_n100.json"
    path = HERE / "output" / name
    if not path.exists():
        return {}
    run = json.loads(path.read_text())
    rows = run["rows"]
    below = [r for r in rows if r["m0"] < q_star]
    end_below = degenerate_end([r["m0"] for r in below[-2:]], [r["asymmetry"] for r in below[-2:]], count=2)[
        0
    ]
    return {
        "last_fold": rows[-1]["m0"],
        "end": run.get("degenerate_m0_last2"),
        "past": [[r["m0"], r["fold"] - r["pitchfork"]] for r in rows if r["m0"] >= q_star],
        "end_below": end_below,
        "last_two_below": [r["m0"] for r in below[-2:]],
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--links", default="10,20,40,100")
    ap.add_argument("--figure", type=Path, default=HERE.parent / "degenerate_pitchfork.png")
    ap.add_argument(
        "--replot", action="store_true", help="only rewrite the tables and figure from the output JSON"
    )
    args = ap.parse_args()
    if args.replot:
        report(json.loads((HERE / "output" / "degenerate_pitchfork.json").read_text())["rows"], args)
        return
    rows = []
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
        rows.append(
            {
                "links": n,
                "degenerate_m0": found.q,
                "error": found.error,
                "sp": found.parameter,
                "evaluations": evaluated,
                "seconds": time.perf_counter() - t0,
            }
        )
        print(f"N = {n}: M0* = {found.q:.6f} +- {found.error:.1e}, Sp* = {found.parameter:.6f}", flush=True)

    report(rows, args)


def report(rows, args) -> None:
    """The tables (printed, and written with the rows to the output files) and the figure."""
    lines = [
        "| N | M0* (zero of c2) | its error | Sp there | c2 evaluations | s | fold trace: last fold "
        "| its A^2 end | its folds past M0* (M0: fold Sp - pitchfork Sp) | A^2 through its last two folds below M0* |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        r["fold_trace"] = t = trace_against(r["links"], r["degenerate_m0"])
        past = ", ".join(f"{q:g}: {d:+.1e}" for q, d in t.get("past", []))
        below = f"{t['end_below']:.5f} ({', '.join(f'{q:g}' for q in t['last_two_below'])})" if t else ""
        lines.append(
            f"| {r['links']} | {r['degenerate_m0']:.6f} | {r['error']:.1e} | {r['sp']:.6f} | "
            f"{len(r['evaluations'])} | {r['seconds']:.0f} | {t.get('last_fold', '')} | "
            f"{t['end']:.5f} | {past} | {below} |"
            if t
            else f"| {r['links']} | {r['degenerate_m0']:.6f} | {r['error']:.1e} | {r['sp']:.6f} | "
            f"{len(r['evaluations'])} | {r['seconds']:.0f} | | | | |"
        )
    lines += [
        "",
        "| N | M0 | pitchfork Sp* (from the pair) | c2 | its error | c4 | kind |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        for e in r["evaluations"]:
            lines.append(
                f"| {r['links']} | {e['m0']:.7f} | {e['pitchfork']:.8f} | {e['c2']:+.4e} | "
                f"{e['c2_error']:.1e} | {e['c4']:+.3g} | {e['kind']} |"
            )
    lines += ["", "| N pair | c | M0*_inf |", "|---|---|---|"]
    extrapolations = extrapolate_in_n(rows, "degenerate_m0", "m0_inf")
    lines += [
        f"| {e['links'][0]}, {e['links'][1]} | {e['c']:.4f} | {e['m0_inf']:.5f} |" for e in extrapolations
    ]
    table = "\n".join(lines)
    print(table)
    out = HERE / "output" / "degenerate_pitchfork"
    out.with_suffix(".json").write_text(
        json.dumps({"rows": rows, "extrapolations": extrapolations}, indent=1) + "\n"
    )
    links = ",".join(str(r["links"]) for r in rows)
    out.with_suffix(".md").write_text(
        f"`python docs/scripts/degenerate_pitchfork.py --links {links}`\n\n{table}\n"
    )
    draw(rows, args.figure)


def extrapolate_in_n(rows, key: str, name: str) -> list[dict]:
    """``q*(N) = q*_inf - c / N`` through each pair of consecutive rows with ``key`` located:
    ``{"links": [N1, N2], "c": c, name: q*_inf}``."""
    located = [r for r in rows if r[key] is not None]
    out = []
    for a, b in zip(located, located[1:], strict=False):
        c = (b[key] - a[key]) / (1 / a["links"] - 1 / b["links"])
        out.append({"links": [a["links"], b["links"]], "c": c, name: b[key] + c / b["links"]})
    return out


def draw(rows, path: Path) -> None:
    """c2 against M0 for each N, its zero starred."""
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    for r in rows:
        pts = sorted((e["m0"], e["c2"]) for e in r["evaluations"])
        ax.plot([p[0] for p in pts], [p[1] for p in pts], "o-", ms=3, label=f"N = {r['links']}")
        ax.plot([r["degenerate_m0"]], [0.0], "k*", ms=8)
    ax.axhline(0.0, color="0.6", lw=0.8)
    ax.set_xlabel("M0")
    ax.set_ylabel("c2 in Sp = Sp* + c2 s^2 + c4 s^4")
    ax.set_title("The pitchfork's cubic coefficient (< 0: subcritical)", fontsize=10)
    ax.legend(frameon=False)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    print(f"figure: {path}")


if __name__ == "__main__":
    main()
