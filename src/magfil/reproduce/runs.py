"""The computations of the reproduction, all on one backend and one point store.

Every ``D`` of a curve goes through the sweep engine (:func:`magfil.sweep.run_sweep`) into
one point store, ``out/sweeps/points``: a rerun after an interruption computes only what is
missing, and a point that several parts need (a coarse point is also an explorer point) is
computed once. The runs that need more than a point record - the shape panels, the
cycle-resolved mirror runs, the heaved-filament thrust, the numerical checks - are mapped on
the same backend with :func:`magfil.sweep.map_ordered`.

Protocol (seed §3): ``D = x_mid((k+1) T) - x_mid(k T)`` after ``k = 24`` periods from a
straight filament along ``+x``; modes as in :mod:`magfil.observables`. Shape panels
simulate 10 periods: the red midpoint trajectory covers all 10 cycles from ``t = 0`` and
the shapes are those of the 10th cycle, drawn where they are (at the end of the red line).
"""

from __future__ import annotations

import copy
import os
import time
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict, replace
from pathlib import Path
from typing import Any

import numpy as np

from .._version import __version__
from ..observables import classify_mode, heading, shape_metrics
from ..params import FilamentParams, SolverOptions
from ..simulation import PERIOD, simulate
from ..sweep import Backend, ExecutorBackend, SweepConfig, local_backend, map_ordered, run_sweep
from ..sweep.store import write_dataset
from .plan import MIRROR_M0, REFINE_OPPOSITE_M0, STIFF_SOLVER, Plan

TABLE_VARIABLES = ("D", "mode", "status", "wall_seconds")
POINT_FIELDS = ("polarity", "m0_fraction", "sperm_number")


# =========================================================================== workers
# Module-level functions, so that a process backend can pickle them.
def shape_run(task: tuple[dict, int, int, int]) -> dict:
    """One run for a shape panel: the drawn shapes, the trajectory, ``D``, mode and metrics."""
    params_dict, periods, samples, instants = task
    params = FilamentParams(**params_dict)
    r = simulate(params, periods=periods, samples_per_period=samples)
    start = r.cycle_index(periods - 1)
    idx = start + np.round(np.linspace(0, samples, instants, endpoint=False)).astype(int)
    return {
        "shape": r.nodes[idx],
        "trajectory": r.midpoint,
        "D": r.displacement_per_cycle(),
        "mode": classify_mode(r),
    } | shape_metrics(r)


def cycle_run(task: tuple[dict, int, int, dict]) -> dict:
    """A run resolved per cycle: ``D`` of every cycle, the heading over the last one, the mode."""
    params_dict, periods, samples, options = task
    r = simulate(
        FilamentParams(**params_dict),
        periods=periods,
        samples_per_period=samples,
        options=SolverOptions(**options),
    )
    return {
        "cycles": r.cycle_displacements(),
        "mode": classify_mode(r),
        "wall_seconds": r.wall_seconds,
    } | heading(r)


def thrust_run(task: tuple[float, float, int, int]) -> float:
    """Propulsive force of the heaved filament (seed Appendix A) at ``(Sp, eps, N, periods)``."""
    from ..thrust import heaving_thrust

    sp, eps, n_links, periods = task
    return float(heaving_thrust(sp, amplitude=eps, n_links=n_links, periods=periods))


# =========================================================================== tables
def write(ds, path: Path) -> Path:
    """Write a result table with the sweeps' atomic writer (NetCDF attributes cannot be bool)."""
    ds = ds.copy()
    ds.attrs.setdefault("magfil_version", __version__)
    for k, v in list(ds.attrs.items()):
        if isinstance(v, bool):
            ds.attrs[k] = int(v)
    return write_dataset(ds, path)


