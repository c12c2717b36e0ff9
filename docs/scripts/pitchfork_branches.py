"""Branches near the symmetry-breaking pitchfork at realistic N, and the hysteresis test.

For opposite polarity at each ``--m0`` (Mn = 1, gamma = 2, N = ``--links``):

1. locate the pitchfork of the mirror-symmetric gait (magfil.orbit.modemap, to 1e-5 in Sp);
2. sample the symmetric gait on both sides (fixed points of the half-period map G, stable
   while its flip multiplier is above -1);
3. switch onto the asymmetric branch along the critical Ritz vector of the period map and
   continue it (pseudo-arclength, matrix-free) both ways: a fold and a stable part below the
   pitchfork means subcritical (bistable between fold and pitchfork), a branch leaving
   upwards in Sp and stable from the start means supercritical;
4. hysteresis by time-stepping: sweep Sp up and then down across the transition, each run
   ``--periods`` periods of simulate starting from the previous run's final state, and
   record D of the last period and the shape's asymmetry ``max |theta(t) + theta(t - pi)|``
   (0 on the symmetric gait; near the pitchfork the transient decays slowly, so a small
   residue remains).

Run: ``python docs/scripts/pitchfork_branches.py [--links 100] [--m0 0.05,0.1,0.3]``
(minutes per M0 on one core). Prints Markdown tables and writes the figure
``docs/bifurcations_n100.png`` (``--figure``).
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
from magfil.errors import ComputationError  # noqa: E402
from magfil.orbit.continuation import Bifurcation, Continuation  # noqa: E402
from magfil.orbit.gait import ORBIT_OPTIONS, filament_system, gait_family  # noqa: E402
from magfil.orbit.hysteresis import sweep_up_down  # noqa: E402
from magfil.orbit.modemap import symmetric_gait, symmetric_test, trace_zero  # noqa: E402
from magfil.orbit.shooting import PeriodMap, floquet_multipliers  # noqa: E402

# Where the pitchfork is looked for, by M0 (N = 10 to 100 all fall inside; docs/bifurcations.md).
WINDOWS = {0.05: (2.30, 2.45), 0.1: (1.85, 1.98), 0.3: (1.22, 1.33)}
SWITCH_AMPLITUDE = 0.05  # along the unit Ritz vector: ~0.005 rad per link at N = 100
BRANCH_POINTS = 14  # of the asymmetric branch (N = 100: ~40 periods each)


def pitchfork(params: FilamentParams, m0: float):
    curve = trace_zero(symmetric_test("pitchfork", params), [m0], WINDOWS[m0], scan_step=0.01)
    if not curve.p:
        raise RuntimeError(curve.stop_reason)
    return curve.p[0], curve.states[0]


def symmetric_samples(params, sp_star, gait, offsets):
    rows = []
    for side in (-1, 1):
        guess = gait.theta
        for off in offsets:
            sp = sp_star + side * off
            try:
                g = symmetric_gait(params.replace(sperm_number=sp), guess=guess)
            except ComputationError as exc:  # beyond the pitchfork single shooting may fail
                print(f"<!-- symmetric gait at Sp = {sp:.5f} not found: {exc} -->")
                break
            guess = g.theta
            rows.append((sp, g.drift, g.flip > 0))
    return sorted(rows)


def asymmetric_branch(params, sp_star, gait):
    """The asymmetric branch off the pitchfork, by switching along the Ritz vector.

    The two signs of the amplitude give the two mirror twins, which have the same Sp and D:
    one is continued.
    """
    p = params.replace(sperm_number=sp_star)
    pmap = PeriodMap(filament_system(p), ORBIT_OPTIONS)
    u = gait.theta
    # centred products near the unit circle: a forward difference's bias moves P's
    # multiplier there by up to 1e-3
    mu, _, vec = floquet_multipliers(pmap, u, 4, vectors=True)
    k = int(np.argmin(np.abs(mu - 1.0)))
    bif = Bifurcation("branch_point", sp_star, u, gait.drift, complex(mu[k]), 0, np.real(vec[:, k]))
    scale = np.sqrt(p.n_links / 10)
    halves = []
    for sign in (+1,):
        cont = Continuation(
            gait_family(p), method="krylov", step=0.01 * scale, max_step=0.05 * scale, min_step=1e-6
        )
        other, first = cont.switch_branch(bif, sign * SWITCH_AMPLITUDE)
        branch = other.run(first, (sp_star - 0.3, sp_star + 0.6), max_points=BRANCH_POINTS)
        halves.append(branch)
    return complex(mu[k]), halves


def sweep(params, sps, periods: int):
    """Time-stepping up then down, each run from the previous final state."""
    return [(s.direction, s.value, s.drift, s.asymmetry) for s in sweep_up_down(params, sps, periods=periods)]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--links", type=int, default=100)
    ap.add_argument("--m0", default="0.05,0.1,0.3")
    ap.add_argument("--periods", type=int, default=40)
    ap.add_argument("--figure", default=str(Path(__file__).resolve().parents[1] / "bifurcations_n100.png"))
    args = ap.parse_args()
    m0s = [float(x) for x in args.m0.split(",")]
    fig, axes = plt.subplots(1, len(m0s), figsize=(4.6 * len(m0s), 3.8), squeeze=False)
    print(f"N = {args.links}, opposite polarity, rtol = atol = {ORBIT_OPTIONS.rtol:g}\n")
    for ax, m0 in zip(axes[0], m0s, strict=True):
        t0 = time.perf_counter()
        params = FilamentParams(sperm_number=2.0, m0_fraction=m0, polarity="opposite", n_links=args.links)
        sp_star, gait = pitchfork(params, m0)
        print(
            f"### M0 = {m0:g}\n\npitchfork at Sp = {sp_star:.5f}, D = {gait.drift:+.5f} ({time.perf_counter() - t0:.0f} s)"
        )
        sym = symmetric_samples(params, sp_star, gait, [0.002, 0.01, 0.03])
        mu, halves = asymmetric_branch(params, sp_star, gait)
        print(f"critical multiplier of P at it: {mu.real:+.6f}{mu.imag:+.1e}i\n")
        print("| asymmetric half | points | Sp range | D range | stable points | bifurcations | stopped |")
        print("|---|---|---|---|---|---|---|")
        lo_fold = None
        for k, br in enumerate(halves):
            bifs = "; ".join(
                f"{b.kind} Sp = {b.parameter:.5f} D = {b.observable:+.5f}" for b in br.bifurcations
            )
            for b in br.bifurcations:
                if b.kind == "fold":
                    lo_fold = b.parameter if lo_fold is None else min(lo_fold, b.parameter)
            print(
                f"| {k} | {len(br.points)} | {br.parameter.min():.5f}..{br.parameter.max():.5f} | "
                f"{br.observable.min():+.4f}..{br.observable.max():+.4f} | {int(br.stable.sum())} | {bifs or '-'} | {br.stop_reason} |",
                flush=True,
            )
            sp, D, st = br.parameter, br.observable, br.stable
            for i in range(len(sp) - 1):
                ax.plot(sp[i : i + 2], D[i : i + 2], "-" if st[i] and st[i + 1] else "--", color="C1", lw=1.3)
        s_sp, s_D, s_st = (np.array(x) for x in zip(*sym, strict=True))
        for i in range(len(s_sp) - 1):
            ax.plot(
                s_sp[i : i + 2], s_D[i : i + 2], "-" if s_st[i] and s_st[i + 1] else "--", color="C0", lw=1.3
            )
        ax.plot(sp_star, gait.drift, "s", color="k", mfc="none", ms=7)
        width = max(0.004, 2 * (sp_star - lo_fold)) if lo_fold is not None else 0.01
        grid = np.linspace(sp_star - width, sp_star + width, 9)
        rows = sweep(params, grid, args.periods)
        print(f"\nhysteresis sweep ({args.periods} periods per Sp, from the previous state):\n")
        print("| sweep | Sp | D (last period) | asymmetry |")
        print("|---|---|---|---|")
        for direction, sp, D, asymmetry in rows:
            print(f"| {direction} | {sp:.5f} | {D:+.5f} | {asymmetry:.1e} |")
            ax.plot(
                sp,
                D,
                "^" if direction == "up" else "v",
                color="C2" if direction == "up" else "C3",
                ms=5,
                mfc="none",
            )
        ax.plot([], [], "-", color="C0", label="symmetric gait")
        ax.plot([], [], "-", color="C1", label="asymmetric gait")
        ax.plot([], [], "^", color="C2", mfc="none", label="simulate, Sp up")
        ax.plot([], [], "v", color="C3", mfc="none", label="simulate, Sp down")
        ax.set_xlim(sp_star - 0.012, sp_star + 0.012)  # the transition; the samples at +-0.03 run off
        ax.set_xlabel("Sp")
        ax.set_ylabel("D per field period")
        ax.set_title(f"opposite, M0 = {m0:g}, N = {args.links}")
        ax.legend(fontsize=7)
        print(f"\n<!-- M0 = {m0:g}: {time.perf_counter() - t0:.0f} s -->\n", flush=True)
    fig.tight_layout()
    fig.savefig(args.figure, dpi=120)
    print(f"figure -> {args.figure}")


if __name__ == "__main__":
    main()
