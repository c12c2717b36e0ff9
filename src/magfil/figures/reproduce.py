"""Reproduce the seed paper in one call: every sweep, figure and movie, and a checked report.

``reproduce(out)`` (CLI: ``magfil reproduce --out DIR [--quick]``) writes into ``out``:

* ``fig3.{png,pdf}`` with ``fig3a.nc`` and ``fig3_shapes.nc`` - same polarity (seed Fig. 3);
* ``fig4.{png,pdf}`` with ``fig4a.nc`` and ``fig4_shapes.nc`` - opposite polarity (Fig. 4);
* ``fig5.{png,pdf}`` with ``fig5_shapes.nc`` - the overview of shapes (Fig. 5);
* ``fig6.{png,pdf}`` with ``fig6.nc`` - the heaved filament against theory (Fig. 6);
* ``checks.nc`` - the extra runs behind the report (mirror cases, stiff limit, numerics);
* ``movies/`` - ESI Movies 1-4 (:func:`magfil.figures.movies.make_paper_movies`);
* ``sweeps/`` - the resumable stores of every sweep: an interrupted run picks up there;
* ``REPRODUCTION.md`` - each claim of seed §3 and Appendix A beside the number computed
  here, and whether it holds.

Protocol (seed §3): ``D = x_mid((k+1) T) - x_mid(k T)`` after ``k = 24`` periods from a
straight filament along ``+x``; modes as in :mod:`magfil.observables`. Shape panels
simulate 10 periods: the red midpoint trajectory covers all 10 cycles from ``t = 0`` and
the shapes are those of the 10th cycle, drawn where they are (at the end of the red line).
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import json
import math
import os
import platform
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import asdict, dataclass, replace
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

from .._version import __version__
from ..errors import InputError
from ..model.fields import PAPER_FIELD
from ..observables import STATIONARY_THRESHOLD, classify_mode, end_alignment, last_cycle_angles
from ..params import FilamentParams, SolverOptions
from ..simulation import PERIOD, simulate
from .style import PAPER_M0

FIG3_ROWS = ((0.0, (1.0, 2.5, 5.0)), (0.05, (1.0, 2.5, 5.0)), (0.5, (1.0, 2.5, 5.0)))  # seed Fig. 3(b)-(d)
FIG4_ROWS = ((0.05, (1.7, 2.3, 5.0)), (0.1, (1.5, 1.8, 3.0)), (0.3, (1.1, 1.2, 2.0)))  # seed Fig. 4(b)-(d)
REFINE_OPPOSITE_M0 = (0.05, 0.1, 0.3)  # curves whose sign and mode changes are bracketed
REFINE_SAME_M0 = (0.0, 0.05, 0.1, 0.3)  # curves whose optimum is refined (0.5 has D = 0)
# Sp -> 0 runs: D ~ 1e-5 there, below what the default tolerances resolve (see REPRODUCTION.md).
STIFF_SOLVER = SolverOptions(rtol=1e-9, atol=1e-9)
RELATIVE_CHANGE = 0.1  # a numerical check "matters" when it moves D by more than this fraction


@dataclass(frozen=True)
class Plan:
    """How finely :func:`reproduce` samples everything (``FULL``, ``QUICK``)."""

    name: str
    n_links: int
    sp_grid: tuple[float, ...]  # coarse Sp grid of Figs. 3(a) and 4(a)
    refine_points: int  # new points inside each refined bracket, per level
    refine_levels: int  # levels of bracketing of sign and mode changes (opposite polarity)
    fig5_sp: tuple[float, ...]
    thrust_sp: tuple[float, ...]
    thrust_conv_sp: tuple[float, ...]
    thrust_eps: tuple[float, ...]
    mirror_sp_same: tuple[float, ...]
    mirror_sp_opposite: tuple[float, ...]
    stiff_sp: tuple[float, ...]
    check_links: int  # N of the resolution check of a claim that does not hold
    max_probes: int  # at most this many points get the numerical checks
    periods: int = 25  # seed §3: D after t = 24 T
    samples_per_period: int = 50  # the velocity estimator of D needs ~40 (docs/convergence.md)
    shape_periods: int = 10  # seed Figs. 3-5: trajectories "over 10 cycles"
    shape_samples: int = 40  # per period, for the drawn trajectory
    shape_instants: int = 9  # shapes drawn per cycle
    thrust_links: int = 50  # seed Appendix A
    thrust_amplitude: float = 0.1  # seed Fig. 6
    thrust_periods: int = 10
    check_rtol: float = 1e-9
    movies: bool = True
    # Sp values of the interactive explorer (explorer.html): Figs. 3(a)-4(a)'s M0 and both
    # polarities, each point with its gait; () skips it.
    explorer_sp: tuple[float, ...] = ()

    def scaled(self, **changes) -> Plan:
        return replace(self, **changes)


def _grid(start: float, stop: float, step: float) -> tuple[float, ...]:
    n = int(round((stop - start) / step))
    return tuple(float(round(start + i * step, 6)) for i in range(n + 1))


_SHAPE_SP = tuple(sorted({sp for rows in (FIG3_ROWS, FIG4_ROWS) for _, sps in rows for sp in sps}))

FULL = Plan(
    name="full",
    n_links=100,
    sp_grid=_grid(0.5, 6.0, 0.1),
    refine_points=5,
    refine_levels=2,
    fig5_sp=(1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0),
    thrust_sp=_grid(0.5, 10.0, 0.25),
    thrust_conv_sp=(2.0, 4.0, 6.0),
    thrust_eps=(0.2, 0.1, 0.05, 0.02, 0.01),
    mirror_sp_same=(1.5, 2.5, 4.0),
    mirror_sp_opposite=(1.0, 1.2, 2.0),
    stiff_sp=(0.1, 0.2, 0.3, 0.5),
    check_links=200,
    max_probes=4,
    explorer_sp=_grid(0.5, 6.0, 0.25),
)

QUICK = Plan(
    name="quick",
    n_links=50,
    sp_grid=tuple(sorted(set(_grid(0.5, 6.0, 0.5)) | {1.2, 1.8, 2.3})),
    refine_points=3,
    refine_levels=2,
    fig5_sp=(1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0),
    thrust_sp=_grid(0.5, 10.0, 0.75),
    thrust_conv_sp=(2.0, 4.0),
    thrust_eps=(0.2, 0.1, 0.05, 0.02),
    mirror_sp_same=(2.5,),
    mirror_sp_opposite=(1.2, 2.0),
    stiff_sp=(0.2, 0.3, 0.5),
    check_links=100,
    max_probes=2,
    explorer_sp=_grid(0.5, 6.0, 0.5),
)


# =========================================================================== workers
# Top-level functions, so that a process pool can pickle them.
def _shape_run(task: tuple[dict, int, int, int]) -> dict:
    """One run for a shape panel and the geometry the report reads off it."""
    params_dict, periods, samples, instants = task
    params = FilamentParams(**params_dict)
    r = simulate(params, periods=periods, samples_per_period=samples)
    start = r.cycle_index(periods - 1)
    idx = start + np.round(np.linspace(0, samples, instants, endpoint=False)).astype(int)
    theta = last_cycle_angles(r)  # (samples + 1, N)
    t = r.times[start:]
    kappa = np.abs(np.diff(theta, axis=1)).mean(axis=0)  # time-averaged |joint bend| (N - 1,)
    s_joint = np.arange(1, params.n_links) / params.n_links
    bend = theta - theta.mean(axis=1, keepdims=True)
    # Point symmetry about the midpoint means theta(s) = theta(1 - s) (seed §3.1, M0 = 0.5).
    defect = np.abs(theta - theta[:, ::-1]).max() / max(np.abs(bend).max(), 1e-300)
    field_dir = np.array([PAPER_FIELD.value(float(ti)) for ti in t])  # (samples + 1, 2)
    field_dir /= np.linalg.norm(field_dir, axis=1, keepdims=True)
    sign_left = 1.0 if params.polarity == "same" else -1.0
    t1 = np.stack([np.cos(theta[:, 0]), np.sin(theta[:, 0])], axis=1)
    tn = np.stack([np.cos(theta[:, -1]), np.sin(theta[:, -1])], axis=1)
    return {
        "shape": r.nodes[idx],
        "trajectory": r.midpoint,
        "D": r.displacement_per_cycle(),
        "mode": classify_mode(r),
        "bend_spread_deg": float(np.degrees((theta.max(axis=1) - theta.min(axis=1)).max())),
        "right_bend_fraction": float(kappa[s_joint > 0.7].sum() / max(kappa.sum(), 1e-300)),
        # how far the actuation penetrates: oscillation of the free end over the driven end
        "free_end_ratio": float(theta[:, 0].std() / max(theta[:, -1].std(), 1e-300)),
        "symmetry_defect": float(defect),
        "align_left": float(np.mean(sign_left * np.sum(t1 * field_dir, axis=1))),
        "align_right": float(np.mean(np.sum(tn * field_dir, axis=1))),
        "end_alignment": end_alignment(theta),
    }


def _cycle_run(task: tuple[dict, int, dict]) -> dict:
    """A run of ``periods`` periods (25 in the seed): ``D`` of every cycle and the mean link angle over the last cycle."""
    params_dict, periods, options = task
    r = simulate(
        FilamentParams(**params_dict),
        periods=periods,
        samples_per_period=50,
        options=SolverOptions(**options),
    )
    theta = last_cycle_angles(r)
    return {
        "cycles": r.cycle_displacements(),
        "mean_angle_deg": float((np.degrees(theta.mean()) + 180.0) % 360.0 - 180.0),
        # circular mean of the left-end link angle: +-180 once the filament has turned around
        "left_angle_deg": float(
            np.degrees(np.arctan2(np.sin(theta[:, 0]).mean(), np.cos(theta[:, 0]).mean()))
        ),
        "mode": classify_mode(r),
        "wall_seconds": r.wall_seconds,
    }


def _thrust_run(task: tuple[float, float, int, int]) -> float:
    from ..thrust import heaving_thrust

    sp, eps, n_links, periods = task
    return float(heaving_thrust(sp, amplitude=eps, n_links=n_links, periods=periods))


class _Runner:
    """Maps the workers above over tasks, on one shared process pool (or in-process)."""

    def __init__(self, workers: int | None):
        self.workers = workers if workers is not None else (os.cpu_count() or 1)
        if isinstance(self.workers, bool) or not isinstance(self.workers, int) or self.workers < 1:
            raise InputError(f"workers must be an integer >= 1, got {workers!r}.")
        self.pool = cf.ProcessPoolExecutor(self.workers) if self.workers > 1 else None

    def map(self, fn: Callable, tasks: Sequence) -> list:
        tasks = list(tasks)
        if self.pool is None or len(tasks) <= 1:
            return [fn(t) for t in tasks]
        return list(self.pool.map(fn, tasks))

    def close(self) -> None:
        if self.pool is not None:
            self.pool.shutdown(wait=True)


# =========================================================================== data
def _long_table(ds, polarity: str, stage: str):
    """A sweep Dataset ``(m0_fraction, sperm_number)`` as a curve table over ``point``."""
    import xarray as xr

    m0, sp = np.meshgrid(ds["m0_fraction"].values, ds["sperm_number"].values, indexing="ij")
    d = ds.transpose("m0_fraction", "sperm_number")
    n = m0.size
    return xr.Dataset(
        {
            "m0_fraction": ("point", m0.ravel()),
            "sperm_number": ("point", sp.ravel()),
            "D": ("point", d["D"].values.ravel().astype(float)),
            "mode": ("point", d["mode"].values.ravel().astype(str)),
            "status": ("point", d["status"].values.ravel().astype(str)),
            "wall_seconds": ("point", d["wall_seconds"].values.ravel().astype(float)),
            "stage": ("point", np.full(n, stage)),
        },
        attrs={"polarity": polarity},
    )


def _concat(tables):
    import xarray as xr

    out = xr.concat([t.drop_vars("point", errors="ignore") for t in tables], dim="point")
    order = np.lexsort((out["sperm_number"].values, out["m0_fraction"].values))
    out = out.isel(point=order)
    return out.assign_coords(point=np.arange(out.sizes["point"]))


def _curve(table, m0):
    from .paper import curve

    return curve(table, m0)


def _new_points(candidates: Iterable[float], existing: np.ndarray) -> list[float]:
    out: list[float] = []
    for sp in candidates:
        sp = float(round(sp, 5))
        if sp > 0 and not np.isclose(existing, sp, atol=1e-6).any() and not np.isclose(out, sp).any():
            out.append(sp)
    return sorted(out)


def _brackets(sp: np.ndarray, D: np.ndarray, mode: np.ndarray) -> list[tuple[float, float]]:
    """Adjacent samples between which the mode or the sign of ``D`` changes."""
    out = []
    for i in range(sp.size - 1):
        if mode[i] != mode[i + 1] or np.sign(D[i]) != np.sign(D[i + 1]):
            out.append((float(sp[i]), float(sp[i + 1])))
    return out


def _around(sp: np.ndarray, i: int, k: int) -> list[float]:
    """``k`` points on each side of sample ``i``, up to its neighbours."""
    lo = sp[max(i - 1, 0)]
    hi = sp[min(i + 1, sp.size - 1)]
    return list(np.linspace(lo, sp[i], k + 2)[1:-1]) + list(np.linspace(sp[i], hi, k + 2)[1:-1])


class _Sweeps:
    """Runs the curve sweeps through :func:`magfil.sweep.sweep` with stores under ``out/sweeps``."""

    def __init__(self, out: Path, plan: Plan, runner: _Runner):
        self.dir = out / "sweeps"
        self.dir.mkdir(parents=True, exist_ok=True)
        self.plan = plan
        self.runner = runner
        self.count = 0

    def run(
        self,
        name: str,
        m0s: Sequence[float],
        sps: Sequence[float],
        polarity: str,
        stage: str,
        n_links=None,
        solver: SolverOptions | None = None,
    ):
        from ..sweep import sweep

        fixed = {"polarity": polarity, "n_links": n_links or self.plan.n_links}
        ds = sweep(
            {"m0_fraction": [float(m) for m in m0s], "sperm_number": [float(s) for s in sps]},
            fixed=fixed,
            periods=self.plan.periods,
            output=self.dir / f"{self.plan.name}-{name}.nc",
            workers=None if self.runner.pool is not None else 1,
            progress=False,
            samples_per_period=self.plan.samples_per_period,
            name=name,
            executor=self.runner.pool,
            solver=solver,
        )
        self.count += int(ds["D"].size)
        return _long_table(ds, polarity, stage)


def curves_same(sweeps: _Sweeps):
    """Fig. 3(a): the coarse grid, then a local grid around each curve's optimum."""
    plan = sweeps.plan
    tables = [sweeps.run("same-coarse", PAPER_M0, plan.sp_grid, "same", "coarse")]
    for m0 in REFINE_SAME_M0:
        sp, D, _ = _curve(tables[0], m0)
        if sp.size < 3:
            continue
        new = _new_points(_around(sp, int(np.argmax(D)), plan.refine_points), sp)
        if new:
            tables.append(sweeps.run(f"same-optimum-m0_{m0:g}", [m0], new, "same", "refine-optimum"))
    return _concat(tables)


