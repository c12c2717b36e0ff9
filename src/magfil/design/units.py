"""Text with units -> SI floats, with :mod:`pint`; every failure is one :class:`InputError` line.

Each physical input has one expected dimension (``QUANTITIES``); a value with another
dimension, or a bare number, is refused with the unit it needs, for example
``viscosity needs a unit of Pa*s, got '3 m'.``
"""

from __future__ import annotations

import functools
import math
import re

from ..errors import InputError
from ..validation import show

# name -> (the unit shown to the user and used for the dimension check, SI unit returned)
QUANTITIES = {
    "length": ("m", "m"),
    "radius": ("m", "m"),
    "modulus": ("Pa", "Pa"),
    "bending_stiffness": ("N*m^2", "N*m^2"),
    "viscosity": ("Pa*s", "Pa*s"),
    "drag": ("Pa*s", "Pa*s"),  # force per length per velocity, N*s/m^2
    "moments": ("A*m^2", "A*m^2"),
    "magnet_volumes": ("m^3", "m^3"),
    "remanence": ("T", "T"),
    "field": ("T", "T"),
    "frequency": ("Hz", "Hz"),
    "speed": ("m/s", "m/s"),
}
_NUMBER = r"[0-9]*\.?[0-9]+(?:[eE][-+]?[0-9]+)?"
# "0.05-2Hz", "0.05 Hz - 2 Hz", "0.05..2 Hz", "0.05 to 2 Hz": two magnitudes, one unit at least.
_RANGE = re.compile(rf"^\s*({_NUMBER})\s*([^\d\s.-][^-]*?)?\s*(?:-|\.\.|\bto\b)\s*({_NUMBER}\s*.*?)\s*$")


@functools.cache
def registry():
    """The one :class:`pint.UnitRegistry` of magfil (built on first use: ~0.3 s)."""
    import pint

    return pint.UnitRegistry()


def quantity(name: str, text, unit: str | None = None) -> float:
    """``text`` (``"10mm"``, ``"3.4e-4 A*m^2"``) as a float in the SI unit of ``name``.

    ``unit`` overrides the expected unit (default ``QUANTITIES[name]``).
    """
    shown, si = QUANTITIES[name] if unit is None else (unit, unit)
    if isinstance(text, bool) or not isinstance(text, str):
        if isinstance(text, (int, float)):
            raise InputError(f"{name} needs a unit of {shown}, got the bare number {show(text)}.")
        raise InputError(
            f"{name} must be a quantity with a unit of {shown} such as '1 {shown}', got {show(text)}."
        )
    if name == "frequency" and "rad" in text:
        raise InputError(
            f"frequency needs a unit of Hz (cycles per second), got {text!r}; give f = omega / (2 pi)."
        )
    ureg = registry()
    try:
        q = ureg.Quantity(text.strip())
    except Exception:  # pint raises several kinds (undefined unit, syntax, tokenizer)
        raise InputError(
            f"{name} needs a unit of {shown}, got {text!r}, which is not a quantity pint can read."
        ) from None
    if not isinstance(q, ureg.Quantity):  # a bare number parses to a float
        q = ureg.Quantity(q)
    if q.dimensionless and not ureg.Quantity(1, si).dimensionless:
        raise InputError(f"{name} needs a unit of {shown}, got {text!r} (a bare number).")
    if q.dimensionality != ureg.Quantity(1, si).dimensionality:
        raise InputError(f"{name} needs a unit of {shown}, got {text!r}.")
    value = float(q.to(si).magnitude)
    if not math.isfinite(value):
        raise InputError(f"{name} must be finite, got {text!r}.")
    return value


def positive(name: str, text, unit: str | None = None) -> float:
    value = quantity(name, text, unit)
    if value <= 0:
        raise InputError(f"{name} must be > 0, got {text!r}.")
    return value


def pair(name: str, text) -> tuple[float, float]:
    """Two quantities, ``"3.4e-4 A*m^2, 3.0e-3 A*m^2"`` or a list of two strings (left, right)."""
    if isinstance(text, str):
        parts = [p for p in text.split(",")]
    elif isinstance(text, (list, tuple)):
        parts = list(text)
    else:
        raise InputError(f"{name} needs two quantities 'left, right', got {show(text)}.")
    if len(parts) != 2:
        raise InputError(f"{name} needs two quantities 'left, right' separated by a comma, got {show(text)}.")
    left, right = (quantity(name, p) for p in parts)
    if left < 0 or right < 0:
        raise InputError(f"{name} must both be >= 0 (the polarity sets the sign), got {show(text)}.")
    return left, right


def value_range(name: str, text) -> tuple[float, float]:
    """``"0.05-2Hz"`` (or one value ``"1Hz"``) as ``(lo, hi)`` in SI, ``0 < lo <= hi``."""
    if isinstance(text, str):
        m = _RANGE.match(text)
        if m:
            lo_num, lo_unit, hi_text = m.groups()
            hi = positive(name, hi_text)
            hi_unit = re.sub(rf"^{_NUMBER}\s*", "", hi_text.strip())
            lo = positive(name, f"{lo_num} {lo_unit or hi_unit}")
        else:
            lo = hi = positive(name, text)
    elif isinstance(text, (list, tuple)) and len(text) == 2:
        lo, hi = (positive(name, t) for t in text)
    else:
        raise InputError(f"{name} needs a value or a range such as '0.05-2 Hz', got {show(text)}.")
    if lo > hi:
        raise InputError(f"{name} range must run from low to high, got {text!r}.")
    return lo, hi
