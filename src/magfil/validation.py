"""The one home of magfil's input rules.

Every check of a user-supplied value - in the parameter dataclasses, the CLI, sweep configs,
the heaved filament, movies - calls these functions, so a rule reads the same everywhere and
a bad value always raises :class:`~magfil.errors.InputError` (a :class:`ValueError`) with
one sentence naming the value and what is allowed.
"""

from __future__ import annotations

import math
import numbers
from typing import Any

from .errors import InputError

# The fewest periods a run may have: one cycle of transient, one measured (seed §3.1 uses 25).
MIN_PERIODS = 2
# The fewest output samples per period: the mode criterion averages over the last cycle's
# samples (D does not depend on them, see magfil.simulation).
MIN_SAMPLES_PER_PERIOD = 4


def show(value: Any) -> str:
    """``repr(value)`` short enough for a one-line message (huge ints cannot even be printed)."""
    if isinstance(value, int) and value.bit_length() > 128:
        return f"an integer of {value.bit_length()} bits"
    text = repr(value)
    return text if len(text) <= 80 else text[:76] + "..."


def require_real(name: str, value: Any) -> float:
    # numbers.Real admits numpy floats and ints; bool is an int but never a magnitude.
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise InputError(f"{name} must be a real number, got {show(value)}.")
    try:
        value = float(value)
    except OverflowError:  # an int beyond the float range
        raise InputError(f"{name} must be finite, got {show(value)}.") from None
    if not math.isfinite(value):
        raise InputError(f"{name} must be finite, got {show(value)}.")
    return value


def require_positive(name: str, value: Any) -> float:
    value = require_real(name, value)
    if value <= 0:
        raise InputError(f"{name} must be > 0, got {show(value)}.")
    return value


def require_at_most(name: str, value: float, maximum: float) -> float:
    if value > maximum:
        raise InputError(f"{name} must be <= {maximum:g} (see docs/supported.md), got {show(value)}.")
    return value


def require_in(name: str, value: Any, bounds: tuple[float, float]) -> float:
    """A real in ``[lo, hi]`` with ``lo > 0``; non-positive values get the plain ``> 0`` message."""
    value = require_positive(name, value)
    lo, hi = bounds
    if not lo <= value <= hi:
        raise InputError(f"{name} must lie in [{lo:g}, {hi:g}] (see docs/supported.md), got {show(value)}.")
    return value


def require_int(name: str, value: Any, minimum: int, maximum: int | None = None) -> int:
    """``value`` as an ``int`` in ``[minimum, maximum]``; integral floats (``3.0``) pass."""
    allowed = f"an integer >= {minimum}" if maximum is None else f"an integer in [{minimum}, {maximum}]"
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        else:
            raise InputError(f"{name} must be {allowed}, got {show(value)}.")
    value = int(value)
    if value < minimum or (maximum is not None and value > maximum):
        raise InputError(f"{name} must be {allowed}, got {show(value)}.")
    return value


def require_choice(name: str, value: Any, choices: tuple[str, ...]) -> str:
    # isinstance first: ``array in tuple`` would raise an ambiguous-truth error instead.
    if not isinstance(value, str) or value not in choices:
        if len(choices) == 2:
            allowed = f"{choices[0]!r} or {choices[1]!r}"
        else:
            allowed = f"one of {', '.join(choices)}"
        raise InputError(f"{name} must be {allowed}, got {show(value)}.")
    return value


def require_periods(value: Any) -> int:
    """Field periods of a run: an integer >= ``MIN_PERIODS``."""
    return require_int("periods", value, MIN_PERIODS)


def require_samples(value: Any) -> int:
    """Output samples per period: an integer >= ``MIN_SAMPLES_PER_PERIOD``."""
    return require_int("samples_per_period", value, MIN_SAMPLES_PER_PERIOD)


def require_count(name: str, value: Any, minimum: int) -> int:
    """A count (frames, periods shown, workers): an integer >= ``minimum``."""
    return require_int(name, value, minimum)