def curves_opposite(sweeps: _Sweeps):
    """Fig. 4(a): the coarse grid, then brackets of every sign and mode change, and extrema."""
    plan = sweeps.plan
    table = sweeps.run("opposite-coarse", PAPER_M0, plan.sp_grid, "opposite", "coarse")
    for level in range(1, plan.refine_levels + 1):
        extra = []
        for m0 in REFINE_OPPOSITE_M0:
            sp, D, mode = _curve(table, m0)
            if sp.size < 3:
                continue
            cand: list[float] = []
            for a, b in _brackets(sp, D, mode):
                cand += list(np.linspace(a, b, plan.refine_points + 2)[1:-1])
            if level == 1:
                fwd = np.flatnonzero(mode == "forward")
                if fwd.size:
                    cand += _around(sp, int(fwd[np.argmax(D[fwd])]), plan.refine_points)
                cand += _around(sp, int(np.argmin(D)), plan.refine_points)
            new = _new_points(cand, sp)
            if new:
                extra.append(
                    sweeps.run(f"opposite-refine{level}-m0_{m0:g}", [m0], new, "opposite", f"refine-{level}")
                )
        if not extra:
            break
        table = _concat([table, *extra])
    return table


def shape_table(runner: _Runner, plan: Plan, cases: Sequence[tuple[float, float]], polarity: str):
    """Runs for shape panels: ``cases`` are ``(m0, sp)``; see the module docstring."""
    import xarray as xr

    tasks = [
        (
            dict(sperm_number=sp, m0_fraction=m0, polarity=polarity, n_links=plan.n_links),
            plan.shape_periods,
            plan.shape_samples,
            plan.shape_instants,
        )
        for m0, sp in cases
    ]
    res = runner.map(_shape_run, tasks)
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


