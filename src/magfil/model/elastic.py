"""Torsional springs between links (seed eq. 8).

The joint between links ``n`` and ``n + 1`` puts the torque ``-k (theta_{n+1} - theta_n)``
on the part to its right and the opposite torque on the part to its left, with
``k = A N / L`` -> ``N / Sp**4`` dimensionless.
"""

from __future__ import annotations

import numpy as np


def joint_torques(theta, k: float) -> np.ndarray:
    """Elastic torque on each link ``(N,)`` from its two neighbouring springs."""
    bend = k * np.diff(theta)  # (N-1,): k (theta_{n+1} - theta_n)
    tau = np.zeros_like(theta, dtype=float)
    tau[:-1] += bend  # the spring pulls link n toward link n+1
    tau[1:] -= bend  # and link n+1 back toward link n
    return tau


def joint_torque_derivative(n_links: int, k: float) -> np.ndarray:
    """``d tau_i / d theta_j`` of :func:`joint_torques`, a constant ``(N, N)`` matrix."""
    d = np.zeros((n_links, n_links))
    idx = np.arange(n_links - 1)
    d[idx, idx] -= k
    d[idx, idx + 1] += k
    d[idx + 1, idx + 1] -= k
    d[idx + 1, idx] += k
    return d


def elastic_energy(theta, k: float) -> np.ndarray:
    """Stored energy ``sum k (theta_{n+1} - theta_n)**2 / 2``; works on ``(..., N)``."""
    return 0.5 * k * np.sum(np.diff(theta, axis=-1) ** 2, axis=-1)
