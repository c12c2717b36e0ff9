"""Frozen, validated parameter sets.

Every physical input of magfil is a field of a frozen dataclass that checks itself on
construction: a bad value raises :class:`ValueError` with one sentence naming the field,
the value and what is allowed. Nothing downstream re-validates.

All quantities are dimensionless as in the seed paper §2.3: lengths by the filament length
``L``, time by ``1/omega`` (the field period is ``2 pi``), forces by ``L**2 xi_perp omega``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import MISSING, asdict, dataclass, fields
from typing import Any, Literal

from .errors import InputError
from .groups import spring_constant
from .validation import (
    require_at_least,
    require_at_most,
    require_choice,
    require_in,
    require_int,
    require_json_value,
    require_known_keys,
    require_positive,
    require_real,
    require_rft_only,
    show,
)

Polarity = Literal["same", "opposite"]
POLARITIES = ("same", "opposite")
SOLVER_METHODS = ("cvode", "BDF", "Radau", "LSODA")
LINEAR_SOLVERS = ("auto", "dense", "banded")
# Supported ranges (docs/supported.md). Beyond them the model says nothing new - the
# filament is rigid (Sp -> 0), has no elasticity left (Sp -> oo) or is locked to the field
# (large Mn) - while the stiffness N / Sp**4 leaves the float range or CVODE grinds.
SPERM_NUMBER_RANGE = (0.1, 1e3)  # below 0.1, round-off in k = N / Sp**4 swamps D
MASON_NUMBER_MAX = 1e6
DRAG_RATIO_RANGE = (1e-3, 1e3)
MAX_LINKS = 2000  # 25 periods take ~5 s on the banded path, minutes on the dense one (docs/supported.md)
HEAD_RADIUS_MAX = 0.5  # a / L: a head as large as the filament is no longer a head
HYDRODYNAMICS = ("rft", "sbt")  # resistive force theory (seed eq. 1) or slender body (docs/hydrodynamics.md)
SLENDERNESS_RANGE = (1e-6, 0.1)  # a / L of the slender body: thicker than 1/10 is not slender
DEFAULT_SLENDERNESS = 0.01
# Fields added after the seed's, written by to_dict only when they differ from the seed's.
OPTIONAL_FIELDS = ("field", "head_radius", "left_head_radius", "hydrodynamics", "slenderness")
MAX_STEPS_LIMIT = 2**31 - 1  # CVODE stores max_num_steps in a C long; keep it portable


class _Frozen:
    """Shared helpers of the parameter dataclasses."""

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)  # type: ignore[call-overload]

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]):
        if not isinstance(data, Mapping):
            raise InputError(f"{cls.__name__} needs a mapping of field names, got {type(data).__name__}.")
        known = {f.name for f in fields(cls)}  # type: ignore[arg-type]
        unknown = sorted((k for k in data if k not in known), key=repr)
        if unknown:
            raise InputError(
                f"unknown {cls.__name__} key(s) {', '.join(map(repr, unknown))}; "
                f"allowed keys are {', '.join(sorted(known))}."
            )
        for f in fields(cls):  # type: ignore[arg-type]
            if f.name not in data and f.default is MISSING and f.default_factory is MISSING:
                raise InputError(f"{f.name} is required ({cls.__name__} has no default for it).")
        return cls(**data)

    def replace(self, **changes: Any):
        data = self.to_dict()
        data.update(changes)
        return type(self).from_dict(data)


def _frozen_value(value: Any) -> Any:
    """Lists as tuples, so that a spec is hashable like the params holding it."""
    return tuple(_frozen_value(v) for v in value) if isinstance(value, list) else value


def _json_value(value: Any) -> Any:
    return [_json_value(v) for v in value] if isinstance(value, tuple) else value


@dataclass(frozen=True)
class FieldSpec:
    """A field named by its registered kind and JSON parameters (:func:`magfil.model.fields.make_field`).

    ``FieldSpec("rotating", {"frequency": 2.0})`` or ``FieldSpec.of("rotating", frequency=2.0)``.
    Checked on construction by building the field once: an unknown kind or parameter, or a
    bad value, is an :class:`~magfil.errors.InputError`. Its dict form is
    ``{"kind": "rotating", "frequency": 2.0}``.
    """

    kind: str
    params: Any = ()

    def __post_init__(self) -> None:
        params = dict(self.params)
        require_known_keys(f"{self.kind!r} field parameter", [k for k in params if k == "kind"], ())
        frozen = tuple(
            sorted((k, _frozen_value(require_json_value(f"field.{k}", v))) for k, v in params.items())
        )
        object.__setattr__(self, "params", frozen)
        self.build()  # validates the kind, the parameter names and their values

    @classmethod
    def of(cls, kind: str, **params: Any) -> FieldSpec:
        return cls(kind, params)

    def build(self):
        """The field object."""
        from .model.fields import make_field

        return make_field(self.kind, **{k: _json_value(v) for k, v in self.params})

    def to_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, **{k: _json_value(v) for k, v in self.params}}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> FieldSpec:
        if isinstance(data, FieldSpec):
            return data
        if not isinstance(data, Mapping) or "kind" not in data:
            raise InputError(f"field must be a table with a 'kind' key, got {show(data)}.")
        return cls(data["kind"], {k: v for k, v in data.items() if k != "kind"})


@dataclass(frozen=True)
class FilamentParams(_Frozen):
    """The two-magnet filament of seed §2.

    Parameters
    ----------
    sperm_number
        ``Sp = L (xi_perp omega / A)**(1/4)`` in [0.1, 1e3]: viscous over elastic torques.
    mason_number
        ``Mn = (m0 + mL) b / (L**3 xi_perp omega)`` in [0, 1e6]: magnetic over viscous torques.
    m0_fraction
        ``M0 = m0 / (m0 + mL)`` in [0, 1]: share of the moment carried by the left end
        (``s = 0``). ``M0 = 0`` is the classic single magnet at the right end.
    polarity
        ``"same"``: both moments along the local tangent; ``"opposite"``: the left moment
        points against it.
    n_links
        Number of rigid links ``N`` in [2, 2000] (seed uses 100; see ``docs/supported.md``).
    drag_ratio
        ``gamma = xi_perp / xi_par`` in [1e-3, 1e3] (seed uses 2, the slender limit).
    field
        ``None`` (default): the seed's ``B = (1, sin t)``; else a :class:`FieldSpec` (or its
        dict, ``{"kind": "rotating", "frequency": 2.0}``). A spec equal to the seed's field
        is stored as ``None``, and ``to_dict`` leaves the key out when it is ``None``, so the
        seed's parameters keep their dict, JSON and sweep hash of before fields had names.
    head_radius, left_head_radius
        Radius ``a / L`` in [0, 0.5] of a spherical magnetic head at the right (left) end,
        carrying that end's moment (``magfil.model.heads``, ``docs/heads.md``); 0 (default)
        is the seed's point magnet. Left out of ``to_dict`` when 0, like ``field``.
    hydrodynamics
        ``"rft"`` (default, the seed's resistive force theory with ``drag_ratio``) or
        ``"sbt"``: the non-local slender body of :mod:`magfil.model.sbt`
        (``docs/hydrodynamics.md``); ``drag_ratio`` and the heads are RFT's only.
    slenderness
        Radius over length ``a / L`` in [1e-6, 0.1] of the slender body (default 0.01);
        ``Sp`` and ``Mn`` then use the ``xi_perp`` of that slenderness (``docs/model.md``).
        Both are left out of ``to_dict`` at their defaults.

    Examples
    --------
    >>> FilamentParams(sperm_number=2.5).n_links
    100
    """

    sperm_number: float
    mason_number: float = 1.0
    m0_fraction: float = 0.0
    polarity: Polarity = "same"
    n_links: int = 100
    drag_ratio: float = 2.0
    field: FieldSpec | None = None
    head_radius: float = 0.0
    left_head_radius: float = 0.0
    hydrodynamics: str = "rft"
    slenderness: float = DEFAULT_SLENDERNESS

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        require_choice("hydrodynamics", self.hydrodynamics, HYDRODYNAMICS)
        set_(self, "slenderness", require_in("slenderness", self.slenderness, SLENDERNESS_RANGE))
        if self.hydrodynamics == "sbt":
            # links no shorter than half the blob sqrt(e) a (magfil.model.sbt.max_links)
            n_max = int(1.0 / (0.5 * math.sqrt(math.e) * self.slenderness))
            if isinstance(self.n_links, int) and self.n_links > n_max:
                raise InputError(
                    f"n_links = {self.n_links} is too many for hydrodynamics='sbt' at slenderness "
                    f"{show(self.slenderness)}: at most {n_max} (links shorter than the filament's radius "
                    "are below slender-body theory's resolution and make its mobility singular)."
                )
            require_rft_only("drag_ratio", self.drag_ratio, 2.0)
            require_rft_only("head_radius", self.head_radius, 0.0)
            require_rft_only("left_head_radius", self.left_head_radius, 0.0)
        for name in ("head_radius", "left_head_radius"):
            radius = require_at_least(name, getattr(self, name), 0.0)
            set_(self, name, require_at_most(name, radius, HEAD_RADIUS_MAX))
        if self.field is not None:
            spec = FieldSpec.from_dict(self.field)
            from .model.fields import PAPER_FIELD

            set_(self, "field", None if spec.build() == PAPER_FIELD else spec)
        set_(self, "sperm_number", require_in("sperm_number", self.sperm_number, SPERM_NUMBER_RANGE))
        mn = require_real("mason_number", self.mason_number)
        if mn < 0:
            raise InputError(f"mason_number must be >= 0, got {show(mn)}.")
        set_(self, "mason_number", require_at_most("mason_number", mn, MASON_NUMBER_MAX))
        m0 = require_real("m0_fraction", self.m0_fraction)
        if not 0.0 <= m0 <= 1.0:
            raise InputError(f"m0_fraction must lie in [0, 1], got {show(m0)}.")
        set_(self, "m0_fraction", m0)
        require_choice("polarity", self.polarity, POLARITIES)
        set_(self, "n_links", require_int("n_links", self.n_links, 2, MAX_LINKS))
        set_(self, "drag_ratio", require_in("drag_ratio", self.drag_ratio, DRAG_RATIO_RANGE))

    def built_field(self):
        """The field as a model piece (:mod:`magfil.model.fields`): ``field`` built, or the
        seed's :data:`~magfil.model.fields.PAPER_FIELD` where it is ``None``."""
        from .model.fields import PAPER_FIELD

        return PAPER_FIELD if self.field is None else self.field.build()

    def to_dict(self) -> dict[str, Any]:
        """Plain fields; ``field`` and the heads only when they are not the seed's (see the
        class docstring): the seed's parameters keep the dict (and sweep hash) they had."""
        data = {f.name: getattr(self, f.name) for f in fields(self) if f.name not in OPTIONAL_FIELDS}
        if self.field is not None:
            data["field"] = self.field.to_dict()
        for name in ("head_radius", "left_head_radius"):
            if getattr(self, name) != 0.0:
                data[name] = getattr(self, name)
        if self.hydrodynamics != "rft":
            data["hydrodynamics"] = self.hydrodynamics
        if self.slenderness != DEFAULT_SLENDERNESS:
            data["slenderness"] = self.slenderness
        return data

    @property
    def spring_constant(self) -> float:
        """Dimensionless joint stiffness ``k = A N / L`` -> ``N / Sp**4`` (seed §2.1)."""
        return spring_constant(self.sperm_number, self.n_links)

    @property
    def left_moment(self) -> float:
        """Signed left-end moment ``+-Mn M0`` along ``t_1`` (seed §2.2)."""
        sign = 1.0 if self.polarity == "same" else -1.0
        return sign * self.mason_number * self.m0_fraction

    @property
    def right_moment(self) -> float:
        """Right-end moment ``Mn (1 - M0)`` along ``t_N`` (seed §2.2)."""
        return self.mason_number * (1.0 - self.m0_fraction)


@dataclass(frozen=True)
class SolverOptions(_Frozen):
    """How the stiff ODE is integrated.

    ``method="cvode"`` (SUNDIALS CVODE, variable-order BDF, analytic dense Jacobian) is the
    default; ``"BDF"``, ``"Radau"`` and ``"LSODA"`` use :func:`scipy.integrate.solve_ivp`.
    The defaults keep the displacement per cycle within 1e-5 of its tolerance limit at the
    seed's parameters (see ``docs/convergence.md``).

    Parameters
    ----------
    rtol, atol
        Relative and absolute tolerances, each in (0, 1).
    method
        ``"cvode"``, ``"BDF"``, ``"Radau"`` or ``"LSODA"``.
    max_steps
        CVODE's cap on internal steps between two output times, in [1, 2**31 - 1]
        (scipy's engines have no such cap).
    max_wall_seconds
        ``None`` (no limit) or a wall-time budget > 0 in seconds for one integration, for
        every engine; past it :func:`magfil.integrate.integrate` raises
        :class:`~magfil.errors.SolverError`. It is checked at every right-hand-side and
        Jacobian evaluation, so it overruns by at most one evaluation or one
        linear-system factorisation.
    linear_solver
        How CVODE solves its Newton systems: ``"dense"`` (LU of the dense ``(N+2)**2``
        Jacobian, ``O(N**3)``), ``"banded"`` (the balance equations as a banded system,
        ``O(N)``; the seed's pieces only) or ``"auto"`` (banded where available from
        ``N + 2 >= magfil.integrate.BANDED_FROM_SIZE``, else dense). Omitted from
        :meth:`to_dict` when ``"auto"``, so older records keep their form.
    """

    rtol: float = 1e-7
    atol: float = 1e-7
    method: str = "cvode"
    max_steps: int = 2_000_000
    max_wall_seconds: float | None = None
    linear_solver: str = "auto"

    def __post_init__(self) -> None:
        require_choice("linear_solver", self.linear_solver, LINEAR_SOLVERS)
        for name in ("rtol", "atol"):
            value = require_positive(name, getattr(self, name))
            if value >= 1:
                raise InputError(f"{name} must lie in (0, 1), got {show(value)}.")
            object.__setattr__(self, name, value)
        require_choice("method", self.method, SOLVER_METHODS)
        object.__setattr__(self, "max_steps", require_int("max_steps", self.max_steps, 1, MAX_STEPS_LIMIT))
        if self.max_wall_seconds is not None:
            budget = require_positive("max_wall_seconds", self.max_wall_seconds)
            object.__setattr__(self, "max_wall_seconds", budget)

    def to_dict(self) -> dict[str, Any]:
        data = asdict(self)
        if data["linear_solver"] == "auto":  # the default: keep the dict (and sweep hashes) as before
            del data["linear_solver"]
        return data