def thrust_table(runner: _Runner, plan: Plan):
    """Fig. 6: multi-link thrust on ``thrust_sp`` and the ``eps`` convergence at a few Sp."""
    import xarray as xr

    from ..theory import continuum_thrust

    N, P, eps0 = plan.thrust_links, plan.thrust_periods, plan.thrust_amplitude
    main = [(sp, eps0, N, P) for sp in plan.thrust_sp]
    conv = [(sp, e, N, P) for sp in plan.thrust_conv_sp for e in plan.thrust_eps]
    eps_min = min(plan.thrust_eps)
    links = (N, 2 * N, 4 * N)
    res_n = [(sp, eps_min, n, P) for sp in plan.thrust_conv_sp for n in links]
    out = runner.map(_thrust_run, main + conv + res_n)
    f_main = np.array(out[: len(main)])
    f_conv = np.array(out[len(main) : len(main) + len(conv)]).reshape(len(plan.thrust_conv_sp), -1)
    f_n = np.array(out[len(main) + len(conv) :]).reshape(len(plan.thrust_conv_sp), -1)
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
            "links": list(links),
        },
        attrs={"amplitude": eps0, "n_links": N, "periods": P, "eps_of_links_check": eps_min},
    )


# =========================================================================== claims
@dataclass
class Claim:
    """One statement of the seed paper, the number computed here, and whether it holds."""

    section: str
    paper: str
    ours: str
    verdict: str  # "✓", "✗", "partly" or "n/a"
    probe: dict | None = None  # FilamentParams fields of the point to check numerically
    check: str = ""
    id: str = ""  # stable name (the claim's function), used by claims.json and the tests


def _verdict(ok: bool, partly: bool = False) -> str:
    return "✓" if ok else ("partly" if partly else "✗")


def _within(value: float, target: float, tol: float, tol_partly: float) -> str:
    err = abs(value - target)
    return _verdict(err <= tol, err <= tol_partly)


def _intervals(sp: np.ndarray, mode: np.ndarray) -> list[tuple[str, float, float, float, float]]:
    """Runs of one mode: ``(mode, first Sp, last Sp, lower boundary, upper boundary)``.

    A boundary is half-way between the last sample of one run and the first of the next.
    """
    runs = []
    start = 0
    for i in range(1, sp.size + 1):
        if i == sp.size or mode[i] != mode[start]:
            lo = sp[start] if start == 0 else 0.5 * (sp[start - 1] + sp[start])
            hi = sp[i - 1] if i == sp.size else 0.5 * (sp[i - 1] + sp[i])
            runs.append((str(mode[start]), float(sp[start]), float(sp[i - 1]), float(lo), float(hi)))
            start = i
    return runs


def _collapse(modes: Iterable[str]) -> list[str]:
    out: list[str] = []
    for m in modes:
        if not out or out[-1] != m:
            out.append(m)
    return out


def _fmt_intervals(runs) -> str:
    return "; ".join(f"{m} Sp ∈ [{lo:.3g}, {hi:.3g}]" for m, _, _, lo, hi in runs)


def _boundary(runs, mode: str) -> tuple[float, float] | None:
    """Lower and upper boundary of the first run of ``mode``."""
    for m, _, _, lo, hi in runs:
        if m == mode:
            return lo, hi
    return None


class _Evidence:
    """Everything the claims are read from, with small accessors."""

    def __init__(self, same, opposite, shapes3, shapes4, shapes5, thrust, mirror, stiff, plan):
        self.same, self.opp = same, opposite
        self.shapes3, self.shapes4, self.shapes5 = shapes3, shapes4, shapes5
        self.thrust, self.mirror, self.stiff, self.plan = thrust, mirror, stiff, plan

    def optimum(self, table, m0, mode: str | None = None):
        sp, D, modes = _curve(table, m0)
        sel = np.ones(sp.size, bool) if mode is None else modes == mode
        if not sel.any():
            raise InputError(f"no {mode} point for M0 = {m0:g}")
        i = np.flatnonzero(sel)[np.argmax(D[sel])]
        return float(sp[i]), float(D[i])

    def minimum(self, table, m0):
        sp, D, _ = _curve(table, m0)
        i = int(np.argmin(D))
        return float(sp[i]), float(D[i])

    def shape(self, ds, m0, sp, key):
        from .paper import find_case

        return float(ds[key].values[find_case(ds, m0, sp)])

    def shape_mode(self, ds, m0, sp) -> str:
        from .paper import find_case

        return str(ds["mode"].values[find_case(ds, m0, sp)])


