"""Quantities read off a run: displacement, modes, end-to-end geometry.

Mode criterion (documented in ``docs/modes.md``), over the last simulated cycle:

* ``"horseshoe"`` - the end tangents point, on average, more than 90 degrees apart
  (``<cos(theta_N - theta_1)> < 0``): the filament is folded into a C so that both
  moments can follow the field; this is checked first, whatever the sign of ``D``;
* otherwise ``"forward"`` if ``D > threshold``, ``"backward"`` if ``D < -threshold``;
* ``"stationary"`` if ``|D| <= threshold`` (for example the antisymmetric ``M0 = 0.5``,
  same polarity). ``threshold`` is ``1e-4`` per cycle by default, ten times the tolerance
  to which ``D`` is converged.
"""

from __future__ import annotations

import numpy as np

MODES = ("forward", "backward", "horseshoe", "stationary")
STATIONARY_THRESHOLD = 1e-4  # |D| per cycle below which a run is called stationary


def end_alignment(angles_last_cycle) -> float:
    """Mean ``cos(theta_N - theta_1)`` over samples ``(T, N)``: 1 straight, -1 folded."""
    a = np.asarray(angles_last_cycle)
    return float(np.mean(np.cos(a[:, -1] - a[:, 0])))


def classify(D: float, alignment: float, threshold: float = STATIONARY_THRESHOLD) -> str:
    """Mode from the displacement per cycle and the end alignment (see module docstring)."""
    if alignment < 0.0:
        return "horseshoe"
    if D > threshold:
        return "forward"
    if D < -threshold:
        return "backward"
    return "stationary"


def last_cycle_angles(result) -> np.ndarray:
    """Link angles over the last cycle of a :class:`~magfil.simulation.SimulationResult`."""
    start = result.cycle_index(result.periods - 1)
    return result.angles[start:]


def classify_mode(result, threshold: float = STATIONARY_THRESHOLD) -> str:
    """Mode of a run (see module docstring)."""
    return classify(result.displacement_per_cycle(), end_alignment(last_cycle_angles(result)), threshold)
