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


# Resolution of the stored gait (sweeps with ``shapes``, the explorer; docs/explorer.md):
SHAPE_FRAMES = 24  # instants over the last cycle, t = (P - 1 + j / 24) T for j = 0..23
SHAPE_NODES = 33  # points along the centreline, s = i / 32 (s = 1/2 is node 16)


def last_cycle_shapes(result, frames: int = SHAPE_FRAMES, nodes: int = SHAPE_NODES) -> np.ndarray:
    """The centreline over the last cycle at modest resolution, ``(frames, nodes, 2)``.

    Frame ``j`` is at ``t = (P - 1 + j / frames) T`` and node ``i`` at ``s = i / (nodes - 1)``,
    both linearly interpolated from the run's samples and links (a display resampling: the
    links of an interpolated frame are not exactly of length ``1/N``). The midpoint
    trajectory of the cycle is ``shapes[:, nodes // 2]`` when ``nodes`` is odd.
    """
    all_nodes = np.asarray(result.nodes)  # (T, N + 1, 2)
    start = result.cycle_index(result.periods - 1)
    cycle = all_nodes[start:]  # (samples_per_period + 1, N + 1, 2), both cycle ends included
    n_samples = cycle.shape[0] - 1
    s_run = np.linspace(0.0, 1.0, cycle.shape[1])
    s_out = np.linspace(0.0, 1.0, nodes)
    t_out = np.arange(frames) * (n_samples / frames)  # fractional sample indices
    lo = np.minimum(np.floor(t_out).astype(int), n_samples - 1)
    w = (t_out - lo)[:, None, None]
    in_time = (1.0 - w) * cycle[lo] + w * cycle[lo + 1]  # (frames, N + 1, 2)
    out = np.empty((frames, nodes, 2))
    for j in range(frames):
        for c in range(2):
            out[j, :, c] = np.interp(s_out, s_run, in_time[j, :, c])
    return out