def as_table(ds, stage: str, polarity: str | None = None):
    """A sweep dataset (any grid or path over :data:`POINT_FIELDS`) as a table over ``point``."""
    import xarray as xr

    ref = ds["D"]
    cols = {k: xr.broadcast(ds[k], ref)[0].transpose(*ref.dims).values.ravel() for k in POINT_FIELDS}
    cols |= {k: ds[k].transpose(*ref.dims).values.ravel() for k in TABLE_VARIABLES}
    out = xr.Dataset(
        {
            "m0_fraction": ("point", cols["m0_fraction"].astype(float)),
            "sperm_number": ("point", cols["sperm_number"].astype(float)),
            "polarity": ("point", cols["polarity"].astype(str)),
            "D": ("point", cols["D"].astype(float)),
            "mode": ("point", cols["mode"].astype(str)),
            "status": ("point", cols["status"].astype(str)),
            "wall_seconds": ("point", cols["wall_seconds"].astype(float)),
            "stage": ("point", np.full(ref.size, stage)),
        }
    )
    return out if polarity is None else select(out, polarity)


def select(table, polarity: str):
    """The rows of one polarity, with the attribute that the figures read."""
    out = table.isel(point=np.flatnonzero(table["polarity"].values == polarity))
    out.attrs["polarity"] = polarity
    return out


def concat(tables):
    """Tables stacked and sorted by ``(M0, Sp)``, renumbered along ``point``."""
    import xarray as xr

    attrs = dict(tables[0].attrs)
    out = xr.concat([t.drop_vars("point", errors="ignore") for t in tables], dim="point")
    order = np.lexsort((out["sperm_number"].values, out["m0_fraction"].values))
    out = out.isel(point=order)
    out.attrs = attrs
    return out.assign_coords(point=np.arange(out.sizes["point"]))


def curve(table, m0: float):
    """``(Sp, D, mode)`` of one ``M0`` of a curve table (:func:`magfil.figures.paper.curve`)."""
    from ..figures.paper import curve as paper_curve

    return paper_curve(table, m0)


# =========================================================================== the runner
class Runs:
    """One backend and one point store for everything :func:`~magfil.reproduce.reproduce` runs.

    Parameters
    ----------
    out
        The output folder; the store is ``out/sweeps/points``, the gathered sweeps
        ``out/sweeps/<plan>-<name>.nc``.
    plan
        The sampling plan.
    workers
        Local processes (default: all cores); ``1`` runs in this process.
    """

    def __init__(self, out: Path, plan: Plan, workers: int | None):
        self.dir = Path(out) / "sweeps"
        self.dir.mkdir(parents=True, exist_ok=True)
        self.store = self.dir / "points"
        self.plan = plan
        self.workers = (os.cpu_count() or 1) if workers is None else workers
        self.backend: Backend = _process_backend(self.workers)

    def close(self) -> None:
        self.backend.close()

    def map(self, fn, tasks: Sequence, cost: Sequence[float] | None = None, dedupe: bool = False) -> list:
        """``[fn(t) for t in tasks]`` on the shared backend, in order.

        With ``dedupe``, equal tasks run once; tasks are equal when their ``repr`` is (for
        tuples of numbers, strings and dicts): Fig. 6's amplitude and resolution checks share
        points with its main curve. With ``cost`` (one estimate per task) the costliest are
        submitted first, so that the batch does not end on one long task while the other
        worker idles.
        """
        keys = [repr(t) for t in tasks] if dedupe else list(range(len(tasks)))
        first = {k: i for i, k in reversed(list(enumerate(keys)))}
        unique = sorted(first.values())
        if cost is not None:
            unique.sort(key=lambda i: -cost[i])  # stable: equal costs keep their order
        done = dict(zip(unique, map_ordered(self.backend, fn, [tasks[i] for i in unique]), strict=True))
        return [done[first[k]] for k in keys]

    def together(self, *jobs: Callable[[], Any]) -> list:
        """Call each job (a function of no arguments that runs its work on this backend) at once.

        Each job runs in a thread of this process and submits its tasks to the shared
        process pool, so independent stages (the curves and their refinement, the shape,
        thrust and mirror runs, the movies) fill both workers together instead of each
        stage ending in a tail that leaves a worker idle. On a serial backend the jobs run
        one after another. Returns their results in order.
        """
        if not isinstance(self.backend, ExecutorBackend) or len(jobs) < 2:
            return [job() for job in jobs]
        with ThreadPoolExecutor(len(jobs), thread_name_prefix="reproduce") as pool:
            futures = [pool.submit(job) for job in jobs]
            return [f.result() for f in futures]

    def beside(self) -> Runs:
        """This runner on the same pool with a narrower window, for work beside the curves.

        The pool starts tasks in the order they arrive. The curves' refinement is a chain of
        levels, each waiting for the one before: if it shared the queue equally it would be
        left finishing alone at the end. Through this view a stage keeps at most one task
        per worker queued, so the chain holds the larger share of the queue while it runs,
        and the other stages still fill both workers while it waits between levels.
        """
        if not isinstance(self.backend, ExecutorBackend):
            return self
        view = copy.copy(self)
        view.backend = ExecutorBackend(self.backend.executor, max_in_flight=self.workers)
        return view

    def sweep(
        self,
        name: str,
        *,
        grid: Mapping[str, Sequence] | None = None,
        path: Sequence[Mapping[str, Any]] | None = None,
        solver: SolverOptions | None = None,
        shapes: bool = False,
    ):
        """Run a grid (``grid``) or a list of points (``path``) through the sweep engine."""
        plan = self.plan
        data: dict[str, Any] = {
            "name": name,
            "periods": plan.periods,
            "samples_per_period": plan.samples_per_period,
            "fixed": {"n_links": plan.n_links},
            "solver": (solver or SolverOptions()).to_dict(),
            "output": {"path": str(self.dir / f"{plan.name}-{name}.nc"), "shapes": shapes},
        }
        if grid is not None:
            data["grid"] = {k: list(v) for k, v in grid.items()}
        if path is not None:
            data["path"] = {k: [p[k] for p in path] for k in POINT_FIELDS}
        config = replace(SweepConfig.from_dict(data), store=self.store)
        return run_sweep(config, executor=self.backend, progress=False)


