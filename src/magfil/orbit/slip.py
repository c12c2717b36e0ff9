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
    from scipy.optimize import root

    from .gait import filament_system
    from .shooting import PeriodMap

    start = time.perf_counter()
    field = circular_field(params)
    w = field.frequency
    system = filament_system(params)
    n = params.n_links

    def flow(theta0, T):
        # three instants: scikit-sundae returns every step for a span of two
        run = system.integrate(geometry.pack((0.0, 0.0), theta0), np.array([0.0, T / 2, T]), options)
        return geometry.unpack(run.y[-1])[1]

    theta0, T0 = _guess(params, field) if guess is None else (np.asarray(guess[0], float), float(guess[1]))
    section = float(np.mean(theta0))

    def equations(z):
        theta, T = z[:n], z[n]
        if not T > 0:
            return np.full(n + 1, 1e3)
        return np.append(flow(theta, T) - theta - (w * T - 2 * np.pi), np.mean(theta) - section)

    sol = root(equations, np.append(theta0, T0), method="hybr", options={"xtol": 1e-13})
    theta, T = sol.x[:n], float(sol.x[n])
    residual = float(np.max(np.abs(equations(sol.x))))
    if not residual <= tol:
        raise ComputationError(
            f"the slip orbit did not converge: residual {residual:.3g} > {tol:g} ({sol.message.strip()})"
        )
    # the exact derivative of the return map (the variational equation over T)
    base, M = PeriodMap(dataclasses.replace(system, period=T, turn=None), options).monodromy(theta)
    mu = np.linalg.eigvals(M)
    mu = mu[np.argsort(-np.abs(mu), kind="stable")]
    rate = float(np.mean(base - theta) / T)
    return SlipOrbit(params, theta, T, rate, residual, mu, time.perf_counter() - start)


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