def _claims(ev: _Evidence) -> list[Claim]:
    """Every claim of seed §3 and Appendix A, each read from the data (never typed in)."""
    out: list[Claim] = []

    def add(section, paper, fn):
        try:
            ours, verdict, probe = fn()
        except Exception as exc:  # a tiny test plan may lack the data for a claim
            ours, verdict, probe = f"not computable from this run's data ({exc})", "n/a", None
        out.append(Claim(section, paper, ours, verdict, probe, id=fn.__name__.removeprefix("c_")))

    same, opp = ev.same, ev.opp

    def c_opt():
        sp, D = ev.optimum(same, 0.0)
        return (
            f"Sp* = {sp:.3g} (D = {D:.4f})",
            _within(sp, 2.5, 0.25, 0.5),
            dict(sperm_number=sp, polarity="same"),
        )

    add("3.1", "M0 = 0: D is largest at Sp ≈ 2.5", c_opt)

    def c_dmax():
        sp, D = ev.optimum(same, 0.0)
        return f"D_max = {D:.4f} at Sp = {sp:.3g}", _within(D, 0.1, 0.015, 0.03), dict(sperm_number=sp)

    add("3.1", "M0 = 0: the maximum displacement is D ≈ 0.1 per cycle", c_dmax)

    def c_decay():
        sp, D, _ = _curve(same, 0.0)
        spo, Do = ev.optimum(same, 0.0)
        after = D[sp >= spo]
        frac = float(np.mean(np.diff(after) < 0)) if after.size > 1 else float("nan")
        return (
            f"D(Sp = {sp[-1]:g}) = {D[-1]:.4f} = {D[-1] / Do:.2f} D_max; {100 * frac:.0f} % of steps beyond Sp* decrease",
            _verdict(frac >= 0.9 and D[-1] < 0.5 * Do, frac >= 0.7),
            None,
        )

    add("3.1", "M0 = 0: beyond the optimum D decays as Sp grows", c_decay)

    def c_stiff_shape():
        spread = {sp: ev.shape(ev.shapes3, 0.0, sp, "bend_spread_deg") for sp in (1.0, 2.5, 5.0)}
        D1 = ev.shape(ev.shapes3, 0.0, 1.0, "D")
        _, Do = ev.optimum(same, 0.0)
        txt = ", ".join(f"{v:.0f}° at Sp = {k:g}" for k, v in spread.items())
        return (
            f"largest end-to-end bend {txt}; D(Sp = 1) = {D1:.4f} = {D1 / Do:.2f} D_max",
            _verdict(spread[1.0] < 0.5 * spread[2.5] and D1 < 0.15 * Do, D1 < 0.3 * Do),
            dict(sperm_number=1.0),
        )

    add("3.1", "M0 = 0, Sp = 1: nearly straight, nearly reciprocal, ineffective propulsion", c_stiff_shape)

    def c_local():
        f = {sp: ev.shape(ev.shapes3, 0.0, sp, "free_end_ratio") for sp in (1.0, 2.5, 5.0)}
        txt = ", ".join(f"{v:.2f} at Sp = {k:g}" for k, v in f.items())
        return (
            f"angle oscillation of the free end (s = 0) / of the driven end (s = 1): {txt}",
            _verdict(f[1.0] > f[2.5] > f[5.0] and f[5.0] < 0.5, f[5.0] < f[1.0]),
            None,
        )

    add("3.1", "M0 = 0, Sp = 5: deformation localized near the actuated end", c_local)

    def c_similar():
        parts, ok = [], True
        for m0 in (0.05, 0.1, 0.3):
            sp, D, _ = _curve(same, m0)
            spo, Do = ev.optimum(same, m0)
            interior = sp[0] < spo < sp[-1]
            ok &= bool(interior and (D > 0).all())
            parts.append(f"M0 = {m0:g}: min D = {D.min():.2g}, max D = {Do:.4f} at Sp = {spo:.3g}")
        return "; ".join(parts), _verdict(ok), None

    add("3.1", "same polarity, M0 = 0.05, 0.1, 0.3: the same qualitative curve as M0 = 0", c_similar)

    def c_opt_all():
        opts = {m0: ev.optimum(same, m0)[0] for m0 in (0.0, 0.05, 0.1, 0.3)}
        ok = all(2.0 <= v <= 3.0 for v in opts.values())
        return (
            ", ".join(f"Sp* = {v:.3g} (M0 = {k:g})" for k, v in opts.items()),
            _verdict(ok, all(1.5 <= v <= 3.5 for v in opts.values())),
            None,
        )

    add("3.2", "same polarity: the optimum lies around Sp = 2.5 for every M0", c_opt_all)

    def c_monotone():
        m0s = [m for m in PAPER_M0]
        curves = [_curve(same, m) for m in m0s]
        common = sorted(set.intersection(*[set(np.round(c[0], 6)) for c in curves]))
        common = [s for s in common if s >= 1.0]
        Ds = np.array([[c[1][np.isclose(c[0], s)][0] for s in common] for c in curves])
        frac = float(np.mean((np.diff(Ds, axis=0) < 0).all(axis=0)))
        maxes = [float(c[1].max()) for c in curves]
        ok = frac >= 0.95 and all(np.diff(maxes) < 0)
        return (
            "max D = "
            + ", ".join(f"{d:.4f}" for d in maxes)
            + f" for M0 = {', '.join(f'{m:g}' for m in m0s)}; "
            f"D decreases with M0 at {100 * frac:.0f} % of the {len(common)} shared Sp ≥ 1",
            _verdict(ok, all(np.diff(maxes) < 0)),
            None,
        )

    add("3.1", "same polarity: D falls monotonically as M0 grows from 0 to 0.5", c_monotone)

    def c_zero():
        sp, D, _ = _curve(same, 0.5)
        i = int(np.argmax(np.abs(D)))
        m = float(abs(D[i]))
        return (
            f"max |D| over Sp = {m:.1e} (at Sp = {sp[i]:g}; the point symmetry of claim 10 makes D = 0 exact)",
            _verdict(m < STATIONARY_THRESHOLD, m < 1e-3),
            dict(sperm_number=float(sp[i]), m0_fraction=0.5, polarity="same"),
        )

    add("3.1", "same polarity, M0 = 0.5: zero net propulsion", c_zero)

    def c_antisym():
        d5 = {sp: ev.shape(ev.shapes3, 0.5, sp, "symmetry_defect") for sp in (1.0, 2.5, 5.0)}
        d0 = ev.shape(ev.shapes3, 0.0, 2.5, "symmetry_defect")
        return (
            "max|θ(s) − θ(1−s)| / max bend = "
            + ", ".join(f"{v:.1e} (Sp = {k:g})" for k, v in d5.items())
            + f" at M0 = 0.5; {d0:.2f} at M0 = 0, Sp = 2.5",
            _verdict(max(d5.values()) < 1e-3 and d0 > 0.1),
            None,
        )

    add("3.1", "same polarity, M0 = 0.5: deformations antisymmetric about the midpoint", c_antisym)

    def c_positive():
        mins = {m0: float(_curve(same, m0)[1].min()) for m0 in (0.0, 0.05, 0.1, 0.3)}
        return (
            "min D = " + ", ".join(f"{v:.1e} (M0 = {k:g})" for k, v in mins.items()),
            _verdict(min(mins.values()) > 0),
            None,
        )

    add("3.1", "same polarity, M0 ∈ [0, 0.5): always propels in +x", c_positive)

    def c_mirror_same():
        m = ev.mirror
        sel = m["polarity"].values == "same"
        d3 = m["D"].values[sel & np.isclose(m["m0_fraction"].values, 0.3)]
        d7 = m["D"].values[sel & np.isclose(m["m0_fraction"].values, 0.7)]
        sps = m["sperm_number"].values[sel & np.isclose(m["m0_fraction"].values, 0.3)]
        rel = np.abs(d7 + d3) / np.abs(d3)
        txt = "; ".join(
            f"Sp = {s:g}: D(0.3) = {a:+.4f}, D(0.7) = {b:+.4f}" for s, a, b in zip(sps, d3, d7, strict=True)
        )
        return (
            f"{txt}; max |D(0.7) + D(0.3)| / |D(0.3)| = {rel.max():.1e}",
            _verdict(rel.max() < 1e-2, rel.max() < 0.1),
            None,
        )

    add("3.1", "same polarity: M0 = 0.7 mirrors M0 = 0.3 (same |D|, propels in −x)", c_mirror_same)

    # ----------------------------------------------------------------- §3.2
    def c_fwd_small():
        parts, ok = [], True
        for m0 in REFINE_OPPOSITE_M0:
            sp, D, mode = _curve(opp, m0)
            ok &= mode[0] == "forward"
            parts.append(f"M0 = {m0:g}: {mode[0]} at Sp = {sp[0]:g} (D = {D[0]:.1e})")
        return "; ".join(parts), _verdict(ok), None

    add("3.2", "opposite polarity, 0 < M0 < 0.5: forward mode at small Sp", c_fwd_small)

    def c_stiff_limit():
        s = ev.stiff
        parts, ok = [], True
        for pol, m0 in (("same", 0.0), ("opposite", 0.05), ("opposite", 0.1), ("opposite", 0.3)):
            sel = (s["polarity"].values == pol) & np.isclose(s["m0_fraction"].values, m0)
            sp, D = s["sperm_number"].values[sel], s["D"].values[sel]
            order = np.argsort(sp)
            sp, D = sp[order], D[order]
            ok &= bool((np.diff(np.abs(D)) > 0).all() and abs(D[0]) < 1e-3)
            slope = np.polyfit(np.log(sp[:2]), np.log(np.abs(D[:2])), 1)[0]
            parts.append(
                f"{pol} M0 = {m0:g}: D(Sp = {sp[0]:g}) = {D[0]:.1e}, slope d ln|D| / d ln Sp ≈ {slope:.1f}"
            )
        return "; ".join(parts), _verdict(ok), None

    add("3.1-3.2", "stiff limit: D → 0 as Sp → 0 (reciprocal motion)", c_stiff_limit)

    def c_fwd_opt(m0, target):
        def fn():
            sp, D = ev.optimum(opp, m0, "forward")
            return (
                f"forward optimum Sp* = {sp:.3g} (D = {D:.4f})",
                _within(sp, target, 0.25, 0.5),
                dict(sperm_number=sp, m0_fraction=m0, polarity="opposite"),
            )

        fn.__name__ = f"c_fwd_opt_{m0:g}"
        return fn

    add("3.2", "opposite polarity, M0 = 0.05: forward optimum at Sp ≈ 2", c_fwd_opt(0.05, 2.0))
    add("3.2", "opposite polarity, M0 = 0.3: forward optimum at Sp ≈ 1", c_fwd_opt(0.3, 1.0))

    def c_enh():
        _, D0 = ev.optimum(opp, 0.0)
        sp5, D5 = ev.optimum(opp, 0.05, "forward")
        r = D5 / D0
        return (
            f"max forward D = {D5:.4f} (M0 = 0.05, Sp = {sp5:.3g}) vs {D0:.4f} (M0 = 0): ratio {r:.3f}",
            _verdict(1.0 < r < 1.2, 0.95 < r <= 1.0),
            dict(sperm_number=sp5, m0_fraction=0.05, polarity="opposite"),
        )

    add("3.2", "opposite polarity: slight enhancement of the optimum D at M0 = 0.05 over M0 = 0", c_enh)

    def c_deteriorate():
        ds = {m0: ev.optimum(opp, m0, "forward")[1] for m0 in (0.05, 0.1, 0.3)}
        return (
            "max forward D = " + ", ".join(f"{v:.4f} (M0 = {k:g})" for k, v in ds.items()),
            _verdict(ds[0.05] > ds[0.1] > ds[0.3]),
            None,
        )

    add("3.2", "opposite polarity: forward performance deteriorates as M0 grows beyond 0.05", c_deteriorate)

    def runs_of(m0):
        sp, _, mode = _curve(opp, m0)
        return _intervals(sp, mode)

    def c_shrink():
        tops = {}
        for m0 in REFINE_OPPOSITE_M0:
            b = _boundary(runs_of(m0), "forward")
            tops[m0] = b[1] if b else float("nan")
        n5 = int(np.sum(_curve(opp, 0.5)[2] == "forward"))
        n_all = _curve(opp, 0.5)[0].size
        ok = tops[0.05] > tops[0.1] > tops[0.3] and n5 == 0
        return (
            "forward mode ends at Sp ≈ "
            + ", ".join(f"{v:.3g} (M0 = {k:g})" for k, v in tops.items())
            + f"; M0 = 0.5: {n5} of {n_all} points forward",
            _verdict(ok, tops[0.05] > tops[0.1] > tops[0.3]),
            None,
        )

    add("3.2", "opposite polarity: the forward range shrinks with M0 and vanishes at M0 = 0.5", c_shrink)

    def c_sequence():
        parts, ok, partly = [], True, True
        for m0 in REFINE_OPPOSITE_M0:
            runs = runs_of(m0)
            seq = _collapse(r[0] for r in runs if r[0] != "stationary")  # |D| < 1e-4 at a sign change
            ok &= seq == ["forward", "backward", "horseshoe"]
            partly &= seq[:2] == ["forward", "backward"] and seq[-1] == "horseshoe"
            parts.append(f"M0 = {m0:g}: {' → '.join(seq)} ({_fmt_intervals(runs)})")
        note = ""
        if partly and not ok:
            note = " — between the backward and horseshoe modes a narrow window of small positive D with unfolded ends"
        return "; ".join(parts) + note, _verdict(ok, partly), None

    add("3.2", "opposite polarity, 0 < M0 < 0.5: forward → backward → horseshoe as Sp grows", c_sequence)

    def c_onset():
        on = {}
        for m0 in REFINE_OPPOSITE_M0:
            b = _boundary(runs_of(m0), "backward")
            on[m0] = b[0] if b else float("nan")
        return (
            "backward mode begins at Sp ≈ " + ", ".join(f"{v:.3g} (M0 = {k:g})" for k, v in on.items()),
            _verdict(on[0.05] > on[0.1] > on[0.3]),
            None,
        )

    add("3.2", "opposite polarity: stronger M0 brings the backward mode to smaller Sp", c_onset)

    def c_narrow():
        parts, ok = [], True
        for m0 in REFINE_OPPOSITE_M0:
            runs = runs_of(m0)
            b, f = _boundary(runs, "backward"), _boundary(runs, "forward")
            wb = b[1] - b[0] if b else float("nan")
            wf = f[1] - f[0] if f else float("nan")
            ok &= bool(wb < wf)
            parts.append(f"M0 = {m0:g}: backward width {wb:.2g} vs forward {wf:.2g}")
        return "; ".join(parts), _verdict(ok), None

    add("3.2", "opposite polarity: the backward mode occupies a relatively small range of Sp", c_narrow)

    def c_stronger():
        parts, ok = [], True
        for m0 in REFINE_OPPOSITE_M0:
            _, Dmin = ev.minimum(opp, m0)
            _, Df = ev.optimum(opp, m0, "forward")
            ok &= abs(Dmin) > Df
            parts.append(f"M0 = {m0:g}: min D = {Dmin:+.4f}, max forward D = {Df:.4f}")
        return "; ".join(parts), _verdict(ok), None

    add("3.2", "opposite polarity: the backward mode moves more per cycle than the forward mode", c_stronger)

    def c_minus015():
        parts, verdicts, probe = [], [], None
        for m0 in (0.05, 0.1):
            sp, Dmin = ev.minimum(opp, m0)
            verdicts.append(_within(Dmin, -0.15, 0.02, 0.04))
            parts.append(f"M0 = {m0:g}: min D = {Dmin:+.4f} at Sp = {sp:.3g}")
            probe = probe or dict(sperm_number=sp, m0_fraction=m0, polarity="opposite")
        v = "✓" if all(x == "✓" for x in verdicts) else ("✗" if all(x == "✗" for x in verdicts) else "partly")
        return "; ".join(parts), v, probe

    add("3.2", "backward mode: D ≈ −0.15 for M0 = 0.05 and 0.1", c_minus015)

    def c_50pct():
        _, D0 = ev.optimum(opp, 0.0)
        rs = {m0: abs(ev.minimum(opp, m0)[1]) / D0 for m0 in (0.05, 0.1)}
        ok = all(1.35 <= r <= 1.65 for r in rs.values())
        return (
            "|min D| / max D(M0 = 0) = " + ", ".join(f"{r:.2f} (M0 = {k:g})" for k, r in rs.items()),
            _verdict(ok, all(1.2 <= r <= 1.8 for r in rs.values())),
            None,
        )

    add("3.2", "backward mode: about 50 % more displacement than the single-magnet maximum", c_50pct)

    def c_horse_small():
        _, D0 = ev.optimum(opp, 0.0)
        Ds = []
        for m0 in (*REFINE_OPPOSITE_M0, 0.5):
            _, D, mode = _curve(opp, m0)
            Ds += list(D[mode == "horseshoe"])
        Ds = np.array(Ds)
        return (
            f"{Ds.size} horseshoe points: D ∈ [{Ds.min():.4f}, {Ds.max():.4f}] (max = {Ds.max() / D0:.2f} of the M0 = 0 maximum)",
            _verdict(bool((Ds > 0).all() and Ds.max() < 0.5 * D0), bool(Ds.max() < 0.5 * D0)),
            None,
        )

    add("3.2", "horseshoe mode: only small positive displacements", c_horse_small)

    def c_horse_align():
        parts, ok = [], True
        for m0, sps in FIG4_ROWS:
            sp = sps[-1]
            al, ar = ev.shape(ev.shapes4, m0, sp, "align_left"), ev.shape(ev.shapes4, m0, sp, "align_right")
            mode = ev.shape_mode(ev.shapes4, m0, sp)
            ok &= al > 0.7 and ar > 0.7 and mode == "horseshoe"
            parts.append(f"M0 = {m0:g}, Sp = {sp:g} ({mode}): <cos(m, B)> = {al:.2f} left, {ar:.2f} right")
        sp0 = FIG4_ROWS[0][1][0]
        al0 = ev.shape(ev.shapes4, 0.05, sp0, "align_left")
        parts.append(f"for contrast M0 = 0.05, Sp = {sp0:g}: left {al0:.2f}")
        return "; ".join(parts), _verdict(ok), None

    add(
        "3.2",
        "horseshoe mode: the filament folds into a C so that both moments align with the field",
        c_horse_align,
    )

    def c_half():
        sp, D, mode = _curve(opp, 0.5)
        runs = _intervals(sp, mode)
        n = int(np.sum(mode == "horseshoe"))
        first = sp[mode == "horseshoe"].min() if n else float("nan")
        return (
            f"{n} of {sp.size} points horseshoe ({_fmt_intervals(runs)}); max D = {D.max():.4f}; horseshoe from Sp ≈ {first:.3g}",
            _verdict(n == sp.size, n >= 0.5 * sp.size),
            dict(
                sperm_number=float(sp[mode != "horseshoe"].max()) if n < sp.size else None,
                m0_fraction=0.5,
                polarity="opposite",
            )
            if n < sp.size
            else None,
        )

    add(
        "3.2",
        "opposite polarity, M0 = 0.5: only the horseshoe mode over the whole Sp range, minimal D",
        c_half,
    )

    def c_zero_only_fwd():
        sp, D, mode = _curve(opp, 0.0)
        n = int(np.sum(mode == "forward"))
        return f"{n} of {sp.size} points forward", _verdict(n == sp.size), None

    add("3.2", "opposite polarity, M0 = 0: only the forward mode", c_zero_only_fwd)

    def c_rank():
        best = {"forward": 0.0, "backward": 0.0, "horseshoe": 0.0}
        for m0 in REFINE_OPPOSITE_M0:
            _, D, mode = _curve(opp, m0)
            for m in best:
                if (mode == m).any():
                    best[m] = max(best[m], float(np.abs(D[mode == m]).max()))
        ok = best["backward"] > best["forward"] > best["horseshoe"]
        return ", ".join(f"max |D| {k} = {v:.4f}" for k, v in best.items()), _verdict(ok), None

    add("3.2", "of the three modes the backward moves most, the horseshoe least", c_rank)

    def c_mirror_opp():
        m = ev.mirror
        sel = m["polarity"].values == "opposite"
        parts, rels, angles = [], [], []
        for sp in sorted(set(m["sperm_number"].values[sel])):
            pick = sel & np.isclose(m["sperm_number"].values, sp)
            d3 = m["D"].values[pick & np.isclose(m["m0_fraction"].values, 0.3)][0]
            d7 = m["D"].values[pick & np.isclose(m["m0_fraction"].values, 0.7)][0]
            a7 = m["left_angle_deg"].values[pick & np.isclose(m["m0_fraction"].values, 0.7)][0]
            rels.append(abs(d7 - d3) / max(abs(d3), 1e-12))
            angles.append(a7)
            parts.append(
                f"Sp = {sp:g}: D(0.3) = {d3:+.4f}, D(0.7) = {d7:+.4f}, left end of M0 = 0.7 at {a7:.0f}° (started at 0°)"
            )
        ok = max(rels) < 0.05 and all(abs(abs(a) - 180) < 45 for a in angles)
        return "; ".join(parts), _verdict(ok, max(rels) < 0.1), None

    add("3.2", "opposite polarity: M0 = 0.7 turns by ≈ 180° and then moves like M0 = 0.3", c_mirror_opp)

    # ----------------------------------------------------------------- Appendix A
    th = ev.thrust

    def c_fig6():
        rel = np.abs(th["thrust"].values / th["theory"].values - 1.0)
        sp = th["sp"].values
        low = sp <= 6.0
        # Where does the gap come from? At the convergence Sp values, compare the smallest
        # amplitude: a gap that shrinks like eps**2 is the finite-amplitude correction.
        F = th["thrust_eps"].values  # (sp_conv, eps)
        eps = th["eps"].values
        small = int(np.argmin(eps))
        gap_small = np.abs(F[:, small] / th["theory_conv"].values - 1.0)
        big = int(np.argmax(eps))
        gap_big = np.abs(F[:, big] / th["theory_conv"].values - 1.0)
        # The gap is the finite-amplitude correction only if it falls as eps**2: its ratio
        # between the largest and smallest amplitude must be (eps_big / eps_small)**2,
        # within a factor of 2 either way.
        ratio = gap_big / np.maximum(gap_small, 1e-300)
        expected = (eps[big] / eps[small]) ** 2
        as_eps2 = bool(np.all((ratio > 0.5 * expected) & (ratio < 2.0 * expected)))
        gaps = ", ".join(
            f"{100 * g:.2f} % (Sp = {x:g})" for g, x in zip(gap_small, th["sp_conv"].values, strict=True)
        )
        why = f"; at ε = {eps[small]:g} the gap is {gaps}" + (
            f" — it shrinks as ε² (ratio {', '.join(f'{r:.0f}' for r in ratio)} for {expected:.0f} expected), "
            "so it is the finite-amplitude correction"
            if as_eps2
            else f" — it does not shrink as ε² (ratio {', '.join(f'{r:.3g}' for r in ratio)} for {expected:.0f} expected)"
        )
        return (
            f"max relative difference {100 * rel[low].max():.1f} % for Sp ≤ 6 (at Sp = {sp[low][np.argmax(rel[low])]:g}), "
            f"{100 * rel.max():.1f} % for Sp ≤ {sp.max():g} (at Sp = {sp[np.argmax(rel)]:g}), N = {int(th.attrs['n_links'])}, ε = {th.attrs['amplitude']:g}"
            + why,
            _verdict(rel[low].max() < 0.1, rel.max() < 0.25),
            None,
        )

    add("A", "Fig. 6: N = 50 multi-link thrust agrees satisfactorily with continuum theory (ε = 0.1)", c_fig6)

    def c_eps2():
        F = th["thrust_eps"].values  # (sp_conv, eps) of F_p / eps^2
        eps = th["eps"].values
        order = np.argsort(eps)
        eps, F = eps[order], F[:, order]
        slopes = []
        for j in range(F.shape[0]):
            dif = np.abs(F[j, 1:] - F[j, 0])
            slopes.append(np.polyfit(np.log(eps[1:]), np.log(dif), 1)[0])
        return (
            "slope of ln|F_p/ε² − F_p/ε²|_{ε_min}| vs ln ε = "
            + ", ".join(f"{s:.2f} (Sp = {sp:g})" for s, sp in zip(slopes, th["sp_conv"].values, strict=True)),
            _verdict(all(1.7 <= s <= 2.3 for s in slopes), all(1.4 <= s <= 2.6 for s in slopes)),
            None,
        )

    add("A", "F_p = ε² F_p⁽²⁾ + O(ε⁴): F_p/ε² approaches its limit as ε²", c_eps2)

    def c_limit():
        rel = np.abs(th["thrust_links"].values / th["theory_conv"].values[:, None] - 1.0)
        links = th["links"].values
        txt = "; ".join(
            f"Sp = {sp:g}: "
            + ", ".join(f"{100 * r:.2f} % (N = {n})" for r, n in zip(row, links, strict=True))
            for sp, row in zip(th["sp_conv"].values, rel, strict=True)
        )
        converged_in_n = bool((np.ptp(rel, axis=1) < 0.1 * rel.max(axis=1) + 1e-4).all())
        note = (
            " — independent of N already at N = 50 (the heaved filament converges at high order in N), "
            "so the residual is the finite-amplitude correction"
            if converged_in_n
            else " — still changing with N"
        )
        return (
            f"relative difference to theory at ε = {th.attrs['eps_of_links_check']:g}: {txt}{note}",
            _verdict(bool((rel < 0.01).all()), bool((rel < 0.03).all())),
            None,
        )

    add("A", "as ε → 0 the multi-link model tends to the continuum theory", c_limit)
    return out


