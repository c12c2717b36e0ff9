"""The one home of magfil's input rules.

Every check of a user-supplied value - in the parameter dataclasses, the CLI, sweep configs,
the heaved filament, movies - calls these functions, so a rule reads the same everywhere and
a bad value always raises :class:`~magfil.errors.InputError` (a :class:`ValueError`) with
one sentence naming the value and what is allowed.
"""

from __future__ import annotations

import math
import numbers
from pathlib import Path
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


def require_output_file(name: str, value: Any) -> Path:
    """``value`` as a Path whose folder exists, made (with its parents) if it does not, so a
    run writes its result where the user asked or is refused before it computes anything."""
    path = Path(value)
    folder = path.parent
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(
            f"{name} {value}: cannot make its folder {folder} ({exc.strerror or exc})."
        ) from None
    if path.is_dir():
        raise InputError(f"{name} {value} is a folder; give a file name.")
    return path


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


def require_real_vector(name: str, value: Any, length: int = 2) -> tuple[float, ...]:
    """A sequence of ``length`` finite reals, as a tuple of floats (a field amplitude, a position)."""
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) != length:
        raise InputError(f"{name} must be a sequence of {length} real numbers, got {show(value)}.")
    return tuple(require_real(f"{name}[{i}]", v) for i, v in enumerate(value))


def require_real_sequence(name: str, value: Any) -> tuple[float, ...]:
    """A (possibly empty) sequence of finite reals, as a tuple of floats (Fourier coefficients)."""
    if isinstance(value, (str, bytes)) or not hasattr(value, "__iter__"):
        raise InputError(f"{name} must be a list of real numbers, got {show(value)}.")
    return tuple(require_real(f"{name}[{i}]", v) for i, v in enumerate(value))


def require_known_keys(what: str, keys, allowed) -> None:
    """Every key in ``keys`` is one of ``allowed``: unknown keys are errors, not warnings."""
    unknown = sorted((k for k in keys if k not in allowed), key=repr)
    if unknown:
        listed = ", ".join(sorted(allowed)) or "none"
        raise InputError(f"unknown {what} key(s) {', '.join(map(repr, unknown))}; allowed keys are {listed}.")


def require_missing(role: str, piece: Any, missing: list[str]) -> None:
    """Refuse an extension piece (field, load source, end condition, hydrodynamics) that
    lacks required members, naming all of them in one message."""
    if missing:
        raise InputError(
            f"{role} {type(piece).__name__} lacks {', '.join(missing)}, "
            f"which {'an' if role[0] in 'aeiou' else 'a'} {role} must provide (see docs/extending.md)."
        )


def require_json_value(name: str, value: Any) -> Any:
    """A value that JSON and TOML carry: a real, a string, a bool or a (nested) list of them.

    Tuples become lists, so that a value reads back as it was written.
    """
    if isinstance(value, (bool, str)):
        return value
    if isinstance(value, numbers.Real):
        return require_real(name, value)
    if isinstance(value, (list, tuple)):
        return [require_json_value(f"{name}[{i}]", v) for i, v in enumerate(value)]
    raise InputError(
        f"{name} must be a number, a string or a list of them (a value JSON can store), got {show(value)}; "
        "build the model with FilamentModel(field=...) for Python objects."
    )


def require_at_least(name: str, value: Any, minimum: float) -> float:
    """A real ``>= minimum`` (a head's radius, ``>= 0``)."""
    value = require_real(name, value)
    if value < minimum:
        raise InputError(f"{name} must be >= {minimum:g}, got {show(value)}.")
    return value


def require_above(name: str, value: Any, bound: float) -> float:
    """A real ``> bound`` (a slenderness ``L / a_f > 1``)."""
    value = require_real(name, value)
    if value <= bound:
        raise InputError(f"{name} must be > {bound:g}, got {show(value)}.")
    return value


def require_segment(start: Any, stop: Any) -> tuple[float, float]:
    """An arclength interval ``0 <= start < stop <= 1`` of the filament."""
    start, stop = require_real("start", start), require_real("stop", stop)
    if not 0.0 <= start < stop <= 1.0:
        raise InputError(f"a segment needs 0 <= start < stop <= 1, got [{show(start)}, {show(stop)}].")
    return start, stop


def require_link(link: int, n_links: int) -> int:
    """A link index of an ``n_links`` filament, 0-based or negative from the right end."""
    if not -n_links <= link < n_links:
        raise InputError(
            f"link {link} does not exist on a filament of {n_links} links (allowed {-n_links}..{n_links - 1})."
        )
    return link


def require_distinct(name: str, values) -> None:
    """No value of ``values`` repeats (one head per end)."""
    values = list(values)
    repeated = sorted({v for v in values if values.count(v) > 1})
    if repeated:
        raise InputError(f"{name} must be distinct, got {', '.join(map(repr, repeated))} more than once.")


def require_zero_gradient(field_name: str, gradients) -> None:
    """A field that declares ``uniform = True`` has a zero gradient at the probed points."""
    import numpy as np

    if any(np.any(np.asarray(g) != 0) for g in gradients):
        raise InputError(
            f"field {field_name} declares uniform = True but its gradient is not zero; "
            "a field that varies in space must say uniform = False."
        )


def require_rft_only(name: str, value: Any, default: float) -> None:
    """A parameter of resistive force theory left at its default under the slender body."""
    if value != default:
        raise InputError(
            f"{name} = {show(value)} applies to hydrodynamics='rft' only; with hydrodynamics='sbt' "
            f"leave it at {default:g} (the slender body takes its drag from the slenderness)."
        )
