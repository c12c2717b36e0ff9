"""The whole reproduction: wall and CPU time per stage, runs made, against the paper's point.

Run ``python benchmarks/bench_reproduce.py`` (the ``--quick`` plan, ~0.5-1 minute on two
cores) or ``python benchmarks/bench_reproduce.py --full`` (the full plan, ~2-4 minutes).
Each run goes into a fresh folder (nothing is resumed) on all cores, movies included, as
``magfil reproduce`` does.

Printed: the stages' wall times (they overlap: independent stages run side by side), the
total wall time, the CPU time of this process and its workers with the *busy fraction*
``CPU / (wall x cores)`` (1 when both cores work all the time), the number of simulated
points in the sweep store, the load average before and after, and the total as a multiple
of one warm 25-period ``N = 100`` run of the paper's point timed in this process just
before (the baseline: it scales with the machine and the load, so the ratio is what to
compare between commits). Issue 12 item 3 asks for the full plan in 120 s and ``--quick``
in 30 s on 2 cores. Nothing is asserted.
"""

from __future__ import annotations

import argparse
import os
import re
import resource
import shutil
import sys
import tempfile
import time
from pathlib import Path

from magfil import FilamentParams, simulate
from magfil.reproduce import reproduce


def cpu_seconds() -> float:
    """User + system CPU of this process and of its reaped children (the pool's workers)."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def paper_point_seconds(repeats: int = 3) -> float:
    """Best of ``repeats`` warm 25-period runs at the paper's point (N = 100, Sp = 2.5)."""
    params = FilamentParams(sperm_number=2.5)
    simulate(params, periods=2)  # load the compiled kernels
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        simulate(params, periods=25)
        best = min(best, time.perf_counter() - t0)
    return best


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--full", action="store_true", help="the full plan instead of --quick")
    ap.add_argument("--no-movies", action="store_true", help="skip ESI Movies 1-4")
    ap.add_argument("--keep", type=Path, help="write the reproduction here (default: a temporary folder)")
    args = ap.parse_args(argv)

    base = paper_point_seconds()
    load0 = os.getloadavg()
    out = args.keep or Path(tempfile.mkdtemp(prefix="bench-reproduce-"))
    if args.keep and out.exists():
        shutil.rmtree(out)
    cpu0, t0 = cpu_seconds(), time.perf_counter()
    report = reproduce(out, quick=not args.full, movies=not args.no_movies)
    wall, cpu = time.perf_counter() - t0, cpu_seconds() - cpu0
    load1 = os.getloadavg()

    text = report.read_text(encoding="utf-8")
    stages = re.search(r"total wall time: \*\*\d+ s\*\* \((.*)\)", text)
    points = len(list((out / "sweeps" / "points").rglob("*.json")))
    cores = os.cpu_count() or 1
    claims = re.search(r"- claims: (.*)", text)
    print(f"plan: {'full' if args.full else 'quick'}, {cores} cores, movies: {not args.no_movies}")
    print(f"stages (wall, side by side): {stages.group(1) if stages else '?'}")
    print(f"total wall {wall:.1f} s; CPU {cpu:.1f} s; busy fraction {cpu / (wall * cores):.2f}")
    print(f"simulated points in the sweep store: {points}")
    print(f"claims: {claims.group(1) if claims else '?'}")
    print(f"paper's point (N = 100, 25 periods, warm): {base:.3f} s; total = {wall / base:.0f} such runs")
    print(f"load average (1, 5, 15 min) before {load0}, after {load1}")
    if not args.keep:
        shutil.rmtree(out, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
