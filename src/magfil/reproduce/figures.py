"""The reproduction's drawn outputs: Figs. 3-6, the ESI movies and the explorer page.

They are independent of one another, so they go to the shared backend as batches: the
movies (which need no curve) with the shape, thrust and mirror runs, while the curves are
computed; each figure and the explorer, once everything is known, in one batch with the
remaining numerical checks (:func:`draw_outputs`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from .plan import FIG3_ROWS, FIG4_ROWS, PAPER_M0, Plan
from .runs import Runs, call

FIGURE_TABLES = {  # the tables each figure is drawn from, in its drawing function's order
    "fig3": ("same", "shapes3"),
    "fig4": ("opp", "shapes4"),
    "fig5": ("shapes5",),
    "fig6": ("thrust",),
}


def draw_figure(out: Path, plan: Plan, name: str, *tables) -> list[Path]:
    """One of ``fig3``-``fig6`` as PNG and PDF (:mod:`magfil.figures.paper`), from its tables."""
    from ..figures import paper

    if name == "fig3":
        fig = paper.fig3(*tables, FIG3_ROWS)
    elif name == "fig4":
        fig = paper.fig4(*tables, FIG4_ROWS)
    elif name == "fig5":
        fig = paper.fig5(*tables, PAPER_M0, plan.fig5_sp)
    else:
        fig = paper.fig6(*tables)
    return paper.save_figure(fig, out / name)


def write_explorer_page(out: Path, plan: Plan, coarse) -> Path:
    """``explorer.html`` from the coarse sweep (both polarities, every ``M0``, each point's gait)."""
    from ..figures.explorer import write_explorer

    ds = coarse.copy()
    ds.attrs["name"] = "seed Figs. 3-4"
    title = f"magfil explorer: seed Figs. 3(a) and 4(a), N = {plan.n_links}"
    return write_explorer(ds, out / "explorer.html", title=title)


def _figure_job(args: tuple) -> list[Path]:
    out, plan, name, keys, tables = args
    return draw_figure(out, plan, name, *(tables[k] for k in keys))


def _explorer_job(args: tuple) -> Path:
    return write_explorer_page(*args)


def movie_jobs(out: Path, quick: bool) -> tuple[list[tuple], str]:
    """ESI Movies 1-4 as jobs ``(fn, arg)`` for :func:`~magfil.reproduce.runs.call`, and why
    there are none (if the movie module cannot be imported)."""
    try:
        from ..figures.movies import paper_movie_jobs, render_paper_movie
    except ImportError as exc:  # the movie module is optional at run time
        return [], f"not made: {exc}"
    return [(render_paper_movie, job) for job in paper_movie_jobs(out / "movies", quick=quick)], ""


def figure_jobs(out: Path, plan: Plan, tables: dict[str, Any], names) -> list[tuple]:
    """Jobs ``(fn, arg)`` drawing the figures ``names`` (of :data:`FIGURE_TABLES`) from ``tables``."""
    return [
        (_figure_job, (out, plan, name, FIGURE_TABLES[name], {k: tables[k] for k in FIGURE_TABLES[name]}))
        for name in names
    ]


def draw_outputs(
    runs: Runs, out: Path, tables: dict[str, Any], coarse, extra: list[tuple] = (), names=tuple(FIGURE_TABLES)
) -> tuple[list[Path], Path | None, list]:
    """The figures ``names`` (default: all four) and the explorer (if the plan has one), as one batch.

    ``tables`` holds the tables of those figures (``same, opp, shapes3, shapes4, shapes5,
    thrust``); ``extra`` are more jobs ``(fn, arg)`` to run in the same batch, submitted
    first (the numerical checks, the longest jobs). Returns the figure files, the explorer
    page (or ``None``) and the results of ``extra``.
    """
    plan = runs.plan
    jobs = list(extra) + figure_jobs(out, plan, tables, names)
    if plan.explorer:
        jobs.append((_explorer_job, (out, plan, coarse)))
    res = runs.map(call, jobs)
    n = len(extra)
    figures = [p for paths in res[n : n + len(names)] for p in paths]
    explorer = res[-1] if plan.explorer else None
    return figures, explorer, res[:n]
