"""Time to D, its scaling with N, start-up and memory: the table of ``docs/performance.md``.

What it measures (run: ``python benchmarks/bench_core.py [--quick] [--port]``, ~3-6 minutes):

1. The paper's point, ``N = 100``, ``Sp = 2.5``, ``M0 = 0``, 25 periods, default tolerance,
   warm, in this process: ``simulate()`` (fused compiled right-hand side and Jacobian, the
   batched quadrature of D) against the general path the model takes for pieces the fused
   kernels do not know (here: the same end magnets behind a subclass that overrides
   ``torques``, so every evaluation sums the sources in Python as before the fused
   kernels), and against the fused kernels called through scikit-sundae's Python callbacks
   (a wall-time budget routes the run there) instead of magfil.native's compiled ones;
   their D must agree to round-off. ``--port`` adds the port of the paper's
   method (dense eqs. 5-7, ``solve_ivp`` BDF with a finite-difference Jacobian; ~2 min).
2. Time to D against N for CVODE's Newton systems solved dense (``O(N**3)``, the reference)
   and banded (``O(N)``), with the fitted exponents; before each N the general path at the
   paper's point runs again as a load probe, from which idle times are estimated.
3. Start-up: ``magfil run --sp 2.5 --json`` end to end in fresh processes, against the warm
   in-process run and a bare interpreter start.
4. Memory: peak resident set of a fresh process running 25 periods at N = 2000 (banded),
   against the same process after importing magfil.

Every figure is also given as a ratio to a baseline measured in the same run, because the
machine may be shared: the load average is printed at the start and at the end. BLAS is
pinned to one thread (one core); numba compilation is excluded (a warm-up run first).
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import dataclasses  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from magfil import FilamentModel, FilamentParams, SolverOptions, native, simulate  # noqa: E402
from magfil.integrate import BANDED_FROM_SIZE  # noqa: E402
from magfil.model import EndMagnets  # noqa: E402

SEED = FilamentParams(sperm_number=2.5, m0_fraction=0.0, n_links=100)
DENSE_UP_TO = 800  # the dense path beyond: N = 800 already takes ~20 s, 2000 would take minutes


class GeneralEndMagnets(EndMagnets):
    """The seed's magnets behind their own ``torques``: the model then takes its general path."""

    def torques(self, t, y, field):
        return super().torques(t, y, field)


def general_model(params: FilamentParams) -> FilamentModel:
    model = FilamentModel.from_params(params)
    magnets = model.sources[0]
    general = dataclasses.replace(model, sources=(GeneralEndMagnets(magnets.left, magnets.right),))
    assert general.fused is None and model.fused is not None
    return general


def timed(params, repeats=1, **kwargs):
    best, result = np.inf, None
    for _ in range(repeats):
        t0 = time.perf_counter()
        run = simulate(params, **kwargs)
        wall = time.perf_counter() - t0
        if wall < best:
            best, result = wall, run
    return best, result


