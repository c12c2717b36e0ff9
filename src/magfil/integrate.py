"""Stiff time integration of ``dy/dt = f(t, y)``; knows nothing of filaments.

Two trusted engines sit behind one function, :func:`integrate`:

* ``"cvode"`` - SUNDIALS CVODE (variable-order BDF with error control, the closest
  relative of MATLAB's ``ode15s`` that the seed used), through ``scikit-sundae``, with a
  dense direct linear solver and the caller's Jacobian;
* ``"BDF"``, ``"Radau"``, ``"LSODA"`` - :func:`scipy.integrate.solve_ivp`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .errors import SolverError
from .params import SolverOptions

# SUNDIALS' own dense LU is fastest for small systems; OpenBLAS-backed LAPACK wins once the
# O(M^3) factorisation dominates (measured crossover near M = 200, docs/performance.md).
LAPACK_FROM_SIZE = 200


@dataclass(frozen=True)
class IntegrationResult:
    """Samples of the solution and the work it took."""

    t: np.ndarray  # (T,)
    y: np.ndarray  # (T, M)
    nfev: int  # right-hand-side evaluations
    njev: int  # Jacobian evaluations
    method: str


def integrate(
    rhs: Callable[[float, np.ndarray], np.ndarray],
    y0: np.ndarray,
    t_eval: np.ndarray,
    options: SolverOptions = SolverOptions(),
    jac: Callable[[float, np.ndarray], np.ndarray] | None = None,
) -> IntegrationResult:
    """Integrate from ``t_eval[0]`` and sample at every ``t_eval`` (increasing).

    Raises
    ------
    SolverError
        If the engine stops before ``t_eval[-1]``; the message carries its own reason.
    """
    t_eval = np.asarray(t_eval, dtype=float)
    y0 = np.asarray(y0, dtype=float)
    if options.method == "cvode":
        return _integrate_cvode(rhs, y0, t_eval, options, jac)
    return _integrate_scipy(rhs, y0, t_eval, options, jac)


def _integrate_cvode(rhs, y0, t_eval, options, jac) -> IntegrationResult:
    from sksundae.cvode import CVODE

    def rhsfn(t, y, yp):
        yp[:] = rhs(t, y)

    kwargs = dict(
        method="BDF",
        rtol=options.rtol,
        atol=options.atol,
        linsolver="lapackdense" if y0.size >= LAPACK_FROM_SIZE else "dense",
        max_num_steps=options.max_steps,
    )
    if jac is not None:

        def jacfn(t, y, yp, JJ):
            JJ[:, :] = jac(t, y)

        kwargs["jacfn"] = jacfn
    solver = CVODE(rhsfn, **kwargs)
    try:
        sol = solver.solve(t_eval, y0)
    except Exception as exc:  # the wrapper raises on some internal failures
        raise SolverError(f"CVODE failed: {exc}") from exc
    if not sol.success or len(sol.t) != len(t_eval):
        reached = sol.t[-1] if len(sol.t) else t_eval[0]
        raise SolverError(f"CVODE stopped at t = {reached:.6g}: {sol.message}")
    return IntegrationResult(np.asarray(sol.t), np.asarray(sol.y), int(sol.nfev), int(sol.njev), "cvode")


def _integrate_scipy(rhs, y0, t_eval, options, jac) -> IntegrationResult:
    from scipy.integrate import solve_ivp

    kwargs = {}
    if jac is not None and options.method in ("BDF", "Radau", "LSODA"):
        kwargs["jac"] = jac
    sol = solve_ivp(
        rhs,
        (t_eval[0], t_eval[-1]),
        y0,
        method=options.method,
        t_eval=t_eval,
        rtol=options.rtol,
        atol=options.atol,
        **kwargs,
    )
    if not sol.success:
        raise SolverError(f"solve_ivp({options.method}) failed: {sol.message}")
    return IntegrationResult(sol.t, sol.y.T.copy(), int(sol.nfev), int(sol.njev), options.method)
