"""The two stable gaits that coexist in the bistable wedge, and how to reach each.

Opposite polarity, M0 = 0.05, Mn = 1, gamma = 2, N = ``--links`` (default 20), at
``--sp`` (default 2.382, inside the N = 20 wedge between the fold 2.38022 and the pitchfork
2.38376; docs/scripts/fold_curve.py). Each gait is reached by the protocol of the hysteresis
sweep (docs/scripts/bifurcations.py) and then solved as an orbit:

* **backward (mirror-symmetric)**: come from lower Sp - ``simulate`` at ``--sp - 0.02``
  from straight, then ``find_orbit`` at ``--sp`` from that state;
* **horseshoe (asymmetric)**: come from higher Sp - ``simulate`` at ``--sp + 0.02`` from
  straight (only the asymmetric pair is stable there), then ``find_orbit`` from that state.

Prints D, the spectral radius (from the dense monodromy at N <= 40; Arnoldi on difference
products above), the mirror symmetry and the residual of both, and draws
the shapes at eight phases of one period to ``docs/bistable_shapes.png``.

Run: ``python docs/scripts/bistable_shapes.py [--links 20] [--sp 2.382]`` (a minute).
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from magfil import FilamentParams, simulate  # noqa: E402
from magfil.orbit import find_orbit  # noqa: E402
from magfil.orbit.gait import ORBIT_OPTIONS  # noqa: E402

APPROACH = 0.02  # Sp offset of the run that prepares each gait
PREPARE_PERIODS = 40


def reach(params: FilamentParams, sp_from: float):
    run = simulate(params.replace(sperm_number=sp_from), periods=PREPARE_PERIODS, samples_per_period=4)
    state = run.states[-1].copy()
    state[:2] = 0.0
    return find_orbit(params, guess=state)  # dense at N <= 40: the exact monodromy


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--links", type=int, default=20)
    ap.add_argument("--sp", type=float, default=2.382)
    ap.add_argument("--m0", type=float, default=0.05)
    ap.add_argument("--figure", default=str(Path(__file__).resolve().parents[1] / "bistable_shapes.png"))
    args = ap.parse_args()
    params = FilamentParams(
        sperm_number=args.sp, m0_fraction=args.m0, polarity="opposite", n_links=args.links
    )
    gaits = {
        f"from Sp = {args.sp - APPROACH:g} (coming up)": reach(params, args.sp - APPROACH),
        f"from Sp = {args.sp + APPROACH:g} (coming down)": reach(params, args.sp + APPROACH),
    }
    print(f"N = {args.links}, opposite, M0 = {args.m0:g}, Sp = {args.sp:g}\n")
    print("| reached | D | mirror-symmetric | spectral radius | residual |")
    print("|---|---|---|---|---|")
    fig, axes = plt.subplots(1, 2, figsize=(9.0, 4.0), constrained_layout=True)
    for ax, (label, orbit) in zip(axes, gaits.items(), strict=True):
        print(
            f"| {label} | {orbit.drift:+.6f} | {orbit.mirror_symmetric} | {orbit.spectral_radius:.4f} | {orbit.residual:.1e} |"
        )
        run = simulate(
            params, periods=2, samples_per_period=8, initial_state=orbit.state, options=ORBIT_OPTIONS
        )
        nodes = run.nodes[:9]  # one period, 8 phases
        for k, xy in enumerate(nodes):
            ax.plot(xy[:, 0], xy[:, 1], "-", color=plt.cm.viridis(k / 8), lw=1.5)
            ax.plot(xy[0, 0], xy[0, 1], "o", color=plt.cm.viridis(k / 8), ms=3)
        ax.set_aspect("equal")
        kind = "mirror-symmetric (backward)" if orbit.mirror_symmetric else "asymmetric (horseshoe)"
        ax.set_title(f"{kind}\n{label}: D = {orbit.drift:+.4f}", fontsize=9)
        ax.set_xlabel("x / L")
    axes[0].set_ylabel("y / L")
    fig.suptitle(f"Two stable gaits at Sp = {args.sp:g}, M0 = {args.m0:g}, N = {args.links} (phase: colour)")
    fig.savefig(args.figure, dpi=120)
    print(f"\nfigure -> {args.figure}")


if __name__ == "__main__":
    main()