def paper_point(repeats: int) -> None:
    general = general_model(SEED)
    simulate(SEED, periods=2, model=general)
    walls = {"fused": np.inf, "sundials_lu": np.inf, "sksundae": np.inf, "general": np.inf}
    res = {}
    via_sksundae = SolverOptions(max_wall_seconds=1e6)  # a budget: its checks need Python callbacks
    lu_from = native.LU_FROM_SIZE
    for _ in range(repeats):  # interleaved, so that a change of load hits all
        for name, model, opts in (
            ("fused", None, SolverOptions()),
            ("sundials_lu", None, SolverOptions()),
            ("sksundae", None, via_sksundae),
            ("general", general, SolverOptions()),
        ):
            native.LU_FROM_SIZE = 10**9 if name == "sundials_lu" else lu_from
            try:
                wall, run = timed(SEED, model=model, options=opts)
            finally:
                native.LU_FROM_SIZE = lu_from
            if wall < walls[name]:
                walls[name], res[name] = wall, run
    print("\n### The paper's point: N = 100, Sp = 2.5, M0 = 0, 25 periods, rtol = atol = 1e-7, warm\n")
    print("| path | wall [s] | of which CVODE [s] | ratio to general | D | rhs evals | Jacobians |")
    print("|---|---|---|---|---|---|---|")
    for name, label in (
        ("general", "general path (Python sources, per-state loop for D)"),
        ("sksundae", "fused kernels, CVODE through scikit-sundae's Python callbacks"),
        ("sundials_lu", "compiled callbacks, SUNDIALS' own dense LU"),
        ("fused", "compiled callbacks, magfil.dense_lu in the dense solver (default)"),
    ):
        r = res[name]
        print(
            f"| {label} | {walls[name]:.3f} | {r.wall_seconds:.3f} | {walls[name] / walls['general']:.2f} | "
            f"{r.displacement_per_cycle():.12f} | {r.nfev} | {r.njev} |"
        )
    dd = abs(res["fused"].displacement_per_cycle() - res["general"].displacement_per_cycle())
    same = np.array_equal(res["fused"].states, res["sundials_lu"].states)
    print(f"\n|D_fused - D_general| = {dd:.1e}; dense_lu and SUNDIALS' LU runs identical: {same}")


def port_baseline() -> None:
    from scipy.integrate import solve_ivp

    from magfil.model import geometry
    from magfil.simulation import sample_times

    model = FilamentModel.from_params(SEED)
    t_eval = sample_times(25, 50)
    fast, r = timed(SEED)
    t0 = time.perf_counter()
    sol = solve_ivp(
        model.rhs_dense,
        (0, t_eval[-1]),
        geometry.straight(100),
        method="BDF",
        t_eval=t_eval,
        rtol=1e-7,
        atol=1e-7,
    )
    wall = time.perf_counter() - t0
    x = geometry.point_at(sol.y.T, 0.5)[:, 0]
    print("\n### Against a port of the paper's method (dense eqs. 5-7, solve_ivp BDF, FD Jacobian)\n")
    print(
        f"port {wall:.3f} s (D = {x[-1] - x[-51]:.6f}), magfil {fast:.3f} s (D = {r.displacement_per_cycle():.6f}): {wall / fast:.0f}x"
    )


PROBE_IDLE = 0.453  # s: the general path at the paper's point on the idle machine (2026-12-13)


def n_scan(ns) -> None:
    general = general_model(SEED)
    print("\n### Time to D against N: CVODE's Newton systems dense (reference) and banded\n")
    print(
        "25 periods, Sp = 2.5, M0 = 0, rtol = atol = 1e-7. Before each N the general path at the\n"
        f"paper's point runs as a load probe (it took {PROBE_IDLE} s on the idle machine); 'idle est.'\n"
        "is the banded time scaled by that probe's slowdown.\n"
    )
    print(
        "| N | dense [s] | banded [s] | banded / dense | probe [s] | banded idle est. [s] | D dense | D banded "
        "| rhs evals d / b | Jacobians d / b |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    rows = []
    for n in ns:
        p = SEED.replace(n_links=n)
        reps = 2 if n <= 200 else 1
        probe, _ = timed(SEED, model=general)
        wb, rb = timed(p, reps, options=SolverOptions(linear_solver="banded"))
        probe = 0.5 * (probe + timed(SEED, model=general)[0])
        if n <= DENSE_UP_TO:
            wd, rd = timed(p, reps, options=SolverOptions(linear_solver="dense"))
            dense = (f"{wd:.3f}", f"{wb / wd:.2f}", f"{rd.displacement_per_cycle():.9f}", rd.nfev, rd.njev)
        else:
            wd, dense = np.nan, ("—", "—", "—", "—", "—")
        idle = wb * PROBE_IDLE / probe
        rows.append((n, wd, wb, idle))
        print(
            f"| {n} | {dense[0]} | {wb:.3f} | {dense[1]} | {probe:.3f} | {idle:.2f} | {dense[2]} | "
            f"{rb.displacement_per_cycle():.9f} | {dense[3]} / {rb.nfev} | {dense[4]} / {rb.njev} |",
            flush=True,
        )
    n_arr = np.array([r[0] for r in rows], float)
    wd = np.array([r[1] for r in rows])
    idle = np.array([r[3] for r in rows])
    big = n_arr >= 200
    slope_b = np.polyfit(np.log(n_arr[big]), np.log(idle[big]), 1)[0]
    ok = big & np.isfinite(wd)
    slope_d = np.polyfit(np.log(n_arr[ok]), np.log(wd[ok]), 1)[0] if ok.sum() >= 2 else np.nan
    print(
        f"\nfitted exponent wall ~ N^p over N >= 200: banded p = {slope_b:.2f} "
        f"(idle estimates, N = {int(n_arr[big][0])}-{int(n_arr[big][-1])}), dense p = {slope_d:.2f} "
        f"(as measured, N = {int(n_arr[ok][0])}-{int(n_arr[ok][-1])})"
    )


# Fresh processes as a user's: byte-code caches written and read (an installed package has
# them; a session with PYTHONDONTWRITEBYTECODE recompiles every module at each start).
_USER_ENV = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}


