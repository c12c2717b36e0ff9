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
        """Torque on each link ``(N,)``: ``m x B`` on the two end links.

        In a non-uniform field the right magnet's force (at node N) is carried to link N's
        left node, where :meth:`forces` puts it, together with its moment
        ``l t_N x F`` added here.
        """
        _, theta = geometry.unpack(y)
        b_left, b_right = self._end_fields(t, y, field)
        tau = np.zeros(theta.shape[0])
        for row, strength, (bx, by) in ((0, self.left, b_left), (-1, self.right, b_right)):
            th = float(theta[row])
            # m x B with m = strength (cos th, sin th): strength (cos th By - sin th Bx)
            tau[row] += strength * (math.cos(th) * by - math.sin(th) * bx)
        if not getattr(field, "uniform", False):
            fx, fy = self._gradient_forces(t, y, field)[1]
            th = float(theta[-1])
            tau[-1] += (math.cos(th) * fy - math.sin(th) * fx) / theta.shape[0]
        return tau

    def _gradient_forces(self, t, y, field) -> np.ndarray:
        """``F = grad(m . B)`` on the left and the right magnet, ``(2, 2)``.

        ``F_j = sum_i m_i dB_i/dx_j``; needs ``field.gradient(t, points) -> (P, 2, 2)``
        with ``[p, i, j] = dB_i/dx_j``.
        """
        _, theta = geometry.unpack(y)
        grad = field.gradient(t, geometry.nodes(y)[[0, -1]])
        m = np.array(
            [
                self.left * np.array([math.cos(theta[0]), math.sin(theta[0])]),
                self.right * np.array([math.cos(theta[-1]), math.sin(theta[-1])]),
            ]
        )
        return np.einsum("pi,pij->pj", m, grad)

    def forces(self, t, y, field) -> np.ndarray:
        """Force on each link ``(N, 2)`` at its left node: zero in a uniform field.

        The left magnet sits at node 0 (link 1's left node); the right one at node N,
        carried to link N's left node (its moment is in :meth:`torques`).
        """
        _, theta = geometry.unpack(y)
        f = np.zeros((theta.shape[0], 2))
        if getattr(field, "uniform", False):
            return f
        F = self._gradient_forces(t, y, field)
        f[0] += F[0]
        f[-1] += F[1]
        return f

    def torque_jacobian(self, t, y, field) -> np.ndarray:
        """``d tau / d state``, ``(N, N + 2)``: analytic in a uniform field, else differences."""
        _, theta = geometry.unpack(y)
        n = theta.shape[0]
        if not getattr(field, "uniform", False):
            return _central_differences(lambda z: self.torques(t, z, field), y)
        d = np.zeros((n, n + 2))
        b_left, b_right = self._end_fields(t, y, field)
        ends = ((0, 2, self.left, b_left), (n - 1, n + 1, self.right, b_right))
        for row, col, strength, (bx, by) in ends:
            th = theta[row]
            # d/dtheta [m (cos th By - sin th Bx)] = -m (sin th By + cos th Bx)
            d[row, col] += -strength * (np.sin(th) * by + np.cos(th) * bx)
        return d

    def force_jacobian(self, t, y, field) -> np.ndarray:
        """``d f / d state``, ``(N, 2, N + 2)``, by central differences (zero if uniform)."""
        n = geometry.unpack(y)[1].shape[0]
        if getattr(field, "uniform", False):
            return np.zeros((n, 2, n + 2))
        return _central_differences(lambda z: self.forces(t, z, field), y)


FD_STEP = 1e-7  # Relative step of the central differences of non-uniform-field loads.


def _central_differences(fun, y) -> np.ndarray:
    """``d fun / d y`` with shape ``fun(y).shape + (len(y),)``.

    Used for the loads of spatially varying fields only: each column costs one evaluation
    of the magnet loads (O(N) for the node positions), not of the right-hand side.
    """
    y = np.asarray(y, dtype=float)
    cols = []
    for j in range(y.size):
        h = FD_STEP * max(1.0, abs(y[j]))
        e = np.zeros_like(y)
        e[j] = h
        cols.append((fun(y + e) - fun(y - e)) / (2 * h))
    return np.stack(cols, axis=-1)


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
