"""Frozen, validated parameter sets.

Every physical input of magfil is a field of a frozen dataclass that checks itself on
construction: a bad value raises :class:`ValueError` with one sentence naming the field,
the value and what is allowed. Nothing downstream re-validates.

All quantities are dimensionless as in the seed paper §2.3: lengths by the filament length
``L``, time by ``1/omega`` (the field period is ``2 pi``), forces by ``L**2 xi_perp omega``.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields
from typing import Any, Literal

Polarity = Literal["same", "opposite"]
POLARITIES = ("same", "opposite")
SOLVER_METHODS = ("cvode", "BDF", "Radau", "LSODA")


def _require_real(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{name} must be a real number, got {value!r}.")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value!r}.")
    return value


def _require_positive(name: str, value: Any) -> float:
    value = _require_real(name, value)
    if value <= 0:
        raise ValueError(f"{name} must be > 0, got {value!r}.")
    return value


def _require_int(name: str, value: Any, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        else:
            raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}.")
    if value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}.")
    return int(value)


class _Frozen:
    """Shared helpers of the parameter dataclasses."""

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)  # type: ignore[call-overload]

    @classmethod
    def from_dict(cls, data: dict[str, Any]):
        known = {f.name for f in fields(cls)}  # type: ignore[arg-type]
        unknown = sorted(set(data) - known)
        if unknown:
            raise ValueError(
                f"unknown {cls.__name__} key(s) {', '.join(map(repr, unknown))}; "
                f"allowed keys are {', '.join(sorted(known))}."
            )
        return cls(**data)

    def replace(self, **changes: Any):
        data = self.to_dict()
        data.update(changes)
        return type(self).from_dict(data)


@dataclass(frozen=True)
class FilamentParams(_Frozen):
    """The two-magnet filament of seed §2.

    Parameters
    ----------
    sperm_number
        ``Sp = L (xi_perp omega / A)**(1/4)`` > 0: viscous over elastic torques.
    mason_number
        ``Mn = (m0 + mL) b / (L**3 xi_perp omega)`` >= 0: magnetic over viscous torques.
    m0_fraction
        ``M0 = m0 / (m0 + mL)`` in [0, 1]: share of the moment carried by the left end
        (``s = 0``). ``M0 = 0`` is the classic single magnet at the right end.
    polarity
        ``"same"``: both moments along the local tangent; ``"opposite"``: the left moment
        points against it.
    n_links
        Number of rigid links ``N`` >= 2 (seed uses 100).
    drag_ratio
        ``gamma = xi_perp / xi_par`` > 0 (seed uses 2, the slender limit).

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

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "sperm_number", _require_positive("sperm_number", self.sperm_number))
        mn = _require_real("mason_number", self.mason_number)
        if mn < 0:
            raise ValueError(f"mason_number must be >= 0, got {mn!r}.")
        set_(self, "mason_number", mn)
        m0 = _require_real("m0_fraction", self.m0_fraction)
        if not 0.0 <= m0 <= 1.0:
            raise ValueError(f"m0_fraction must lie in [0, 1], got {m0!r}.")
        set_(self, "m0_fraction", m0)
        if self.polarity not in POLARITIES:
            raise ValueError(f"polarity must be 'same' or 'opposite', got {self.polarity!r}.")
        set_(self, "n_links", _require_int("n_links", self.n_links, 2))
        set_(self, "drag_ratio", _require_positive("drag_ratio", self.drag_ratio))

    @property
    def spring_constant(self) -> float:
        """Dimensionless joint stiffness ``k = A N / L`` -> ``N / Sp**4`` (seed §2.1)."""
        return self.n_links / self.sperm_number**4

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
    """

    rtol: float = 1e-7
    atol: float = 1e-7
    method: str = "cvode"
    max_steps: int = 2_000_000

    def __post_init__(self) -> None:
        for name in ("rtol", "atol"):
            value = _require_positive(name, getattr(self, name))
            if value >= 1:
                raise ValueError(f"{name} must lie in (0, 1), got {value!r}.")
            object.__setattr__(self, name, value)
        if self.method not in SOLVER_METHODS:
            raise ValueError(f"method must be one of {', '.join(SOLVER_METHODS)}, got {self.method!r}.")
        object.__setattr__(self, "max_steps", _require_int("max_steps", self.max_steps, 1))
