"""Resistive force theory on straight links (seed eqs. 1, 3, 4): the one statement of its integrals.

The force density on a slender filament is ``f = -(xi_perp n n + xi_par t t) . u``
(seed eq. 1); dimensionless with ``xi_perp = 1`` and ``xi_par = 1 / gamma``. On a straight
link of length ``l`` whose left end moves with ``v`` and which turns at ``omega``, the
velocity is ``u(s) = v + s omega n`` and the integrals of eqs. 3-4 are exact:

    F   = -l R v - (l**2 / 2) xi_perp omega n                       (eq. 3)
    T   = -(l**2 / 2) xi_perp n . v - (l**3 / 3) xi_perp omega     (eq. 4, about the left end)

with ``R = xi_perp n n + xi_par t t``. In the link's generalised velocity ``q = (v, omega)``
this is ``(F, T) = -[[Rvv, Rvw], [Rvw^T, Rww]] q`` with the blocks of :func:`rft_link_blocks`
(``Rvv = l R``, ``Rvw = (l**2/2) xi_perp n``, ``Rww = (l**3/3) xi_perp``); the moments
``l**2/2`` and ``l**3/3`` are :func:`rft_moments` and ``l R`` is :func:`rft_translational`,
which the compiled kernels of :mod:`magfil.model.mobility` call too. :class:`ResistiveForceTheory` is the
:class:`~magfil.model.protocols.Hydrodynamics` built on them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numba import njit

from ..errors import InputError


@njit(cache=True)
def rft_moments(ell, xi_perp):
    """``(int_0^l s ds, int_0^l s**2 ds)`` times ``xi_perp``: the ``h2 = l**2 xi_perp / 2`` and
    ``h3 = l**3 xi_perp / 3`` of eqs. 3-4."""
    return 0.5 * ell * ell * xi_perp, ell * ell * ell * xi_perp / 3.0


@njit(cache=True)
def rft_translational(ell, xi_perp, xi_par, nx, ny, tx, ty):
    """``l R = l (xi_perp n n + xi_par t t)`` as ``(xx, xy, yy)``: ``int_0^l ds`` of eq. 3."""
    return (
        ell * (xi_perp * nx * nx + xi_par * tx * tx),
        ell * (xi_perp * nx * ny + xi_par * tx * ty),
        ell * (xi_perp * ny * ny + xi_par * ty * ty),
    )


def rft_link_blocks(theta, ell: float, xi_perp: float, xi_par: float) -> tuple[np.ndarray, ...]:
    """Resistance blocks of each link and their derivatives in the link's own angle.

    Returns ``Rvv (N, 2, 2)``, ``Rvw (N, 2)``, ``Rww (N,)``, ``dRvv``, ``dRvw``, ``dRww``
    (same shapes): ``dR/dtheta = l (xi_par - xi_perp)(n t + t n)`` and ``dn/dtheta = -t``.
    """
    theta = np.asarray(theta, dtype=float)
    t = np.stack([np.cos(theta), np.sin(theta)], axis=-1)
    n = np.stack([-np.sin(theta), np.cos(theta)], axis=-1)
    h2, h3 = rft_moments(ell, xi_perp)
    nt = n[:, :, None] * t[:, None, :]
    xx, xy, yy = rft_translational(
        ell, xi_perp, xi_par, n[:, 0].copy(), n[:, 1].copy(), t[:, 0].copy(), t[:, 1].copy()
    )
    Rvv = np.stack([np.stack([xx, xy], axis=-1), np.stack([xy, yy], axis=-1)], axis=-2)
    dRvv = ell * (xi_par - xi_perp) * (nt + nt.swapaxes(1, 2))
    Rww = np.full(theta.shape, h3)
    return Rvv, h2 * n, Rww, dRvv, -h2 * t, np.zeros(theta.shape)


def block_diagonal(Rvv, Rvw, Rww) -> np.ndarray:
    """The ``(3N, 3N)`` resistance of a local model from its link blocks."""
    n = Rww.shape[0]
    R = np.zeros((n, 3, n, 3))
    idx = np.arange(n)
    R[idx, :2, idx, :2] = Rvv
    R[idx, :2, idx, 2] = Rvw
    R[idx, 2, idx, :2] = Rvw
    R[idx, 2, idx, 2] = Rww
    return R.reshape(3 * n, 3 * n)


def link_loads(blocks, v, omega) -> tuple[np.ndarray, np.ndarray]:
    """Force ``(N, 2)`` and torque about the left node ``(N,)``: ``-(R q)`` per link."""
    Rvv, Rvw, Rww = blocks[:3]
    force = -(np.einsum("iab,ib->ia", Rvv, v) + Rvw * omega[:, None])
    torque = -(np.einsum("ia,ia->i", Rvw, v) + Rww * omega)
    return force, torque


def quadratic_dissipation(blocks, v, omega) -> np.ndarray:
    """``q . R q`` per link ``(N,)``: the viscous dissipation ``-int f . u ds >= 0``."""
    Rvv, Rvw, Rww = blocks[:3]
    return np.einsum("ia,iab,ib->i", v, Rvv, v) + 2 * omega * np.einsum("ia,ia->i", Rvw, v) + Rww * omega**2


@dataclass(frozen=True)
class ResistiveForceTheory:
    """Local anisotropic drag, ``xi_perp = 1`` and ``xi_par = 1 / drag_ratio``."""

    drag_ratio: float = 2.0
    local: ClassVar[bool] = True

    def __post_init__(self) -> None:
        if not (np.isfinite(self.drag_ratio) and self.drag_ratio > 0):
            raise InputError(f"drag_ratio must be a finite number > 0, got {self.drag_ratio!r}.")

    @property
    def xi_perp(self) -> float:
        return 1.0

    @property
    def xi_par(self) -> float:
        return 1.0 / self.drag_ratio

    def link_blocks(self, theta) -> tuple[np.ndarray, ...]:
        """:func:`rft_link_blocks` with links of length ``1 / N``."""
        return rft_link_blocks(theta, 1.0 / np.shape(theta)[0], self.xi_perp, self.xi_par)

    def resistance(self, theta) -> np.ndarray:
        """Block-diagonal ``(3N, 3N)`` resistance (see :class:`~magfil.model.protocols.Hydrodynamics`)."""
        return block_diagonal(*self.link_blocks(theta)[:3])

    def link_force_torque(self, theta, v, omega, ell=None):
        """Hydrodynamic force ``(N, 2)`` and torque about the left end ``(N,)`` per link.

        ``theta (N,)`` link angles, ``v (N, 2)`` left-end velocities, ``omega (N,)``;
        ``ell`` defaults to ``1 / N``.
        """
        ell = 1.0 / np.shape(theta)[0] if ell is None else ell
        blocks = rft_link_blocks(theta, ell, self.xi_perp, self.xi_par)
        return link_loads(blocks, np.asarray(v, float), np.asarray(omega, float))

    def link_dissipation(self, theta, v, omega, ell=None) -> np.ndarray:
        """Viscous dissipation ``-int f . u ds >= 0`` per link ``(N,)``, integrated exactly:
        ``l v.R.v + l**2 omega xi_perp (n.v) + l**3 omega**2 xi_perp / 3``."""
        ell = 1.0 / np.shape(theta)[0] if ell is None else ell
        blocks = rft_link_blocks(theta, ell, self.xi_perp, self.xi_par)
        return quadratic_dissipation(blocks, np.asarray(v, float), np.asarray(omega, float))