# =========================================================================== checks
def _diagnose(runner: _Runner, plan: Plan, claims: list[Claim]) -> list[dict]:
    """N, tolerance and transient checks for each claim that does not hold and has a probe."""
    probes: list[dict] = []
    for c in claims:
        if c.verdict in ("✓", "n/a") or not c.probe or c.probe.get("sperm_number") is None:
            continue
        p = dict(m0_fraction=0.0, polarity="same") | c.probe
        p["sperm_number"] = float(round(p["sperm_number"], 5))
        if p not in probes and len(probes) < plan.max_probes:
            probes.append(p)
    base_opts = asdict(SolverOptions())
    tasks = []
    for p in probes:
        tasks += [
            (p | {"n_links": plan.n_links}, plan.periods, base_opts),
            (p | {"n_links": plan.check_links}, plan.periods, base_opts),
            (
                p | {"n_links": plan.n_links},
                plan.periods,
                base_opts | {"rtol": plan.check_rtol, "atol": plan.check_rtol},
            ),
        ]
    res = runner.map(_cycle_run, tasks)
    out = []
    for k, p in enumerate(probes):
        base, fine, tight = res[3 * k : 3 * k + 3]
        D = base["cycles"][-1]
        last6 = base["cycles"][-6:]
        scale = max(abs(D), 1e-3)
        reasons = []
        if abs(fine["cycles"][-1] - D) > RELATIVE_CHANGE * scale:
            reasons.append(f"resolution (N = {plan.check_links} moves D by {fine['cycles'][-1] - D:+.4f})")
        if abs(tight["cycles"][-1] - D) > RELATIVE_CHANGE * scale:
            reasons.append("solver tolerance")
        if np.ptp(last6) > RELATIVE_CHANGE * scale:
            reasons.append(f"transient (D not yet periodic by cycle {plan.periods - 5})")
        modes = (base["mode"], fine["mode"], tight["mode"])
        if len(set(modes)) > 1:
            reasons.append(f"the mode depends on the numerics ({', '.join(modes)})")
        if not reasons:
            reasons.append(
                f"none numerical: N = {plan.check_links}, rtol = {plan.check_rtol:g} and cycles {plan.periods - 5}-{plan.periods} agree within "
                f"{100 * RELATIVE_CHANGE:.0f} %, so the difference is in the model or its reading"
            )
        for c in claims:
            if c.probe and c.verdict not in ("✓", "n/a"):
                q = dict(m0_fraction=0.0, polarity="same") | c.probe
                if (
                    q.get("sperm_number") is not None
                    and math.isclose(q["sperm_number"], p["sperm_number"], abs_tol=1e-5)
                    and all(q[key] == p[key] for key in ("m0_fraction", "polarity"))
                ):
                    c.check = f"checked at Sp = {p['sperm_number']:g}: likely reason {'; '.join(reasons)}"
        out.append(
            dict(
                params=p,
                D=D,
                D_fine=fine["cycles"][-1],
                D_tight=tight["cycles"][-1],
                cycles_20_25=list(map(float, last6)),
                reason="; ".join(reasons) + f" [mode {base['mode']} in all three runs]"
                if len(set(modes)) == 1
                else "; ".join(reasons),
            )
        )
    return out


