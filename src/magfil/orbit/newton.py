"""Newton's method for fixed points ``P(u) = u`` of a period map; knows nothing of filaments.

Two ways to solve the Newton system ``(M - I) du = -(P(u) - u)``, ``M = dP/du``:

* ``"dense"`` - the whole monodromy ``M (n, n)`` from one variational integration with
  ``n`` directions, then LU. Cheapest for small ``n``; the Floquet multipliers are then
  the eigenvalues of the same ``M``.
* ``"krylov"`` - matrix-free: GMRES on products ``M v``, inexact Newton with forcing term
  ``eta_k = min(ETA_MAX, ||F_k||)`` (Eisenstat & Walker). The stiff filament has most
  multipliers near 0, so ``M - I`` is ``-I`` plus a low-rank part and GMRES needs about as
  many products as there are multipliers that matter. Each product is, by default
  (``jvp="fd"``), a forward difference of ``P`` - one plain period - instead of a
  variational integration (``jvp="variational"``), whose right-hand side evaluates the
  Jacobian at every call (~35 right-hand sides each at N = 100).

  First, Anderson acceleration of the plain iteration ``u <- P(u)``
  (:func:`scipy.optimize.anderson`, Walker & Ni, SIAM J. Numer. Anal. 49, 1715 (2011)):
  each period is one step, and the differences of the last ``ANDERSON_DEPTH`` steps act as
  secant products of ``M``, so a gait with one slow multiplier (0.7 at Sp = 5, same
  polarity) converges in ~5 periods with no product at all. Only if that has not reached
  the tolerance in ``ANDERSON_MAXITER`` periods does Newton-Picard take over from the
  best point it saw.

  Newton-Picard (Lust, Roose, Spence & Champneys, SIAM J. Sci. Comput. 19, 1188 (1998)),
  in its simplest form: while the plain iteration ``u <- P(u)`` contracts the residual by at
  least ``PICARD_RATE`` per period - all multipliers small, the filament's usual case - it
  is the Newton step with ``M ~ 0`` and costs one period and no product; GMRES is used
  only once it stops contracting that fast (a multiplier near or beyond the unit circle).
  The leading multipliers then come from a short Arnoldi on the same products
  (:func:`~magfil.orbit.shooting.arnoldi_multipliers`).

A backtracking line search (plain integrations of ``P``) guards the Newton steps from a
poor guess.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from ..errors import ComputationError
from ..validation import require_choice
from .shooting import PeriodMap, floquet_multipliers, sort_multipliers

NEWTON_MAXITER = 25  # Newton steps before giving up
BACKTRACK_MAX = 6  # step halvings in the line search
ETA_MAX = 1e-2  # largest relative GMRES tolerance of the inexact Newton step
# smallest one with difference products: they are good to ~3e-6 (shooting.FD_STEP), so
# GMRES cannot resolve a smaller relative residual; Newton then converges linearly at this rate
ETA_MIN_FD = 1e-4
GMRES_RESTART = 60  # Krylov dimension before GMRES restarts
DENSE_MAX = 40  # "auto" uses the dense monodromy up to this many shape unknowns
PICARD_RATE = 0.05  # a plain period that shrinks |F| at least this much is kept as the step
JVP_KINDS = ("fd", "variational")
ANDERSON_DEPTH = 5  # secant pairs kept by Anderson acceleration ("krylov"; 0: none)
ANDERSON_MAXITER = 12  # its periods before Newton-Picard-GMRES takes over
NOISE_STALL = 1e3  # a line search that fails within this factor of tol has met the noise
# Where the period map's noise reaches tol, the integration is tightened by this factor and
# the solve redone from where it stalled, down to TIGHTEST_RTOL (CVODE's rtol near 1e-13 is
# still ~500 times the unit round-off).
TIGHTEN_FACTOR = 100.0
TIGHTEST_RTOL = 1e-13


class NewtonError(ComputationError):
    """Newton's method did not converge to a fixed point of the period map."""


class NoiseStall(NewtonError):
    """Newton stalled within ``NOISE_STALL`` x tol: at the period map's own integration noise.

    ``u`` is the last iterate, a start for the same solve at a tighter integration.
    """

    def __init__(self, message: str, u):
        super().__init__(message)
        self.u = np.array(u, dtype=float)


def tighter(options, floor: float | None = TIGHTEST_RTOL):
    """``options`` with ``rtol`` and ``atol`` divided by ``TIGHTEN_FACTOR`` (not below
    ``floor``), or ``None`` if ``rtol`` is already at ``floor`` (or ``floor`` is None)."""
    if floor is None or options.rtol <= floor * (1 + 1e-9):
        return None
    return options.replace(
        rtol=max(options.rtol / TIGHTEN_FACTOR, floor), atol=max(options.atol / TIGHTEN_FACTOR, floor)
    )


