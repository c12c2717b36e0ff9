"""Sweep throughput: points per second against the number of workers, local pool and Dask.

What it measures (run: ``python benchmarks/bench_sweep.py [--quick]``, ~2-3 minutes on two
cores; needs ``pip install magfil[dask]``):

* two sweeps - *cheap* points (``N = 20``, 5 periods, 24 points, ~0.05 s each) and
  *realistic* ones (``N = 100``, 25 periods, 6 points, ~1 s each, the seed's filament);
* through five ways of running them - ``serial`` (in this process, the baseline), the local
  process pool with 1 and 2 processes (a real ``ProcessPoolExecutor`` even for 1), and a
  local Dask cluster (``distributed.LocalCluster``, processes, one thread each) with 1 and 2
  workers, in which each worker also writes its points' records;
* each timing is a whole ``run_sweep`` into a fresh store (submission, computation, record
  writes, gathering and the NetCDF write), on a backend started and warmed beforehand (its
  start-up time is reported on its own); the backends take turns, and the best of
  ``--repeats`` rounds is kept.

Printed: a Markdown table of seconds, points per second and speed-up over ``serial`` per
row; the per-point overhead of each backend with one worker (its seconds per point minus
serial's); and the start-up times. The numbers go into ``docs/throughput.md``.
"""

from __future__ import annotations

import os

# One core per worker: single-threaded BLAS, so that N workers use N cores.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import concurrent.futures as cf  # noqa: E402
import platform  # noqa: E402
import shutil  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

from magfil import __version__  # noqa: E402
from magfil.sweep import ExecutorBackend, SerialBackend, SweepConfig, run_sweep  # noqa: E402

SWEEPS = {  # name -> (config table, what it stands for)
    "cheap": (
        {
            "periods": 5,
            "samples_per_period": 8,
            "grid": {"sperm_number": {"start": 1.0, "stop": 6.5, "num": 12}, "m0_fraction": [0.1, 0.3]},
            "fixed": {"n_links": 20},
        },
        "N=20, 5 periods",
    ),
    "realistic": (
        {
            "periods": 25,
            "samples_per_period": 20,  # as measured for docs/throughput.md; costs little either way
            "grid": {"sperm_number": [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]},
            "fixed": {"n_links": 100, "m0_fraction": 0.3},
        },
        "N=100, 25 periods",
    ),
}
WORKERS = (1, 2)


def config(name: str, folder: Path, label: str) -> SweepConfig:
    data, _ = SWEEPS[name]
    return SweepConfig.from_dict({"name": name, **data}, base_dir=folder / label)


def time_sweep(name: str, backend, folder: Path, label: str) -> float:
    cfg = config(name, folder, label)
    t0 = time.perf_counter()
    ds = run_sweep(cfg, executor=backend, progress=False)
    seconds = time.perf_counter() - t0
    assert (ds["status"] == "ok").all(), f"{label}: a point failed"
    shutil.rmtree(cfg.output.parent)
    return seconds


def warm(backend, folder: Path, label: str, n: int) -> None:
    """Start every worker and load magfil (and its cached numba kernels) in it."""
    data = {
        "periods": 3,
        "grid": {"sperm_number": [1.0 + 0.1 * i for i in range(2 * n)]},
        "fixed": {"n_links": 10},
    }
    run_sweep(
        SweepConfig.from_dict(data, base_dir=folder / f"warm-{label}"), executor=backend, progress=False
    )


def backends(quick: bool):
    """(label, kind, workers, start) for each way of running; ``start()`` -> (backend, close)."""
    yield "serial", "in-process", 1, lambda: (SerialBackend(), lambda: None)
    for n in WORKERS:

        def pool(n=n):
            executor = cf.ProcessPoolExecutor(max_workers=n)
            return ExecutorBackend(executor, max_in_flight=2 * n), executor.shutdown

        yield f"pool-{n}", "local pool", n, pool
    try:
        from magfil.sweep.dask_backend import DaskBackend
    except ImportError:
        print("(dask is not installed: pip install magfil[dask]; Dask rows skipped)")
        return
    for n in WORKERS:

        def dask(n=n):
            backend = DaskBackend.local(n)
            return backend, backend.close

        yield f"dask-{n}", "Dask LocalCluster", n, dask


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="cheap points only")
    ap.add_argument("--repeats", type=int, default=3, help="timings per row, best kept (default 3)")
    args = ap.parse_args()
    names = ["cheap"] if args.quick else list(SWEEPS)
    print(
        f"# magfil {__version__} sweep throughput on {platform.machine()}, {os.cpu_count()} cores, "
        f"Python {platform.python_version()}"
    )
    rows, startup = [], {}
    started = []
    with tempfile.TemporaryDirectory(prefix="magfil-bench-") as tmp:
        folder = Path(tmp)
        try:
            for label, kind, n, start in backends(args.quick):
                t0 = time.perf_counter()
                backend, close = start()
                started.append((label, kind, n, backend, close))
                warm(backend, folder, label, n)
                startup[label] = time.perf_counter() - t0
            # Interleaved (every backend once per round, best of the rounds kept), so that a
            # burst of load from elsewhere on the machine does not fall on one backend only.
            best: dict = {}
            for i in range(args.repeats):
                for name in names:
                    for label, _, _, backend, _ in started:
                        seconds = time_sweep(name, backend, folder, f"{label}-{name}-{i}")
                        best[name, label] = min(best.get((name, label), float("inf")), seconds)
                        print(f"  round {i}: {name:9s} {label:8s} {seconds:7.2f} s", flush=True)
            for name in names:
                for label, kind, n, _, _ in started:
                    rows.append((name, label, kind, n, best[name, label]))
        finally:
            for *_, close in reversed(started):  # the last started first: its logs stay quiet
                close()
    load = os.getloadavg()

    serial = {name: s for name, label, _, _, s in rows if label == "serial"}
    print("\n| sweep | backend | workers | points | seconds | points/s | speed-up |")
    print("| --- | --- | ---: | ---: | ---: | ---: | ---: |")
    for name, _label, kind, n, seconds in rows:
        n_points = config(name, Path("."), "x").n_points
        print(
            f"| {name} ({SWEEPS[name][1]}) | {kind} | {n} | {n_points} | {seconds:.2f} | "
            f"{n_points / seconds:.2f} | {serial[name] / seconds:.2f} |"
        )
    print("\nPer-point overhead with one worker (seconds per point minus serial's):")
    for name in names:
        n_points = config(name, Path("."), "x").n_points
        base = serial[name] / n_points
        for name_, label, kind, n, seconds in rows:
            if name_ == name and n == 1 and label != "serial":
                extra = seconds / n_points - base
                print(f"  {name:9s} {kind:18s} {1e3 * extra:+7.1f} ms/point ({base * 1e3:.0f} ms serial)")
    print(f"\nLoad average at the end: {load[0]:.2f} (1 min), {load[1]:.2f} (5 min)")
    print("\nStart-up (start the backend and run a first point on every worker):")
    for label, seconds in startup.items():
        print(f"  {label:8s} {seconds:6.2f} s")


if __name__ == "__main__":
    main()
