"""Resistive force theory on straight links (seed eqs. 1, 3, 4).

The force density on a slender filament is ``f = -(xi_perp n n + xi_par t t) . u``
(seed eq. 1); dimensionless with ``xi_perp = 1`` and ``xi_par = 1 / gamma``. On a straight
link of length ``l`` whose left end moves with ``v`` and which turns at ``omega``, the
velocity is ``u(s) = v + s omega n`` and the integrals of eqs. 3-4 are exact:

    F   = -l R v - (l**2 / 2) xi_perp omega n                       (eq. 3)
    T   = -(l**2 / 2) xi_perp n . v - (l**3 / 3) xi_perp omega     (eq. 4, about the left end)

with ``R = xi_perp n n + xi_par t t``. A drag law is a small object holding its
coefficients; the mobility solvers read them. Non-local hydrodynamics (slender-body
theory) would be another class with its own mobility solver.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ResistiveForceTheory:
    """Local anisotropic drag, ``xi_perp = 1`` and ``xi_par = 1 / drag_ratio``."""

    drag_ratio: float = 2.0

    def __post_init__(self) -> None:
        if not (np.isfinite(self.drag_ratio) and self.drag_ratio > 0):
            raise ValueError(f"drag_ratio must be a finite number > 0, got {self.drag_ratio!r}.")

    @property
    def xi_perp(self) -> float:
        return 1.0

    @property
    def xi_par(self) -> float:
        return 1.0 / self.drag_ratio

    def link_force_torque(self, theta, v, omega, ell):
        """Hydrodynamic force ``(N, 2)`` and torque about the left end ``(N,)`` per link.

        ``theta (N,)`` link angles, ``v (N, 2)`` left-end velocities, ``omega (N,)``.
        """
        t = np.stack([np.cos(theta), np.sin(theta)], axis=-1)
        n = np.stack([-np.sin(theta), np.cos(theta)], axis=-1)
        vn = np.einsum("ij,ij->i", n, v)
        vt = np.einsum("ij,ij->i", t, v)
        force = -ell * (self.xi_perp * vn[:, None] * n + self.xi_par * vt[:, None] * t)
        force -= 0.5 * ell**2 * self.xi_perp * omega[:, None] * n
        torque = -self.xi_perp * (0.5 * ell**2 * vn + ell**3 / 3.0 * omega)
        return force, torque

    def link_dissipation(self, theta, v, omega, ell) -> np.ndarray:
        """Viscous dissipation ``-int f . u ds >= 0`` per link ``(N,)``, integrated exactly.

        A quadratic form in the link velocities, independent of the force formula above:
        ``l v.R.v + l**2 omega xi_perp (n.v) + l**3 omega**2 xi_perp / 3``.
        """
        t = np.stack([np.cos(theta), np.sin(theta)], axis=-1)
        n = np.stack([-np.sin(theta), np.cos(theta)], axis=-1)
        vn = np.einsum("ij,ij->i", n, v)
        vt = np.einsum("ij,ij->i", t, v)
        vrv = self.xi_perp * vn**2 + self.xi_par * vt**2
        return ell * vrv + ell**2 * self.xi_perp * omega * vn + ell**3 / 3.0 * self.xi_perp * omega**2