@dataclass(frozen=True)
class FixedPoint:
    """A fixed point of ``P`` and what is known at it."""

    u: np.ndarray  # (n,) shape on the orbit
    residual: float  # max |P(u) - u|
    multipliers: np.ndarray  # (k,) complex, by decreasing modulus
    monodromy: np.ndarray | None  # (n, n) when computed densely
    method: str
    image: np.ndarray | None = None  # P(u), when the last evaluation was a plain one


def choose_method(method: str, n: int) -> str:
    """``"dense"`` or ``"krylov"`` for ``n`` unknowns; ``"auto"`` picks by ``DENSE_MAX``."""
    require_choice("method", method, ("auto", "dense", "krylov"))
    if method == "auto":
        return "dense" if n <= DENSE_MAX else "krylov"
    return method


def product(pmap: PeriodMap, u, Pu, jvp: str = "fd"):
    """``v -> M v`` at ``u``: a forward difference around ``Pu = P(u)`` or the variational equation."""
    require_choice("jvp", jvp, JVP_KINDS)
    if jvp == "fd":
        return lambda v: pmap.jvp_fd(u, v, Pu)
    return lambda v: pmap.jvp(u, v)


def newton_step(pmap: PeriodMap, u, F, method: str, monodromy=None, jvp: str = "variational") -> np.ndarray:
    """The Newton correction ``du`` solving ``(M - I) du = -F`` at ``u``."""
    n = u.size
    if method == "dense":
        return np.linalg.solve(monodromy - np.eye(n), -F)
    from scipy.sparse.linalg import LinearOperator, gmres

    Mv = product(pmap, u, u + F, jvp)
    op = LinearOperator((n, n), matvec=lambda v: Mv(v) - v, dtype=float)
    eta = min(ETA_MAX, float(np.linalg.norm(F)))
    if jvp == "fd":
        eta = max(eta, ETA_MIN_FD)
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
    jvp: str = "fd",
    anderson: int | None = None,
    anderson_only: bool = False,
) -> FixedPoint:
    """Newton on ``F(u) = P(u) - u`` from ``u0`` until ``max |F| <= tol``.

    ``jvp`` (``"fd"`` or ``"variational"``) is how ``"krylov"`` forms ``M v`` (and
    ``n_multipliers = 0`` leaves its multipliers to the caller: none are computed); ``anderson``
    the depth of its Anderson acceleration (default ``ANDERSON_DEPTH``; 0: Newton-Picard
    from the start); with ``anderson_only``, ``"krylov"`` raises :class:`AndersonShort`
    where Anderson's periods end above ``NOISE_STALL * tol``, instead of going on with
    Newton-Picard-GMRES.

    Raises
    ------
    NewtonError
        If ``maxiter`` steps do not reach ``tol`` or the line search cannot reduce ``|F|``.
    """
    u = np.array(u0, dtype=float)
    n = u.size
    method = choose_method(method, n)
    require_choice("jvp", jvp, JVP_KINDS)
    if method == "krylov":
        depth = ANDERSON_DEPTH if anderson is None else int(anderson)
        return _solve_krylov(pmap, u, tol, n_multipliers, maxiter, jvp, depth, anderson_only)
    F = M = None
    for step in range(maxiter + 1):
        # the monodromy at every accepted u; the last one gives the multipliers
        Pu, M = pmap.monodromy(u)
        F = Pu - u
        if np.max(np.abs(F)) <= tol:
            break
        if step == maxiter:
            raise _not_converged(tol, maxiter, F)
        pmap.work.newton_iterations += 1
        du = newton_step(pmap, u, F, method, M)
        u, F = _line_search(pmap, u, du, F, tol)
    residual = float(np.max(np.abs(F)))
    mu = sort_multipliers(np.linalg.eigvals(M))[: max(n_multipliers, 1)]
    return FixedPoint(u, residual, mu, M, method)


def _not_converged(tol, maxiter, F) -> NewtonError:
    return NewtonError(
        f"Newton did not reach |P(u) - u| <= {tol:g} in {maxiter} steps (last {np.max(np.abs(F)):.3g})."
    )