def _fresh(code: str) -> dict:
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, env=_USER_ENV
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def start_up(repeats: int) -> None:
    magfil = [os.path.join(os.path.dirname(sys.executable), "magfil")]  # the installed console script
    runs, reported = [], []
    subprocess.run([*magfil, "run", "--sp", "2.5", "--json"], capture_output=True, check=True, env=_USER_ENV)
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = subprocess.run(
            [*magfil, "run", "--sp", "2.5", "--json"],
            capture_output=True,
            text=True,
            check=True,
            env=_USER_ENV,
        )
        runs.append(time.perf_counter() - t0)
        reported.append(json.loads(out.stdout)["wall_seconds"])
    bare = min(_timed_process([sys.executable, "-c", "pass"]) for _ in range(repeats))
    with tempfile.TemporaryDirectory() as folder:  # numba's own floor: one trivial cached function
        with open(os.path.join(folder, "trivial_kernel.py"), "w") as f:
            f.write("from numba import njit\n@njit(cache=True)\ndef one(x):\n    return x + 1.0\n")
        floor_cmd = [
            sys.executable,
            "-c",
            f"import sys; sys.path.insert(0, {folder!r}); import trivial_kernel; trivial_kernel.one(1.0)",
        ]
        _timed_process(floor_cmd)  # compiles and caches it
        floor = min(_timed_process(floor_cmd) for _ in range(repeats))
    parts = _fresh(
        "import time, json, sys; t0 = time.perf_counter(); import magfil; t1 = time.perf_counter(); "
        "from magfil.model import FilamentModel; import numpy as np; "
        "m = FilamentModel.from_params(magfil.FilamentParams(sperm_number=2.5)); m.rhs(0.0, np.zeros(102)); "
        "t2 = time.perf_counter(); magfil.simulate(magfil.FilamentParams(sperm_number=2.5), periods=2); "
        "names = ('xarray', 'pandas', 'matplotlib', 'sksundae', 'scipy.optimize', 'scipy.integrate'); "
        "heavy = sorted(k for k in names if k in sys.modules); "
        "t3 = time.perf_counter(); import sksundae.cvode; t4 = time.perf_counter(); "
        "print(json.dumps({'import': t1 - t0, 'kernels': t2 - t1, 'sksundae': t4 - t3, 'heavy': heavy}))"
    )
    warm, _ = timed(SEED)
    print("\n### Start-up: `magfil run --sp 2.5 --json` (N = 100, 25 periods) in a fresh process\n")
    print("| what | seconds | ratio to the warm in-process run |")
    print("|---|---|---|")
    best = min(runs)
    for label, value in (
        (f"end to end (best of {repeats})", best),
        ("its own wall_seconds (CVODE)", min(reported)),
        ("warm in-process simulate()", warm),
        ("bare `python -c pass`", bare),
        ("numba's floor: numpy + numba + one trivial cached kernel, fresh process", floor),
        ("`import magfil`", parts["import"]),
        ("first kernel call (numba start-up, cache load)", parts["kernels"]),
        ("`import sksundae.cvode` (scipy.optimize with it; not needed by this run)", parts["sksundae"]),
    ):
        print(f"| {label} | {value:.3f} | {value / warm:.2f} |")
    print(
        f"\nof xarray, pandas, matplotlib, sksundae, scipy.optimize, scipy.integrate, loaded by import + a run: {parts['heavy'] or 'none'}"
    )


