"""Gaits beyond step-out in a rotating field: periodic orbits in the field's frame.

In a circular rotating field ``B(t) = b (cos(w t + c), sin(w t + c))`` the filament's
dynamics are the same after turning every link by ``a`` and waiting ``a / w``: in the
frame turning with the field, ``psi = theta - (w t + c)``, they are autonomous. Below
step-out the gait is an equilibrium there, the synchronous gait that
:func:`~magfil.orbit.gait.find_orbit` finds as a fixed point of the period map modulo
whole turns. Beyond it the filament cannot keep up: its lag grows by one turn in a *slip
period* ``T`` of its own, not a multiple of the field's, so in the laboratory the gait is
quasi-periodic, and in the field's frame it is a periodic orbit of unknown period:

    theta(T; theta_0) - theta_0 = w T - 2 pi,    mean(theta_0) = the section's value,

``N + 1`` equations in ``(theta_0, T)``, the second a Poincare section (the orbit could be
started anywhere along itself). They are solved with ``scipy.optimize.root`` (MINPACK's
hybrid method, its Jacobian by differences of the flow). The Floquet multipliers are the
eigenvalues of the field-frame return map's derivative at ``T`` (the variational equation,
exact to the integration): one of them is the trivial 1 of the shift along the orbit.

The rigid rod gives the known answer (docs/bifurcations.md): with net moment ``m`` and
drag ``Z = 1/12``, ``phi' = w - (m b / Z) sin phi`` has the slip period
``T = 2 pi / sqrt(w^2 - (12 m b)^2)`` and the mean turning rate ``w - 2 pi / T``.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass

import numpy as np

from ..errors import ComputationError, InputError
from ..model import geometry
from ..params import FilamentParams, SolverOptions

SLIP_OPTIONS = SolverOptions(rtol=1e-11, atol=1e-11)
SLIP_TOL = 1e-8  # max |residual| of the N + 1 equations
GUESS_PERIODS = 12  # field periods of simulate from the straight start before the first slip is timed


@dataclass(frozen=True)
class SlipOrbit:
    """A gait beyond step-out: ``theta`` at ``t = 0`` (on the section), its slip period
    ``T`` (the lag grows by 2 pi in it), the mean turning rate of the links in the
    laboratory, the residual and the Floquet multipliers of the field-frame return map
    (by decreasing modulus, the trivial 1 among them)."""

    params: FilamentParams
    theta: np.ndarray
    slip_period: float
    rotation_rate: float
    residual: float
    multipliers: np.ndarray
    wall_seconds: float

    @property
    def stable(self) -> bool:
        """All multipliers but the trivial one (the nearest to 1) inside the unit circle."""
        k = int(np.argmin(np.abs(self.multipliers - 1.0)))
        return bool(np.all(np.abs(np.delete(self.multipliers, k)) < 1.0))


def circular_field(params: FilamentParams):
    """The circular rotating field of ``params``; InputError for any other field."""
    from ..model.fields import RotatingField

    field = params.built_field()
    if not isinstance(field, RotatingField) or field.bx != field.by or field.bx == 0:
        raise InputError(
            "slip orbits need a circular rotating field (--field rotating with bx = by), whose turn "
            "and time shift are a symmetry; this is the "
            f"{'seed' if params.field is None else repr(params.field.kind)} field."
        )
    return field


def find_slip_orbit(
    params: FilamentParams,
    guess: tuple[np.ndarray, float] | None = None,
    options: SolverOptions = SLIP_OPTIONS,
    tol: float = SLIP_TOL,
) -> SlipOrbit:
    """The gait beyond step-out of ``params`` (module docstring), from ``guess`` =
    ``(theta_0, T)`` or, by default, from a run of ``simulate`` from the straight start:
    its shape after ``GUESS_PERIODS`` field periods, and the time its lag then takes to grow
    by 2 pi.

    Raises InputError where the field is not a circular rotating one, ComputationError
    where the filament does not slip (it is synchronous: :func:`~magfil.orbit.find_orbit`)
    or the solve does not converge.
    """
    start = time.perf_counter()
    field = circular_field(params)
    n = params.n_links
    theta0, T0 = _guess(params, field) if guess is None else (np.asarray(guess[0], float), float(guess[1]))
    section = float(np.mean(theta0))
    flows = {}

    def equations(z, options):
        theta, T = z[:n], z[n]
        if not T > 0:
            return np.full(n + 1, 1e3)
        if options not in flows:
            flows[options] = _field_frame_flow(params, options)
        return _slip_residual(flows[options], theta, T, field.frequency, section)

    z, residual, options = _solve(equations, np.append(theta0, T0), tol, options)
    return _slip_orbit(params, z[:n], float(z[n]), residual, options, start)


def _field_frame_flow(params: FilamentParams, options: SolverOptions):
    """``(theta_0, T) -> theta(T)``: the links' angles after ``T`` from ``theta_0`` at ``t = 0``."""
    from .gait import filament_system

    system = filament_system(params)

    def flow(theta0, T):
        # three instants: scikit-sundae returns every step for a span of two
        run = system.integrate(geometry.pack((0.0, 0.0), theta0), np.array([0.0, T / 2, T]), options)
        return geometry.unpack(run.y[-1])[1]

    return flow


