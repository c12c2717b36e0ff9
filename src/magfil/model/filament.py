"""The multi-link filament: state -> velocities (seed §2.1-2.2).

:class:`FilamentModel` combines separate, swappable pieces: a drag law
(:mod:`~magfil.model.drag`), the springs (:mod:`~magfil.model.elastic`), a field
(:mod:`~magfil.model.fields`), torque sources such as end magnets and a left-end condition
(:mod:`~magfil.model.actuation`). It knows nothing about time integration: it offers
``rhs(t, y)`` and ``jacobian(t, y)`` on the state layout of :mod:`~magfil.model.geometry`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from dataclasses import field as dc_field

import numpy as np

from ..params import FilamentParams
from . import elastic, geometry, mobility
from .actuation import EndMagnets, FreeEnd
from .drag import ResistiveForceTheory
from .fields import OscillatingField

_NO_VELOCITY = np.zeros(2)


@dataclass(frozen=True)
class FilamentModel:
    """A filament of ``n_links`` links with ``spring_constant`` joints.

    Build the seed's system with :meth:`from_params`; assemble other systems (a heaving
    end, no field, other fields) from the pieces directly.
    """

    n_links: int
    spring_constant: float
    drag: ResistiveForceTheory = dc_field(default_factory=ResistiveForceTheory)
    field: object = dc_field(default_factory=OscillatingField)
    sources: Sequence[object] = ()
    left_end: object = dc_field(default_factory=FreeEnd)

    @classmethod
    def from_params(cls, params: FilamentParams) -> FilamentModel:
        """The two-magnet filament of seed §2 in the field ``B = (1, sin t)``."""
        magnets = EndMagnets(left=params.left_moment, right=params.right_moment)
        return cls(
            n_links=params.n_links,
            spring_constant=params.spring_constant,
            drag=ResistiveForceTheory(params.drag_ratio),
            field=OscillatingField(),
            sources=(magnets,),
        )

    # ------------------------------------------------------------------ applied loads
    def _sum_of_sources(self, method: str, shape: tuple, t: float, y) -> np.ndarray:
        """Sum of ``source.<method>(t, y, field)`` over the sources that have it."""
        total = np.zeros(shape)
        for source in self.sources:
            load = getattr(source, method, None)
            if load is not None:
                total += load(t, y, self.field)
        return total

    def source_torques(self, t: float, y) -> np.ndarray:
        """Torque of the sources (magnets...) on each link ``(N,)``, springs excluded."""
        return self._sum_of_sources("torques", (self.n_links,), t, y)

    def applied_torques(self, t: float, y) -> np.ndarray:
        """Elastic plus source torque on each link ``(N,)``."""
        _, theta = geometry.unpack(y)
        return elastic.joint_torques(theta, self.spring_constant) + self.source_torques(t, y)

    def source_torque_jacobian(self, t: float, y) -> np.ndarray:
        """``d tau / d y`` of :meth:`source_torques`, shape ``(N, N + 2)``."""
        return self._sum_of_sources("torque_jacobian", (self.n_links, self.n_links + 2), t, y)

    def source_forces(self, t: float, y) -> np.ndarray:
        """External force of the sources on each link ``(N, 2)``, at the link's left node.

        Zero in a uniform field (skipped there: it is on the hot path).
        """
        if getattr(self.field, "uniform", False):
            return np.zeros((self.n_links, 2))
        return self._sum_of_sources("forces", (self.n_links, 2), t, y)

    def source_force_jacobian(self, t: float, y) -> np.ndarray:
        """``d f / d y`` of :meth:`source_forces`, shape ``(N, 2, N + 2)``."""
        shape = (self.n_links, 2, self.n_links + 2)
        if getattr(self.field, "uniform", False):
            return np.zeros(shape)
        return self._sum_of_sources("force_jacobian", shape, t, y)

    def _left(self, t: float):
        v0 = self.left_end.left_velocity(t)
        return (False, _NO_VELOCITY) if v0 is None else (True, np.asarray(v0, dtype=float))

    # --------------------------------------------------------------------- dynamics
    def rhs(self, t: float, y) -> np.ndarray:
        """``dy/dt`` by the ``O(N)`` mobility solve (compiled; springs added in the kernel)."""
        y = np.asarray(y, dtype=float)
        out = np.empty(self.n_links + 2)
        prescribed, v0 = self._left(t)
        mobility._fast_rhs(
            geometry.unpack(y)[1],
            self.spring_constant,
            self.drag.xi_perp,
            self.drag.xi_par,
            self.source_torques(t, y),
            self.source_forces(t, y),
            prescribed,
            v0,
            out,
        )
        return out

    def _mobility_problem(self, t: float, y) -> tuple:
        """Arguments of the public mobility solvers at ``(t, y)``: angles, drag, all applied
        torques, the left-end condition and the external forces."""
        _, theta = geometry.unpack(y)
        return (
            theta,
            self.drag.xi_perp,
            self.drag.xi_par,
            self.applied_torques(t, y),
            self.left_end.left_velocity(t),
            self.source_forces(t, y),
        )

    def rhs_dense(self, t: float, y) -> np.ndarray:
        """``dy/dt`` by the dense reference formulation of seed eqs. 5-7."""
        v1, omega = mobility.dense_velocities(*self._mobility_problem(t, y))
        return geometry.pack(v1, omega)

    def jacobian(self, t: float, y) -> np.ndarray:
        """Exact ``d(dy/dt)/dy``, ``(N + 2, N + 2)``, in ``O(N**2)``."""
        y = np.asarray(y, dtype=float)
        J = np.empty((self.n_links + 2, self.n_links + 2))
        prescribed, v0 = self._left(t)
        mobility._fast_rhs_jacobian(
            geometry.unpack(y)[1],
            self.spring_constant,
            self.drag.xi_perp,
            self.drag.xi_par,
            self.source_torques(t, y),
            self.source_forces(t, y),
            self.source_torque_jacobian(t, y),
            self.source_force_jacobian(t, y),
            prescribed,
            v0,
            J,
        )
        return J

    # ------------------------------------------------------------------ diagnostics
    def state_velocities(self, t: float, y):
        """Node velocities ``(N+1, 2)``, ``omega (N,)`` and joint forces ``(N+1, 2)``."""
        problem = self._mobility_problem(t, y)
        theta = problem[0]
        v1, omega, lam = mobility.fast_velocities(*problem)
        ell = 1.0 / self.n_links
        vel = np.zeros((self.n_links + 1, 2))
        vel[0] = v1
        vel[1:] = v1 + np.cumsum(ell * omega[:, None] * geometry.normals(theta), axis=0)
        return vel, omega, lam

    def hydrodynamic_force(self, t: float, y) -> np.ndarray:
        """Total RFT force on the filament ``int f^h ds``, shape ``(2,)``."""
        _, theta = geometry.unpack(y)
        vel, omega, _ = self.state_velocities(t, y)
        f, _ = self.drag.link_force_torque(theta, vel[:-1], omega, 1.0 / self.n_links)
        return f.sum(axis=0)

    def power_balance(self, t: float, y) -> dict[str, float]:
        """Power of the sources, viscous dissipation and elastic energy rate at ``(t, y)``."""
        _, theta = geometry.unpack(y)
        vel, omega, lam = self.state_velocities(t, y)
        ell = 1.0 / self.n_links
        source_tau = self.source_torques(t, y)
        input_power = float(source_tau @ omega)
        # external forces act at the left node of their link
        input_power += float(np.sum(self.source_forces(t, y) * vel[:-1]))
        # A prescribed end does work through its reaction force on node 0.
        input_power += float(lam[0] @ vel[0])
        dissipation = float(self.drag.link_dissipation(theta, vel[:-1], omega, ell).sum())
        energy_rate = float(self.spring_constant * np.diff(theta) @ np.diff(omega))
        return {"input": input_power, "dissipation": dissipation, "elastic_rate": energy_rate}
