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


@dataclass(frozen=True)
class DipoleField:
    """Field of a point magnetic dipole in the filament's plane (seed §4: a permanent magnet).

    ``B(r) = (3 (m . u) u - m) / |r - r0|**3`` with ``u`` the unit vector from the dipole at
    ``position`` to ``r``, in magfil's field units (the prefactor ``mu0 / 4 pi`` and the
    dipole strength are absorbed into ``m``). The moment may oscillate like
    :class:`OscillatingField`: ``m(t) = m_static + m_oscillating sin(frequency t + phase)``.
    The end magnets then also feel the force ``grad(m . B)``.
    """

    position: tuple[float, float] = (-10.0, 0.0)
    m_static: tuple[float, float] = (500.0, 0.0)
    m_oscillating: tuple[float, float] = (0.0, -1000.0)
    frequency: float = 1.0
    phase: float = 0.0
    uniform: bool = False

    def moment(self, t: float) -> np.ndarray:
        s = math.sin(self.frequency * t + self.phase)
        return np.array(self.m_static) + s * np.array(self.m_oscillating)

    def _relative(self, points) -> tuple[np.ndarray, np.ndarray]:
        r = np.atleast_2d(np.asarray(points, dtype=float)) - np.array(self.position)
        dist = np.linalg.norm(r, axis=-1)
        if np.any(dist == 0):
            raise ValueError(f"the field of a point dipole is singular at its position {self.position}.")
        return r, dist

    def __call__(self, t: float, points) -> np.ndarray:
        """``B (P, 2)`` at ``points (P, 2)``."""
        m = self.moment(t)
        r, dist = self._relative(points)
        mr = r @ m
        return (3 * mr[:, None] * r / dist[:, None] ** 5) - m / dist[:, None] ** 3

    def gradient(self, t: float, points) -> np.ndarray:
        """``dB_i/dx_j`` at ``points``, shape ``(P, 2, 2)`` (symmetric: the field is curl-free).

        ``dB_i/dx_j = 3 (m_j r_i + m_i r_j + (m . r) delta_ij) / r**5 - 15 (m . r) r_i r_j / r**7``.
        """
        m = self.moment(t)
        r, dist = self._relative(points)
        mr = r @ m
        r5 = dist[:, None, None] ** 5
        r7 = dist[:, None, None] ** 7
        outer_mr = m[None, :, None] * r[:, None, :] + r[:, :, None] * m[None, None, :]
        eye = np.eye(2)[None]
        return (
            3 * (outer_mr + mr[:, None, None] * eye) / r5
            - 15 * mr[:, None, None] * r[:, :, None] * r[:, None, :] / r7
        )
