"""External magnetic fields ``B(t, r)`` (seed §2.2).

A field is any object with ``__call__(t, points) -> (P, 2)`` giving the dimensionless
field at positions ``points (P, 2)``; it declares ``uniform = True`` when it does not
depend on position, which lets the model skip position derivatives. New waveforms or a
spatially varying (dipole) field are new classes here; nothing else changes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class OscillatingField:
    """``B(t) = b_static + b_oscillating sin(frequency t + phase)``, uniform in space.

    The default is the seed's field ``B = (1, sin t)``: a static unit field along x plus a
    unit oscillation along y, sweeping +-45 degrees about the x-axis.
    """

    b_static: tuple[float, float] = (1.0, 0.0)
    b_oscillating: tuple[float, float] = (0.0, 1.0)
    frequency: float = 1.0
    phase: float = 0.0
    uniform: bool = True

    def value(self, t: float) -> tuple[float, float]:
        """The field ``(Bx, By)`` at time ``t``."""
        s = math.sin(self.frequency * t + self.phase)
        return (self.b_static[0] + s * self.b_oscillating[0], self.b_static[1] + s * self.b_oscillating[1])

    def __call__(self, t: float, points) -> np.ndarray:
        points = np.asarray(points, dtype=float)
        return np.broadcast_to(np.array(self.value(t)), points.shape).copy()


@dataclass(frozen=True)
class NoField:
    """``B = 0``: the filament only relaxes elastically."""

    uniform: bool = True

    def value(self, t: float) -> tuple[float, float]:
        return (0.0, 0.0)

    def __call__(self, t: float, points) -> np.ndarray:
        return np.zeros_like(np.asarray(points, dtype=float))
