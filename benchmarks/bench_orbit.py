"""Cost of one periodic gait by shooting against the seed's 25-period run, in one process.

What it measures (run: ``python benchmarks/bench_orbit.py [--links 20]``, ~1 minute):

* baseline: ``simulate(params, periods=25)`` - the seed's protocol for D - at the default
  ``rtol = atol = 1e-7`` and at the orbit's ``1e-11``;
* ``find_orbit(params)`` from the straight start (its default guess: 4 periods of simulate);
* ``find_orbit(params, guess=neighbour)`` from the gait at ``Sp - 0.05``;
* one period from the converged orbit at the orbit's tolerances (``orbit_drift``: its residual
  and D), the least that any shot costs - a shot from a guess needs at least two;
* one point of a continued branch (predictor, corrector, multipliers, D; the mean over
  ``--points`` points after the start), the cost a branch pays per point; a mirror-symmetric
  gait is continued on the half-period map, as ``magfil continue`` does.

Prints wall times (best of ``--repeats``), ratios to the baseline, the periods integrated and
D of each. numba compilation is excluded (one warm-up first).
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import platform  # noqa: E402
import time  # noqa: E402

from magfil import FilamentParams, simulate  # noqa: E402
from magfil.orbit import find_orbit  # noqa: E402
from magfil.orbit.continuation import Continuation  # noqa: E402
from magfil.orbit.gait import ORBIT_OPTIONS, gait_family, orbit_drift  # noqa: E402

CASES = [
    dict(sperm_number=3.0, m0_fraction=0.05, polarity="opposite"),
    dict(sperm_number=5.0, m0_fraction=0.0, polarity="same"),
]


def best(fn, repeats: int):
    times, out = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - start)
    return min(times), out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--links", type=int, default=100)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--points", type=int, default=5, help="branch points timed per case")
    args = ap.parse_args()
    print(
        f"# bench_orbit: N = {args.links}, {platform.processor() or platform.machine()}, best of {args.repeats}\n"
    )
    print("| case | run | wall s | / simulate 1e-7 | periods | D |")
    print("|---|---|---|---|---|---|")
    for case in CASES:
        params = FilamentParams(n_links=args.links, **case)
        simulate(params, periods=2)  # warm-up: compilation
        label = f"{case['polarity']} M0={case['m0_fraction']} Sp={case['sperm_number']}"
        t_sim, run = best(lambda p=params: simulate(p, periods=25), args.repeats)
        t_sim_tight, run_tight = best(
            lambda p=params: simulate(p, periods=25, options=ORBIT_OPTIONS), args.repeats
        )
        t_orbit, orbit = best(lambda p=params: find_orbit(p), args.repeats)
        neighbour = find_orbit(params.replace(sperm_number=params.sperm_number - 0.05))
        t_next, orbit_next = best(lambda p=params, g=neighbour: find_orbit(p, guess=g), args.repeats)
        t_one, (D_one, _) = best(
            lambda o=orbit: orbit_drift(o.params, o.state, 1, ORBIT_OPTIONS), args.repeats
        )
        t_point, periods_point, D_point = branch_points(params, orbit, args.points)
        rows = [
            ("simulate 25 periods, rtol 1e-7", t_sim, 25, run.displacement_per_cycle()),
            ("simulate 25 periods, rtol 1e-11", t_sim_tight, 25, run_tight.displacement_per_cycle()),
            ("find_orbit from straight", t_orbit, _periods(orbit), orbit.drift),
            ("find_orbit from Sp - 0.05", t_next, _periods(orbit_next), orbit_next.drift),
            ("one period from the orbit, rtol 1e-11", t_one, 1, D_one),
            (f"branch point (mean of {args.points})", t_point, periods_point, D_point),
        ]
        for name, t, periods, D in rows:
            print(f"| {label} | {name} | {t:.3f} | {t / t_sim:.2f} | {periods} | {D:+.9f} |")


def branch_points(params, orbit, count: int):
    """Mean wall time and periods per point of a branch continued in Sp from ``orbit``."""
    scale = (params.n_links / 10) ** 0.5  # as docs/scripts: steps of similar size in Sp
    # as `magfil continue` does: a mirror-symmetric gait on the half-period map
    cont = Continuation(
        gait_family(params), step=0.05 * scale, max_step=0.2 * scale, half_period=orbit.mirror_symmetric
    )
    point = cont.start(orbit.theta, params.sperm_number, +1)
    before = cont.work.frozen()
    start = time.perf_counter()
    h = cont.step
    chords = 0
    for _ in range(count):
        point, used = cont.advance(point, h)
        chords += point.corrector == "newton-picard"
        h = cont.next_step(point, used)
    wall = (time.perf_counter() - start) / count
    w = cont.work.frozen()
    periods = (w.periods - before.periods) / count
    where = (
        f"Sp {params.sperm_number:g} -> {point.parameter:.4f}, {chords} of {count} by Newton-Picard chords"
    )
    where += ", on G" if cont.half_period else ""
    return wall, f"{periods:.1f} ({where})", point.observable


def _periods(orbit) -> str:
    w = orbit.work
    return (
        f"{w.periods:g} + {w.variational_periods:g} var. ({w.anderson_iterations} Anderson, "
        f"{w.picard_iterations} Picard, {w.newton_iterations} Newton)"
    )


if __name__ == "__main__":
    main()
