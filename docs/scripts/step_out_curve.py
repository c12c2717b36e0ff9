"""The step-out curve: how fast a filament turns in a rotating field, below and beyond step-out.

In a circular rotating field a rigid rod with net moment ``m`` keeps up while ``12 m >= 1``
(turning rate = the field's) and beyond it slips (Adler): its mean rate is
``1 - sqrt(1 - (12 m)^2)`` of the field's. A flexible filament keeps up further: this
follows the slipping gait of N = 10 filaments (same polarity, M0 = 0, so m = Mn) at
Sp = 1, 2 and 3 from 12 m = 0.3 towards step-out with ``magfil.orbit.slip.slip_branch``
(each point a periodic orbit in the field's frame at a slip frequency Omega given, Mn solved
for), reads off where the slip period diverges, and checks it against the fold of the
synchronous gait that ``magfil continue`` locates from the other side.

Run: ``python docs/scripts/step_out_curve.py [--figure docs/img/step_out_curve.png]``
(about 3 minutes); prints Markdown. Output of a run: ``docs/scripts/output/step_out_curve.md``.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from magfil import FilamentParams, SolverOptions  # noqa: E402
from magfil.figures.step_out import write_step_out_figure  # noqa: E402
from magfil.orbit import find_orbit  # noqa: E402
from magfil.orbit.continuation import Continuation  # noqa: E402
from magfil.orbit.gait import gait_family  # noqa: E402
from magfil.orbit.slip import slip_branch  # noqa: E402

SPERM = (1.0, 2.0, 3.0)
N_LINKS = 10
START = 0.3  # 12 m of the first slip orbit
POINTS = 12
TIGHT = SolverOptions(rtol=1e-11, atol=1e-11)


def params(sp: float, twelve_m: float) -> FilamentParams:
    return FilamentParams(
        sperm_number=sp, mason_number=twelve_m / 12, n_links=N_LINKS, field={"kind": "rotating"}
    )


def fold(sp: float) -> float:
    """The synchronous gait's step-out fold in Mn, continued down from 12 m = 1.08."""
    base = params(sp, 1.08)
    cont = Continuation(gait_family(base, "mason_number", TIGHT), options=TIGHT, step=0.05, max_step=0.2)
    start = cont.start(find_orbit(base).theta, base.mason_number, -1)
    branch = cont.run(start, (base.mason_number, 0.02), max_points=60)
    return next(b.parameter for b in branch.bifurcations if b.kind == "fold")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--figure", default=None, help="write the figure here (PNG)")
    args = ap.parse_args()
    branches = []
    print(
        f"N = {N_LINKS}, same polarity, M0 = 0 (m = Mn), slip orbits from 12 m = {START}, {POINTS} points\n"
    )
    print(
        "| Sp | step-out 12 Mn_c, from the slip (error) | fold of the synchronous gait | difference | rigid rod | exponent of T at the last point | s |"
    )
    print("|---|---|---|---|---|---|---|")
    for sp in SPERM:
        begun = time.perf_counter()
        branch = slip_branch(params(sp, START), points=POINTS)
        at_fold = fold(sp)
        T = np.array([o.slip_period for o in branch.orbits])
        exponent = np.diff(np.log(T)) / np.diff(np.log(at_fold - branch.values))
        branches.append((f"Sp = {sp:g}", branch))
        print(
            f"| {sp:g} | {12 * branch.step_out:.8f} ({12 * branch.step_out_error:.1e}) | {12 * at_fold:.8f} | "
            f"{12 * (branch.step_out - at_fold):+.1e} | 1 | {exponent[-1]:.4f} | {time.perf_counter() - begun:.0f} |"
        )
        if branch.stopped:
            print(f"\n(Sp = {sp:g}: stopped {branch.stopped})\n")
    if args.figure:
        title = f"Step-out of an N = {N_LINKS} filament in a rotating field (same polarity, M0 = 0)"
        write_step_out_figure(branches, args.figure, title)
        print(f"\nwrote {args.figure}")


if __name__ == "__main__":
    main()