START_WAIT = 0.2  # seconds each worker sleeps at start-up, so that all of them are forked


def _process_backend(workers: int) -> Backend:
    """``workers`` local processes, every one forked before any thread.

    :meth:`Runs.together` submits from several threads, and a process pool forks its
    workers as tasks arrive; a worker forked while another thread of this process holds a
    lock (an import, a file) inherits it held and hangs (a ``--quick`` run did, in its
    figure jobs). So each worker is started here, from this thread alone: one sleeping task
    per worker, submitted at once, finds no idle worker and forks a new one.
    """
    backend = local_backend(workers, n_tasks=1 << 20)
    if isinstance(backend, ExecutorBackend):
        map_ordered(backend, time.sleep, [START_WAIT] * workers)
    return backend


# =========================================================================== other runs
def shape_tasks(plan: Plan, cases: Sequence[tuple[float, float]], polarity: str) -> list[tuple]:
    """Tasks of :func:`shape_run` for ``cases`` ``(m0, sp)``."""
    # M0 = 0 has no left magnet: its run is the same under either polarity (see refine._coarse), so
    # it is one task for Figs. 3 and 5 alike.
    return [
        (
            dict(
                sperm_number=sp,
                m0_fraction=m0,
                polarity="same" if m0 == 0 else polarity,
                n_links=plan.n_links,
            ),
            plan.shape_periods,
            plan.shape_samples,
            plan.shape_instants,
        )
        for m0, sp in cases
    ]


