"""Link angles -> nodes, tangents and normals; the one state layout of magfil.

State layout (seed §2.1), a float array of length ``N + 2``::

    y[0]      x_1      x-position of the left end (node 0, s = 0)
    y[1]      y_1      y-position of the left end
    y[2:]     theta_i  angle of link i (i = 1..N) to e_x, left to right

Node ``j`` (``j = 0..N``) sits at ``s = j / N``; link ``i`` runs from node ``i - 1`` to node
``i`` along ``t_i = (cos theta_i, sin theta_i)`` with normal ``n_i = e_z x t_i``. Nothing
else in magfil indexes the state vector by hand: use :func:`pack` and :func:`unpack`.
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError


def state_size(n_links: int) -> int:
    """Length of the state vector for ``n_links`` links."""
    return n_links + 2


def pack(origin, theta) -> np.ndarray:
    """State vector from the left-end position ``(2,)`` and link angles ``(N,)``."""
    theta = np.asarray(theta, dtype=float)
    y = np.empty(theta.shape[-1] + 2)
    y[:2] = origin
    y[2:] = theta
    return y


def unpack(y):
    """``(origin, theta)`` views of a state ``(..., N + 2)``: shapes ``(..., 2)``, ``(..., N)``."""
    y = np.asarray(y)
    return y[..., :2], y[..., 2:]


def straight(n_links: int, angle: float = 0.0, origin=(0.0, 0.0)) -> np.ndarray:
    """The seed's initial condition: a straight filament along ``angle`` (default +x)."""
    return pack(origin, np.full(n_links, float(angle)))


def tangents(theta) -> np.ndarray:
    """Unit tangents ``(..., N, 2)`` of the links."""
    theta = np.asarray(theta)
    return np.stack([np.cos(theta), np.sin(theta)], axis=-1)


def normals(theta) -> np.ndarray:
    """Unit normals ``n = e_z x t``, shape ``(..., N, 2)``."""
    theta = np.asarray(theta)
    return np.stack([-np.sin(theta), np.cos(theta)], axis=-1)


def nodes(y) -> np.ndarray:
    """Node positions ``(..., N + 1, 2)`` of one state ``(N + 2,)`` or many ``(T, N + 2)``.

    Implements the kinematic chain ``x_{i+1} = x_i + l t_i`` (seed eq. 2) with ``l = 1/N``.
    """
    origin, theta = unpack(y)
    ell = 1.0 / theta.shape[-1]
    steps = ell * tangents(theta)
    out = np.zeros(theta.shape[:-1] + (theta.shape[-1] + 1, 2))
    out[..., 1:, :] = np.cumsum(steps, axis=-2)
    return out + origin[..., None, :]


def point_at(y, s: float) -> np.ndarray:
    """Centreline position at arclength ``s`` in [0, 1]: ``(2,)`` or ``(T, 2)``.

    Exact on the piecewise-straight multi-link centreline (interpolates along the link
    that contains ``s``; at a node it is that node).
    """
    if not 0.0 <= s <= 1.0:
        raise InputError(f"arclength s must lie in [0, 1], got {s!r}.")
    origin, theta = unpack(y)
    n = theta.shape[-1]
    ell = 1.0 / n
    j = min(int(np.floor(s * n + 1e-12)), n - 1)
    frac = s - j * ell
    t = tangents(theta)
    base = origin + ell * t[..., :j, :].sum(axis=-2)
    return base + frac * t[..., j, :]
