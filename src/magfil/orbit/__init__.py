"""Gaits as periodic orbits: shooting, Floquet multipliers and continuation (issue #9).

* :mod:`~magfil.orbit.shooting` - period map of a forced ODE and its variational derivative;
* :mod:`~magfil.orbit.newton` - Newton (dense or Newton-GMRES) for its fixed points;
* :mod:`~magfil.orbit.gait` - the filament's gaits: :func:`find_orbit`;
* :mod:`~magfil.orbit.continuation` - pseudo-arclength continuation and bifurcations;
* :mod:`~magfil.orbit.modemap` - symmetric gaits by half-period shooting and two-parameter
  curves of their transitions (reversal, pitchfork);
* :mod:`~magfil.orbit.fold` - folds of a branch and their curves in a second parameter;
* :mod:`~magfil.orbit.criticality` - whether a pitchfork is sub- or supercritical (its cubic
  normal-form coefficient, from the asymmetric pair), and the degenerate pitchfork where
  that changes (:func:`~magfil.orbit.modemap.degenerate_pitchfork_in` for the filament);
* :mod:`~magfil.orbit.hysteresis` - the slow up/down sweep by time-stepping that shows
  which of coexisting gaits a filament is on.
* :mod:`~magfil.orbit.slip` - beyond step-out in a rotating field, the gait that slips
  behind the field: a periodic orbit of its own period in the field's frame.
"""

from .fold import FoldPoint, locate_fold, trace_fold
from .gait import OrbitResult, filament_system, find_orbit, mirror_multipliers
from .hysteresis import sweep_up_down
from .modemap import SymmetricGait, symmetric_gait, trace_zero
from .shooting import PeriodicSystem, PeriodMap

__all__ = [
    "FoldPoint",
    "OrbitResult",
    "PeriodMap",
    "PeriodicSystem",
    "SymmetricGait",
    "filament_system",
    "find_orbit",
    "locate_fold",
    "mirror_multipliers",
    "sweep_up_down",
    "symmetric_gait",
    "trace_fold",
    "trace_zero",
]
