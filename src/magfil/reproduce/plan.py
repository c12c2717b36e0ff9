"""What the reproduction computes: the figure rows of the seed paper and the sampling plans.

A :class:`Plan` says how finely everything is sampled; :data:`FULL` is the paper's
resolution (``N = 100``), :data:`QUICK` a coarser one (``N = 50``) with the same figures and
claims. The figure rows are the seed's panels: Fig. 3(b)-(d) (same polarity) and
Fig. 4(b)-(d) (opposite polarity), each ``(M0, (Sp, Sp, Sp))``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from ..figures.style import PAPER_M0
from ..params import SolverOptions

FIG3_ROWS = ((0.0, (1.0, 2.5, 5.0)), (0.05, (1.0, 2.5, 5.0)), (0.5, (1.0, 2.5, 5.0)))  # seed Fig. 3(b)-(d)
FIG4_ROWS = ((0.05, (1.7, 2.3, 5.0)), (0.1, (1.5, 1.8, 3.0)), (0.3, (1.1, 1.2, 2.0)))  # seed Fig. 4(b)-(d)
REFINE_OPPOSITE_M0 = (0.05, 0.1, 0.3)  # curves whose sign and mode changes are bracketed
REFINE_SAME_M0 = (0.0, 0.05, 0.1, 0.3)  # curves whose optimum is refined (0.5 has D = 0)
# Sp -> 0 runs: D ~ 1e-5 there, below what the default tolerances resolve (see REPRODUCTION.md).
STIFF_SOLVER = SolverOptions(rtol=1e-9, atol=1e-9)
RELATIVE_CHANGE = 0.1  # a numerical check "matters" when it moves D by more than this fraction
MIRROR_M0 = (0.3, 0.7)  # seed §3: M0 = 0.7 is the mirror image of M0 = 0.3

__all__ = [
    "FIG3_ROWS",
    "FIG4_ROWS",
    "FULL",
    "MIRROR_M0",
    "PAPER_M0",
    "QUICK",
    "REFINE_OPPOSITE_M0",
    "REFINE_SAME_M0",
    "RELATIVE_CHANGE",
    "STIFF_SOLVER",
    "Plan",
    "grid",
]


@dataclass(frozen=True)
class Plan:
    """How finely :func:`~magfil.reproduce.reproduce` samples everything (``FULL``, ``QUICK``)."""

    name: str
    n_links: int
    sp_grid: tuple[float, ...]  # coarse Sp grid of Figs. 3(a) and 4(a) (and of the explorer)
    refine_points: int  # new points inside each refined bracket, per level
    refine_levels: int  # levels of bracketing of sign and mode changes (opposite polarity)
    refine_extrema_levels: int  # of those, the levels that also refine around each extremum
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
    # Whether the interactive explorer (explorer.html) is written: D against Sp of the coarse
    # grid of Figs. 3(a)-4(a), both polarities, each point with its gait. Its points are the
    # coarse points themselves (the sweeps keep each point's gait), so it costs no extra run.
    explorer: bool = True

    def scaled(self, **changes) -> Plan:
        """A copy with ``changes`` applied (a smaller plan for tests)."""
        return replace(self, **changes)


def grid(start: float, stop: float, step: float) -> tuple[float, ...]:
    """``start, start + step, ..., stop``, rounded to 6 decimals (so that points match exactly)."""
    n = int(round((stop - start) / step))
    return tuple(float(round(start + i * step, 6)) for i in range(n + 1))


# The full plan samples each curve every 0.25 in Sp up to Sp = 3.5 and every 0.5 beyond (the
# explorer's grid, whose points it shares: past Sp = 3.5 every curve is smooth and in one
# mode, decaying or horseshoe), then puts its points where they matter. Every bracket of a
# sign or mode change is bisected eight times (to 0.25 / 256 ~ 0.001 in Sp: the backward
# minimum lies next to a mode change, and a coarser bracket leaves it 2 % shallow); every
# optimum and minimum is closed in on over the first four levels (to 0.25 / 16). M0 = 0 is
# computed once for both polarities (it has no left magnet).
FULL = Plan(
    name="full",
    n_links=100,
    sp_grid=grid(0.5, 3.5, 0.25) + grid(4.0, 6.0, 0.5),
    refine_points=1,
    refine_levels=8,
    refine_extrema_levels=4,
    fig5_sp=(1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0),
    thrust_sp=grid(0.5, 10.0, 0.25),
    thrust_conv_sp=(2.0, 4.0, 6.0),
    thrust_eps=(0.2, 0.1, 0.05, 0.02, 0.01),
    mirror_sp_same=(1.5, 2.5, 4.0),
    mirror_sp_opposite=(1.0, 1.2, 2.0),
    stiff_sp=(0.1, 0.2, 0.3, 0.5),
    check_links=200,
    max_probes=4,
)

QUICK = Plan(
    name="quick",
    n_links=50,
    sp_grid=tuple(sorted(set(grid(0.5, 3.0, 0.5)) | {1.2, 1.8, 2.3, 4.0, 5.0, 6.0})),
    refine_points=1,
    refine_levels=4,
    refine_extrema_levels=2,
    fig5_sp=(1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0),
    thrust_sp=grid(0.5, 10.0, 0.75),
    thrust_conv_sp=(2.0, 4.0),
    thrust_eps=(0.2, 0.1, 0.05, 0.02),
    mirror_sp_same=(2.5,),
    mirror_sp_opposite=(1.2, 2.0),
    stiff_sp=(0.2, 0.3, 0.5),
    check_links=100,
    max_probes=2,
)
