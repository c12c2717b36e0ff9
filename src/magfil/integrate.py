"""Stiff time integration of ``dy/dt = f(t, y)``; knows nothing of filaments.

Two trusted engines sit behind one function, :func:`integrate`:

* ``"cvode"`` - SUNDIALS CVODE (variable-order BDF with error control, the closest
  relative of MATLAB's ``ode15s`` that the seed used), through ``scikit-sundae``, with a
  dense direct linear solver and the caller's Jacobian, or with the caller's ``O(M)``
  Newton-system solver (``newton``, see :func:`_krylov_options`);
* ``"BDF"``, ``"Radau"``, ``"LSODA"`` - :func:`scipy.integrate.solve_ivp`.

Both engines call the user's functions through the same guards: a non-finite derivative
stops the run at once (CVODE would otherwise shrink its step until ``max_steps``), and with
``SolverOptions.max_wall_seconds`` the clock is read at every right-hand-side and Jacobian
evaluation. Either raises :class:`~magfil.errors.SolverError` from inside the engine's
callback, which both engines propagate unchanged.
"""

from __future__ import annotations

import contextlib
import ctypes
import math
import os
import re
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numba import njit

from .errors import InputError, SolverError
from .params import SolverOptions

# SUNDIALS' own dense LU is fastest for small systems; OpenBLAS-backed LAPACK wins once the
# O(M^3) factorisation dominates (measured crossover near M = 200, docs/performance.md).
LAPACK_FROM_SIZE = 200
# Where SUNDIALS' error report starts in what it printed: "[cvHandleFailure, Error: -4] ...".
_SUNDIALS_ERROR = re.compile(r"\[\w+, Error: -?\d+\]")
# From this size CVODE's Newton systems go to a banded O(M) solver where the caller has one:
# measured break-even near N = 150-200 (docs/performance.md); below it the dense LU of
# M x M is cheaper than the Krylov interface's extra callbacks.
BANDED_FROM_SIZE = 200


class NewtonSystems(Protocol):
    """What CVODE needs to solve ``(I - gamma J) x = r`` without a dense ``J``."""

    setups: int  # evaluations of the Jacobian's data so far

    def setup(self, t: float, y: np.ndarray) -> None:
        """Evaluate the Jacobian's data at ``(t, y)``."""

    def factor(self, gamma: float) -> None:
        """Factorise ``I - gamma J`` with the Jacobian of the last setup."""

    def solve_factored(self, r: np.ndarray, out: np.ndarray) -> None:
        """``out = (I - gamma J)^-1 r`` with the last factorisation's ``gamma``."""


@njit(cache=True)
def _all_finite(f) -> bool:
    """True unless ``f (M,)`` holds nan or inf: ``v * 0`` is 0 for finite ``v``, else nan."""
    s = 0.0
    for v in f:
        s += v * 0.0
    return s == 0.0


@dataclass(frozen=True)
class IntegrationResult:
    """Samples of the solution and the work it took."""

    t: np.ndarray  # (T,)
    y: np.ndarray  # (T, M)
    nfev: int  # right-hand-side evaluations
    njev: int  # Jacobian evaluations
    method: str


def newton_systems_used(options: SolverOptions, size: int) -> bool:
    """Whether CVODE's Newton systems of ``size`` unknowns go to a caller's structured solver
    (``integrate``'s ``newton``) rather than the dense LU: ``linear_solver = "banded"``, or
    ``"auto"`` from ``BANDED_FROM_SIZE`` (also the compiled variational run's rule, ``magfil.native``)."""
    return options.linear_solver == "banded" or (options.linear_solver == "auto" and size >= BANDED_FROM_SIZE)


