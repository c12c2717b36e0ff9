"""The multi-link filament: state -> velocities (seed §2.1-2.2).

:class:`FilamentModel` combines separate, swappable pieces, each typed by a protocol of
:mod:`~magfil.model.protocols` and checked when the model is built: the hydrodynamics
(:mod:`~magfil.model.drag`, :mod:`~magfil.model.heads`), the springs
(:mod:`~magfil.model.elastic`), a field (:mod:`~magfil.model.fields`), load sources such as
magnets and a left-end condition (:mod:`~magfil.model.actuation`). It knows nothing about
time integration: it offers ``rhs(t, y)`` and ``jacobian(t, y)`` on the state layout of
:mod:`~magfil.model.geometry`.

Which balance solve runs is chosen once, from the hydrodynamics: exactly
:class:`~magfil.model.drag.ResistiveForceTheory` - the seed's compiled kernels; another
local model (heads) - the same recursion on its link blocks; a non-local one - its own
``mobility_solve`` if it has one (the slender body of :mod:`~magfil.model.sbt`) or the dense
solve on its resistance matrix, with the Newton matrix it names (``newton``) or central
differences (``docs/extending.md``, ``docs/hydrodynamics.md``).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from dataclasses import field as dc_field

import numpy as np

from ..params import FilamentParams
from ..validation import require_zero_gradient
from . import elastic, geometry, kernels, mobility
from .actuation import EndMagnets, FreeEnd, PointMoments
from .drag import ResistiveForceTheory, link_loads
from .fields import PAPER_FIELD, uniform_values
from .protocols import (
    ChoosesNewtonMatrix,
    ClampedEndCondition,
    EndCondition,
    Field,
    Hydrodynamics,
    LoadSource,
    UniformFieldProtocol,
    check_piece,
)

_NO_VELOCITY = np.zeros(2)
FD_STEP = 1e-7  # Relative step of the difference Jacobian of a non-local hydrodynamics.
# Points and times where a field that declares itself uniform must have a zero gradient.
UNIFORM_PROBES = np.array([[0.0, 0.0], [1.0, 0.5], [-3.0, 2.0]])
UNIFORM_PROBE_TIMES = (0.0, 1.0)


def _declares_uniform(field) -> bool:
    """Only to pick the protocol to check against (a missing ``uniform`` is reported then)."""
    return bool(getattr(field, "uniform", False))


def _declares_clamp(end) -> bool:
    """Only to pick the protocol to check an end against: one that prescribes an angle
    (or a rate) means to be a clamp, and must then give both (checked)."""
    return hasattr(end, "left_angular_velocity") or hasattr(end, "left_angle")


def elastic_jacobian(n_links: int, k: float) -> np.ndarray:
    """``d tau_springs / d y``, ``(N, N + 2)`` (no dependence on the position)."""
    d = np.zeros((n_links, n_links + 2))
    d[:, 2:] = elastic.joint_torque_derivative(n_links, k)
    return d


@dataclass(frozen=True)
class FusedPieces:
    """Arguments of the fused kernels (:mod:`magfil.model.kernels`): RFT coefficients and
    the point moments as ``links (K,)`` (0-based) and ``strengths (K,)``."""

    xi_perp: float
    xi_par: float
    links: np.ndarray
    strengths: np.ndarray


_MOMENT_METHODS = ("torques", "torque_jacobian", "forces", "force_jacobian")


def _fused_pieces(model) -> FusedPieces | None:
    """:class:`FusedPieces` of ``model`` if its pieces are the seed's kinds, else ``None``."""
    if model._solver != "rft" or not model._forces_vanish or not hasattr(model.field, "value"):
        return None
    links, strengths = [], []
    for source in model.sources:
        own = all(getattr(type(source), m) is getattr(PointMoments, m) for m in _MOMENT_METHODS)
        if not own:  # a subclass with its own loads: only the general path knows them
            return None
        for mom in source.moments(model.n_links):
            links.append(mom.link % model.n_links)
            strengths.append(float(mom.strength))
    return FusedPieces(
        float(model.drag.xi_perp),
        float(model.drag.xi_par),
        np.array(links, dtype=np.int64),
        np.array(strengths, dtype=float),
    )


