"""Newton's method for fixed points ``P(u) = u`` of a period map; knows nothing of filaments.

Two ways to solve the Newton system ``(M - I) du = -(P(u) - u)``, ``M = dP/du``:

* ``"dense"`` - the whole monodromy ``M (n, n)`` from one variational integration with
  ``n`` directions, then LU. Cheapest for small ``n``; the Floquet multipliers are then
  the eigenvalues of the same ``M``.
* ``"krylov"`` - matrix-free: GMRES on products ``M v`` (one variational integration each),
  inexact Newton with forcing term ``eta_k = min(ETA_MAX, ||F_k||)`` (Eisenstat & Walker).
  The stiff filament has most multipliers near 0, so ``M - I`` is ``-I`` plus a low-rank
  part and GMRES needs about as many products as there are multipliers that matter.

A backtracking line search (plain integrations of ``P``) guards the first steps from a
poor guess.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ComputationError
from ..validation import require_choice
from .shooting import PeriodMap, leading_multipliers, sort_multipliers

NEWTON_MAXITER = 25  # Newton steps before giving up
BACKTRACK_MAX = 6  # step halvings in the line search
ETA_MAX = 1e-2  # largest relative GMRES tolerance of the inexact Newton step
GMRES_RESTART = 60  # Krylov dimension before GMRES restarts
DENSE_MAX = 40  # "auto" uses the dense monodromy up to this many shape unknowns


class NewtonError(ComputationError):
    """Newton's method did not converge to a fixed point of the period map."""


@dataclass(frozen=True)
class FixedPoint:
    """A fixed point of ``P`` and what is known at it."""

    u: np.ndarray  # (n,) shape on the orbit
    residual: float  # max |P(u) - u|
    multipliers: np.ndarray  # (k,) complex, by decreasing modulus
    monodromy: np.ndarray | None  # (n, n) when computed densely
    method: str


def choose_method(method: str, n: int) -> str:
    """``"dense"`` or ``"krylov"`` for ``n`` unknowns; ``"auto"`` picks by ``DENSE_MAX``."""
    require_choice("method", method, ("auto", "dense", "krylov"))
    if method == "auto":
        return "dense" if n <= DENSE_MAX else "krylov"
    return method


def newton_step(pmap: PeriodMap, u, F, method: str, monodromy=None) -> np.ndarray:
    """The Newton correction ``du`` solving ``(M - I) du = -F`` at ``u``."""
    n = u.size
    if method == "dense":
        return np.linalg.solve(monodromy - np.eye(n), -F)
    from scipy.sparse.linalg import LinearOperator, gmres

    op = LinearOperator((n, n), matvec=lambda v: pmap.jvp(u, v) - v, dtype=float)
    eta = min(ETA_MAX, float(np.linalg.norm(F)))
    counter = [0]

    def count(_):
        counter[0] += 1

    du, info = gmres(
        op,
        -F,
        rtol=eta,
        atol=0.0,
        restart=min(n, GMRES_RESTART),
        maxiter=10,
        callback=count,
        callback_type="pr_norm",
    )
    pmap.work.gmres_iterations += counter[0]
    if info < 0:
        raise NewtonError(f"GMRES failed (info = {info}) in the Newton step.")
    return du


def solve_fixed_point(
    pmap: PeriodMap,
    u0,
    tol: float = 1e-8,
    method: str = "auto",
    n_multipliers: int = 6,
    maxiter: int = NEWTON_MAXITER,
) -> FixedPoint:
    """Newton on ``F(u) = P(u) - u`` from ``u0`` until ``max |F| <= tol``.

    Raises
    ------
    NewtonError
        If ``maxiter`` steps do not reach ``tol`` or the line search cannot reduce ``|F|``.
    """
    u = np.array(u0, dtype=float)
    n = u.size
    method = choose_method(method, n)
    F = M = None
    for step in range(maxiter + 1):
        if method == "dense":  # the monodromy at every accepted u; the last one gives the multipliers
            Pu, M = pmap.monodromy(u)
            F = Pu - u
        elif F is None:
            F = pmap(u) - u
        if np.max(np.abs(F)) <= tol:
            break
        if step == maxiter:
            raise NewtonError(
                f"Newton did not reach |P(u) - u| <= {tol:g} in {maxiter} steps "
                f"(last {np.max(np.abs(F)):.3g})."
            )
        pmap.work.newton_iterations += 1
        du = newton_step(pmap, u, F, method, M)
        norm = np.linalg.norm(F)
        for _ in range(BACKTRACK_MAX + 1):
            trial = u + du
            F_trial = pmap(trial) - trial
            if np.linalg.norm(F_trial) < norm:
                break
            du = 0.5 * du
        else:
            raise NewtonError(
                f"the line search could not reduce |P(u) - u| = {norm:.3g}; the guess is too far "
                "from a periodic orbit."
            )
        u, F = trial, F_trial
    residual = float(np.max(np.abs(F)))
    if method == "dense":
        mu = sort_multipliers(np.linalg.eigvals(M))[: max(n_multipliers, 1)]
        return FixedPoint(u, residual, mu, M, method)
    count = min(n_multipliers, n - 2)
    mu = leading_multipliers(lambda v: pmap.jvp(u, v), n, count)
    return FixedPoint(u, residual, mu, None, method)