def _mirror_and_stiff(runner: _Runner, sweeps: _Sweeps, plan: Plan):
    """Runs behind the symmetry and stiff-limit claims (cycle-resolved, 25 periods)."""
    import xarray as xr

    opts = asdict(SolverOptions())
    cases = [("same", m0, sp) for sp in plan.mirror_sp_same for m0 in (0.3, 0.7)]
    cases += [("opposite", m0, sp) for sp in plan.mirror_sp_opposite for m0 in (0.3, 0.7)]
    tasks = [
        (dict(sperm_number=sp, m0_fraction=m0, polarity=pol, n_links=plan.n_links), plan.periods, opts)
        for pol, m0, sp in cases
    ]
    res = runner.map(_cycle_run, tasks)
    mirror = xr.Dataset(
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
    stiff = _concat(
        [
            sweeps.run("stiff-same", [0.0], plan.stiff_sp, "same", "stiff", solver=STIFF_SOLVER),
            sweeps.run(
                "stiff-opposite",
                list(REFINE_OPPOSITE_M0),
                plan.stiff_sp,
                "opposite",
                "stiff",
                solver=STIFF_SOLVER,
            ),
        ]
    )
    # The stiff table mixes both polarities: M0 = 0 was run with "same", the rest "opposite".
    pol = np.where(np.isclose(stiff["m0_fraction"].values, 0.0), "same", "opposite")
    stiff["polarity"] = ("point", pol)
    stiff.attrs["polarity"] = "same for M0 = 0, opposite otherwise"
    return mirror, stiff


# =========================================================================== report
def _table_md(rows: list[list[str]], header: list[str]) -> str:
    esc = [[str(c).replace("|", "\\|") for c in r] for r in rows]
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in esc]
    return "\n".join(lines)


