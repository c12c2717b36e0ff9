"""``reproduce(out)``: every computation of the seed paper, its figures, movies and report."""

from __future__ import annotations

import contextlib
import sys
import time
from pathlib import Path

from .checks import apply_checks, check_tasks
from .claims import evaluate
from .evidence import Evidence
from .figures import draw_outputs, figure_jobs, movie_jobs
from .plan import FIG3_ROWS, FIG4_ROWS, FULL, PAPER_M0, QUICK, Plan
from .refine import curves
from .report import command_line, write_report
from .runs import Runs, call, cycle_run, extra_runs, stiff_table, write


def reproduce(
    out, quick: bool = False, workers: int | None = None, movies: bool = True, *, plan: Plan | None = None
) -> Path:
    """Run every computation of the seed paper, draw its figures and write ``REPRODUCTION.md``.

    Parameters
    ----------
    out
        Output folder (created). Points are stored in ``out/sweeps/points``, so calling again
        after an interruption resumes instead of recomputing.
    quick
        Coarser grids (N = 50, 12 coarse Sp values per curve), the same figures and report.
    workers
        Local processes (default: all cores).
    movies
        Make ESI Movies 1-4 in ``out/movies``.
    plan
        Another sampling plan than :data:`FULL` or :data:`QUICK` (tests use a tiny one).

    Returns
    -------
    Path of ``REPRODUCTION.md``.
    """
    plan = plan or (QUICK if quick else FULL)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    command = command_line(out, quick, workers, movies)
    timings: dict[str, float] = {}

    @contextlib.contextmanager
    def timed(name):
        t0 = time.perf_counter()
        print(f"[reproduce] {name} ...", file=sys.stderr, flush=True)
        yield
        timings[name] = time.perf_counter() - t0
        print(f"[reproduce] {name}: {timings[name]:.1f} s", file=sys.stderr, flush=True)

    shape_cases = [
        ([(m0, sp) for m0, sps in FIG3_ROWS for sp in sps], "same"),
        ([(m0, sp) for m0, sps in FIG4_ROWS for sp in sps], "opposite"),
        ([(m0, sp) for m0 in PAPER_M0 for sp in plan.fig5_sp], "opposite"),
    ]
    movies, movie_note = movie_jobs(out, quick) if movies and plan.movies else ([], "")

    def the_curves():
        # Figs. 3(a)-4(a), then at once the numerical checks that the curves alone ask for.
        with timed("Figs. 3-4 sweeps and refinement"):
            same, opp, coarse = curves(runs)
            write(same, out / "fig3a.nc")
            write(opp, out / "fig4a.nc")
        with timed("checks known from the curves"):
            early = evaluate(Evidence(same, opp, *(None,) * 6))  # the other claims are n/a here
            points, tasks = check_tasks(plan, early)
            cost = [t[0]["n_links"] * t[1] for t in tasks]  # the finer resolution first
            checked = dict(zip(map(repr, tasks), runs.map(cycle_run, tasks, cost=cost), strict=True))
        return same, opp, coarse, checked

    def the_other_runs():
        # Independent of the curves: beside them, the stiff-limit sweep, then the movies
        # (the longest jobs) first with the shape, thrust and mirror runs.
        side = runs.beside()
        with timed("stiff-limit runs"):
            stiff = stiff_table(side)
            write(stiff, out / "stiff.nc")
        with timed("movies, shape, thrust and mirror runs"):
            shapes, thrust, mirror, movie_res = extra_runs(side, shape_cases, movies)
            for ds, name in zip(shapes, ("fig3_shapes", "fig4_shapes", "fig5_shapes"), strict=True):
                write(ds, out / f"{name}.nc")
            write(thrust, out / "fig6.nc")
            write(mirror, out / "checks.nc")
        with timed("Figs. 5 and 6"):  # they need no curve: drawn while the refinement goes on
            side.map(call, figure_jobs(out, plan, dict(shapes5=shapes[2], thrust=thrust), ("fig5", "fig6")))
        return shapes, thrust, mirror, stiff, [p for paths in movie_res for p in paths]

    start = time.perf_counter()
    runs = Runs(out, plan, workers)
    try:
        (same, opp, coarse, checked), (shapes, thrust, mirror, stiff, movie_paths) = runs.together(
            the_curves, the_other_runs
        )
        shapes3, shapes4, shapes5 = shapes
        claims = evaluate(Evidence(same, opp, shapes3, shapes4, shapes5, thrust, mirror, stiff))
        points, tasks = check_tasks(plan, claims)
        missing = [t for t in tasks if repr(t) not in checked]  # probes only the other tables name
        # The remaining checks run beside the drawing.
        with timed("Figs. 3-4, explorer and remaining checks"):
            tables = dict(same=same, opp=opp, shapes3=shapes3, shapes4=shapes4)
            checks = [(cycle_run, t) for t in missing]
            _, explorer, res = draw_outputs(runs, out, tables, coarse, checks, names=("fig3", "fig4"))
            checked |= dict(zip(map(repr, missing), res, strict=True))
            diagnostics = apply_checks(plan, claims, points, [checked[repr(t)] for t in tasks])
    finally:
        runs.close()
    total = time.perf_counter() - start
    report = write_report(
        out, plan, claims, diagnostics, opp, timings, command, movie_paths, movie_note, explorer, total
    )
    print(f"[reproduce] total {total:.0f} s -> {report}", file=sys.stderr, flush=True)
    return report
