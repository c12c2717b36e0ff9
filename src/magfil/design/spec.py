"""A physical filament and its field, :class:`Design`, and its groups along a frequency path.

:func:`design_from_inputs` reads the text inputs of ``magfil design`` (flags or a TOML
table, values with units) into a :class:`Design` of SI floats; :meth:`Design.groups` gives
``Sp``, ``Mn``, ``M0`` and ``gamma`` at each frequency (:mod:`magfil.design.physics`).
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError
from ..params import DRAG_RATIO_RANGE, MASON_NUMBER_MAX, POLARITIES, SPERM_NUMBER_RANGE
from ..validation import require_choice, require_int, show
from . import physics, units

GAMMA_SOURCES = ("slender", "paper")  # gamma from ln(L/a) (default) or the seed's gamma = 2
SPACINGS = ("log", "linear")
DEFAULT_POINTS = 12  # frequencies of a range
MAX_POINTS = 200  # frequencies of one design sweep
WEAK_MASON = 0.01  # Mn below this at every frequency: the magnets cannot bend or move the filament
# Inputs of a design, as TOML keys (flags are the same with dashes).
INPUT_KEYS = (
    "length",
    "radius",
    "modulus",
    "bending_stiffness",
    "viscosity",
    "drag",
    "moments",
    "magnet_volumes",
    "remanence",
    "polarity",
    "field",
    "freq",
    "points",
    "spacing",
    "gamma",
    "links",
    "periods",
)


@dataclass(frozen=True)
class Design:
    """A filament with end magnets in a viscous fluid and an oscillating field, in SI units.

    Parameters
    ----------
    length, radius
        ``L`` and ``a`` in m (``radius`` may be ``nan`` when ``drag`` and
        ``bending_stiffness`` are given directly).
    bending_stiffness
        ``A = E I`` in N m^2.
    xi_perp, xi_par
        Resistive coefficients in Pa s (from the viscosity by seed eq. 1, or given).
    moments
        ``(m0, mL)`` in A m^2, left (``s = 0``) and right end, both >= 0.
    polarity
        ``"same"`` or ``"opposite"`` (seed §2.2).
    field
        ``b`` in T: the field is ``b (e_x + sin(omega t) e_y)``.
    frequencies
        The field frequencies ``f`` in Hz (``omega = 2 pi f``).
    gamma_source
        ``"slender"``: ``gamma = xi_perp / xi_par`` of the filament (about 1.5 at
        ``L/a = 33``); ``"paper"``: the seed's ``gamma = 2`` (its ``L/a -> oo`` limit).
    viscosity
        ``mu`` in Pa s if given (``nan`` when the drag was given directly); for the record.
    """

    length: float
    radius: float
    bending_stiffness: float
    xi_perp: float
    xi_par: float
    moments: tuple[float, float]
    polarity: str
    field: float
    frequencies: tuple[float, ...]
    gamma_source: str = "slender"
    viscosity: float = math.nan

    def __post_init__(self) -> None:
        require_choice("polarity", self.polarity, POLARITIES)
        require_choice("gamma", self.gamma_source, GAMMA_SOURCES)
        if sum(self.moments) <= 0:
            raise InputError("moments: at least one end magnet needs a moment > 0.")
        if not self.frequencies:
            raise InputError("freq: give at least one frequency.")

    # ----------------------------------------------------------------- the groups
    @property
    def total_moment(self) -> float:
        return float(sum(self.moments))

    @property
    def m0_fraction(self) -> float:
        """``M0 = m0 / (m0 + mL)`` (seed §2.3)."""
        return self.moments[0] / self.total_moment

    @property
    def drag_ratio(self) -> float:
        """The ``gamma`` the simulations use (see ``gamma_source``)."""
        if self.gamma_source == "paper":
            return physics.PAPER_DRAG_RATIO
        return self.xi_perp / self.xi_par

    @property
    def omega(self) -> np.ndarray:
        return 2.0 * np.pi * np.asarray(self.frequencies, dtype=float)

    def sperm_numbers(self) -> np.ndarray:
        return np.array(
            [physics.sperm_number(self.length, self.xi_perp, w, self.bending_stiffness) for w in self.omega]
        )

    def mason_numbers(self) -> np.ndarray:
        return np.array(
            [
                physics.mason_number(self.total_moment, self.field, self.length, self.xi_perp, w)
                for w in self.omega
            ]
        )

    def check_supported(self) -> None:
        """Refuse groups outside what the model supports (``docs/supported.md``), naming the frequency."""
        lo, hi = SPERM_NUMBER_RANGE
        for f, sp, mn in zip(self.frequencies, self.sperm_numbers(), self.mason_numbers(), strict=True):
            if not lo <= sp <= hi:
                why = "the filament is practically rigid" if sp < lo else "elasticity no longer matters"
                raise InputError(
                    f"at f = {f:.4g} Hz the sperm number is Sp = {sp:.3g}, outside the supported "
                    f"[{lo:g}, {hi:g}] ({why}; docs/supported.md); change the frequency range or the filament."
                )
            if mn > MASON_NUMBER_MAX:
                raise InputError(
                    f"at f = {f:.4g} Hz the Mason number is Mn = {mn:.3g} > {MASON_NUMBER_MAX:g}."
                )
        glo, ghi = DRAG_RATIO_RANGE
        if not glo <= self.drag_ratio <= ghi:
            raise InputError(f"the drag ratio gamma = {self.drag_ratio:.3g} lies outside [{glo:g}, {ghi:g}].")

    @property
    def too_weak(self) -> bool:
        """``Mn < WEAK_MASON`` at every frequency: magnetic torques are negligible."""
        return bool(np.all(self.mason_numbers() < WEAK_MASON))

    def groups(self) -> list[dict[str, float]]:
        """One row per frequency: ``f`` (Hz), ``Sp``, ``Mn``, ``M0``, ``gamma``."""
        return [
            {
                "f": float(f),
                "Sp": float(sp),
                "Mn": float(mn),
                "M0": self.m0_fraction,
                "gamma": self.drag_ratio,
            }
            for f, sp, mn in zip(self.frequencies, self.sperm_numbers(), self.mason_numbers(), strict=True)
        ]

    # ----------------------------------------------------------------- variants
    def with_length(self, length: float, viscosity_known: bool = True) -> Design:
        """The same materials and magnets on a filament of another length.

        The drag coefficients follow ``ln(L/a)`` when the viscosity is known; given drag
        coefficients are kept. The bending stiffness ``A`` does not depend on ``L``.
        """
        xi = (self.xi_perp, self.xi_par)
        if math.isfinite(self.viscosity) and math.isfinite(self.radius):
            xi = physics.drag_coefficients(self.viscosity, length, self.radius)
        return replace(self, length=length, xi_perp=xi[0], xi_par=xi[1])

    def with_m0_fraction(self, m0_fraction: float) -> Design:
        """The same total moment shared as ``M0 : 1 - M0`` between the ends."""
        total = self.total_moment
        return replace(self, moments=(m0_fraction * total, (1.0 - m0_fraction) * total))

    def with_frequencies(self, frequencies) -> Design:
        return replace(self, frequencies=tuple(float(f) for f in frequencies))

    def to_dict(self) -> dict[str, Any]:
        """SI inputs and derived ``M0``, ``gamma`` (JSON-ready; ``nan`` -> ``None``)."""
        out = asdict(self)
        out["moments"] = list(self.moments)
        out["frequencies"] = list(self.frequencies)
        out["m0_fraction"] = self.m0_fraction
        out["drag_ratio"] = self.drag_ratio
        return {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in out.items()}


def frequency_path(lo: float, hi: float, points: int, spacing: str) -> tuple[float, ...]:
    """``points`` frequencies from ``lo`` to ``hi``, log or linearly spaced, rounded to 12 digits."""
    require_choice("spacing", spacing, SPACINGS)
    points = require_int("points", points, 1, MAX_POINTS)
    if lo == hi or points == 1:
        return (lo,) if lo == hi else (lo, hi)[:points]
    grid = np.geomspace(lo, hi, points) if spacing == "log" else np.linspace(lo, hi, points)
    return tuple(float(f"{f:.12g}") for f in grid)


def load_inputs(path: str | Path) -> dict[str, Any]:
    """The design inputs of a TOML file (keys ``INPUT_KEYS``; unknown keys are errors)."""
    path = Path(path)
    try:
        with path.open("rb") as fh:
            data = tomllib.load(fh)
    except FileNotFoundError:
        raise InputError(f"design file {path} does not exist.") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"design file {path} is not valid TOML: {exc}.") from None
    unknown = [k for k in data if k not in INPUT_KEYS]
    if unknown:
        raise InputError(f"unknown key {unknown[0]!r} in {path}; allowed keys are {', '.join(INPUT_KEYS)}.")
    return data


def _flag(key: str) -> str:
    return "--" + key.replace("_", "-")


def _one_of(inputs: Mapping[str, Any], *keys: str) -> str:
    given = [k for k in keys if inputs.get(k) is not None]
    names = " or ".join(_flag(k) for k in keys)
    if not given:
        raise InputError(f"{names} is required (a flag, or a key of the --config file).")
    if len(given) > 1:
        raise InputError(f"give one of {names}, not both.")
    return given[0]


def design_from_inputs(inputs: Mapping[str, Any]) -> Design:
    """A :class:`Design` from text inputs with units (``INPUT_KEYS``; ``None`` = not given).

    Examples
    --------
    >>> d = design_from_inputs({"length": "10mm", "radius": "0.3mm", "modulus": "3MPa",
    ...     "viscosity": "10Pa*s", "moments": "3.4e-4 A*m^2, 3.0e-3 A*m^2",
    ...     "polarity": "opposite", "field": "10mT", "freq": "1Hz"})
    >>> round(float(d.sperm_numbers()[0]), 3), round(float(d.mason_numbers()[0]), 3)
    (3.188, 0.169)
    """
    missing = [k for k in ("length", "field", "freq") if inputs.get(k) is None]
    if missing:
        raise InputError(f"{_flag(missing[0])} is required (a flag, or a key of the --config file).")
    length = units.positive("length", inputs["length"])
    radius = math.nan
    if inputs.get("radius") is not None:
        radius = units.positive("radius", inputs["radius"])
    source = _one_of(inputs, "viscosity", "drag")
    viscosity = math.nan
    if source == "viscosity":
        viscosity = units.positive("viscosity", inputs["viscosity"])
        if not math.isfinite(radius):
            raise InputError(
                "--radius is required to turn the viscosity into drag coefficients (seed eq. 1)."
            )
        if length / radius < physics.MIN_SLENDERNESS:
            raise InputError(
                f"length / radius = {length / radius:.3g}: resistive force theory (seed eq. 1) needs a "
                f"slender filament, L/a >= {physics.MIN_SLENDERNESS:g}."
            )
        xi_perp, xi_par = physics.drag_coefficients(viscosity, length, radius)
    else:
        xi_perp, xi_par = units.pair("drag", inputs["drag"])
        if xi_perp <= 0 or xi_par <= 0:
            raise InputError(
                f"drag coefficients 'xi_perp, xi_par' must both be > 0, got {show(inputs['drag'])}."
            )
    stiffness = _one_of(inputs, "modulus", "bending_stiffness")
    if stiffness == "modulus":
        if not math.isfinite(radius):
            raise InputError(
                "--radius is required to turn the modulus into a bending stiffness A = E pi a^4 / 4."
            )
        bending = units.positive("modulus", inputs["modulus"]) * physics.second_moment_of_area(radius)
    else:
        bending = units.positive("bending_stiffness", inputs["bending_stiffness"])
    if _one_of(inputs, "moments", "magnet_volumes") == "moments":
        moments = units.pair("moments", inputs["moments"])
    else:
        if inputs.get("remanence") is None:
            raise InputError("--remanence is required with --magnet-volumes (m = B_r V / mu_0).")
        remanence = units.positive("remanence", inputs["remanence"])
        moments = tuple(
            physics.magnet_moment(v, remanence)
            for v in units.pair("magnet_volumes", inputs["magnet_volumes"])
        )
    field = units.positive("field", inputs["field"])
    lo, hi = units.value_range("frequency", inputs["freq"])
    points = inputs.get("points")
    points = DEFAULT_POINTS if points is None else points
    freqs = frequency_path(lo, hi, points, inputs.get("spacing") or "log")
    return Design(
        length=length,
        radius=radius,
        bending_stiffness=bending,
        xi_perp=xi_perp,
        xi_par=xi_par,
        moments=moments,
        polarity=inputs.get("polarity") or "same",
        field=field,
        frequencies=freqs,
        gamma_source=inputs.get("gamma") or "slender",
        viscosity=viscosity,
    )