def _explorer(out: Path, plan: Plan, workers: int | None) -> Path:
    """``explorer.html``: D against Sp of Figs. 3(a)-4(a), each point's gait one click away.

    Its points go through the sweep engine and its store (``sweeps/explorer.nc.points``), so
    a rerun reuses them.
    """
    from ..sweep import SweepConfig, run_sweep
    from .explorer import write_explorer

    config = SweepConfig.from_dict(
        {
            "name": "seed Figs. 3-4",
            "periods": plan.periods,
            "samples_per_period": plan.samples_per_period,
            "grid": {
                "polarity": ["same", "opposite"],
                "m0_fraction": list(PAPER_M0),
                "sperm_number": list(plan.explorer_sp),
            },
            "fixed": {"n_links": plan.n_links},
            "output": {"path": str(out / "sweeps" / "explorer.nc"), "shapes": True},
        }
    )
    ds = run_sweep(config, workers=workers, progress=False)
    title = f"magfil explorer: seed Figs. 3(a) and 4(a), N = {plan.n_links}"
    return write_explorer(ds, out / "explorer.html", title=title)


def _report(
    out: Path,
    plan: Plan,
    claims,
    diagnostics,
    opp,
    timings,
    command,
    movie_paths,
    movie_note,
    explorer: Path | None = None,
) -> Path:
    n_ok = sum(c.verdict == "✓" for c in claims)
    n_partly = sum(c.verdict == "partly" for c in claims)
    n_no = sum(c.verdict == "✗" for c in claims)
    total = sum(timings.values())
    lines = [
        "# Reproduction of Gürbüz, Qin, Abbott & Pak, Soft Matter 19, 7100 (2023)",
        "",
        f"Generated by `magfil.figures.reproduce` on {datetime.now(UTC):%Y-%m-%d %H:%M UTC}; "
        "regenerated on every run, every number below is computed, none typed in.",
        "",
        f"- command: `{command}`",
        f"- magfil {__version__}, Python {platform.python_version()}, {platform.machine()}, "
        f"{os.cpu_count()} CPU(s)",
        f"- plan: **{plan.name}**: N = {plan.n_links} links, {len(plan.sp_grid)} coarse Sp values in "
        f"[{min(plan.sp_grid):g}, {max(plan.sp_grid):g}] per curve plus refinements, {plan.periods} periods, "
        f"D from cycle {plan.periods - 1} → {plan.periods} (seed: N = 100, after t = 24 T)",
        f"- total wall time: **{total:.0f} s** ("
        + ", ".join(f"{k} {v:.0f} s" for k, v in timings.items())
        + ")",
        f"- claims: {n_ok} ✓, {n_partly} partly, {n_no} ✗ of {len(claims)}",
        "",
        "## Claims of §3 and Appendix A",
        "",
        _table_md(
            [
                [
                    str(i + 1),
                    f"`{c.id}`",
                    c.section,
                    c.paper,
                    c.ours + (f" — {c.check}" if c.check else ""),
                    c.verdict,
                ]
                for i, c in enumerate(claims)
            ],
            ["#", "id", "§", "paper", "this reproduction", "holds"],
        ),
        "",
        "Tolerances of the verdicts: an optimum Sp within ±0.25 is ✓ (±0.5 partly); D within 15 % of "
        "the paper's value is ✓ (30 % partly); trends must hold at every sampled point for ✓.",
        "",
        "## Opposite polarity: where each mode begins (Fig. 4a)",
        "",
    ]
    rows = []
    for m0 in PAPER_M0:
        sp, _, mode = _curve(opp, m0)
        for m, first, last, lo, hi in _intervals(sp, mode):
            rows.append([f"{m0:g}", m, f"{lo:.4g}", f"{hi:.4g}", f"{first:.4g} – {last:.4g}"])
    lines += [
        _table_md(rows, ["M0", "mode", "from Sp ≈", "to Sp ≈", "sampled Sp"]),
        "",
        "Boundaries are half-way between the last sample of one mode and the first of the next; "
        f"brackets of every sign or mode change were refined {plan.refine_levels} time(s) with "
        f"{plan.refine_points} points each. Mode criterion: `magfil.observables` (horseshoe when "
        "<cos(θ_N − θ_1)> < 0 over the last cycle; stationary when |D| < 1e-4).",
        "",
        "## Numerical checks of the claims that do not hold",
        "",
    ]
    if diagnostics:
        lines.append(
            _table_md(
                [
                    [
                        ", ".join(f"{k}={v}" for k, v in d["params"].items()),
                        f"{d['D']:+.5f}",
                        f"{d['D_fine']:+.5f}",
                        f"{d['D_tight']:+.5f}",
                        ", ".join(f"{x:+.4f}" for x in d["cycles_20_25"]),
                        d["reason"],
                    ]
                    for d in diagnostics
                ],
                [
                    "point",
                    f"D (N = {plan.n_links})",
                    f"D (N = {plan.check_links})",
                    f"D (rtol = {plan.check_rtol:g})",
                    f"D of cycles {plan.periods - 5}-{plan.periods}",
                    "likely reason",
                ],
            )
        )
    else:
        lines.append("None needed: every claim with a single probe point holds.")
    lines += [
        "",
        "## Figures and data",
        "",
        "| figure | data |",
        "|---|---|",
        "| fig3.png, fig3.pdf | fig3a.nc (curves), fig3_shapes.nc |",
        "| fig4.png, fig4.pdf | fig4a.nc (curves, modes), fig4_shapes.nc |",
        "| fig5.png, fig5.pdf | fig5_shapes.nc |",
        "| fig6.png, fig6.pdf | fig6.nc |",
        "| — | checks.nc (mirror cases M0 = 0.7 vs 0.3), stiff.nc (Sp → 0) |",
        "",
        f"Shape panels: {plan.shape_periods} periods from a straight filament; the red line is the midpoint "
        f"over all {plan.shape_periods} cycles from its start (black line, x = 0.5); the shapes are "
        f"{plan.shape_instants} instants of cycle {plan.shape_periods}, light to dark, drawn where they are. "
        f"The D printed over each panel is that of cycle {plan.shape_periods}, and may differ slightly from "
        f"the {plan.periods}-period D of panel (a).",
        "",
        "Fig. 4(a): open markers are horseshoe points; the strip below shows the mode of every sample.",
        "",
        "## Movies",
        "",
    ]
    if movie_paths:
        lines += [f"- [movies/{Path(p).name}](movies/{Path(p).name})" for p in movie_paths]
    else:
        lines.append(movie_note or "not made (--no-movies)")
    lines += ["", "## Interactive explorer", ""]
    if explorer is not None:
        lines.append(
            f"[{explorer.name}]({explorer.name}): D against Sp for every curve of Figs. 3(a) and 4(a) "
            f"({len(plan.explorer_sp)} Sp values, N = {plan.n_links}), coloured by mode; hover for the "
            "numbers, click a point to animate its last cycle. One self-contained file: it opens offline."
        )
    else:
        lines.append("not made (this plan has no explorer grid)")
    lines.append("")
    path = out / "REPRODUCTION.md"
    path.write_text("\n".join(lines), encoding="utf-8")
    verdicts = [
        {"id": c.id, "section": c.section, "paper": c.paper, "ours": c.ours, "verdict": c.verdict}
        for c in claims
    ]
    (out / "claims.json").write_text(
        json.dumps(verdicts, indent=1, ensure_ascii=False) + "\n", encoding="utf-8"
    )
    return path


