"""How the filament is driven: end magnets (seed §2.2) and a prescribed end (Appendix A).

Two kinds of pieces live here:

* torque sources, with ``torques(t, y, field) -> (N,)`` and
  ``torque_jacobian(t, y, field) -> (N, N + 2)`` (derivative with respect to the state
  ``y``, see :mod:`magfil.model.geometry` for its layout);
* end conditions for the left end ``s = 0``: :class:`FreeEnd` (no external force, seed
  eq. 5) or :class:`HeavingEnd` (its velocity is prescribed and the reaction force is
  whatever the constraint needs, Appendix A). Their ``left_velocity(t)`` returns ``None``
  for a free end or the prescribed ``(2,)`` velocity.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import geometry


@dataclass(frozen=True)
class EndMagnets:
    """Point moments along the end tangents: ``m_0 = left t_1`` and ``m_L = right t_N``.

    Signed strengths in units of ``(m0 + mL)`` times ``Mn``; a negative ``left`` is the
    opposite polarity. The torques ``T = m x B`` (seed §2.2) act on the end links; with
    ``B = (1, sin t)`` they read ``T_L = right (cos theta_N sin t - sin theta_N)``.
    """

    left: float
    right: float

    def _end_fields(self, t, y, field):
        """Field at the left and the right magnet, two ``(Bx, By)`` pairs."""
        if getattr(field, "uniform", False):
            b = field.value(t)  # evaluated once: it is the same at both ends
            return b, b
        b = field(t, geometry.nodes(y)[[0, -1]])
        return b[0], b[1]

    def torques(self, t, y, field) -> np.ndarray:
        """Torque on each link ``(N,)``: ``m x B`` on the two end links."""
        _, theta = geometry.unpack(y)
        b_left, b_right = self._end_fields(t, y, field)
        tau = np.zeros(theta.shape[0])
        for row, strength, (bx, by) in ((0, self.left, b_left), (-1, self.right, b_right)):
            th = float(theta[row])
            # m x B with m = strength (cos th, sin th): strength (cos th By - sin th Bx)
            tau[row] += strength * (math.cos(th) * by - math.sin(th) * bx)
        return tau

    def torque_jacobian(self, t, y, field) -> np.ndarray:
        """``d tau / d state``, ``(N, N + 2)`` (uniform fields only)."""
        _, theta = geometry.unpack(y)
        n = theta.shape[0]
        d = np.zeros((n, n + 2))
        if not getattr(field, "uniform", False):
            raise NotImplementedError(
                "EndMagnets.torque_jacobian supports uniform fields only; a spatially varying "
                "field needs the position derivatives of B."
            )
        b_left, b_right = self._end_fields(t, y, field)
        ends = ((0, 2, self.left, b_left), (n - 1, n + 1, self.right, b_right))
        for row, col, strength, (bx, by) in ends:
            th = theta[row]
            # d/dtheta [m (cos th By - sin th Bx)] = -m (sin th By + cos th Bx)
            d[row, col] += -strength * (np.sin(th) * by + np.cos(th) * bx)
        return d


@dataclass(frozen=True)
class FreeEnd:
    """The left end is free: no external force acts on the filament (seed eq. 5)."""

    def left_velocity(self, t: float):
        return None


@dataclass(frozen=True)
class HeavingEnd:
    """Left end moved as ``y(0, t) = amplitude sin t`` with ``x(0)`` held, angle free.

    The pivot-driven filament of the seed's Appendix A (``amplitude`` is its epsilon).
    """

    amplitude: float = 0.1
    frequency: float = 1.0

    def left_velocity(self, t: float) -> np.ndarray:
        return np.array([0.0, self.amplitude * self.frequency * np.cos(self.frequency * t)])

    def left_position(self, t: float) -> np.ndarray:
        return np.array([0.0, self.amplitude * np.sin(self.frequency * t)])