def _slip_residual(flow, theta, T: float, w: float, section: float) -> np.ndarray:
    """The ``N + 1`` equations of the slip orbit: one turn lost to the field in ``T``, on the section."""
    return np.append(flow(theta, T) - theta - (w * T - 2 * np.pi), np.mean(theta) - section)


STALL_FACTOR = 1e3  # a residual this near the tolerance at the tightest integration is its noise


class _Stalled(ComputationError):
    """The solve stalled at the integration's noise, within ``STALL_FACTOR`` of its tolerance."""


def _solve(
    equations, z0: np.ndarray, tol: float, options: SolverOptions
) -> tuple[np.ndarray, float, SolverOptions]:
    """The root of ``equations(z, options)`` near ``z0`` (MINPACK's hybrid method), its
    residual and the options it was reached with. Where the residual stalls above ``tol``
    (the integration's error over a long slip period: ~1e-8 over 40 field periods at
    ``rtol = 1e-11``), the integration is tightened 100x (as far as ``rtol = 1e-13``) and the
    root solved again from there; ComputationError if it still is above."""
    from scipy.optimize import root

    from .newton import tighter

    while True:
        sol = root(equations, z0, args=(options,), method="hybr", options={"xtol": 1e-13})
        residual = float(np.max(np.abs(equations(sol.x, options))))
        if residual <= tol:
            return sol.x, residual, options
        finer = tighter(options)
        if finer is None:
            error = _Stalled if residual <= STALL_FACTOR * tol else ComputationError
            raise error(
                f"the slip orbit did not converge: residual {residual:.3g} > {tol:g} ({sol.message.strip()})"
            )
        z0, options = sol.x, finer


def _slip_orbit(params, theta, T: float, residual: float, options, start: float) -> SlipOrbit:
    """The :class:`SlipOrbit` of a solved ``(theta, T)``, with its multipliers: the exact
    derivative of the field-frame return map (the variational equation over ``T``)."""
    from .gait import filament_system
    from .shooting import PeriodMap

    system = dataclasses.replace(filament_system(params), period=T, turn=None)
    base, M = PeriodMap(system, options).monodromy(theta)
    mu = np.linalg.eigvals(M)
    mu = mu[np.argsort(-np.abs(mu), kind="stable")]
    rate = float(np.mean(base - theta) / T)
    return SlipOrbit(params, theta, T, rate, residual, mu, time.perf_counter() - start)


# ------------------------------------------------------------------ towards step-out
STEP_OUT_POINTS = 9  # slip orbits of a branch towards step-out, the first included
STEP_OUT_RATIO = 0.75  # each at this fraction of the previous one's slip frequency
STEP_OUT_FIT = 6  # the points nearest step-out that its extrapolation fits
STEP_OUT_DEGREE = 4  # the degree of that fit, a polynomial in Omega^2
# A point that does not converge from its predictor is tried again after one halfway to it,
# down to steps of 2^-HALVINGS of a whole one; not where it stalled at the integration's noise
HALVINGS = 4