def integrate(
    rhs: Callable[[float, np.ndarray], np.ndarray],
    y0: np.ndarray,
    t_eval: np.ndarray,
    options: SolverOptions = SolverOptions(),
    jac: Callable[[float, np.ndarray], np.ndarray] | None = None,
    *,
    rhs_into: Callable[[float, np.ndarray, np.ndarray], bool] | None = None,
    jac_into: Callable[[float, np.ndarray, np.ndarray], None] | None = None,
    newton: NewtonSystems | None = None,
) -> IntegrationResult:
    """Integrate from ``t_eval[0]`` and sample at every ``t_eval`` (increasing).

    Parameters
    ----------
    rhs, jac
        ``f(t, y)`` and its Jacobian ``(M, M)`` (``None``: CVODE's difference quotients).
    rhs_into, jac_into
        Optional in-place forms used by CVODE instead of ``rhs`` and ``jac``:
        ``rhs_into(t, y, out)`` writes ``f`` into ``out`` and returns ``False`` if it is not
        finite; ``jac_into(t, y, J)`` fills ``J``. They save an allocation and a copy per call.
    newton
        Optional structured solver of CVODE's Newton systems (:class:`NewtonSystems`: the
        filament's banded one, the variational equation's block-diagonal one), used when
        ``options.linear_solver`` is ``"banded"``, or ``"auto"`` with ``M >=
        BANDED_FROM_SIZE`` (where either overtakes the dense LU: docs/performance.md);
        ``jac`` is then not called by CVODE (the scipy engines still use it).

    Raises
    ------
    SolverError
        If the engine stops before ``t_eval[-1]`` (the message carries its own reason), if
        ``rhs`` returns a non-finite value, or if ``options.max_wall_seconds`` runs out.
    """
    t_eval = np.asarray(t_eval, dtype=float)
    y0 = np.asarray(y0, dtype=float)
    if not np.isfinite(y0).all():
        raise SolverError("the initial state holds a non-finite value.")
    guard = _Guard(options.method, options.max_wall_seconds, float(t_eval[-1]))
    if options.linear_solver == "banded" and newton is None:
        raise InputError(
            "linear_solver='banded' needs a model with the seed's pieces (RFT drag, a uniform field, "
            "point moments); use 'auto' or 'dense'."
        )
    use_newton = newton is not None and newton_systems_used(options, y0.size)
    if options.method == "cvode":
        out = _integrate_cvode(
            rhs, y0, t_eval, options, jac, guard, rhs_into, jac_into, newton if use_newton else None
        )
    else:
        out = _integrate_scipy(rhs, y0, t_eval, options, jac, guard)
    if not np.isfinite(out.y).all():
        raise SolverError(f"{guard.engine} returned a non-finite state.")
    return out


class _Guard:
    """What every callback checks: the wall-time budget and a finite derivative.

    The checks cost ~0.5 us per call (a compiled scan and, with a budget, one clock read),
    against ~40 us per right-hand side of the filament at N = 100: about 1 % of a run.
    """

    def __init__(self, engine: str, budget: float | None, t_end: float) -> None:
        self.engine = "CVODE" if engine == "cvode" else f"solve_ivp({engine})"
        self.budget = budget
        self.t_end = t_end
        self.deadline = math.inf if budget is None else time.perf_counter() + budget

    def check_time(self, t: float) -> None:
        if time.perf_counter() > self.deadline:
            raise SolverError(
                f"{self.engine} exceeded the wall-time budget of {self.budget:g} s "
                f"at t = {t:.6g} of {self.t_end:.6g}"
            )

    def check_finite(self, t: float, f: np.ndarray) -> None:
        if not _all_finite(f):
            bad = int(np.flatnonzero(~np.isfinite(f))[0])
            raise SolverError(
                f"{self.engine}: the right-hand side is not finite (component {bad} = {f[bad]}) "
                f"at t = {t:.6g} of {self.t_end:.6g}"
            )


# File descriptor 1 belongs to the whole process: two threads redirecting it at once would
# restore each other's buffers and leave stdout pointing at a closed file. CVODE runs hold
# this lock for the whole solve, so under a thread pool they take turns (their Python
# callbacks hold the GIL anyway, so threads could not run them side by side).
_STDOUT_LOCK = threading.RLock()


@contextlib.contextmanager
def _c_stdout_captured():
    """Route what SUNDIALS prints on the C-level stdout into a buffer.

    SUNDIALS writes its error lines to ``stdout``, which would corrupt machine-readable
    output such as ``magfil run --json``; the text is kept and put into the
    :class:`SolverError` message instead. Yields a list that holds the text afterwards.
    Holds :data:`_STDOUT_LOCK` throughout, so it is safe under threads; text other threads
    print to the C-level stdout meanwhile lands in the buffer too.
    """
    with _STDOUT_LOCK:
        with _c_stdout_redirected() as box:
            yield box