def _timed_process(cmd) -> float:
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True, env=_USER_ENV)
    return time.perf_counter() - t0


def memory(n: int) -> None:
    code = (
        "import resource, json, time, tracemalloc\n"
        "def rss():  # current resident set in KiB (Linux), else the high-water mark\n"
        "    try:\n"
        "        with open('/proc/self/status') as f:\n"
        "            return next(int(line.split()[1]) for line in f if line.startswith('VmRSS'))\n"
        "    except OSError:\n"
        "        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss\n"
        "from magfil import FilamentParams, simulate\n"
        f"p = FilamentParams(sperm_number=2.5, n_links={n})\n"
        "simulate(p.replace(n_links=10), periods=2)\n"
        "base = rss(); tracemalloc.start(); t0 = time.perf_counter()\n"
        "r = simulate(p)\n"
        "wall = time.perf_counter() - t0; peak = tracemalloc.get_traced_memory()[1]\n"
        "print(json.dumps({'base': base, 'peak': resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, "
        "'after': rss(), 'traced': peak, 'wall': wall, 'out': r.states.nbytes}))"
    )
    m = _fresh(code)
    mib = 1024.0  # KiB
    solver = "banded" if n + 2 >= BANDED_FROM_SIZE else "dense"
    print(f"\n### Memory: 25 periods at N = {n} ({solver} Newton systems), fresh process\n")
    print("| what | MiB |")
    print("|---|---|")
    print(f"| peak resident set of the process (ru_maxrss) | {m['peak'] / mib:.0f} |")
    print(f"| resident set after import and warm-up, before the run | {m['base'] / mib:.0f} |")
    print(f"| resident set after the run (result held) | {m['after'] / mib:.0f} |")
    print(f"| peak of Python/numpy allocations during the run (tracemalloc) | {m['traced'] / 2**20:.0f} |")
    print(f"| kept output: states (T, N + 2) | {m['out'] / 2**20:.0f} |")
    print(f"\n(run took {m['wall']:.1f} s under tracemalloc)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="N up to 400, fewer repeats")
    ap.add_argument("--port", action="store_true", help="also time the port of the paper's method (~2 min)")
    args = ap.parse_args()
    load0 = os.getloadavg()
    cpu = platform.processor()
    try:
        with open("/proc/cpuinfo") as f:
            cpu = next(line.split(":", 1)[1].strip() for line in f if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    print(
        f"Machine: {cpu or platform.machine()}, {os.cpu_count()} cores, {platform.system()}, "
        f"Python {platform.python_version()}, numpy {np.__version__}"
    )
    print(f"load average at start: {load0[0]:.2f} (1 min), {load0[1]:.2f} (5 min)")
    simulate(SEED.replace(n_links=10), periods=2)  # compile / load the numba kernels
    simulate(SEED.replace(n_links=10), periods=2, options=SolverOptions(linear_solver="banded"))
    paper_point(2 if args.quick else 3)
    if args.port:
        port_baseline()
    n_scan([100, 200, 400] if args.quick else [100, 200, 400, 800, 1000, 2000])
    start_up(2 if args.quick else 3)
    memory(400 if args.quick else 2000)
    load1 = os.getloadavg()
    print(
        f"\nload average at the end: {load1[0]:.2f} (1 min), {load1[1]:.2f} (5 min), on {os.cpu_count()} cores"
    )


if __name__ == "__main__":
    main()
