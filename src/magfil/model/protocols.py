"""What each swappable piece of :class:`~magfil.model.filament.FilamentModel` must provide.

Four extension points, each a runtime-checkable :class:`typing.Protocol`; a piece that
lacks a member is refused when the model is built, by :func:`check_piece`, with one
message naming everything missing (never probed later with ``getattr``). Shapes use
``N`` links and the state layout of :mod:`magfil.model.geometry` (length ``N + 2``).

* :class:`Field` - ``B(t, x)`` (:mod:`magfil.model.fields`).
* :class:`LoadSource` - torques on links and forces at nodes with their *exact* Jacobians
  (:mod:`magfil.model.actuation`); a source without a Jacobian is refused, not
  differentiated silently.
* :class:`EndCondition` - what holds the left end ``s = 0`` (free, heaved, pinned);
  :class:`ClampedEndCondition` also prescribes the first link's angle (clamped).
* :class:`Hydrodynamics` - the resistance the balance solve needs
  (:mod:`magfil.model.drag`, :mod:`magfil.model.heads`). See ``docs/extending.md`` for how
  a non-local (slender-body) mobility fits.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np

from ..validation import require_missing


@runtime_checkable
class Field(Protocol):
    """``B(t, x)`` and its space derivatives; a uniform field also gives ``value(t)``."""

    uniform: bool

    def __call__(self, t: float, points) -> np.ndarray:
        """``B`` at ``points (P, 2)``: ``(P, 2)``."""

    def gradient(self, t: float, points) -> np.ndarray:
        """``[p, i, j] = dB_i/dx_j``, ``(P, 2, 2)``."""

    def hessian(self, t: float, points) -> np.ndarray:
        """``[p, i, j, k] = d2B_i/dx_j dx_k``, ``(P, 2, 2, 2)``."""


@runtime_checkable
class UniformFieldProtocol(Field, Protocol):
    """A field with ``uniform = True`` must also give its one value."""

    def value(self, t: float) -> tuple[float, float]:
        """``(Bx, By)`` at time ``t``."""


@runtime_checkable
class LoadSource(Protocol):
    """External loads on the links and their exact derivatives with respect to the state.

    Forces act at each link's left node (their moment about it belongs in ``torques``).
    """

    def torques(self, t: float, y, field: Field) -> np.ndarray:
        """Torque on each link ``(N,)``."""

    def forces(self, t: float, y, field: Field) -> np.ndarray:
        """Force on each link at its left node ``(N, 2)``."""

    def torque_jacobian(self, t: float, y, field: Field) -> np.ndarray:
        """``d torques / d y``, ``(N, N + 2)``."""

    def force_jacobian(self, t: float, y, field: Field) -> np.ndarray:
        """``d forces / d y``, ``(N, 2, N + 2)``."""


@runtime_checkable
class EndCondition(Protocol):
    """The left end: ``left_velocity(t)`` is ``None`` (free: no external force, seed eq. 5)
    or the prescribed velocity ``(2,)`` of node 0 (the reaction force is whatever the
    constraint needs, Appendix A)."""

    def left_velocity(self, t: float) -> np.ndarray | None:
        """``None`` or ``(2,)``."""


@runtime_checkable
class ClampedEndCondition(EndCondition, Protocol):
    """A left end that also prescribes the first link's angle (a clamp, held or driven).

    ``left_velocity(t)`` must then be a velocity (a clamp holds the end); the clamp's
    reaction is a force on node 0 and a torque on link 1, whatever the constraints need.
    ``left_angle(t)`` is the angle the state starts from and follows.
    """

    def left_angular_velocity(self, t: float) -> float:
        """``d theta_1 / dt`` at ``t``."""

    def left_angle(self, t: float) -> float:
        """``theta_1`` at ``t``."""


@runtime_checkable
class Hydrodynamics(Protocol):
    """Viscous resistance of the links, in the generalised velocities of the links.

    Each link ``i`` moves with the velocity ``v_i`` of its left node and the angular
    velocity ``omega_i``: ``q = (v_1x, v_1y, omega_1, ..., omega_N)`` per link, ``(3N,)``.
    ``resistance(theta)`` is the symmetric positive matrix ``(3N, 3N)`` with
    ``(F_i, T_i) = -R q`` (force and torque about the left node on each link); the dense
    balance solve needs nothing else, so a non-local model (slender-body theory) is one
    class giving a full ``R``. A *local* model (``local = True``: link ``i``'s load depends
    on link ``i`` only) gives its ``3 x 3`` blocks and their derivatives with respect to
    its own angle, ``link_blocks(theta)``, and gets the ``O(N)`` recursion of
    :mod:`magfil.model.mobility`.
    """

    local: bool

    def resistance(self, theta) -> np.ndarray:
        """``(3N, 3N)``."""

    def link_blocks(self, theta) -> tuple[np.ndarray, ...]:
        """``(Rvv (N, 2, 2), Rvw (N, 2), Rww (N,))`` and their ``d/dtheta_i``, six arrays."""

    def link_dissipation(self, theta, v, omega) -> np.ndarray:
        """``q . R q`` per link ``(N,)`` (local) or its share (non-local), ``>= 0``."""


@runtime_checkable
class ChoosesNewtonMatrix(Hydrodynamics, Protocol):
    """A non-local hydrodynamics that names the stiff integrator's Newton matrix.

    ``newton`` is ``"frozen"`` (the applied loads differentiated through the mobility at
    the current shape; the model then calls ``frozen_jacobian``), ``"local"`` (the exact
    Jacobian of the local RFT counterpart) or ``"difference"`` (central differences, the
    default of any hydrodynamics that does not choose).
    """

    newton: str

    def frozen_jacobian(self, theta, tau, dtau, left_velocity, force, dforce) -> np.ndarray:
        """``(N + 2, N + 2)``: ``d(v_1, omega)/dy`` with the mobility held at ``theta``."""


def _members(protocol: type) -> list[str]:
    """Names a protocol requires: its annotated attributes and its methods, bases included."""
    names: list[str] = []
    for klass in reversed(protocol.__mro__):
        if klass in (object, Protocol, Any) or not getattr(klass, "_is_protocol", False):
            continue
        for name in (*getattr(klass, "__annotations__", {}), *vars(klass)):
            public = not name.startswith("_") or name == "__call__"
            if public and name not in names and name != "_is_protocol":
                names.append(name)
    return names


def missing_members(piece: Any, protocol: type) -> list[str]:
    """Members of ``protocol`` that ``piece`` lacks (or has as a non-callable where a
    method is required)."""
    missing = []
    for name in _members(protocol):
        declared = next((vars(k)[name] for k in protocol.__mro__ if name in vars(k)), None)
        if not hasattr(piece, name):
            missing.append(name)
        elif callable(declared) and not callable(getattr(piece, name)):
            missing.append(f"{name} (not callable)")
    return missing


def check_piece(piece: Any, protocol: type, role: str) -> None:
    """Raise :class:`~magfil.errors.InputError` naming every member ``piece`` lacks."""
    require_missing(role, piece, missing_members(piece, protocol))