@contextlib.contextmanager
def _c_stdout_redirected():
    box: list[str] = []
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):  # no real stdout (e.g. captured by a test)
        box.append("")
        yield box
        return
    sys.stdout.flush()
    saved = os.dup(fd)
    with tempfile.TemporaryFile() as buffer:
        os.dup2(buffer.fileno(), fd)
        try:
            yield box
        finally:
            _libc_fflush()
            os.dup2(saved, fd)
            os.close(saved)
            buffer.seek(0)
            box.append(buffer.read().decode(errors="replace"))


@contextlib.contextmanager
def _single_threaded_blas(active: bool):
    """One BLAS thread while CVODE's LAPACK solver runs.

    The factorisations are small (a few hundred unknowns) and runs are usually many
    processes side by side (sweeps); a multi-threaded BLAS per process then oversubscribes
    the cores. Measured: docs/performance.md.
    """
    if not active:
        yield
        return
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1, user_api="blas"):
        yield


def _libc_fflush() -> None:
    try:
        ctypes.CDLL(None).fflush(None)
    except (OSError, AttributeError):  # no C library to flush: nothing was buffered there
        pass


def _sundials_reason(text: str) -> str:
    """The error SUNDIALS printed, without its repeated warnings (kept as a count).

    A failing CVODE run prints up to ``mxhnil`` (10) step-size warnings of one long line
    each before its error (``[cvHandleFailure, Error: -4] At t = ...``); the message keeps
    the error and says how many warnings there were.
    """
    text = " ".join(text.split())
    warnings = text.count("[WARNING]")
    match = _SUNDIALS_ERROR.search(text)
    error = text[match.start() :] if match else ("" if warnings else text)
    if warnings:
        error += f"{'; ' if error else ''}after {warnings} step-size warnings (t + h == t)"
    return error


def _integrate_cvode(
    rhs, y0, t_eval, options, jac, guard: _Guard, rhs_into=None, jac_into=None, newton=None
) -> IntegrationResult:
    from sksundae.cvode import CVODE

    # The checks are inlined: a method call per evaluation would cost as much as they do.
    check_finite, check_time = guard.check_finite, guard.check_time
    all_finite, clock, deadline = _all_finite, time.perf_counter, guard.deadline
    timed = options.max_wall_seconds is not None
    if rhs_into is not None and not timed:

        def rhsfn(t, y, yp):
            if not rhs_into(t, y, yp):
                check_finite(t, yp)

    elif rhs_into is not None:

        def rhsfn(t, y, yp):
            if clock() > deadline:
                check_time(t)
            if not rhs_into(t, y, yp):
                check_finite(t, yp)

    elif not timed:

        def rhsfn(t, y, yp):
            yp[:] = rhs(t, y)
            if not all_finite(yp):
                check_finite(t, yp)

    else:

        def rhsfn(t, y, yp):
            if clock() > deadline:
                check_time(t)
            yp[:] = rhs(t, y)
            if not all_finite(yp):
                check_finite(t, yp)

    kwargs = dict(method="BDF", rtol=options.rtol, atol=options.atol, max_num_steps=options.max_steps)
    lapack = False
    if newton is not None:
        kwargs.update(_krylov_options(newton, check_time))
    else:
        lapack = y0.size >= LAPACK_FROM_SIZE
        kwargs["linsolver"] = "lapackdense" if lapack else "dense"
        if jac_into is not None:

            def jacfn(t, y, yp, JJ):
                check_time(t)
                jac_into(t, y, JJ)

            kwargs["jacfn"] = jacfn
        elif jac is not None:

            def jacfn(t, y, yp, JJ):
                check_time(t)
                JJ[:, :] = jac(t, y)

            kwargs["jacfn"] = jacfn
    with _c_stdout_captured() as printed, _single_threaded_blas(lapack):
        try:
            solver = CVODE(rhsfn, **kwargs)
            sol = solver.solve(t_eval, y0)
        except SolverError:  # raised by a guard inside a callback; sksundae re-raises it as is
            raise
        except Exception as exc:  # the wrapper raises on some internal failures
            raise SolverError(f"CVODE failed: {exc}") from exc
    if not sol.success or len(sol.t) != len(t_eval):
        reached = sol.t[-1] if len(sol.t) else t_eval[0]
        detail = _sundials_reason(printed[0])
        raise SolverError(
            f"CVODE stopped at t = {reached:.6g} of {t_eval[-1]:.6g}: {sol.message}"
            + (f" [{detail}]" if detail else "")
        )
    njev = newton.setups if newton is not None else int(sol.njev)
    return IntegrationResult(np.asarray(sol.t), np.asarray(sol.y), int(sol.nfev), njev, "cvode")


