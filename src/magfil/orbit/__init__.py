"""Gaits as periodic orbits: shooting, Floquet multipliers and continuation (issue #9).

* :mod:`~magfil.orbit.shooting` - period map of a forced ODE and its variational derivative;
* :mod:`~magfil.orbit.newton` - Newton (dense or Newton-GMRES) for its fixed points;
* :mod:`~magfil.orbit.gait` - the filament's gaits: :func:`find_orbit`;
* :mod:`~magfil.orbit.continuation` - pseudo-arclength continuation and bifurcations.
"""

from .gait import OrbitResult, filament_system, find_orbit, mirror_multipliers
from .shooting import PeriodicSystem, PeriodMap

__all__ = [
    "OrbitResult",
    "PeriodMap",
    "PeriodicSystem",
    "filament_system",
    "find_orbit",
    "mirror_multipliers",
]