@dataclass(frozen=True)
class SlipBranch:
    """Slip orbits towards step-out, each at a slip frequency ``Omega = 2 pi / T`` given
    and the ``parameter`` solved for: ``orbits[i]`` has ``Omega = slip_frequency[i]`` at
    ``parameter = values[i]``. ``step_out`` is the parameter at ``Omega -> 0``, where the
    slip period diverges (:func:`slip_branch`), and ``step_out_error`` the difference of
    its extrapolation from one point fewer."""

    parameter: str
    slip_frequency: np.ndarray
    values: np.ndarray
    orbits: tuple[SlipOrbit, ...]
    step_out: float
    step_out_error: float
    wall_seconds: float
    stopped: str | None = None  # why the branch ended before the points asked for


def slip_branch(
    params: FilamentParams,
    parameter: str = "mason_number",
    points: int = STEP_OUT_POINTS,
    ratio: float = STEP_OUT_RATIO,
    options: SolverOptions = SLIP_OPTIONS,
    tol: float = SLIP_TOL,
) -> SlipBranch:
    """The slipping gait of ``params`` followed to step-out, and the step-out itself.

    Step-out is a saddle-node on the invariant circle (SNIC; Strogatz, *Nonlinear Dynamics
    and Chaos*, §4.3 and §8.4): the slip orbit's period diverges as ``(p_c - p)^(-1/2)`` where
    the synchronous gait and the one lagging by more than 90 degrees are born in a fold of
    the period map (docs/bifurcations.md). Near it a branch in ``p`` needs ever smaller steps;
    in the slip frequency ``Omega = 2 pi / T`` it does not: ``p(Omega)`` is smooth in
    ``Omega^2`` with ``p(0) = p_c``, for the rigid rod ``12 m(Omega) = sqrt(w^2 - Omega^2)``
    (Adler). So the branch fixes ``Omega`` and solves for ``(theta_0, p)``, the same ``N + 1``
    equations as :func:`find_slip_orbit` with ``p`` in the place of ``T``, at ``points``
    slip frequencies falling by ``ratio`` from that of ``params``'s slip orbit; each starts
    from the last two or three, extrapolated in ``Omega^2``. A point that does not converge
    is tried again after one halfway to it (down to ``HALVINGS`` halvings; in ``Sp`` the first
    step can double ``Sp``), and then ends the branch there (``stopped`` says why) if
    ``STEP_OUT_FIT`` points are in hand, else raises ComputationError: the integration's error
    grows as ``T^2`` (over 40 field periods at N = 10 the residual stalls at 2.5e-8 even at
    ``rtol = 1e-13``). ``p_c`` is a polynomial of degree ``STEP_OUT_DEGREE`` in ``Omega^2``
    through the ``STEP_OUT_FIT`` points nearest step-out, evaluated at 0.

    ``parameter`` is one of ``"mason_number"``, ``"sperm_number"``, ``"m0_fraction"``. Each
    point costs ``~N + 5`` integrations over its slip period, which grows as ``1 / Omega``:
    at N = 10, 9 points to ``Omega = 0.1 Omega_start`` take ~20 s.
    """
    from ..validation import require_choice, require_int, require_positive
    from .gait import CONTINUABLE

    start = time.perf_counter()
    require_choice("parameter", parameter, CONTINUABLE)
    points = require_int("points", points, STEP_OUT_FIT, 64)
    if not 0.0 < ratio < 1.0:
        raise InputError(f"ratio must lie in (0, 1), got {ratio!r}.")
    tol = require_positive("tol", tol)
    first = find_slip_orbit(params, options=options, tol=tol)
    w = circular_field(params).frequency
    n = params.n_links
    section = float(np.mean(first.theta))
    targets = list((2 * np.pi / first.slip_period) * ratio ** np.arange(1, points))
    orbits, stopped = [first], None
    while targets:
        W = targets[0]
        T, begun = 2 * np.pi / W, time.perf_counter()

        def equations(z, options, T=T):
            try:
                at = params.replace(**{parameter: float(z[n])})
            except InputError:
                return np.full(n + 1, 1e3)
            return _slip_residual(_field_frame_flow(at, options), z[:n], T, w, section)

        omega, values = _slip_frequencies(orbits), _values(orbits, parameter)
        known = [np.append(o.theta, v) for o, v in zip(orbits, values, strict=True)]
        guess = _extrapolated(omega**2, known, W**2)
        try:
            z, residual, reached = _solve(equations, guess, tol, options)
        except ComputationError as exc:
            if not isinstance(exc, _Stalled) and omega[-1] - W > 0.5**HALVINGS * (1 - ratio) * omega[-1]:
                targets.insert(0, 0.5 * (omega[-1] + W))  # halfway first, from a nearer predictor
                continue
            if len(orbits) < STEP_OUT_FIT:
                raise
            stopped = f"at Omega = {W:.4g} (T = {T:.4g}): {exc}"
            break
        targets.pop(0)
        at = params.replace(**{parameter: float(z[n])})
        orbits.append(_slip_orbit(at, z[:n], T, residual, reached, begun))
    omega, values = _slip_frequencies(orbits), _values(orbits, parameter)
    p_c = step_out_extrapolation(omega, values)
    error = abs(step_out_extrapolation(omega[:-1], values[:-1]) - p_c)
    wall = time.perf_counter() - start
    return SlipBranch(parameter, omega, values, tuple(orbits), p_c, error, wall, stopped)


