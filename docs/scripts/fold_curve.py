"""The fold curve of the asymmetric (horseshoe) gait in (Sp, M0), and where it meets the pitchfork.

Opposite polarity, Mn = 1, gamma = 2, N = ``--links`` (default 20). At a subcritical
pitchfork of the mirror-symmetric gait the asymmetric pair is born unstable, runs back to a
fold and turns stable there: between fold and pitchfork both gaits are stable (bistable
wedge). This script

1. locates the pitchfork at ``--m0`` (default 0.05; magfil.orbit.modemap, to 1e-5 in Sp);
2. switches onto the asymmetric branch along the critical Ritz vector of P and continues it
   (pseudo-arclength, matrix-free) until its fold is detected;
3. locates that fold (magfil.orbit.fold.locate_fold: the extremum of Sp along the branch,
   ``|Sp - Sp*| <= 1e-7`` from the parabola's curvature) and traces it in M0
   (trace_fold: secant predictor in M0, the fold located again at each M0);
4. at each M0 of the fold curve locates the pitchfork too and measures the fold
   orbit's asymmetry ``A = max |H(theta) + theta|`` (``H`` the half-period map; 0 on a
   mirror-symmetric gait);
5. extrapolates where the fold curve ends on the pitchfork curve: the degenerate pitchfork,
   where the pitchfork turns from subcritical to supercritical, by ``A^2 ~ (M0* - M0)``
   (normal form ``x' = mu x + lambda x^3 - x^5``, tests/test_orbit_fold.py) and by the
   width ``w ~ (M0* - M0)^2``; the trace itself stops at the first M0 where the only
   extremum of Sp left is the pitchfork (asymmetry below ``MIN_ASYMMETRY``);
6. writes ``docs/scripts/output/fold_curve_n{N}.json`` (read by mode_map.py for the bistable
   wedge) and the figure ``docs/fold_curve.png``.

With ``--c2-check`` an extremum is also refused where the pitchfork at its M0 is not
subcritical (the sign of its ``c2``, ``magfil.orbit.modemap.pitchfork_criticality``): past the
degenerate pitchfork the extremum found is the pitchfork itself, which the asymmetry test lets
through near the end.

Run: ``python docs/scripts/fold_curve.py [--links 20] [--m0 0.05] [--m0-values 0.05,0.075,...]
[--m0-below 0.045,0.04,...] [--c2-check]``
(minutes on one core). Prints Markdown tables.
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
from magfil.orbit.fold import degenerate_end, trace_fold  # noqa: E402
from magfil.orbit.gait import ORBIT_OPTIONS, filament_system, gait_family  # noqa: E402
from magfil.orbit.modemap import (  # noqa: E402
    fold_off_pitchfork,
    pitchfork_criticality,
    sp_continuation,
    steadier_twin,
    symmetric_test,
    trace_zero,
)
from magfil.orbit.shooting import PeriodMap  # noqa: E402
from magfil.simulation import PERIOD  # noqa: E402

HERE = Path(__file__).resolve().parent
SWITCH_AMPLITUDE = 0.05  # along the unit Ritz vector (pitchfork_branches.py)
PITCHFORK_TOL = 1e-7  # the pitchfork's zero located to this in Sp (the wedge is < 1e-4 wide near its end)
# max |H(theta) + theta| (rad) below which an extremum is the pitchfork (--min-asymmetry): past
# the end the extremum found is the symmetric gait itself, A = 5e-4 at N = 20, while a fold's A
# falls as (M0* - M0)^(1/2) towards it; at N = 100 folds with A = 0.015 lie 8e-4 before the end
MIN_ASYMMETRY = 0.02


def base(n: int, m0: float) -> FilamentParams:
    return FilamentParams(sperm_number=2.0, m0_fraction=m0, polarity="opposite", n_links=n)


def pitchfork(params: FilamentParams, window):
    curve = trace_zero(symmetric_test("pitchfork", params), [params.m0_fraction], window, scan_step=0.01)
    if not curve.p:
        raise RuntimeError(curve.stop_reason)
    return curve.p[0], curve.states[0]


def asymmetry(params: FilamentParams, u) -> float:
    """``max |H(theta) + theta|``: 0 on a mirror-symmetric gait."""
    half = PeriodMap(filament_system(params), ORBIT_OPTIONS, duration=PERIOD / 2)
    return float(np.max(np.abs(half(u) + u)))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--links", type=int, default=20)
    ap.add_argument("--m0", type=float, default=0.05)
    ap.add_argument(
        "--m0-values",
        default="0.05,0.055,0.06,0.065,0.07,0.0725,0.075,0.0775,0.08,0.085,0.09,0.095,0.1,0.1025,0.105,0.1075,0.11",
    )
    ap.add_argument(
        "--m0-below",
        default="",
        help="M0 values below --m0-values' first, traced downwards from it (descending, comma-separated)",
    )
    ap.add_argument("--pitchfork-window", default="2.25:2.5")
    ap.add_argument(
        "--min-asymmetry",
        type=float,
        default=MIN_ASYMMETRY,
        help="A below which an extremum is taken for the pitchfork and the trace stops",
    )
    ap.add_argument(
        "--c2-check",
        action="store_true",
        help="also refuse an extremum where the pitchfork at that M0 is not subcritical (c2 of "
        "magfil.orbit.modemap.pitchfork_criticality): past the degenerate pitchfork the extremum "
        "is the pitchfork itself, which the asymmetry alone lets through within ~1e-3 of the end",
    )
    ap.add_argument("--figure", default=str(HERE.parent / "fold_curve.png"))
    args = ap.parse_args()
    n = args.links
    params = base(n, args.m0)
    t0 = time.perf_counter()
    lo, hi = (float(x) for x in args.pitchfork_window.split(":"))
    sp_star, gait = pitchfork(params, (lo, hi))
    print(f"N = {n}, opposite polarity, rtol = atol = {ORBIT_OPTIONS.rtol:g}\n")
    print(f"pitchfork at M0 = {args.m0:g}: Sp = {sp_star:.5f} ({time.perf_counter() - t0:.0f} s)")
    fold, count = fold_off_pitchfork(params.replace(sperm_number=sp_star), gait, SWITCH_AMPLITUDE)
    print(
        f"fold of the asymmetric branch (found after {count} continuation points): "
        f"Sp = {fold.parameter:.7f} ({fold.samples} corrector solves, |Sp - Sp*| <= {fold.error:.1e}; "
        f"{time.perf_counter() - t0:.0f} s)\n",
        flush=True,
    )

    def show(curve):
        f = curve.folds[-1]
        print(f"<!-- M0 = {curve.q[-1]:.5g}: fold Sp = {f.parameter:.7f}, {f.samples} solves -->", flush=True)

    def asymmetric(q, f):
        # past the degenerate pitchfork locate_fold lands on the pitchfork (A ~ 0): not a fold
        A = asymmetry(base(n, q).replace(sperm_number=f.parameter), f.u)
        print(f"<!-- M0 = {q:.5g}: extremum Sp = {f.parameter:.7f}, asymmetry {A:.2e} -->", flush=True)
        if A < args.min_asymmetry:
            return False
        if not args.c2_check:
            return True
        # the pitchfork beside it (the fold lies below it by the wedge, < 6e-3; past the end
        # the extremum is the pitchfork itself), and which way it opens there
        at_q = base(n, q)
        located = trace_zero(
            symmetric_test("pitchfork", at_q),
            [q],
            (f.parameter - 0.005, f.parameter + 0.02),
            scan_step=0.0025,
        )
        if not located.p:
            print(
                f"<!-- M0 = {q:.5g}: no pitchfork beside the extremum: {located.stop_reason} -->", flush=True
            )
            return False
        crit = pitchfork_criticality(located.states[0])
        print(
            f"<!-- M0 = {q:.5g}: pitchfork Sp = {located.p[0]:.7f}, c2 = {crit.coefficient:+.3e} "
            f"(fit error {crit.error:.1e}), {crit.kind} -->",
            flush=True,
        )
        return crit.kind == "subcritical"

    m0s = [float(x) for x in args.m0_values.split(",")]
    # trace the twin of the mirror pair whose shape at t = 0 moves the less with M0
    t1 = time.perf_counter()
    chosen, twin, speed, speed_twin = steadier_twin(
        lambda q: sp_continuation(base(n, q)), m0s[0], fold, m0s[1]
    )
    print(
        f"<!-- the mirror twin's fold: Sp = {twin.parameter:.10f} against {fold.parameter:.10f}; "
        f"|dX/dM0| {speed:.3g} on the branch switched to, {speed_twin:.3g} on its twin: tracing "
        f"{'the twin' if chosen is not fold else 'the branch switched to'} ({time.perf_counter() - t1:.0f} s) -->",
        flush=True,
    )
    fold = chosen
    t1 = time.perf_counter()
    curve = trace_fold(lambda q: sp_continuation(base(n, q)), m0s, fold, on_point=show, accept=asymmetric)
    print(
        f"<!-- fold curve: {len(curve.q)} points in {time.perf_counter() - t1:.0f} s; {curve.stop_reason} -->"
    )
    below = [float(x) for x in args.m0_below.split(",") if x]
    down = None
    if below:  # the same fold traced the other way, to smaller M0
        t1 = time.perf_counter()
        down = trace_fold(
            lambda q: sp_continuation(base(n, q)), [m0s[0], *below], fold, on_point=show, accept=asymmetric
        )
        print(
            f"<!-- fold curve below M0 = {m0s[0]:g}: {len(down.q) - 1} points in "
            f"{time.perf_counter() - t1:.0f} s; {down.stop_reason} -->"
        )
    # The pitchfork at every M0 of the fold curve (secant predictor in M0), to PITCHFORK_TOL in
    # its test function; its accuracy is that of the multiplier from centred difference products (~1e-6).
    t1 = time.perf_counter()
    pitchforks, reasons = {}, []
    for traced in (curve,) if down is None else (curve, down):
        pf = trace_zero(
            symmetric_test("pitchfork", params), traced.q, (lo, hi), tol=PITCHFORK_TOL, scan_step=0.01
        )
        pitchforks.update(zip(pf.q, pf.p, strict=True))
        reasons.append(pf.stop_reason)
    print(
        f"<!-- pitchfork curve: {len(pitchforks)} points in {time.perf_counter() - t1:.0f} s; "
        + "; below: ".join(reasons)
        + " -->"
    )
    print()
    rows = []
    print(
        "| M0 | fold Sp | pitchfork Sp | width (pitchfork - fold) | asymmetry A at the fold | D at the fold | solves |"
    )
    print("|---|---|---|---|---|---|---|")
    traced = list(zip(curve.q, curve.folds, strict=True))
    if down is not None:  # ascending in M0: the downward trace reversed, without its start
        traced = list(zip(down.q[:0:-1], down.folds[:0:-1], strict=True)) + traced
    for q, f in traced:
        p_q = base(n, q).replace(sperm_number=f.parameter)
        A = asymmetry(p_q, f.u)
        D = gait_family(base(n, q)).observable(f.parameter, f.u, 1)
        sp_pf = pitchforks.get(q, float("nan"))  # traced at the same q values
        rows.append(dict(m0=q, fold=f.parameter, pitchfork=sp_pf, asymmetry=A, drift=D, solves=f.samples))
        print(
            f"| {q:.5g} | {f.parameter:.7f} | {sp_pf:.7f} | {sp_pf - f.parameter:.2e} | {A:.4f} | {D:+.5f} | {f.samples} |",
            flush=True,
        )
    q_arr = np.array([r["m0"] for r in rows])
    A_arr = np.array([r["asymmetry"] for r in rows])
    end = spread = float("nan")
    if len(rows) >= 2:  # an end needs a curve
        end, spread = degenerate_end(q_arr, A_arr)
    print(
        f"\ndegenerate pitchfork (the fold curve's end, A^2 linear in M0 through the last 3 folds): "
        f"M0* = {end:.4f} (last-2 fit differs by {spread:.4f})"
    )
    # A^2 is convex in M0 until close to the end, so a chord through three folds undershoots;
    # through the last two it is closest to the normal form's straight line
    end2 = degenerate_end(q_arr, A_arr, count=2)[0] if len(rows) >= 2 else float("nan")
    print(f"... A^2 linear through the last 2 folds: M0* = {end2:.5f}")
    print(f"the fold curve's own end: the last fold at M0 = {curve.q[-1]:g}; {curve.stop_reason}")
    # a second estimate from the wedge's width w ~ (M0* - M0)^2 (the folds where w is well
    # above the pitchfork's tolerance): w^(1/2) linear, i.e. amplitude w^(1/4)
    wide = [r for r in rows if r["pitchfork"] - r["fold"] > 100 * PITCHFORK_TOL]
    end_w, spread_w = (
        degenerate_end([r["m0"] for r in wide], [(r["pitchfork"] - r["fold"]) ** 0.25 for r in wide])
        if len(wide) >= 2
        else (float("nan"), float("nan"))
    )
    print(
        f"... from the width, sqrt(w) linear through the last 3 folds with w > {100 * PITCHFORK_TOL:g}: M0* = {end_w:.4f} (last-2 fit differs by {spread_w:.4f})"
    )
    out = HERE / "output" / f"fold_curve_n{n}.json"
    record = dict(
        links=n,
        rows=rows,
        degenerate_m0=end,
        spread=spread,
        degenerate_m0_last2=end2,
        degenerate_m0_width=end_w,
        stop_reason=curve.stop_reason,
        stop_reason_below=None if down is None else down.stop_reason,
    )
    out.write_text(json.dumps(record, indent=1) + "\n")
    print(f"table -> {out}")
    draw(rows, end, n, args.figure)


def draw(rows, end, n, path) -> None:
    q = np.array([r["m0"] for r in rows])
    fold = np.array([r["fold"] for r in rows])
    pf = np.array([r["pitchfork"] for r in rows])
    A = np.array([r["asymmetry"] for r in rows])
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(9.0, 3.6), constrained_layout=True)
    ax.plot(q, pf - fold, "o-", color="tab:purple")
    ax.axvline(end, color="k", ls=":", lw=1)
    ax.set_xlabel("M0")
    ax.set_ylabel("Sp(pitchfork) - Sp(fold)")
    ax.set_title(f"width of the bistable wedge, N = {n}")
    bx.plot(q, A**2, "o-", color="tab:green")
    bx.axvline(end, color="k", ls=":", lw=1, label=f"extrapolated end M0 = {end:.3f}")
    bx.set_xlabel("M0")
    bx.set_ylabel("asymmetry$^2$ of the fold orbit")
    bx.legend(fontsize=8)
    fig.savefig(path, dpi=120)
    print(f"figure -> {path}")


if __name__ == "__main__":
    main()
