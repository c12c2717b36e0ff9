"""Where the symmetric gait's pitchfork turns supercritical as the Mason number grows, at M0 = 0.05.

Opposite polarity, M0 = 0.05, gamma = 2. The same measurement as
docs/scripts/degenerate_pitchfork.py, with the Mason number in place of M0: at each Mn the
pitchfork of the mirror-symmetric gait is located in Sp and its cubic coefficient ``c2`` (and
the coefficient per squared amplitude ``a``) measured from the asymmetric pair
(magfil.orbit.criticality); ``Mn*`` is the zero of ``c2(Mn)`` by regula falsi (Illinois),
the pitchfork re-located at each Mn from the secant through the two nearest
(magfil.orbit.modemap.degenerate_pitchfork_in with ``q_name="mason_number"``). The Mn are
stepped by 0.1 from 1 until ``c2`` changes sign, up to 4: a step of 0.5 leaves the symmetric
gait's Newton without a guess near enough (N = 10, Mn 1 -> 1.5). An N whose ``c2`` keeps its
sign up to the last Mn is recorded as such; the files are rewritten after each N.

Run: ``python docs/scripts/degenerate_pitchfork_mn.py [--links 10,20,40,100]`` (minutes on one
core, most of it at N = 100). Writes ``docs/scripts/output/degenerate_pitchfork_mn.json`` and
``.md``.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from degenerate_pitchfork import extrapolate_in_n  # noqa: E402 (the script beside this one)

from magfil import FilamentParams  # noqa: E402
from magfil.errors import ComputationError  # noqa: E402
from magfil.orbit.modemap import degenerate_pitchfork_in  # noqa: E402

HERE = Path(__file__).resolve().parent
M0 = 0.05
MN_VALUES = [round(1.0 + 0.1 * k, 1) for k in range(31)]  # 1, 1.1, ..., 4
WINDOW = (2.25, 2.5)  # Sp scanned for the first pitchfork, at Mn = 1


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--links", default="10,20,40,100")
    ap.add_argument("--mn-values", default=None, help="the Mn to step through (default 1, 1.1, ..., 4)")
    ap.add_argument(
        "--window", default=None, help="Sp scanned for the first pitchfork, a:b (default 2.25:2.5)"
    )
    ap.add_argument(
        "--spacing", type=float, default=None, help="of the pair's samples (default the library's)"
    )
    ap.add_argument(
        "--check-spacing", action="store_true", help="each c2 also at half the spacing (check=True)"
    )
    ap.add_argument("--precise", action="store_true", help="the samples at the tighter tolerances")
    ap.add_argument("--tag", default="", help="suffix of the output files (e.g. _fine)")
    args = ap.parse_args()
    mn_values = MN_VALUES if args.mn_values is None else [float(x) for x in args.mn_values.split(",")]
    window = WINDOW if args.window is None else tuple(float(x) for x in args.window.split(":"))
    rows = []
    for n in (int(x) for x in args.links.split(",")):
        base = FilamentParams(
            n_links=n, m0_fraction=M0, mason_number=1.0, polarity="opposite", sperm_number=2.0
        )
        t0 = time.perf_counter()
        evaluated = []

        def show(q, crit, evaluated=evaluated, t0=t0, n=n):
            evaluated.append(
                {
                    "mn": q,
                    "pitchfork": crit.parameter,
                    "c2": crit.coefficient,
                    "c2_error": crit.error,
                    "a": crit.amplitude_coefficient,
                    "kind": crit.kind,
                }
            )
            print(
                f"  N = {n}, Mn = {q:.7f}: Sp* {crit.parameter:.8f}, c2 {crit.coefficient:+.4e} "
                f"({crit.error:.1e}), a {crit.amplitude_coefficient:+.4e}, {crit.kind} "
                f"({time.perf_counter() - t0:.0f} s)",
                flush=True,
            )

        try:
            found = degenerate_pitchfork_in(
                base,
                mn_values,
                window,
                q_name="mason_number",
                on_point=show,
                spacing=args.spacing,
                check=args.check_spacing,
                precise=args.precise,
            )
        except ComputationError as exc:  # no sign change up to the last Mn (or a solve failed)
            found, reason = None, str(exc)
            print(f"N = {n}: no zero of c2 found: {reason}", flush=True)
        rows.append(
            {
                "links": n,
                "degenerate_mn": None if found is None else found.q,
                "error": None if found is None else found.error,
                "sp": None if found is None else found.parameter,
                "bracket": None if found is None else list(found.bracket),
                "stop_reason": "" if found is not None else reason,
                "evaluations": evaluated,
                "seconds": time.perf_counter() - t0,
            }
        )
        if found is not None:
            print(
                f"N = {n}: Mn* = {found.q:.6f} +- {found.error:.1e}, Sp* = {found.parameter:.6f}", flush=True
            )
        report(rows, args)  # after each N, so that a later one's failure loses nothing


def report(rows, args) -> None:
    lines = [
        f"At M0 = {M0}, opposite polarity: the zero of c2(Mn) (the degenerate pitchfork)",
        "",
        "| N | Mn* (zero of c2) | its error | Sp there | c2 evaluations | s |",
        "|---|---|---|---|---|---|",
    ]
    lines += [
        f"| {r['links']} | {r['degenerate_mn']:.6f} | {r['error']:.1e} | {r['sp']:.6f} | "
        f"{len(r['evaluations'])} | {r['seconds']:.0f} |"
        if r["degenerate_mn"] is not None
        else f"| {r['links']} | none up to Mn = {max(e['mn'] for e in r['evaluations']):g} | | | "
        f"{len(r['evaluations'])} | {r['seconds']:.0f} |"
        for r in rows
    ]
    lines += [
        "",
        "| N | Mn | pitchfork Sp* (from the pair) | c2 | its error | a | kind |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        for e in sorted(r["evaluations"], key=lambda e: e["mn"]):
            lines.append(
                f"| {r['links']} | {e['mn']:.7f} | {e['pitchfork']:.8f} | {e['c2']:+.4e} | "
                f"{e['c2_error']:.1e} | {e['a']:+.4e} | {e['kind']} |"
            )
    lines += ["", "| N pair | c | Mn*_inf |", "|---|---|---|"]
    extrapolations = extrapolate_in_n(rows, "degenerate_mn", "mn_inf")
    lines += [
        f"| {e['links'][0]}, {e['links'][1]} | {e['c']:.4f} | {e['mn_inf']:.5f} |" for e in extrapolations
    ]
    table = "\n".join(lines)
    print(table)
    out = HERE / "output" / f"degenerate_pitchfork_mn{args.tag}"
    out.with_suffix(".json").write_text(
        json.dumps({"rows": rows, "extrapolations": extrapolations}, indent=1) + "\n"
    )
    out.with_suffix(".md").write_text(
        f"`python docs/scripts/degenerate_pitchfork_mn.py {' '.join(sys.argv[1:])}`\n\n{table}\n"
    )


if __name__ == "__main__":
    main()
