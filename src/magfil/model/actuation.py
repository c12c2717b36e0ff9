"""How the filament is driven: magnetic moments on links (seed §2.2) and the left-end condition.

Load sources (:class:`~magfil.model.protocols.LoadSource`) give ``torques (N,)``,
``forces (N, 2)`` and their exact Jacobians ``(N, N + 2)`` and ``(N, 2, N + 2)`` with
respect to the state ``y`` (layout: :mod:`magfil.model.geometry`):

* :class:`PointMoments` - point moments ``m = strength t_i`` carried by links, each at a
  position along its link; the general case;
* :class:`EndMagnets` - the seed's two end moments, ``m_0 = left t_1`` at node 0 and
  ``m_L = right t_N`` at node N (a :class:`PointMoments` with two entries);
* :class:`MagnetisedSegment` - a moment spread over ``s in [start, stop]`` with a density
  profile ``m(s)``, lumped onto the links it covers.

End conditions (:class:`~magfil.model.protocols.EndCondition`) for ``s = 0``:
:class:`FreeEnd` (seed eq. 5), :class:`HeavingEnd` (Appendix A), :class:`PinnedEnd`
(position held, angle free). A clamped end (angle held too) needs ``omega_1`` prescribed in
the balance solve and is not implemented (``docs/extending.md``).
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..validation import (
    require_above,
    require_choice,
    require_int,
    require_known_keys,
    require_link,
    require_real,
    require_segment,
)
from . import geometry


@dataclass(frozen=True)
class LinkMoment:
    """A moment ``strength t_link`` at ``at`` link lengths from the link's left node.

    ``link`` is 0-based, negative counts from the right end (``-1`` is link N); ``at = 0``
    is the left node, ``1`` the right node; values outside [0, 1] (a head's centre) are
    allowed: the moment is rigidly attached to the link.
    """

    link: int
    strength: float
    at: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "link", require_int("link", self.link, -(2**31)))
        object.__setattr__(self, "strength", require_real("strength", self.strength))
        object.__setattr__(self, "at", require_real("at", self.at))


class PointMoments:
    """Point moments along link tangents; subclasses give :meth:`moments`.

    Each moment ``m = strength t_i`` at ``p = x_i + at l t_i`` feels the torque ``m x B(p)``
    (seed §2.2) and, in a non-uniform field, the force ``F = grad(m . B)(p)``, carried to
    the link's left node together with its moment ``at l t_i x F``.
    """

    def moments(self, n_links: int) -> tuple[LinkMoment, ...]:  # pragma: no cover - abstract
        raise NotImplementedError

    # -------------------------------------------------------------- uniform field (hot path)
    def torques(self, t, y, field) -> np.ndarray:
        """Torque on each link ``(N,)``."""
        _, theta = geometry.unpack(y)
        n = theta.shape[0]
        if not field.uniform:
            return self._nonuniform(t, y, field)[0]
        bx, by = field.value(t)  # evaluated once: it is the same at every moment
        tau = np.zeros(n)
        for mom in _cached_moments(self, n):
            th = float(theta[mom.link])
            # m x B with m = strength (cos th, sin th): strength (cos th By - sin th Bx)
            tau[mom.link] += mom.strength * (math.cos(th) * by - math.sin(th) * bx)
        return tau

    def torque_jacobian(self, t, y, field) -> np.ndarray:
        """``d tau / d y``, ``(N, N + 2)``, exact."""
        _, theta = geometry.unpack(y)
        n = theta.shape[0]
        if not field.uniform:
            return self._nonuniform(t, y, field, jacobian=True)[2]
        d = np.zeros((n, n + 2))
        bx, by = field.value(t)
        for mom in _cached_moments(self, n):
            row = mom.link % n
            th = theta[row]
            # d/dtheta [m (cos th By - sin th Bx)] = -m (sin th By + cos th Bx)
            d[row, row + 2] += -mom.strength * (np.sin(th) * by + np.cos(th) * bx)
        return d

    def forces(self, t, y, field) -> np.ndarray:
        """Force on each link ``(N, 2)`` at its left node: zero in a uniform field."""
        if field.uniform:
            return np.zeros((geometry.unpack(y)[1].shape[0], 2))
        return self._nonuniform(t, y, field)[1]

    def force_jacobian(self, t, y, field) -> np.ndarray:
        """``d f / d y``, ``(N, 2, N + 2)``, exact (uses ``field.hessian``)."""
        n = geometry.unpack(y)[1].shape[0]
        if field.uniform:
            return np.zeros((n, 2, n + 2))
        return self._nonuniform(t, y, field, jacobian=True)[3]

    # -------------------------------------------------------------- non-uniform field
    def _nonuniform(self, t, y, field, jacobian: bool = False):
        """``(tau (N,), f (N, 2), dtau (N, N+2) | None, df (N, 2, N+2) | None)``.

        For moment ``k`` on link ``i`` (shapes per moment): ``p = x_i + a l t_i``,
        ``dp/dy (2, N+2)``: identity on ``x_1``, ``l n_j`` on ``theta_j`` (``j < i``),
        ``a l n_i`` on ``theta_i``. With ``G = grad B (2, 2)``, ``H = hess B (2, 2, 2)``:
        ``F_j = m_i G_ij``, ``dF_j = m_i H_ijl dp_l + dm_i G_ij``, ``dm = strength n_i dtheta_i``.
        """
        _, theta = geometry.unpack(y)
        n = theta.shape[0]
        ell = 1.0 / n
        links, strength, at = _moment_arrays(self, n)
        th = theta[links]
        tan = np.stack([np.cos(th), np.sin(th)], axis=-1)  # (K, 2)
        nrm = np.stack([-np.sin(th), np.cos(th)], axis=-1)
        p = geometry.nodes(y)[links] + (at * ell)[:, None] * tan  # (K, 2)
        B = field(t, p)
        G = field.gradient(t, p)  # (K, 2, 2)
        m = strength[:, None] * tan
        F = np.einsum("ki,kij->kj", m, G)
        cross = lambda a, b: a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]  # noqa: E731
        arm = at * ell
        tau_k = strength * cross(tan, B) + arm * cross(tan, F)
        tau = np.zeros(n)
        f = np.zeros((n, 2))
        np.add.at(tau, links, tau_k)
        np.add.at(f, links, F)
        if not jacobian:
            return tau, f, None, None
        K = links.size
        normals = geometry.normals(theta)  # (N, 2)
        P = np.zeros((K, 2, n + 2))
        P[:, 0, 0] = P[:, 1, 1] = 1.0
        for k, i in enumerate(links):
            P[k, :, 2 : 2 + i] = ell * normals[:i].T
            P[k, :, 2 + i] = arm[k] * normals[i]
        H = field.hessian(t, p)  # (K, 2, 2, 2)
        dB = np.einsum("kij,kjc->kic", G, P)  # (K, 2, N+2)
        dF = np.einsum("ki,kijl,klc->kjc", m, H, P)
        own = np.zeros((K, n + 2))
        own[np.arange(K), 2 + links] = 1.0  # d theta_i / d y
        dm = (strength[:, None] * nrm)[:, :, None] * own[:, None, :]  # (K, 2, N+2)
        dF += np.einsum("kic,kij->kjc", dm, G)
        # d(t x B) = t x dB + (n x B) dtheta_i; likewise for the arm term with F.
        dtau_k = strength[:, None] * (cross(tan[:, :, None].swapaxes(1, 2), dB.swapaxes(1, 2)))
        dtau_k += (strength * cross(nrm, B))[:, None] * own
        dtau_k += arm[:, None] * cross(tan[:, :, None].swapaxes(1, 2), dF.swapaxes(1, 2))
        dtau_k += (arm * cross(nrm, F))[:, None] * own
        dtau = np.zeros((n, n + 2))
        df = np.zeros((n, 2, n + 2))
        np.add.at(dtau, links, dtau_k)
        np.add.at(df, links, dF)
        return tau, f, dtau, df


def _cached_moments(source: PointMoments, n_links: int) -> tuple[LinkMoment, ...]:
    """``source.moments(n_links)``, kept on the (frozen) source: it is on the hot path."""
    cache = source.__dict__.get("_moments_cache")
    if cache is None:
        cache = {}
        object.__setattr__(source, "_moments_cache", cache)
    moms = cache.get(n_links)
    if moms is None:
        moms = cache[n_links] = tuple(source.moments(n_links))
    return moms


def _moment_arrays(source: PointMoments, n_links: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(links (K,) in 0..N-1, strengths (K,), at (K,))`` of a source."""
    moms = _cached_moments(source, n_links)
    links = np.array([m.link % n_links for m in moms], dtype=np.intp)
    return links, np.array([m.strength for m in moms]), np.array([m.at for m in moms])


@dataclass(frozen=True)
class LinkMoments(PointMoments):
    """Point moments given explicitly, e.g. ``LinkMoments((LinkMoment(3, 0.5, 0.5),))``."""

    entries: tuple[LinkMoment, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "entries", tuple(self.entries))

    def moments(self, n_links: int) -> tuple[LinkMoment, ...]:
        for m in self.entries:
            require_link(m.link, n_links)
        return self.entries


@dataclass(frozen=True)
class EndMagnets(PointMoments):
    """Point moments along the end tangents: ``m_0 = left t_1`` and ``m_L = right t_N``.

    Signed strengths in units of ``(m0 + mL)`` times ``Mn``; a negative ``left`` is the
    opposite polarity. The torques ``T = m x B`` (seed §2.2) act on the end links; with
    ``B = (1, sin t)`` they read ``T_L = right (cos theta_N sin t - sin theta_N)``.
    """

    left: float
    right: float

    def moments(self, n_links: int) -> tuple[LinkMoment, ...]:
        return (LinkMoment(0, self.left, 0.0), LinkMoment(-1, self.right, 1.0))


GAUSS_POINTS = 8  # Gauss-Legendre points per link for a segment's profile m(s)


@dataclass(frozen=True)
class MagnetisedSegment(PointMoments):
    """A moment ``moment`` spread over ``s in [start, stop]`` along the local tangent.

    ``profile(s) >= 0`` is the density shape (``None``: uniform), normalised so that the
    total is ``moment`` (signed: negative is the opposite polarity). Each link gets the
    integral of the density over its part of the segment, at the centroid of that part.
    In a uniform field the torque on a straight link is exact whatever the lumping;
    in a field gradient the lumping is second-order accurate in the link length.
    """

    start: float
    stop: float
    moment: float
    profile: Callable[[np.ndarray], np.ndarray] | None = None

    def __post_init__(self) -> None:
        start, stop = require_segment(self.start, self.stop)
        object.__setattr__(self, "start", start)
        object.__setattr__(self, "stop", stop)
        object.__setattr__(self, "moment", require_real("moment", self.moment))

    def moments(self, n_links: int) -> tuple[LinkMoment, ...]:
        ell = 1.0 / n_links
        x, w = np.polynomial.legendre.leggauss(GAUSS_POINTS)
        parts = []
        for i in range(n_links):
            lo, hi = max(self.start, i * ell), min(self.stop, (i + 1) * ell)
            if hi <= lo:
                continue
            s = 0.5 * (hi - lo) * x + 0.5 * (hi + lo)
            dens = np.ones_like(s) if self.profile is None else np.asarray(self.profile(s), dtype=float)
            mass = 0.5 * (hi - lo) * float(w @ dens)
            centroid = 0.5 * (hi - lo) * float(w @ (dens * s)) / mass if mass else 0.5 * (lo + hi)
            parts.append((i, mass, (centroid - i * ell) / ell))
        total = sum(m for _, m, _ in parts)
        require_above("the integral of a segment's profile over [start, stop]", total, 0.0)
        return tuple(LinkMoment(i, self.moment * m / total, a) for i, m, a in parts)


# --------------------------------------------------------------------------- registry
SOURCE_KINDS: dict[str, Callable[..., Any]] = {}


def register_source(kind: str, factory: Callable[..., Any]) -> None:
    """Name a load source: ``make_source(kind, **params)`` then calls ``factory(**params)``."""
    if kind in SOURCE_KINDS and SOURCE_KINDS[kind] is not factory:
        raise ValueError(f"source kind {kind!r} is already registered.")
    SOURCE_KINDS[kind] = factory


def make_source(kind: str, **params: Any):
    """The load source named ``kind``, e.g. ``make_source("end_magnets", left=-0.05, right=0.95)``."""
    require_choice("source kind", kind, tuple(sorted(SOURCE_KINDS)))
    factory = SOURCE_KINDS[kind]
    require_known_keys(f"{kind!r} source", params, inspect.signature(factory).parameters)
    return factory(**params)


register_source("end_magnets", EndMagnets)
register_source("segment", MagnetisedSegment)


# --------------------------------------------------------------------------- end conditions
@dataclass(frozen=True)
class FreeEnd:
    """The left end is free: no external force acts on the filament (seed eq. 5)."""

    def left_velocity(self, t: float):
        return None


@dataclass(frozen=True)
class HeavingEnd:
    """Left end moved as ``y(0, t) = amplitude sin t`` with ``x(0)`` held, angle free.

    The pivot-driven filament of the seed's Appendix A (``amplitude`` is its epsilon).
    """

    amplitude: float = 0.1
    frequency: float = 1.0

    def left_velocity(self, t: float) -> np.ndarray:
        return np.array([0.0, self.amplitude * self.frequency * np.cos(self.frequency * t)])

    def left_position(self, t: float) -> np.ndarray:
        return np.array([0.0, self.amplitude * np.sin(self.frequency * t)])


_AT_REST = np.zeros(2)


@dataclass(frozen=True)
class PinnedEnd:
    """Node 0 is held in place (a pin joint): zero velocity, angle free; the pin's reaction
    is the external force on node 0 that the balance solve returns."""

    def left_velocity(self, t: float) -> np.ndarray:
        return _AT_REST