def _krylov_options(newton: NewtonSystems, check_time) -> dict:
    """CVODE options that hand its Newton systems to ``newton``, solved as the dense path does.

    CVODE's iterative (GMRES) interface is the one that accepts a user's solver; GMRES is
    used here as a conduit only. The dense path factorises ``P = I - gamma_s J`` at each
    linear-solver setup (``gamma_s`` the step's ``gamma`` then; ``J`` re-evaluated unless
    CVODE says ``jok``) and scales each solve by ``c = 2 / (1 + gamma / gamma_s)``
    (SUNDIALS' correction for a changed ``gamma``). Here the setups factorise the same ``P``
    (``newton``'s banded LU). Left-preconditioned GMRES first applies the preconditioner to
    the right-hand side: that is the exact solve ``P^-1 r``. Its next preconditioner call
    acts on the operator times the Krylov vector ``v`` (``jtimes`` has just received it) and
    returns ``v / c``, i.e. the preconditioned operator is ``I / c``: GMRES stops after one
    iteration with ``c P^-1 r``, the dense path's Newton correction. ``jtimes`` therefore
    only records ``v``: the product itself is never used.
    """
    from sksundae.cvode import CVODEJacTimes, CVODEPrecond

    newton.setups = 0
    state = {"gamma_s": 1.0, "krylov": None}

    def psetup(t, y, yp, jok, jnew, gamma):
        check_time(t)
        if jok:
            jnew[0] = 0
        else:
            newton.setup(t, y)
            jnew[0] = 1
        newton.factor(gamma)
        state["gamma_s"] = gamma

    def psolve(t, y, yp, rvec, zvec, gamma, delta, lr):
        v = state["krylov"]
        if v is None:  # GMRES' first call: the right-hand side
            newton.solve_factored(rvec, zvec)
        else:  # the operator applied to the Krylov vector v: the preconditioned operator is I / c
            state["krylov"] = None
            zvec[:] = v * (0.5 * (1.0 + gamma / state["gamma_s"]))

    def jtimes(t, y, yp, v, Jv):
        # Only v is needed (see above); Jv is filled so that CVODE reads defined values.
        Jv[:] = 0.0
        state["krylov"] = v.copy()

    return dict(
        linsolver="gmres",
        krylov_dim=5,
        precond=CVODEPrecond(psetup, psolve, side="left"),
        jactimes=CVODEJacTimes(None, jtimes),
    )


def _integrate_scipy(rhs, y0, t_eval, options, jac, guard: _Guard) -> IntegrationResult:
    from scipy.integrate import solve_ivp

    check_finite, check_time = guard.check_finite, guard.check_time

    def fun(t, y):
        check_time(t)
        f = np.asarray(rhs(t, y), dtype=float)
        check_finite(t, f)
        return f

    kwargs = {}
    if jac is not None and options.method in ("BDF", "Radau", "LSODA"):

        def jacobian(t, y):
            check_time(t)
            return jac(t, y)

        kwargs["jac"] = jacobian
    sol = solve_ivp(
        fun,
        (t_eval[0], t_eval[-1]),
        y0,
        method=options.method,
        t_eval=t_eval,
        rtol=options.rtol,
        atol=options.atol,
        **kwargs,
    )
    if not sol.success:
        reached = sol.t[-1] if len(sol.t) else t_eval[0]
        raise SolverError(
            f"solve_ivp({options.method}) stopped at t = {reached:.6g} of {t_eval[-1]:.6g}: {sol.message}"
        )
    return IntegrationResult(sol.t, sol.y.T.copy(), int(sol.nfev), int(sol.njev), options.method)