def _slip_frequencies(orbits) -> np.ndarray:
    """``Omega = 2 pi / T`` of each orbit."""
    return np.array([2 * np.pi / o.slip_period for o in orbits])


def _values(orbits, parameter: str) -> np.ndarray:
    """The ``parameter`` of each orbit's filament."""
    return np.array([float(getattr(o.params, parameter)) for o in orbits])


def _extrapolated(x, rows, at: float) -> np.ndarray:
    """The polynomial through the last (up to) three ``(x, row)`` at ``at``."""
    x, rows = np.asarray(x[-3:]), np.asarray(rows[-3:])
    if len(x) == 1:
        return rows[0]
    return np.array([np.polyval(np.polyfit(x, col, len(x) - 1), at) for col in rows.T])


def step_out_extrapolation(omega, values) -> float:
    """The parameter at ``Omega = 0`` from ``(Omega, p)`` of a slip branch: the polynomial
    of degree ``STEP_OUT_DEGREE`` in ``Omega^2`` fitted to the ``STEP_OUT_FIT`` points of
    least ``Omega`` (interpolating, where there are fewer)."""
    order = np.argsort(omega)[:STEP_OUT_FIT]
    x, y = np.asarray(omega)[order] ** 2, np.asarray(values)[order]
    return float(np.polyval(np.polyfit(x, y, min(STEP_OUT_DEGREE, len(x) - 1)), 0.0))


def _guess(params: FilamentParams, field) -> tuple[np.ndarray, float]:
    """The shape after ``GUESS_PERIODS`` field periods from straight, and the slip period:
    the time between the last two instants at which the lag passes a whole turn."""
    from ..simulation import simulate

    samples = 64
    run = simulate(params, periods=GUESS_PERIODS, samples_per_period=samples)
    t = np.asarray(run.times)
    lag = field.frequency * t + field.phase - np.mean(np.asarray(run.angles), axis=1)
    turns = np.floor(lag / (2 * np.pi))
    passes = np.flatnonzero(np.diff(turns) > 0)
    if passes.size < 2:
        raise ComputationError(
            f"the filament does not slip behind the field in {GUESS_PERIODS} periods (it lags by "
            f"{lag[-1] % (2 * np.pi):.3g} rad and keeps up): it is synchronous, a gait of find_orbit."
        )
    i, k = passes[-2], passes[-1]
    T = float(t[k] - t[i])
    y = run.states[i + 1]
    # the shape at the pass, turned back to t = 0 by the symmetry: theta - w t_i
    theta = geometry.unpack(y)[1] - field.frequency * t[i + 1]
    return theta, T