def shape_table(plan: Plan, cases: Sequence[tuple[float, float]], polarity: str, res: list[dict]):
    """The shape-panel table of ``cases`` from their :func:`shape_run` results."""
    import xarray as xr

    scalars = [k for k in res[0] if k not in ("shape", "trajectory")]
    data = {
        "shape": (("case", "instant", "node", "xy"), np.stack([r["shape"] for r in res])),
        "trajectory": (("case", "sample", "xy"), np.stack([r["trajectory"] for r in res])),
        "sperm_number": ("case", np.array([sp for _, sp in cases], float)),
        "m0_fraction": ("case", np.array([m0 for m0, _ in cases], float)),
    }
    for k in scalars:
        data[k] = ("case", np.array([r[k] for r in res]))
    ds = xr.Dataset(data, coords={"xy": ["x", "y"]})
    ds["sample_time"] = ("sample", np.arange(ds.sizes["sample"]) * PERIOD / plan.shape_samples)
    ds.attrs.update(
        polarity=polarity,
        n_links=plan.n_links,
        periods=plan.shape_periods,
        instants=f"{plan.shape_instants} evenly spaced instants of cycle {plan.shape_periods}",
        magfil_version=__version__,
    )
    return ds


def thrust_tasks(plan: Plan) -> list[tuple]:
    """Fig. 6: thrust on ``thrust_sp``, its ``eps`` convergence, and its ``N`` convergence."""
    N, P, eps0 = plan.thrust_links, plan.thrust_periods, plan.thrust_amplitude
    main = [(sp, eps0, N, P) for sp in plan.thrust_sp]
    conv = [(sp, e, N, P) for sp in plan.thrust_conv_sp for e in plan.thrust_eps]
    res_n = [(sp, min(plan.thrust_eps), n, P) for sp in plan.thrust_conv_sp for n in (N, 2 * N, 4 * N)]
    return main + conv + res_n


def thrust_table(plan: Plan, out: list[float]):
    """The Fig. 6 table from the results of :func:`thrust_tasks`, with the continuum theory."""
    import xarray as xr

    from ..theory import continuum_thrust

    N, P, eps0 = plan.thrust_links, plan.thrust_periods, plan.thrust_amplitude
    n_main, n_conv = len(plan.thrust_sp), len(plan.thrust_conv_sp) * len(plan.thrust_eps)
    f_main = np.array(out[:n_main])
    f_conv = np.array(out[n_main : n_main + n_conv]).reshape(len(plan.thrust_conv_sp), -1)
    f_n = np.array(out[n_main + n_conv :]).reshape(len(plan.thrust_conv_sp), -1)
    sp_fine = np.linspace(min(plan.thrust_sp), max(plan.thrust_sp), 400)
    return xr.Dataset(
        {
            "thrust": ("sp", f_main),
            "theory": ("sp", np.array([continuum_thrust(s) for s in plan.thrust_sp])),
            "theory_fine": ("sp_fine", np.array([continuum_thrust(s) for s in sp_fine])),
            "thrust_eps": (("sp_conv", "eps"), f_conv),
            "theory_conv": ("sp_conv", np.array([continuum_thrust(s) for s in plan.thrust_conv_sp])),
            "thrust_links": (("sp_conv", "links"), f_n),
        },
        coords={
            "sp": list(plan.thrust_sp),
            "sp_fine": sp_fine,
            "sp_conv": list(plan.thrust_conv_sp),
            "eps": list(plan.thrust_eps),
            "links": [N, 2 * N, 4 * N],
        },
        attrs={"amplitude": eps0, "n_links": N, "periods": P, "eps_of_links_check": min(plan.thrust_eps)},
    )


def mirror_cases(plan: Plan) -> list[tuple[str, float, float]]:
    """``(polarity, M0, Sp)`` of the mirror-symmetry runs (seed §3.1-3.2: M0 = 0.7 vs 0.3)."""
    cases = [("same", m0, sp) for sp in plan.mirror_sp_same for m0 in MIRROR_M0]
    return cases + [("opposite", m0, sp) for sp in plan.mirror_sp_opposite for m0 in MIRROR_M0]