# =========================================================================== entry point
def _command(out, quick, workers, movies) -> str:
    cmd = f"magfil reproduce --out {out}"
    if quick:
        cmd += " --quick"
    if workers is not None:
        cmd += f" --processes {workers}"
    if not movies:
        cmd += " --no-movies"
    return cmd


def reproduce(
    out, quick: bool = False, workers: int | None = None, movies: bool = True, *, _plan: Plan | None = None
) -> Path:
    """Run every computation of the seed paper, draw its figures and write ``REPRODUCTION.md``.

    Parameters
    ----------
    out
        Output folder (created). Sweep stores live in ``out/sweeps``, so calling again
        after an interruption resumes instead of recomputing.
    quick
        Coarser grids (N = 50, ~15 Sp values per curve), the same figures and report.
    workers
        Local processes (default: all cores).
    movies
        Make ESI Movies 1-4 in ``out/movies``.

    Returns
    -------
    Path of ``REPRODUCTION.md``.
    """
    from . import paper

    plan = _plan or (QUICK if quick else FULL)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    command = _command(out, quick, workers, movies)
    timings: dict[str, float] = {}
    runner = _Runner(workers)

    @contextlib.contextmanager
    def timed(name):
        t0 = time.perf_counter()
        print(f"[reproduce] {name} ...", file=sys.stderr, flush=True)
        yield
        timings[name] = time.perf_counter() - t0
        print(f"[reproduce] {name}: {timings[name]:.1f} s", file=sys.stderr, flush=True)

    try:
        sweeps = _Sweeps(out, plan, runner)
        with timed("Fig. 3 sweeps"):
            same = curves_same(sweeps)
            _write(same, out / "fig3a.nc")
        with timed("Fig. 4 sweeps"):
            opp = curves_opposite(sweeps)
            _write(opp, out / "fig4a.nc")
        with timed("shape runs"):
            shapes3 = shape_table(runner, plan, [(m0, sp) for m0, sps in FIG3_ROWS for sp in sps], "same")
            shapes4 = shape_table(runner, plan, [(m0, sp) for m0, sps in FIG4_ROWS for sp in sps], "opposite")
            shapes5 = shape_table(
                runner, plan, [(m0, sp) for m0 in PAPER_M0 for sp in plan.fig5_sp], "opposite"
            )
            for ds, name in ((shapes3, "fig3_shapes"), (shapes4, "fig4_shapes"), (shapes5, "fig5_shapes")):
                _write(ds, out / f"{name}.nc")
        with timed("Fig. 6 thrust"):
            thrust = thrust_table(runner, plan)
            _write(thrust, out / "fig6.nc")
        with timed("mirror and stiff-limit runs"):
            mirror, stiff = _mirror_and_stiff(runner, sweeps, plan)
            _write(mirror, out / "checks.nc")
            _write(stiff, out / "stiff.nc")
        with timed("figures"):
            paper.save_figure(paper.fig3(same, shapes3, FIG3_ROWS), out / "fig3")
            paper.save_figure(paper.fig4(opp, shapes4, FIG4_ROWS), out / "fig4")
            paper.save_figure(paper.fig5(shapes5, PAPER_M0, plan.fig5_sp), out / "fig5")
            paper.save_figure(paper.fig6(thrust), out / "fig6")
        with timed("claims and checks"):
            ev = _Evidence(same, opp, shapes3, shapes4, shapes5, thrust, mirror, stiff, plan)
            claims = _claims(ev)
            diagnostics = _diagnose(runner, plan, claims)
    finally:
        runner.close()
    movie_paths: list[Path] = []
    movie_note = ""
    if movies and plan.movies:
        with timed("movies"):
            try:
                from .movies import make_paper_movies
            except ImportError as exc:  # the movie module is optional at run time
                movie_note = f"not made: {exc}"
            else:
                movie_paths = list(make_paper_movies(out / "movies", quick=quick))
    explorer = None
    if plan.explorer_sp:
        with timed("explorer"):
            explorer = _explorer(out, plan, workers)
    report = _report(out, plan, claims, diagnostics, opp, timings, command, movie_paths, movie_note, explorer)
    print(f"[reproduce] total {sum(timings.values()):.0f} s -> {report}", file=sys.stderr, flush=True)
    return report


def _write(ds, path: Path) -> Path:
    ds = ds.copy()
    ds.attrs.setdefault("magfil_version", __version__)
    for k, v in list(ds.attrs.items()):
        if isinstance(v, bool):
            ds.attrs[k] = int(v)
    tmp = path.with_suffix(".nc.tmp")
    ds.to_netcdf(tmp, engine="h5netcdf")
    os.replace(tmp, path)
    return path


__all__ = ["FULL", "QUICK", "Plan", "reproduce"]
