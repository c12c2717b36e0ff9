"""External magnetic fields ``B(t, r)`` (seed §2.2) and the registry that names them.

A field (the :class:`~magfil.model.protocols.Field` protocol) gives, at positions
``points (P, 2)``:

* ``field(t, points) -> (P, 2)``, the dimensionless field ``B``;
* ``field.gradient(t, points) -> (P, 2, 2)`` with ``[p, i, j] = dB_i/dx_j``;
* ``field.hessian(t, points) -> (P, 2, 2, 2)`` with ``[p, i, j, k] = d2B_i/dx_j dx_k`` (the
  exact Jacobian of the magnet forces needs it);
* ``field.uniform``: ``True`` when ``B`` does not depend on position. A uniform field also
  gives ``field.value(t) -> (Bx, By)``, and the model then skips every position
  derivative; :class:`UniformField` derives the rest from ``value``.

Fields are named by :func:`make_field` (``make_field("rotating", frequency=2)``); the
paper's field is :data:`PAPER_FIELD`, ``make_field("oscillating")`` with its defaults, and
is the one place where ``B = (1, sin t)`` is written. A new field is one class plus one
:func:`register_field` line (``docs/extending.md``). How amplitudes and frequencies map to
``Mn`` and ``Sp``: :mod:`magfil.groups` and ``docs/model.md``.
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from numba import njit

from ..errors import ContactError
from ..validation import (
    require_known_keys,
    require_positive,
    require_real,
    require_real_sequence,
    require_real_vector,
)

# Default radius of a dipole field's magnet, in filament lengths: the filament must stay outside.
DIPOLE_RADIUS = 0.1


class UniformField:
    """Base of the fields that do not depend on position: subclasses define ``value(t)``."""

    uniform: ClassVar[bool] = True

    def value(self, t: float) -> tuple[float, float]:  # pragma: no cover - abstract
        raise NotImplementedError

    def __call__(self, t: float, points) -> np.ndarray:
        points = np.asarray(points, dtype=float)
        return np.broadcast_to(np.array(self.value(t)), points.shape).copy()

    def gradient(self, t: float, points) -> np.ndarray:
        return np.zeros((np.atleast_2d(points).shape[0], 2, 2))

    def hessian(self, t: float, points) -> np.ndarray:
        return np.zeros((np.atleast_2d(points).shape[0], 2, 2, 2))


def _frequency(value: float) -> float:
    return require_positive("frequency", value)


@dataclass(frozen=True)
class OscillatingField(UniformField):
    """``B(t) = b_static + b_oscillating sin(frequency t + phase)``, uniform in space.

    The default is the seed's field ``B = (1, sin t)`` (§2.2): a static unit field along x
    plus a unit oscillation along y, sweeping +-45 degrees about the x-axis. Its
    ``frequency`` is in units of the reference frequency ``omega`` that sets ``Sp`` and
    ``Mn`` (``docs/model.md``).
    """

    b_static: tuple[float, float] = (1.0, 0.0)
    b_oscillating: tuple[float, float] = (0.0, 1.0)
    frequency: float = 1.0
    phase: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "b_static", require_real_vector("b_static", self.b_static))
        object.__setattr__(self, "b_oscillating", require_real_vector("b_oscillating", self.b_oscillating))
        object.__setattr__(self, "frequency", _frequency(self.frequency))
        object.__setattr__(self, "phase", require_real("phase", self.phase))

    def value(self, t: float) -> tuple[float, float]:
        """The field ``(Bx, By)`` at time ``t``."""
        s = math.sin(self.frequency * t + self.phase)
        return (self.b_static[0] + s * self.b_oscillating[0], self.b_static[1] + s * self.b_oscillating[1])


def uniform_values(field, times) -> np.ndarray:
    """``field.value(t)`` at each of ``times``, ``(T, 2)``: one compiled loop for the
    seed's :class:`OscillatingField` (the same expression, so the same bits), else a
    Python loop over ``value``."""
    times = np.asarray(times, dtype=float)
    if type(field) is OscillatingField:
        out = np.empty((times.size, 2))
        _oscillating_values(times, *field.b_static, *field.b_oscillating, field.frequency, field.phase, out)
        return out
    return np.array([field.value(t) for t in times], dtype=float).reshape(-1, 2)


@njit(cache=True)
def _oscillating_values(times, sx, sy, ox, oy, frequency, phase, out):
    for r in range(times.shape[0]):
        s = math.sin(frequency * times[r] + phase)
        out[r, 0] = sx + s * ox
        out[r, 1] = sy + s * oy


@dataclass(frozen=True)
class NoField(UniformField):
    """``B = 0``: the filament only relaxes elastically."""

    def value(self, t: float) -> tuple[float, float]:
        return (0.0, 0.0)


@dataclass(frozen=True)
class RotatingField(UniformField):
    """``B(t) = (bx cos(w t + phase), by sin(w t + phase))``: circular if ``bx == by``,
    elliptical otherwise; it turns counter-clockwise for ``w > 0``."""

    bx: float = 1.0
    by: float = 1.0
    frequency: float = 1.0
    phase: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "bx", require_real("bx", self.bx))
        object.__setattr__(self, "by", require_real("by", self.by))
        object.__setattr__(self, "frequency", _frequency(self.frequency))
        object.__setattr__(self, "phase", require_real("phase", self.phase))

    def value(self, t: float) -> tuple[float, float]:
        a = self.frequency * t + self.phase
        return (self.bx * math.cos(a), self.by * math.sin(a))


@dataclass(frozen=True)
class SquareField(UniformField):
    """A smoothed square wave: ``B(t) = (bx, by tanh(sin(w t) / delta) / tanh(1 / delta))``.

    ``sharpness = delta``: the y-component switches sign at each zero of ``sin w t`` and
    goes from -0.8 by to +0.8 by in the rise time (:meth:`rise_time`)
    ``2 arcsin(delta artanh(0.8 tanh(1/delta))) / w ~= 2 artanh(0.8) delta / w = 2.197 delta / w``. As ``delta -> 0`` it tends to ``by sign(sin w t)``; the peak is
    ``by`` for every ``delta``.
    """

    bx: float = 1.0
    by: float = 1.0
    frequency: float = 1.0
    sharpness: float = 0.05

    def __post_init__(self) -> None:
        object.__setattr__(self, "bx", require_real("bx", self.bx))
        object.__setattr__(self, "by", require_real("by", self.by))
        object.__setattr__(self, "frequency", _frequency(self.frequency))
        object.__setattr__(self, "sharpness", require_positive("sharpness", self.sharpness))

    def rise_time(self) -> float:
        """Time for ``B_y`` to go from -80 % to +80 % of its peak at a zero crossing."""
        x = self.sharpness * math.atanh(0.8 * math.tanh(1.0 / self.sharpness))
        return 2.0 * math.asin(min(1.0, x)) / self.frequency

    def value(self, t: float) -> tuple[float, float]:
        s = math.sin(self.frequency * t)
        return (self.bx, self.by * math.tanh(s / self.sharpness) / math.tanh(1.0 / self.sharpness))


@dataclass(frozen=True)
class FourierField(UniformField):
    """A finite Fourier series per component, harmonics ``k = 1..K`` of ``frequency``::

        B_x(t) = mean[0] + sum_k cos_x[k-1] cos(k w t) + sin_x[k-1] sin(k w t)

    and likewise ``B_y`` with ``cos_y``, ``sin_y``. The seed's field is ``mean = (1, 0)``,
    ``sin_y = (1,)``.
    """

    mean: tuple[float, float] = (0.0, 0.0)
    cos_x: tuple[float, ...] = ()
    sin_x: tuple[float, ...] = ()
    cos_y: tuple[float, ...] = ()
    sin_y: tuple[float, ...] = ()
    frequency: float = 1.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "mean", require_real_vector("mean", self.mean))
        for name in ("cos_x", "sin_x", "cos_y", "sin_y"):
            object.__setattr__(self, name, require_real_sequence(name, getattr(self, name)))
        object.__setattr__(self, "frequency", _frequency(self.frequency))

    def value(self, t: float) -> tuple[float, float]:
        w = self.frequency * t
        out = list(self.mean)
        for c, (cos_k, sin_k) in enumerate(((self.cos_x, self.sin_x), (self.cos_y, self.sin_y))):
            for k, a in enumerate(cos_k, start=1):
                out[c] += a * math.cos(k * w)
            for k, b in enumerate(sin_k, start=1):
                out[c] += b * math.sin(k * w)
        return (out[0], out[1])


@dataclass(frozen=True)
class DipoleField:
    """Field of a point magnetic dipole in the filament's plane (seed §4: a permanent magnet).

    ``B(r) = (3 (m . u) u - m) / |r - r0|**3`` with ``u`` the unit vector from the dipole at
    ``position`` to ``r``, in magfil's field units (the prefactor ``mu0 / 4 pi`` and the
    dipole strength are absorbed into ``m``). The moment may oscillate like
    :class:`OscillatingField`: ``m(t) = m_static + m_oscillating sin(frequency t + phase)``.
    The magnets then also feel the force ``grad(m . B)``. ``uniform`` is fixed to ``False``
    (a class constant, not an argument): the model can never be told to drop that force.

    ``radius`` is the size of the magnet that makes the field: a uniformly magnetised
    sphere has exactly this field outside itself. The filament must stay outside it; a
    point of the filament inside (it is pulled in, as a free magnet is) stops the run with a
    :class:`~magfil.errors.ContactError` rather than integrating on through the singularity
    (there is no contact model).
    """

    position: tuple[float, float] = (-10.0, 0.0)
    m_static: tuple[float, float] = (500.0, 0.0)
    m_oscillating: tuple[float, float] = (0.0, -1000.0)
    frequency: float = 1.0
    phase: float = 0.0
    radius: float = DIPOLE_RADIUS
    uniform: ClassVar[bool] = False

    def __post_init__(self) -> None:
        for name in ("position", "m_static", "m_oscillating"):
            object.__setattr__(self, name, require_real_vector(name, getattr(self, name)))
        object.__setattr__(self, "frequency", _frequency(self.frequency))
        object.__setattr__(self, "phase", require_real("phase", self.phase))
        object.__setattr__(self, "radius", require_positive("radius", self.radius))

    def moment(self, t: float) -> np.ndarray:
        s = math.sin(self.frequency * t + self.phase)
        return np.array(self.m_static) + s * np.array(self.m_oscillating)

    def _relative(self, t: float, points) -> tuple[np.ndarray, np.ndarray]:
        r = np.atleast_2d(np.asarray(points, dtype=float)) - np.array(self.position)
        dist = np.linalg.norm(r, axis=-1)
        if np.any(dist < self.radius):
            raise ContactError(
                f"the filament reached the dipole's magnet (radius {self.radius:g} at "
                f"{self.position[0]:g}, {self.position[1]:g}) at t = {t:.6g}; the model has no "
                "contact: place the dipole farther away or weaken it (docs/model.md)."
            )
        return r, dist

    def __call__(self, t: float, points) -> np.ndarray:
        """``B (P, 2)`` at ``points (P, 2)``."""
        m = self.moment(t)
        r, dist = self._relative(t, points)
        mr = r @ m
        return (3 * mr[:, None] * r / dist[:, None] ** 5) - m / dist[:, None] ** 3

    def gradient(self, t: float, points) -> np.ndarray:
        """``dB_i/dx_j`` at ``points``, shape ``(P, 2, 2)`` (symmetric: the field is curl-free).

        ``dB_i/dx_j = 3 (m_j r_i + m_i r_j + (m . r) delta_ij) / r**5 - 15 (m . r) r_i r_j / r**7``.
        """
        m = self.moment(t)
        r, dist = self._relative(t, points)
        mr = r @ m
        r5 = dist[:, None, None] ** 5
        r7 = dist[:, None, None] ** 7
        outer_mr = m[None, :, None] * r[:, None, :] + r[:, :, None] * m[None, None, :]
        eye = np.eye(2)[None]
        return (
            3 * (outer_mr + mr[:, None, None] * eye) / r5
            - 15 * mr[:, None, None] * r[:, :, None] * r[:, None, :] / r7
        )

    def hessian(self, t: float, points) -> np.ndarray:
        """``d2B_i/dx_j dx_k``, shape ``(P, 2, 2, 2)``, symmetric in ``i, j, k`` (B = grad phi)::

        3 (m_i d_jk + m_j d_ik + m_k d_ij) / r**5
        - 15 [m_i r_j r_k + m_j r_i r_k + m_k r_i r_j + (m . r)(d_ij r_k + d_ik r_j + d_jk r_i)] / r**7
        + 105 (m . r) r_i r_j r_k / r**9
        """
        m = self.moment(t)
        r, dist = self._relative(t, points)
        mr = r @ m
        d = np.eye(2)
        sym_md = np.einsum("i,jk->ijk", m, d) + np.einsum("j,ik->ijk", m, d) + np.einsum("k,ij->ijk", m, d)
        rr_m = (
            np.einsum("i,pj,pk->pijk", m, r, r)
            + np.einsum("j,pi,pk->pijk", m, r, r)
            + np.einsum("k,pi,pj->pijk", m, r, r)
        )
        dr = np.einsum("ij,pk->pijk", d, r) + np.einsum("ik,pj->pijk", d, r) + np.einsum("jk,pi->pijk", d, r)
        rrr = np.einsum("pi,pj,pk->pijk", r, r, r)
        inv = dist[:, None, None, None]
        return (
            3 * sym_md[None] / inv**5
            - 15 * (rr_m + mr[:, None, None, None] * dr) / inv**7
            + 105 * mr[:, None, None, None] * rrr / inv**9
        )


HESSIAN_STEP = 1e-5  # Step of the central differences of a given gradient (CallableField).


@dataclass(frozen=True)
class CallableField:
    """A field from Python functions.

    ``CallableField(b)`` with ``b(t) -> (Bx, By)`` is uniform. ``CallableField(b, gradient)``
    with ``b(t, points) -> (P, 2)`` and ``gradient(t, points) -> (P, 2, 2)`` varies in
    space; give ``hessian(t, points) -> (P, 2, 2, 2)`` too for an exact Jacobian of the
    magnet forces, else it is taken by central differences of ``gradient`` (step
    ``HESSIAN_STEP``; the Jacobian is then accurate to ~1e-10, not to round-off).
    Python objects do not go into :class:`~magfil.params.FilamentParams` (they are not
    JSON): build the model with ``FilamentModel(field=CallableField(...))``.
    """

    function: Callable
    gradient_function: Callable | None = None
    hessian_function: Callable | None = None

    @property
    def uniform(self) -> bool:
        return self.gradient_function is None

    def value(self, t: float) -> tuple[float, float]:
        if not self.uniform:
            raise TypeError("a space-dependent CallableField has no single value(t); call it at points.")
        bx, by = self.function(t)
        return (float(bx), float(by))

    def __call__(self, t: float, points) -> np.ndarray:
        points = np.atleast_2d(np.asarray(points, dtype=float))
        if self.uniform:
            return np.broadcast_to(np.array(self.value(t)), points.shape).copy()
        return np.asarray(self.function(t, points), dtype=float)

    def gradient(self, t: float, points) -> np.ndarray:
        points = np.atleast_2d(np.asarray(points, dtype=float))
        if self.uniform:
            return np.zeros((points.shape[0], 2, 2))
        return np.asarray(self.gradient_function(t, points), dtype=float)

    def hessian(self, t: float, points) -> np.ndarray:
        points = np.atleast_2d(np.asarray(points, dtype=float))
        if self.uniform:
            return np.zeros((points.shape[0], 2, 2, 2))
        if self.hessian_function is not None:
            return np.asarray(self.hessian_function(t, points), dtype=float)
        h = HESSIAN_STEP
        cols = [
            (self.gradient(t, points + h * e) - self.gradient(t, points - h * e)) / (2 * h) for e in np.eye(2)
        ]
        return np.stack(cols, axis=-1)


# ---------------------------------------------------------------------------- registry
FIELD_KINDS: dict[str, Callable[..., Any]] = {}


def register_field(kind: str, factory: Callable[..., Any]) -> None:
    """Name a field: ``make_field(kind, **params)`` then calls ``factory(**params)``.

    The factory's keyword arguments are the field's parameters (its defaults are the
    kind's defaults); they must be JSON values for the kind to be usable in
    :class:`~magfil.params.FieldSpec`, the CLI and sweep configs.
    """
    if kind in FIELD_KINDS and FIELD_KINDS[kind] is not factory:
        raise ValueError(f"field kind {kind!r} is already registered.")
    FIELD_KINDS[kind] = factory


def field_parameters(kind: str) -> dict[str, Any]:
    """The parameters of a registered kind and their defaults."""
    sig = inspect.signature(_factory(kind))
    return {name: p.default for name, p in sig.parameters.items()}


def _factory(kind: str) -> Callable[..., Any]:
    from ..validation import require_choice

    require_choice("field kind", kind, tuple(sorted(FIELD_KINDS)))
    return FIELD_KINDS[kind]


def make_field(kind: str, **params: Any):
    """The field named ``kind`` with ``params`` (unknown parameters are errors).

    Examples
    --------
    >>> make_field("oscillating") == PAPER_FIELD
    True
    >>> make_field("rotating", frequency=2.0).value(0.0)
    (1.0, 0.0)
    """
    factory = _factory(kind)
    require_known_keys(f"{kind!r} field", params, field_parameters(kind))
    return factory(**params)


def _oscillating(bx: float = 1.0, by: float = 1.0, frequency: float = 1.0, phase: float = 0.0):
    """The seed's waveform ``B = (bx, by sin(frequency t + phase))``."""
    return OscillatingField(b_static=(bx, 0.0), b_oscillating=(0.0, by), frequency=frequency, phase=phase)


def _dipole(
    position=(-10.0, 0.0),
    m_static=(500.0, 0.0),
    m_oscillating=(0.0, -1000.0),
    frequency=1.0,
    phase=0.0,
    radius=DIPOLE_RADIUS,
):
    return DipoleField(tuple(position), tuple(m_static), tuple(m_oscillating), frequency, phase, radius)


def _fourier(mean=(0.0, 0.0), cos_x=(), sin_x=(), cos_y=(), sin_y=(), frequency=1.0):
    return FourierField(tuple(mean), tuple(cos_x), tuple(sin_x), tuple(cos_y), tuple(sin_y), frequency)


def _none():
    return NoField()


register_field("oscillating", _oscillating)
register_field("rotating", RotatingField)
register_field("elliptical", RotatingField)
register_field("square", SquareField)
register_field("fourier", _fourier)
register_field("dipole", _dipole)
register_field("none", _none)

PAPER_FIELD = make_field("oscillating")  # seed §2.2: B = b e_x + b sin(wt) e_y, b = 1