def cycle_task(plan: Plan, params: dict, n_links: int | None = None, rtol: float | None = None) -> tuple:
    """A :func:`cycle_run` task of ``plan``'s periods, optionally at other ``N`` or tolerance."""
    options = asdict(SolverOptions())
    if rtol is not None:
        options |= {"rtol": rtol, "atol": rtol}
    return (params | {"n_links": n_links or plan.n_links}, plan.periods, 50, options)


def mirror_table(plan: Plan, res: list[dict]):
    """``checks.nc``: the cycle-resolved mirror runs."""
    import xarray as xr

    cases = mirror_cases(plan)
    return xr.Dataset(
        {
            "polarity": ("run", [c[0] for c in cases]),
            "m0_fraction": ("run", [c[1] for c in cases]),
            "sperm_number": ("run", [c[2] for c in cases]),
            "D": ("run", [r["cycles"][-1] for r in res]),
            "cycle_D": (("run", "cycle"), np.stack([r["cycles"] for r in res])),
            "mean_angle_deg": ("run", [r["mean_angle_deg"] for r in res]),
            "left_angle_deg": ("run", [r["left_angle_deg"] for r in res]),
            "mode": ("run", [r["mode"] for r in res]),
        },
        coords={"cycle": np.arange(1, plan.periods + 1)},
    )


def stiff_table(runs: Runs):
    """``stiff.nc``: Sp -> 0 at tight tolerances, M0 = 0 (same) and the opposite-polarity curves."""
    plan = runs.plan
    points = [dict(polarity="same", m0_fraction=0.0, sperm_number=sp) for sp in plan.stiff_sp]
    points += [
        dict(polarity="opposite", m0_fraction=m0, sperm_number=sp)
        for m0 in REFINE_OPPOSITE_M0
        for sp in plan.stiff_sp
    ]
    stiff = concat([as_table(runs.sweep("stiff", path=points, solver=STIFF_SOLVER), "stiff")])
    stiff.attrs["polarity"] = "same for M0 = 0, opposite otherwise"
    return stiff


def run_cost(job: tuple) -> float:
    """A rough cost of a :func:`call` job of the workers above: links × periods simulated."""
    fn, arg = job
    if fn is thrust_run:
        return float(arg[2] * arg[3])
    if fn in (shape_run, cycle_run):
        return float(arg[0]["n_links"] * arg[1])
    return 0.0


def extra_runs(
    runs: Runs,
    shape_cases: Sequence[tuple[Sequence[tuple[float, float]], str]],
    first: Sequence[tuple] = (),
):
    """The shape panels, the thrust and the mirror runs, as one batch on the backend.

    ``first`` are more jobs ``(fn, arg)`` for the same batch, submitted before the others
    (the movies, the longest jobs of all). Returns ``(shape tables in the order of
    shape_cases, thrust table, mirror table, results of first)``.
    """
    plan = runs.plan
    jobs: list[tuple] = list(first)
    for cases, polarity in shape_cases:
        jobs += [(shape_run, t) for t in shape_tasks(plan, cases, polarity)]
    thrust = thrust_tasks(plan)
    jobs += [(thrust_run, t) for t in thrust]
    mirror = [
        cycle_task(plan, dict(sperm_number=sp, m0_fraction=m0, polarity=pol))
        for pol, m0, sp in mirror_cases(plan)
    ]
    jobs += [(cycle_run, t) for t in mirror]
    cost = [float("inf")] * len(first) + [run_cost(j) for j in jobs[len(first) :]]
    res = runs.map(call, jobs, cost=cost, dedupe=True)
    first_res, res = res[: len(first)], res[len(first) :]
    tables, k = [], 0
    for cases, polarity in shape_cases:
        tables.append(shape_table(plan, cases, polarity, res[k : k + len(cases)]))
        k += len(cases)
    thrust_ds = thrust_table(plan, res[k : k + len(thrust)])
    return tables, thrust_ds, mirror_table(plan, res[k + len(thrust) :]), first_res


def call(job: tuple) -> Any:
    """``fn(arg)`` of a job ``(fn, arg)``: lets one batch mix the workers above."""
    fn, arg = job
    return fn(arg)