def _line_search(pmap: PeriodMap, u, du, F, tol: float):
    """``(u + lambda du, F there)`` for the first ``lambda = 1, 1/2, ...`` that reduces ``|F|``."""
    norm = np.linalg.norm(F)
    for _ in range(BACKTRACK_MAX + 1):
        trial = u + du
        F_trial = pmap(trial) - trial
        if np.linalg.norm(F_trial) < norm:
            return trial, F_trial
        du = 0.5 * du
    size = float(np.max(np.abs(F)))
    if size <= NOISE_STALL * tol:
        # So close, a step that cannot reduce |F| is lost in the integration's own error.
        raise NoiseStall(
            f"Newton stalled at |P(u) - u| = {size:.3g}, above tol = {tol:g}: that is the "
            f"period map's own integration noise here (rtol = {pmap.options.rtol:g}); tighten "
            "rtol and atol, or loosen tol.",
            u,
        )
    raise NewtonError(
        f"the line search could not reduce |P(u) - u| = {size:.3g}; the guess is too far "
        "from a periodic orbit."
    )


class AndersonShort(NewtonError):
    """Anderson acceleration ended above ``NOISE_STALL * tol`` (``solve_fixed_point(anderson_only=True)``)."""


class _Exhausted(Exception):
    """Anderson acceleration used its ``ANDERSON_MAXITER`` periods."""


def _anderson(pmap: PeriodMap, u, tol: float, depth: int):
    """Anderson acceleration of ``u <- P(u)``: ``(u, F)`` of the smallest ``max |F|`` it met.

    ``alpha = 1`` makes the first step the plain one (``F' = M - I ~ -I``); no line search,
    so every step is exactly one period. A failed integration (a wild step) ends it.
    """
    from scipy.linalg import LinAlgWarning
    from scipy.optimize import anderson

    best_u = best_F = None
    best_size = np.inf
    evaluations = 0

    def residual(v):
        nonlocal best_u, best_F, best_size, evaluations
        # the cap is ours: scipy's NoConvergence is public only from scipy 1.13
        if evaluations > ANDERSON_MAXITER:
            raise _Exhausted
        if evaluations:
            pmap.work.anderson_iterations += 1
        evaluations += 1
        F = pmap(v) - v
        size = float(np.max(np.abs(F)))
        if size < best_size or best_u is None:
            best_u, best_F, best_size = np.array(v, dtype=float), F, size
        return F

    with warnings.catch_warnings():
        # ill-conditioned secant least squares near convergence: expected, and harmless
        warnings.simplefilter("ignore", LinAlgWarning)
        # its step-size test on a step that left the integrable range (the step then fails)
        warnings.filterwarnings("ignore", "invalid value", RuntimeWarning, "scipy.optimize._nonlin")
        try:
            anderson(
                residual, u, alpha=1.0, M=depth, f_tol=tol, maxiter=2 * ANDERSON_MAXITER, line_search=None
            )
        except (_Exhausted, ComputationError, ValueError, np.linalg.LinAlgError):
            if best_u is None:  # the guess itself did not integrate: the caller's error
                raise
    return best_u, best_F


def _solve_krylov(
    pmap: PeriodMap, u, tol, n_multipliers, maxiter, jvp, depth: int = 0, anderson_only: bool = False
) -> FixedPoint:
    """Anderson-accelerated periods; if they fall short (and not ``anderson_only``), Picard
    periods while they contract by ``PICARD_RATE``, then Newton-GMRES; the multipliers by Arnoldi."""
    n = u.size
    if depth > 0:
        u, F = _anderson(pmap, u, tol, depth)
        # short of tol, and not by the period map's own noise (the line search's business)
        if anderson_only and np.max(np.abs(F)) > NOISE_STALL * tol:
            raise AndersonShort(
                f"Anderson acceleration did not reach |P(u) - u| <= {tol:g} in {ANDERSON_MAXITER} "
                f"periods (best {np.max(np.abs(F)):.3g})."
            )
    else:
        F = pmap(u) - u
    picard = True
    for step in range(maxiter + 1):
        if np.max(np.abs(F)) <= tol:
            break
        if step == maxiter:
            raise _not_converged(tol, maxiter, F)
        norm = np.linalg.norm(F)
        if picard:  # the Newton step of M = 0: u <- P(u), already computed
            trial = u + F
            F_trial = pmap(trial) - trial
            pmap.work.picard_iterations += 1
            if np.linalg.norm(F_trial) < norm:
                picard = np.linalg.norm(F_trial) <= PICARD_RATE * norm
                u, F = trial, F_trial
                continue
            picard = False
        pmap.work.newton_iterations += 1
        du = newton_step(pmap, u, F, "krylov", jvp=jvp)
        u, F = _line_search(pmap, u, du, F, tol)
    Pu = u + F
    mu = np.zeros(0, dtype=complex)  # n_multipliers = 0: the caller's to compute
    if n_multipliers > 0:
        mu, _ = floquet_multipliers(pmap, u, min(n_multipliers, n), Pu, jvp)
    return FixedPoint(u, float(np.max(np.abs(F))), mu, None, "krylov", image=Pu)
