"""The nearly vertical asymmetric branch at M0 = 0.3, N = 20, continued through, at two tolerances.

Opposite polarity, Mn = 1, gamma = 2. Past the supercritical pitchfork of the mirror-symmetric
gait (Sp = 1.27954) the asymmetric gait's D climbs from -0.12 to +0.02 while Sp moves by only
~2e-4. At the orbits' default ``rtol = atol = 1e-11`` the continuation stalls inside that
climb, where the period map's integration noise (~1e-8, amplified by a strongly non-normal
monodromy) is as large as the residual asked for. This script switches onto the branch at the
pitchfork (``magfil.orbit.modemap.asymmetric_start``) and continues it

1. at ``rtol = atol = --rtol`` (default 1e-13), residual ``--tol`` (1e-9), to Sp = 6;
2. at the default 1e-11 / 1e-8, with the same smallest step and the continuation's own
   tightening of the integration where its noise reaches tol (``Continuation.tightest_rtol``);
3. the same without that tightening, for comparison;

and reports where each stops, whether ``tau_p`` (the tangent's Sp component) ever changes
sign (a fold pair, i.e. a bistable window), the multipliers, and where D = 0 on the branch.

Run: ``python docs/scripts/vertical_branch.py`` (about 2 minutes on one core). Prints Markdown;
writes ``docs/vertical_branch.png`` (``--figure``).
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
from magfil.orbit.gait import ORBIT_OPTIONS, ORBIT_TOL  # noqa: E402
from magfil.orbit.modemap import asymmetric_start, sp_continuation, symmetric_gait  # noqa: E402
from magfil.params import SolverOptions  # noqa: E402

HERE = Path(__file__).resolve().parent
PITCHFORK = 1.27954  # N = 20, M0 = 0.3 (docs/bifurcations.md, pinned)
SWITCH_AMPLITUDE = 1e-2
MIN_STEP = 1e-7


def branch(params: FilamentParams, options: SolverOptions, tol: float, max_points: int, tighten: bool = True):
    # the steps of docs/scripts/bifurcations.py
    extra = {} if tighten else {"tightest_rtol": None}
    cont = sp_continuation(params, 0.05, 0.2, MIN_STEP, options, tol=tol, **extra)
    gait = symmetric_gait(params, options=options)
    other, start = asymmetric_start(params, gait, SWITCH_AMPLITUDE, continuation=cont)
    t0 = time.perf_counter()
    result = other.run(start, (1.0, 6.0), max_points=max_points)
    return result, time.perf_counter() - t0, other.tightened, other.loosened


def changes(record) -> str:
    """``rtol at Sp, ...`` of a continuation's tightenings or loosenings, or ``no``."""
    return ", ".join(f"{r:g} at {q:.6f}" for q, r in record) or "no"


def summary(label: str, result, wall: float, tightened, loosened) -> dict:
    p, D = result.parameter, result.observable
    tau = np.array([pt.tangent[-1] for pt in result.points])
    rho = np.array([np.max(np.abs(pt.multipliers)) for pt in result.points])
    res = np.array([pt.residual for pt in result.points])
    turns = int(np.sum(np.sign(tau[1:]) != np.sign(tau[:-1])))
    crossing = np.flatnonzero((D[:-1] < 0) & (D[1:] >= 0))
    sp_zero = float("nan")
    if crossing.size:
        i = crossing[0]
        sp_zero = float(p[i] + (p[i + 1] - p[i]) * (-D[i]) / (D[i + 1] - D[i]))
    kinds = [f"{b.kind} {b.parameter:.6f}" for b in result.bifurcations]
    print(
        f"| {label} | {len(p)} | {p.min():.6f} .. {p.max():.6f} | {D.min():+.4f} .. {D.max():+.4f} | "
        f"{turns} | {', '.join(kinds) or 'none'} | {int(np.sum(rho < 1))} of {len(p)} | {res.max():.1e} | "
        f"{sp_zero:.6f} | {changes(tightened)} | {changes(loosened)} | "
        f"{wall:.0f} s | {result.stop_reason} |",
        flush=True,
    )
    return dict(p=p, D=D, tau=tau, rho=rho)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--links", type=int, default=20)
    ap.add_argument("--rtol", type=float, default=1e-13)
    ap.add_argument("--tol", type=float, default=1e-9)
    ap.add_argument("--max-points", type=int, default=1000)
    ap.add_argument("--figure", default=str(HERE.parent / "vertical_branch.png"))
    args = ap.parse_args()
    params = FilamentParams(sperm_number=PITCHFORK, m0_fraction=0.3, polarity="opposite", n_links=args.links)
    tight = SolverOptions(rtol=args.rtol, atol=args.rtol)
    print(f"N = {args.links}, opposite polarity, M0 = 0.3, from the pitchfork at Sp = {PITCHFORK}\n")
    print(
        "| integration, residual | points | Sp | D | tau_p sign changes | bifurcations | stable | "
        "max residual | Sp at D = 0 | tightened to | loosened to | wall | stopped |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    runs = {}
    default = f"rtol = atol = {ORBIT_OPTIONS.rtol:g}, {ORBIT_TOL:g} (default)"
    for label, options, tol, tighten in (
        (f"rtol = atol = {args.rtol:g}, {args.tol:g}", tight, args.tol, True),
        (default, ORBIT_OPTIONS, ORBIT_TOL, True),
        (f"{default}, not tightened", ORBIT_OPTIONS, ORBIT_TOL, False),
    ):
        result, wall, tightened, loosened = branch(params, options, tol, args.max_points, tighten)
        runs[label] = summary(label, result, wall, tightened, loosened)

    tight_run = next(iter(runs.values()))
    climb = tight_run["p"] <= PITCHFORK + 3e-4
    print("\nThe climb, every 20th point of the tight run:\n")
    print("| Sp | D | tau_p | leading multiplier (modulus) |")
    print("|---|---|---|---|")
    for i in np.flatnonzero(climb)[::20]:
        print(
            f"| {tight_run['p'][i]:.8f} | {tight_run['D'][i]:+.5f} | {tight_run['tau'][i]:+.2e} | {tight_run['rho'][i]:.4f} |"
        )

    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    for (label, run), style in zip(runs.items(), ("-", ":", "--"), strict=True):
        keep = run["p"] <= PITCHFORK + 3e-4
        ax.plot((run["p"][keep] - PITCHFORK) * 1e4, run["D"][keep], style, marker=".", ms=3, label=label)
    ax.set_xlabel("(Sp - 1.27954) x 1e4")
    ax.set_ylabel("D per field period")
    ax.set_title(f"Asymmetric gait past the pitchfork, M0 = 0.3, N = {args.links}")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(args.figure, dpi=120)
    print(f"\nfigure: {Path(args.figure).name}")


if __name__ == "__main__":
    main()
