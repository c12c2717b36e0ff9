"""A new load source in one file: a uniform body force g per unit length (e.g. sedimentation).

On link i (length l) the force l g acts at its midpoint: at the left node it is the force
l g plus the torque (l / 2) t_i x (l g) = (l**2 / 2)(cos th g_y - sin th g_x). Its exact
Jacobian: the forces do not depend on the state, the torque on link i depends on theta_i
only, d/dtheta_i = -(l**2 / 2)(sin th g_y + cos th g_x).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from magfil.model import geometry
from magfil.model.actuation import register_source
from magfil.validation import require_real_vector


@dataclass(frozen=True)
class BodyForce:
    """A uniform force per unit length ``g (2,)`` on the whole filament (any field)."""

    g: tuple[float, float] = (0.0, -1.0)

    def __post_init__(self) -> None:
        object.__setattr__(self, "g", require_real_vector("g", self.g))

    def torques(self, t, y, field) -> np.ndarray:  # (N,)
        theta = geometry.unpack(y)[1]
        ell = 1.0 / theta.size
        gx, gy = self.g
        return 0.5 * ell**2 * (np.cos(theta) * gy - np.sin(theta) * gx)

    def forces(self, t, y, field) -> np.ndarray:  # (N, 2), at each link's left node
        n = geometry.unpack(y)[1].size
        return np.tile(np.array(self.g) / n, (n, 1))

    def torque_jacobian(self, t, y, field) -> np.ndarray:  # (N, N + 2)
        theta = geometry.unpack(y)[1]
        n = theta.size
        gx, gy = self.g
        d = np.zeros((n, n + 2))
        d[np.arange(n), 2 + np.arange(n)] = -0.5 / n**2 * (np.sin(theta) * gy + np.cos(theta) * gx)
        return d

    def force_jacobian(self, t, y, field) -> np.ndarray:  # (N, 2, N + 2)
        n = geometry.unpack(y)[1].size
        return np.zeros((n, 2, n + 2))


register_source("body_force", BodyForce)
