"""Reproduce the seed paper in one call: every sweep, figure and movie, and a checked report.

``reproduce(out)`` (CLI: ``magfil reproduce --out DIR [--quick]``) writes into ``out``:

* ``fig3.{png,pdf}`` with ``fig3a.nc`` and ``fig3_shapes.nc`` - same polarity (seed Fig. 3);
* ``fig4.{png,pdf}`` with ``fig4a.nc`` and ``fig4_shapes.nc`` - opposite polarity (Fig. 4);
* ``fig5.{png,pdf}`` with ``fig5_shapes.nc`` - the overview of shapes (Fig. 5);
* ``fig6.{png,pdf}`` with ``fig6.nc`` - the heaved filament against theory (Fig. 6);
* ``checks.nc``, ``stiff.nc`` - the extra runs behind the report (mirror cases, stiff limit);
* ``movies/`` - ESI Movies 1-4 (:func:`magfil.figures.movies.make_paper_movies`);
* ``explorer.html`` - the coarse points of Figs. 3(a)-4(a), each with its gait;
* ``sweeps/`` - the point store of every sweep: an interrupted run picks up there;
* ``REPRODUCTION.md`` and ``claims.json`` - each claim of seed §3 and Appendix A beside the
  number computed here, and whether it holds.

The package, in the order the work flows:

* :mod:`~magfil.reproduce.plan` - what is sampled (:class:`Plan`, :data:`FULL`, :data:`QUICK`);
* :mod:`~magfil.reproduce.runs` - the runs, on one backend and one point store;
* :mod:`~magfil.reproduce.refine` - the curves: coarse grid, bisection where the mode changes;
* :mod:`~magfil.reproduce.evidence` and :mod:`~magfil.reproduce.quantities` - what is read
  off the runs for each claim;
* :mod:`~magfil.reproduce.claims` - the claims as a declarative table with verdict rules;
* :mod:`~magfil.reproduce.checks` - numerical checks of the claims that do not hold;
* :mod:`~magfil.reproduce.figures`, :mod:`~magfil.reproduce.report` - the outputs;
* :mod:`~magfil.reproduce.pipeline` - :func:`reproduce`, which ties them together.
"""

from .claims import CLAIMS, Claim, ClaimSpec, Rule, evaluate
from .evidence import Evidence
from .pipeline import reproduce
from .plan import FULL, QUICK, Plan

__all__ = [
    "CLAIMS",
    "FULL",
    "QUICK",
    "Claim",
    "ClaimSpec",
    "Evidence",
    "Plan",
    "Rule",
    "evaluate",
    "reproduce",
]