@dataclass(frozen=True)
class FilamentModel:
    """A filament of ``n_links`` links with ``spring_constant`` joints.

    Build the seed's system with :meth:`from_params`; assemble other systems (a heaving
    end, no field, other fields) from the pieces directly.
    """

    n_links: int
    spring_constant: float
    drag: Hydrodynamics = dc_field(default_factory=ResistiveForceTheory)
    field: Field = PAPER_FIELD
    sources: Sequence[LoadSource] = ()
    left_end: EndCondition = dc_field(default_factory=FreeEnd)

    def __post_init__(self) -> None:
        object.__setattr__(self, "sources", tuple(self.sources))
        check_piece(self.drag, Hydrodynamics, "hydrodynamics")
        check_piece(self.field, UniformFieldProtocol if _declares_uniform(self.field) else Field, "field")
        if _declares_uniform(self.field):
            # else the magnet forces the model skips for uniform fields would be dropped silently
            gradients = [self.field.gradient(t, UNIFORM_PROBES) for t in UNIFORM_PROBE_TIMES]
            require_zero_gradient(type(self.field).__name__, gradients)
        for source in self.sources:
            check_piece(source, LoadSource, "load source")
        clamped = _declares_clamp(self.left_end)
        check_piece(self.left_end, ClampedEndCondition if clamped else EndCondition, "end condition")
        if clamped:
            solver = "clamped"  # dense solve with the clamp's two constraints, any hydrodynamics
        elif type(self.drag) is ResistiveForceTheory:
            solver = "rft"  # the seed's filament: its own kernels, bit for bit
        elif self.drag.local:
            solver = "blocks"
        else:
            solver = "dense"
        object.__setattr__(self, "_solver", solver)
        # Moments feel no force in a uniform field; other sources (a body force) may.
        vanish = bool(self.field.uniform) and all(isinstance(s, PointMoments) for s in self.sources)
        object.__setattr__(self, "_forces_vanish", vanish)

    @classmethod
    def from_params(cls, params: FilamentParams) -> FilamentModel:
        """The two-magnet filament of seed §2 in ``params``' field (default the seed's,
        ``B = (1, sin t)``), with its heads if it has any (:func:`~magfil.model.heads.headed_model`)."""
        if params.head_radius or params.left_head_radius:
            from .heads import headed_model

            return headed_model(params, right=params.head_radius, left=params.left_head_radius)
        magnets = EndMagnets(left=params.left_moment, right=params.right_moment)
        if params.hydrodynamics == "sbt":
            from .sbt import SlenderBody

            drag = SlenderBody(params.slenderness)
        else:
            drag = ResistiveForceTheory(params.drag_ratio)
        return cls(
            n_links=params.n_links,
            spring_constant=params.spring_constant,
            drag=drag,
            field=params.built_field(),
            sources=(magnets,),
        )

    # ------------------------------------------------------------------ applied loads
    def _sum_of_sources(self, method: str, shape: tuple, t: float, y) -> np.ndarray:
        """Sum of ``source.<method>(t, y, field)`` over the sources (all have it: checked)."""
        total = np.zeros(shape)
        for source in self.sources:
            total += getattr(source, method)(t, y, self.field)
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

        Skipped (zero) when every source is a set of magnetic moments and the field is
        uniform: it is on the hot path. Any other source is always asked.
        """
        if self._forces_vanish:
            return np.zeros((self.n_links, 2))
        return self._sum_of_sources("forces", (self.n_links, 2), t, y)

    def source_force_jacobian(self, t: float, y) -> np.ndarray:
        """``d f / d y`` of :meth:`source_forces`, shape ``(N, 2, N + 2)``."""
        shape = (self.n_links, 2, self.n_links + 2)
        if self._forces_vanish:
            return np.zeros(shape)
        return self._sum_of_sources("force_jacobian", shape, t, y)

    def _left(self, t: float):
        v0 = self.left_end.left_velocity(t)
        return (False, _NO_VELOCITY) if v0 is None else (True, np.asarray(v0, dtype=float))

    # --------------------------------------------------------------------- dynamics
    def rhs(self, t: float, y) -> np.ndarray:
        """``dy/dt`` by the ``O(N)`` mobility solve (compiled; springs added in the kernel)."""
        y = np.asarray(y, dtype=float)
        if self._solver != "rft":
            return self._rhs_general(t, y)
        out = np.empty(self.n_links + 2)
        if self.fused is not None:
            self.rhs_into(t, y, out)
            return out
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

    @property
    def fused(self) -> FusedPieces | None:
        """The seed's pieces as compiled-kernel arguments, or ``None`` if the model has others.

        Set when the drag is exactly RFT, the field is uniform and every source is a set of
        point moments with :class:`~magfil.model.actuation.PointMoments`' own load methods:
        then :meth:`rhs_into` and :meth:`jacobian_into` are one compiled call each
        (:mod:`magfil.model.kernels`). Other models keep the general path.
        """
        cached = self.__dict__.get("_fused_cache", False)
        if cached is False:
            cached = _fused_pieces(self)
            object.__setattr__(self, "_fused_cache", cached)
        return cached

    def rhs_into(self, t: float, y: np.ndarray, out: np.ndarray) -> bool:
        """Write ``dy/dt`` into ``out (N + 2,)``; ``False`` if it is not finite.

        ``y`` must be a float array; one compiled call for the seed's pieces (:attr:`fused`).
        """
        fused = self.fused
        if fused is None:
            out[:] = self.rhs(t, y)
            return bool(np.isfinite(out).all())
        return kernels.seed_rhs(y, *self._seed_arguments(t, fused), out)

    def _seed_arguments(self, t: float, fused) -> tuple:
        """The fused kernels' arguments between the state and the output, at time ``t``."""
        bx, by = self.field.value(t)
        v0 = self.left_end.left_velocity(t)
        return (
            self.spring_constant,
            fused.xi_perp,
            fused.xi_par,
            fused.links,
            fused.strengths,
            float(bx),
            float(by),
            v0 is not None,
            _NO_VELOCITY if v0 is None else np.asarray(v0, dtype=float),
        )

    def jacobian_into(self, t: float, y: np.ndarray, J: np.ndarray) -> None:
        """Write :meth:`jacobian` into ``J (N + 2, N + 2)``."""
        fused = self.fused
        if fused is None:
            J[:, :] = self.jacobian(t, y)
            return
        kernels.seed_jacobian(y, *self._seed_arguments(t, fused), J)

    def banded_newton(self):
        """An ``O(N)`` solver of the Newton systems ``(I - gamma J) x = r``
        (:class:`~magfil.model.banded.BandedNewton`), or ``None`` without the seed's pieces."""
        if self.fused is None:
            return None
        from .banded import BandedNewton

        return BandedNewton(self)

    def midpoint_velocities(self, times, states) -> np.ndarray:
        """Velocity ``(T, 2)`` of the centreline point ``s = 1/2`` at states ``(T, N + 2)``.

        ``u(1/2) = v_1 + l sum_{i < N/2} omega_i n_i`` (the chain, seed eq. 2), plus half a
        link of the middle link for odd ``N``; one compiled call for the seed's pieces.
        """
        times = np.asarray(times, dtype=float)
        states = np.ascontiguousarray(states, dtype=float)
        fused = self.fused
        if fused is None:
            rates = np.array([self.rhs(t, y) for t, y in zip(times, states, strict=True)])
            v1, omega = geometry.unpack(rates)
            normal = geometry.normals(geometry.unpack(states)[1])
            half, odd = divmod(self.n_links, 2)
            u = v1 + np.einsum("ti,tik->tk", omega[:, :half], normal[:, :half]) / self.n_links
            if odd:
                u += 0.5 / self.n_links * omega[:, half, None] * normal[:, half]
            return u
        b = uniform_values(self.field, times)
        if type(self.left_end) is FreeEnd:
            prescribed, v0 = np.zeros(times.size, dtype=bool), np.zeros((times.size, 2))
        else:
            lefts = [self.left_end.left_velocity(t) for t in times]
            prescribed = np.array([v is not None for v in lefts], dtype=bool)
            v0 = np.array([_NO_VELOCITY if v is None else v for v in lefts], dtype=float).reshape(-1, 2)
        out = np.empty((times.size, 2))
        kernels.midpoint_velocities(
            states,
            self.spring_constant,
            fused.xi_perp,
            fused.xi_par,
            fused.links,
            fused.strengths,
            b,
            prescribed,
            v0,
            out,
        )
        return out

    def _mobility_problem(self, t: float, y) -> tuple:
        """Arguments of the public mobility solvers at ``(t, y)``: angles, drag, all applied
        torques, the left-end condition and the external forces."""
        _, theta = geometry.unpack(y)
        rft = self._solver == "rft"  # only RFT has the two coefficients the RFT solvers take
        return (
            theta,
            self.drag.xi_perp if rft else None,
            self.drag.xi_par if rft else None,
            self.applied_torques(t, y),
            self.left_end.left_velocity(t),
            self.source_forces(t, y),
        )

    def rhs_dense(self, t: float, y) -> np.ndarray:
        """``dy/dt`` by the dense reference formulation of seed eqs. 5-7 (any hydrodynamics)."""
        if self._solver == "rft":
            v1, omega = mobility.dense_velocities(*self._mobility_problem(t, y))
        else:
            theta, _, _, tau, left, force = self._mobility_problem(t, y)
            v1, omega = mobility.resistance_velocities(
                theta, self.drag.resistance(theta), tau, left, force, self._clamp_rate(t)
            )
        return geometry.pack(v1, omega)

    def _clamp_rate(self, t: float):
        """The clamp's prescribed ``omega_1``, or ``None`` when the left end is not clamped."""
        return self.left_end.left_angular_velocity(t) if self._solver == "clamped" else None

    def _rhs_general(self, t: float, y) -> np.ndarray:
        if self._solver == "clamped":
            return self.rhs_dense(t, y)
        theta, _, _, tau, left, force = self._mobility_problem(t, y)
        if self._solver == "dense":
            # A non-local model may solve the balance itself (the slender body does, without
            # inverting its mobility); else the reference solve on its resistance matrix.
            solve = getattr(self.drag, "mobility_solve", None)
            if solve is None:
                return self.rhs_dense(t, y)
            v1, omega, _ = solve(theta, tau, left, force)
            return geometry.pack(v1, omega)
        v1, omega, _ = mobility.block_velocities(theta, self.drag.link_blocks(theta), tau, left, force)
        return geometry.pack(v1, omega)

    def _local_counterpart(self) -> FilamentModel:
        """This model with RFT of the non-local model's ``drag_ratio`` (its Newton matrix)."""
        model = self.__dict__.get("_local_model")
        if model is None:
            model = dataclasses.replace(self, drag=ResistiveForceTheory(self.drag.drag_ratio))
            object.__setattr__(self, "_local_model", model)
        return model

    def _jacobian_general(self, t: float, y) -> np.ndarray:
        if self._solver in ("dense", "clamped"):
            # The Newton matrix a non-local hydrodynamics asks for (docs/hydrodynamics.md):
            # "frozen" - the applied loads differentiated through the mobility at this shape
            # (the stiffness is elastic, seed eq. 8); "local" - the exact Jacobian of RFT
            # with the same slenderness; else central differences, 2 (N + 2) right-hand sides.
            # A clamp has no Newton matrix of its own here yet: central differences.
            chooses = self._solver == "dense" and isinstance(self.drag, ChoosesNewtonMatrix)
            newton = self.drag.newton if chooses else "difference"
            if newton == "frozen":
                theta, _, _, tau, left, force = self._mobility_problem(t, y)
                dtau = elastic_jacobian(self.n_links, self.spring_constant)
                dtau += self.source_torque_jacobian(t, y)
                dforce = self.source_force_jacobian(t, y)
                return self.drag.frozen_jacobian(theta, tau, dtau, left, force, dforce)
            if newton == "local":
                return self._local_counterpart().jacobian(t, y)
            cols = []
            for j in range(y.size):
                h = FD_STEP * max(1.0, abs(y[j]))
                e = np.zeros_like(y)
                e[j] = h
                cols.append((self._rhs_general(t, y + e) - self._rhs_general(t, y - e)) / (2 * h))
            return np.stack(cols, axis=-1)
        theta, _, _, tau, left, force = self._mobility_problem(t, y)
        dtau = elastic_jacobian(self.n_links, self.spring_constant) + self.source_torque_jacobian(t, y)
        return mobility.block_jacobian(
            theta,
            self.drag.link_blocks(theta),
            tau,
            dtau,
            left,
            force,
            self.source_force_jacobian(t, y),
        )

    def jacobian(self, t: float, y) -> np.ndarray:
        """``d(dy/dt)/dy``, ``(N + 2, N + 2)``: exact in ``O(N**2)`` for local hydrodynamics
        (RFT, heads); for a non-local one the Newton matrix it asks for (the slender body's
        "frozen" one by default, docs/hydrodynamics.md); central differences for a clamp."""
        y = np.asarray(y, dtype=float)
        if self._solver != "rft":
            return self._jacobian_general(t, y)
        J = np.empty((self.n_links + 2, self.n_links + 2))
        if self.fused is not None:
            self.jacobian_into(t, y, J)
            return J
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
        _, _, _, tau, left, force = problem
        if self._solver == "rft":
            v1, omega, lam = mobility.fast_velocities(*problem)
        elif self._solver == "blocks":
            v1, omega, lam = mobility.block_velocities(theta, self.drag.link_blocks(theta), tau, left, force)
        else:
            v1, omega, lam = *geometry.unpack(self.rhs_dense(t, y)), None
        ell = 1.0 / self.n_links
        vel = np.zeros((self.n_links + 1, 2))
        vel[0] = v1
        vel[1:] = v1 + np.cumsum(ell * omega[:, None] * geometry.normals(theta), axis=0)
        if lam is None:  # only the external force on node 0 (the reaction) is known here
            lam = np.zeros((self.n_links + 1, 2))
            lam[0] = -(self._link_loads(theta, vel[:-1], omega)[0].sum(axis=0) + force.sum(axis=0))
        return vel, omega, lam

    def _link_loads(self, theta, v, omega):
        """Hydrodynamic force ``(N, 2)`` and torque about the left node ``(N,)`` per link."""
        if self.drag.local:
            return link_loads(self.drag.link_blocks(theta), v, omega)
        q = np.concatenate([v, omega[:, None]], axis=1).ravel()
        loads = -(self.drag.resistance(theta) @ q).reshape(-1, 3)
        return loads[:, :2], loads[:, 2]

    def clamp_reaction(self, t: float, y) -> tuple[np.ndarray, float]:
        """Force ``(2,)`` on node 0 and torque on link 1 that a clamped left end applies.

        The torque is what the total torque balance about ``x_1`` (seed eq. 6), which the
        clamp's angle constraint replaced, lacks: minus the hydrodynamic, applied and
        external-force torques about ``x_1`` of the whole filament.
        """
        if self._solver != "clamped":
            raise ValueError("clamp_reaction needs a clamped left end (ClampedEnd)")
        vel, omega, lam = self.state_velocities(t, y)
        return lam[0], self._clamp_torque(t, y, vel, omega)

    def _clamp_torque(self, t: float, y, vel, omega) -> float:
        """The clamp's torque on link 1 at ``(t, y)`` with the node velocities ``vel`` and
        angular velocities ``omega`` of :meth:`state_velocities` already solved for."""
        _, theta = geometry.unpack(y)
        force_h, torque_h = self._link_loads(theta, vel[:-1], omega)
        f = self.source_forces(t, y)
        x = geometry.nodes(y)[:-1]
        x = x - x[0]  # left nodes relative to x_1, (N, 2)
        total = force_h + f
        moment = torque_h.sum() + self.applied_torques(t, y).sum()
        moment += float(np.sum(x[:, 0] * total[:, 1] - x[:, 1] * total[:, 0]))
        return -float(moment)

    def hydrodynamic_force(self, t: float, y) -> np.ndarray:
        """Total hydrodynamic force on the filament (and heads) ``int f^h ds``, shape ``(2,)``."""
        _, theta = geometry.unpack(y)
        vel, omega, _ = self.state_velocities(t, y)
        f, _ = self._link_loads(theta, vel[:-1], omega)
        return f.sum(axis=0)

    def power_balance(self, t: float, y) -> dict[str, float]:
        """Power of the sources, viscous dissipation and elastic energy rate at ``(t, y)``."""
        _, theta = geometry.unpack(y)
        vel, omega, lam = self.state_velocities(t, y)
        source_tau = self.source_torques(t, y)
        input_power = float(source_tau @ omega)
        # external forces act at the left node of their link
        input_power += float(np.sum(self.source_forces(t, y) * vel[:-1]))
        # A prescribed end does work through its reaction force on node 0.
        input_power += float(lam[0] @ vel[0])
        if self._solver == "clamped":  # and the clamp through its torque on link 1
            input_power += self._clamp_torque(t, y, vel, omega) * float(omega[0])
        dissipation = float(self.drag.link_dissipation(theta, vel[:-1], omega).sum())
        energy_rate = float(self.spring_constant * np.diff(theta) @ np.diff(omega))
        return {"input": input_power, "dissipation": dissipation, "elastic_rate": energy_rate}
