"""Gaits of the filament as periodic orbits of its shape: :func:`find_orbit`.

The field ``B = (1, sin t)`` has period ``T = 2 pi``. The right-hand side of seed eqs. 2-8
does not depend on the left-end position ``(x_1, y_1)`` (translation invariance), so the
link angles ``theta (N,)`` obey a closed ODE; its period map ``P`` is shot for a fixed point
``P(theta) = theta`` with :mod:`magfil.orbit.newton`. On the orbit, ``D`` - the
x-displacement of the midpoint ``s = 1/2`` per field period (seed §3.1) - is the same
after every period, so one period from the orbit state replaces the seed's 25-period run.

Symmetries (docs/bifurcations.md):

* translation of ``(x_1, y_1)``: the two trivial multipliers 1 of the full state's
  monodromy; they are factored out by shooting on ``theta`` only;
* the mirror ``y -> -y`` with the half-period shift ``t -> t + pi``: ``B(t + pi)`` is the
  mirror image of ``B(t)``, so with ``theta(t)`` also ``-theta(t + pi)`` is a solution. A
  gait is either mirror-symmetric, ``theta(t + pi) = -theta(t)``, or one of a mirror pair
  with the same ``D``. On a symmetric gait ``P = G o G`` with ``G = S o H`` (``H`` the
  half-period map, ``S theta = -theta``), so the multipliers of ``P`` are the squares of
  those of ``G``: a multiplier of ``G`` through -1 shows up as one of ``P`` through +1 - a
  symmetry-breaking pitchfork, not a fold.
* whole turns: every link angle turned by ``2 pi`` is the same filament, so the period
  map is taken modulo whole turns (``PeriodicSystem.turn``). In the seed's field the static
  component fixes a direction and no gait turns; in a rotating field the filament turns
  with it, once a period, and that gait is a fixed point of ``P`` modulo the turn.

What shooting needs of the field (:func:`require_orbit_field`): it is uniform (a
position-dependent field, such as a dipole's, makes the shape's ODE depend on where the
filament is) and repeats after the shot's ``period_multiple * 2 pi``. The mirror symmetry is
the field's, ``B(t + pi) = (B_x, -B_y)(t)`` (:func:`mirror_symmetric_field`): only then are
the half-period map ``G`` and its multipliers used.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .._version import __version__
from ..errors import InputError
from ..integrate import integrate
from ..model import FilamentModel, geometry
from ..params import FilamentParams, SolverOptions
from ..simulation import PERIOD, midpoint_velocities, quadrature_rule, simulate
from ..validation import MIN_SAMPLES_PER_PERIOD, require_choice, require_int, require_positive
from .newton import JVP_KINDS, AndersonShort, NoiseStall, choose_method, solve_fixed_point, tighter
from .shooting import (
    ARNOLDI_FLOOR,
    MirroredMap,
    PeriodicSystem,
    PeriodMap,
    Work,
    WorkRecord,
    floquet_multipliers,
    sort_multipliers,
)

ORBIT_OPTIONS = SolverOptions(rtol=1e-11, atol=1e-11)  # P to ~1e-9 (Sp <= 6, N = 10), below ORBIT_TOL
ORBIT_TOL = 1e-8  # max |P(theta) - theta| at which Newton stops
GUESS_PERIODS = 4  # periods of simulate() from straight that make the default guess
# The guess is a transient: it runs at simulate's default tolerances (a third of the cost of
# ORBIT_OPTIONS per period at N = 100); Newton-Picard then works at ORBIT_OPTIONS.
GUESS_OPTIONS = SolverOptions()
# Where the orbit shot from that guess is unstable (the transient does not settle there), the
# transient runs on to the seed's 25 periods and is shot again from there.
SETTLED_PERIODS = 25
SYMMETRY_TOL = 1e-6  # max |theta(t + pi) + theta(t)| of a mirror-symmetric gait
# An orbit shot over m > 1 field periods whose shape repeats after a divisor d of m, to
# this (rad), is a period-d gait (OrbitResult.least_period_multiple)
LEAST_PERIOD_TOL = 1e-6
# A straight start whose last half period is mirror-symmetric to this (rad) is shot on G
# first (half-period evaluations); it keeps that gait only if it is stable.
SYMMETRIC_START = 0.1
N_MULTIPLIERS = 6  # leading Floquet multipliers kept
ORBIT_FORMAT = "magfil-orbit-1"  # the "format" key of OrbitResult.save's JSON
# What find_orbit shot from (OrbitResult.start): the caller's guess, the straight start's
# GUESS_PERIODS of simulate, or that transient run on to SETTLED_PERIODS because the orbit
# shot from the first was unstable or its Anderson periods fell short; "unrecorded" in a
# file saved before the field existed.
ORBIT_STARTS = ("guess", "straight", "settled", "unrecorded")


def filament_system(params: FilamentParams) -> PeriodicSystem:
    """The filament of seed §2 as a :class:`PeriodicSystem`: state ``(x1, y1, theta)``,
    ``theta`` taken modulo whole turns of the filament."""
    model = FilamentModel.from_params(params)
    if params.hydrodynamics == "sbt":  # shooting needs the exact derivative, not a Newton matrix
        model = dataclasses.replace(model, drag=dataclasses.replace(model.drag, newton="difference"))
    return PeriodicSystem(
        rhs=model.rhs,
        jacobian=model.jacobian,
        size=geometry.state_size(params.n_links),
        period=PERIOD,
        n_neutral=2,
        integrator=functools.partial(_filament_flow, model),
        variational=functools.partial(_filament_variational, model),
        turn=np.full(params.n_links, 2.0 * np.pi),
    )


# Instants (over one field period, none at a special phase) at which a field is compared
# with itself shifted, and the agreement asked, relative to its largest component there
FIELD_PROBE_TIMES = (np.arange(16) + 0.3183) * (PERIOD / 16)
FIELD_PROBE_TOL = 1e-12
MAX_PERIOD_MULTIPLE = 64  # as PeriodMap's period_multiple


def field_name(params: FilamentParams) -> str:
    return "seed's" if params.field is None else repr(params.field.kind)


def _shifted_agrees(field, shift: float, mirror: bool) -> bool:
    """``B(t + shift) = B(t)`` (or its mirror image ``(B_x, -B_y)(t)``) at FIELD_PROBE_TIMES."""
    from ..model.fields import uniform_values

    now = uniform_values(field, FIELD_PROBE_TIMES)
    later = uniform_values(field, FIELD_PROBE_TIMES + shift)
    if mirror:
        now = now * np.array([1.0, -1.0])
    scale = max(1.0, float(np.max(np.abs(now))))
    return bool(np.max(np.abs(later - now)) <= FIELD_PROBE_TOL * scale)


def orbit_method(params: FilamentParams, method: str = "auto") -> str:
    """:func:`~magfil.orbit.newton.choose_method` for the filament: ``"auto"`` is ``"krylov"``
    at every N for slender-body hydrodynamics, else dense up to ``newton.DENSE_MAX`` links.

    The slender body's exact Jacobian is a difference of ``N + 2`` mobility solves
    (``filament_system``), and the variational equation needs it at every right-hand side:
    at N = 20, Sp = 3 (same polarity) the dense orbit took 72 s, the Krylov one 3.0 s, with
    the same leading multiplier (0.14946 and 0.149459) and D (docs/bifurcations.md).
    """
    if method == "auto" and params.hydrodynamics == "sbt":
        return "krylov"
    return choose_method(method, params.n_links)


def require_orbit_field(params: FilamentParams, period_multiple: int | None = 1) -> None:
    """Raise :class:`~magfil.errors.InputError` unless ``params``' field allows shooting
    over ``period_multiple`` field periods ``2 pi``: it exerts a torque (``Mn > 0`` and
    ``B`` not zero: else every orientation of the straight filament is a fixed point, the
    rotation a symmetry with a multiplier 1 that a continuation in Mn reported as a branch
    point at Mn = 0), is uniform (else the shape alone obeys no closed ODE) and repeats
    after ``period_multiple * 2 pi`` (a field of frequency
    0.5 repeats only after 4 pi: ``period_multiple`` must then be even; ``None``: after
    some multiple up to ``MAX_PERIOD_MULTIPLE``)."""
    from ..model.fields import uniform_values

    field = params.built_field()
    name = field_name(params)
    if params.mason_number == 0:
        raise InputError(
            "periodic gaits need a magnetic torque: at Mn = 0 the filament only relaxes, every "
            "orientation of the straight filament is a fixed point and none moves; take Mn > 0."
        )
    if not getattr(field, "uniform", False):
        raise InputError(
            f"periodic gaits need a uniform field: the {name} field depends on position, so the "
            "shape alone obeys no closed ODE (the filament's position matters); simulate it instead."
        )
    if not np.any(uniform_values(field, FIELD_PROBE_TIMES)):
        raise InputError(
            f"periodic gaits need a magnetic torque: in the {name} field the filament only relaxes, "
            "every orientation of the straight filament is a fixed point and none moves."
        )
    if period_multiple is not None and _shifted_agrees(field, period_multiple * PERIOD, mirror=False):
        return
    repeat = next(
        (m for m in range(1, MAX_PERIOD_MULTIPLE + 1) if _shifted_agrees(field, m * PERIOD, mirror=False)),
        None,
    )
    if repeat is None:
        raise InputError(
            f"the {name} field does not repeat within {MAX_PERIOD_MULTIPLE} field periods 2 pi: "
            "it has no periodic gait to shoot for."
        )
    if period_multiple is None:
        return
    raise InputError(
        f"the {name} field repeats only after {repeat} x 2 pi, not after period_multiple = "
        f"{period_multiple}: shoot over a multiple of {repeat} field periods (period_multiple, "
        "magfil orbit --period-multiple)."
    )


def mirror_symmetric_field(params: FilamentParams) -> bool:
    """``B(t + pi) = (B_x, -B_y)(t)``: half a period on, the field is its own mirror image
    in the x-axis (the seed's, a square wave, any odd harmonics of ``B_y`` about a static
    ``B_x``), so that mirror-symmetric gaits exist and ``P = G o G`` (module docstring)."""
    field = params.built_field()
    return bool(getattr(field, "uniform", False)) and _shifted_agrees(field, PERIOD / 2, mirror=True)


def _filament_flow(model: FilamentModel, y0, times, options):
    """The period map's integration: CVODE with compiled callbacks where the model's pieces
    allow it (:mod:`magfil.native`: the same run as scikit-sundae's, step for step), else
    :func:`magfil.integrate.integrate` with the model's Python callbacks."""
    from .. import native  # its kernels load on first use, not with magfil.orbit

    y0 = np.asarray(y0, dtype=float)
    if native.supported(model, options, y0.size):
        return native.integrate_model(model, y0, times, options)
    return integrate(model.rhs, y0, times, options, jac=model.jacobian)


def _filament_variational(model: FilamentModel, z0, blocks: int, times, options):
    """The variational integration with compiled callbacks (:func:`magfil.native.integrate_variational`)
    where the model's pieces and the options allow it, else ``None`` (the Python callbacks)."""
    from .. import native

    if not native.variational_supported(model, options, np.size(z0)):
        return None
    return native.integrate_variational(model, z0, blocks, times, options)


@dataclass(frozen=True)
class OrbitResult:
    """A periodic gait: where it is, what it does, whether it is stable, what it cost.

    ``state (N + 2,)`` is the state at ``t = 0`` (phase of the field) with the left end at
    the origin; ``multipliers`` are the leading Floquet multipliers of the shape over
    ``period``, by decreasing modulus (the two trivial multipliers 1 of translation are
    not among them). ``start`` is what the orbit was shot from (``ORBIT_STARTS``).
    """

    params: FilamentParams
    options: SolverOptions
    period_multiple: int
    state: np.ndarray
    drift: float  # D: midpoint x-displacement per field period (mean over the orbit period)
    residual: float  # max |P(theta) - theta|
    multipliers: np.ndarray
    mirror_symmetric: bool
    method: str
    work: WorkRecord
    wall_seconds: float
    version: str = __version__
    start: str = "guess"
    # the least number of field periods after which the shape repeats (a divisor of
    # period_multiple: 1 where a shot over 2 periods found a period-1 gait); None where
    # unrecorded (a file saved before the field existed)
    least_period_multiple: int | None = None

    @property
    def period(self) -> float:
        """Period of the orbit, ``period_multiple * 2 pi``."""
        return self.period_multiple * PERIOD

    @property
    def theta(self) -> np.ndarray:
        return geometry.unpack(self.state)[1]

    @property
    def spectral_radius(self) -> float:
        return float(np.max(np.abs(self.multipliers)))

    @property
    def stable(self) -> bool:
        """All Floquet multipliers inside the unit circle."""
        return self.spectral_radius < 1.0

    def to_dict(self) -> dict:
        """A JSON-ready summary."""
        return {
            "params": self.params.to_dict(),
            "period_multiple": self.period_multiple,
            "period": self.period,
            "D": self.drift,
            "residual": self.residual,
            "multipliers": [[float(m.real), float(m.imag)] for m in self.multipliers],
            "stable": self.stable,
            "mirror_symmetric": self.mirror_symmetric,
            "method": self.method,
            "work": self.work.__dict__,
            "solver": self.options.to_dict(),
            "wall_seconds": self.wall_seconds,
            "version": self.version,
            "start": self.start,
            "least_period_multiple": self.least_period_multiple,
        }

    def save(self, path) -> Path:
        """Write the orbit to ``path`` as JSON (the :meth:`to_dict` summary plus the state).

        Floats are written by ``repr``, which round-trips exactly, so :meth:`load` gives
        back the same state to the last bit - a saved gait is a guess as good as the
        original.
        """
        data = self.to_dict() | {"format": ORBIT_FORMAT, "state": [float(x) for x in self.state]}
        path = Path(path)
        tmp = path.with_name(path.name + ".tmp")
        tmp.write_text(json.dumps(data, indent=1))
        os.replace(tmp, path)
        return path

    @classmethod
    def load(cls, path) -> OrbitResult:
        """An :class:`OrbitResult` from a file of :meth:`save`."""
        try:
            data = json.loads(Path(path).read_text())
        except UnicodeDecodeError:
            raise InputError(
                f"{path} is not an orbit file: magfil orbit --save writes JSON (a branch of "
                "magfil continue is NetCDF)."
            ) from None
        except (OSError, ValueError) as exc:
            raise InputError(f"cannot read an orbit from {path}: {exc}.") from None
        if not isinstance(data, dict) or data.get("format") != ORBIT_FORMAT:
            raise InputError(f"{path} is not an orbit file of magfil (no format {ORBIT_FORMAT!r}).")
        params = FilamentParams.from_dict(data["params"])
        state = np.array(data["state"], dtype=float)
        if state.shape != (params.n_links + 2,):
            raise InputError(
                f"{path}: the state has {state.size} values, N + 2 = {params.n_links + 2} expected."
            )
        return cls(
            params=params,
            options=SolverOptions.from_dict(data["solver"]),
            period_multiple=int(data["period_multiple"]),
            state=state,
            drift=float(data["D"]),
            residual=float(data["residual"]),
            multipliers=np.array([complex(re, im) for re, im in data["multipliers"]]),
            mirror_symmetric=bool(data["mirror_symmetric"]),
            method=str(data["method"]),
            work=WorkRecord(**data["work"]),
            wall_seconds=float(data["wall_seconds"]),
            version=str(data["version"]),
            start=str(data.get("start", "unrecorded")),
            least_period_multiple=_optional_int(data.get("least_period_multiple")),
        )


def _optional_int(value) -> int | None:
    return None if value is None else int(value)


def _initial_shape(params: FilamentParams, guess, options: SolverOptions) -> tuple[np.ndarray, float | None]:
    """``(theta, asymmetry)``: the guess's link angles and, for the default (straight) start,
    :func:`_last_shape`'s asymmetry (``None`` for a caller's guess)."""
    n = params.n_links
    if guess is None:
        run = simulate(
            params, periods=GUESS_PERIODS, samples_per_period=MIN_SAMPLES_PER_PERIOD, options=GUESS_OPTIONS
        )
        return _last_shape(run)
    if isinstance(guess, OrbitResult):
        guess = guess.theta
    guess = np.asarray(guess, dtype=float)
    if guess.shape == (n + 2,):
        guess = geometry.unpack(guess)[1]
    if guess.shape != (n,) or not np.isfinite(guess).all():
        raise InputError(
            f"guess must be N = {n} finite link angles or a state of length {n + 2}, "
            f"got an array of shape {guess.shape}."
        )
    return guess.copy(), None


def _last_shape(run) -> tuple[np.ndarray, float]:
    """``(theta, asymmetry)`` at the end of a run sampled ``MIN_SAMPLES_PER_PERIOD`` times a
    period: how far its last half period is from mirror-symmetric, ``max |theta(t_end) +
    theta(t_end - T/2)|``."""
    theta = geometry.unpack(run.states[-1])[1].copy()
    theta_before = geometry.unpack(run.states[-1 - MIN_SAMPLES_PER_PERIOD // 2])[1]  # T/2 earlier
    return theta, mirror_asymmetry(theta_before, theta)


def drift_observer(params: FilamentParams, period_multiple: int):
    """``(times, observer)`` for :class:`PeriodMap`: ``(D per field period, mirror-symmetric?)``.

    ``D`` is simulate's Gauss-Legendre quadrature of the midpoint velocity
    (``quadrature_rule``, ``D_QUADRATURE_NODES`` nodes per field period, spectrally accurate
    on a periodic motion), averaged over the ``period_multiple`` field periods; the shape at
    half a period tells a mirror-symmetric gait (module docstring).
    """
    model = FilamentModel.from_params(params)
    t_quad, weights = quadrature_rule(period_multiple)
    # t = 0 is the start itself (the integrator's first output), t = pi half a period on
    times = np.concatenate([[0.0, PERIOD / 2], t_quad.ravel()])
    mirror_field = mirror_symmetric_field(params)  # else no gait is mirror-symmetric

    def observe(t, states):
        u = midpoint_velocities(model, t[2:], states[2:])[:, 0]
        drift = float(np.mean(u.reshape(period_multiple, -1) @ weights))
        theta0, theta_half = geometry.unpack(states[:2])[1]
        return drift, mirror_field and mirror_symmetric_shape(theta0, theta_half)

    return times, observe


def mirror_asymmetry(theta0, theta_half) -> float:
    """``max |theta(pi) + theta(0)|``, angles modulo ``2 pi`` (-theta and -theta + 2 pi are
    the same mirrored shape): 0 on a mirror-symmetric gait."""
    return float(np.max(np.abs(np.angle(np.exp(1j * (np.asarray(theta_half) + np.asarray(theta0)))))))


def mirror_symmetric_shape(theta0, theta_half) -> bool:
    """``theta(pi) = -theta(0)`` to ``SYMMETRY_TOL`` (angles modulo ``2 pi``)."""
    return mirror_asymmetry(theta0, theta_half) < SYMMETRY_TOL


def observed_period_map(
    params: FilamentParams, options: SolverOptions, period_multiple: int = 1, work=None
) -> PeriodMap:
    """The period map of ``params`` whose plain evaluations also measure ``D`` and the symmetry."""
    times, observe = drift_observer(params, period_multiple)
    extra = {} if work is None else {"work": work}
    return PeriodMap(
        filament_system(params),
        options,
        multiple=period_multiple,
        observer=observe,
        observe_times=times,
        **extra,
    )


def orbit_drift(params: FilamentParams, state, period_multiple: int, options: SolverOptions):
    """``(D per field period, mirror-symmetric?)`` from one orbit period starting at ``state``."""
    pmap = observed_period_map(params, options, period_multiple)
    return pmap.observed_at(geometry.unpack(np.asarray(state, dtype=float))[1])


def find_orbit(
    params: FilamentParams,
    guess=None,
    period_multiple: int = 1,
    options: SolverOptions = ORBIT_OPTIONS,
    tol: float = ORBIT_TOL,
    method: str = "auto",
    n_multipliers: int = N_MULTIPLIERS,
    jvp: str = "fd",
) -> OrbitResult:
    """The periodic gait of ``params`` nearest ``guess``, by shooting on the period map.

    Parameters
    ----------
    params
        The filament.
    guess
        Link angles ``(N,)``, a state ``(N + 2,)`` or an :class:`OrbitResult` (e.g. a
        neighbour on a branch). Default: the shape after ``GUESS_PERIODS`` periods of
        :func:`~magfil.simulation.simulate` from the straight start. A mirror-symmetric
        neighbour is shot on the half-period map ``G``; so is a straight start whose last
        half period is mirror-symmetric to ``SYMMETRIC_START``, which keeps that gait only
        if it is stable (an unstable one is not where the transient settles: it is then
        shot on ``P`` from the same start).
    period_multiple
        Shoot for ``P^m(theta) = theta`` (``m = 2``: a period-doubled gait).
    options, tol
        Integration tolerances, and the residual ``max |P(theta) - theta|`` to reach. Where
        Newton stalls at the period map's own noise above ``tol``, the integration is
        tightened 100x (down to ``rtol = 1e-13``) and the solve goes on from there; the
        result's ``options`` are those it converged with.
    method
        ``"dense"`` (whole monodromy, small N), ``"krylov"`` (Newton-Picard-GMRES and
        Arnoldi on monodromy-vector products) or ``"auto"`` (dense up to
        ``newton.DENSE_MAX`` links, Krylov for slender-body hydrodynamics: :func:`orbit_method`).
    jvp
        ``"krylov"`` only: monodromy-vector products by differences of the period map
        (``"fd"``: forward, one period each, for Newton and Arnoldi; where a multiplier lies
        within ``shooting.NEAR_UNIT`` of the unit circle, centred, two, which leaves ~1e-6
        there at N = 100; elsewhere the multipliers are good to ~1e-5 at N = 100 and worse
        where the period map is noisier, 1.5e-4 at N = 20 near its pitchfork:
        docs/scripts/multiplier_accuracy.py) or by the variational equation
        (``"variational"``, exact to the integration, ~20x dearer at N = 100).

    Examples
    --------
    >>> orbit = find_orbit(FilamentParams(sperm_number=2.5, n_links=10))
    >>> orbit.stable, orbit.residual < 1e-8
    (True, True)
    """
    start = time.perf_counter()
    period_multiple = require_int("period_multiple", period_multiple, 1, 64)
    tol = require_positive("tol", tol)
    n_multipliers = require_int("n_multipliers", n_multipliers, 1)
    method = orbit_method(params, method)
    jvp = require_choice("jvp", jvp, JVP_KINDS)
    require_orbit_field(params, period_multiple)
    u0, start_asymmetry = _initial_shape(params, guess, options)
    work = Work()
    if guess is None:
        work.periods += GUESS_PERIODS
    symmetric_guess = isinstance(guess, OrbitResult) and guess.mirror_symmetric
    shoot = _Shot(
        params,
        period_multiple,
        options,
        tol,
        method,
        n_multipliers,
        jvp,
        start,
        work,
        mirror_symmetric_field(params),
    )
    # From straight, Anderson falling short means the start is far from a stable gait: the
    # transient is sent on at once rather than Newton-GMRES (often onto an unstable gait).
    orbit = shoot(u0, symmetric_guess, start_asymmetry, anderson_only=guess is None)
    if guess is None and (orbit is None or not orbit.stable):
        # The straight start's transient does not settle on an unstable gait: it runs on to
        # the seed's SETTLED_PERIODS, and is shot again from there.
        run = simulate(
            params,
            periods=SETTLED_PERIODS - GUESS_PERIODS,
            samples_per_period=MIN_SAMPLES_PER_PERIOD,
            options=GUESS_OPTIONS,
            initial_state=geometry.pack((0.0, 0.0), u0),
        )
        work.periods += SETTLED_PERIODS - GUESS_PERIODS
        u0, start_asymmetry = _last_shape(run)
        orbit, begun = shoot(u0, False, start_asymmetry), "settled"
    else:
        begun = "guess" if guess is not None else "straight"
    least = least_period_multiple(params, orbit.theta, period_multiple, orbit.options, work)
    return dataclasses.replace(
        orbit,
        start=begun,
        least_period_multiple=least,
        work=work.frozen(),
        wall_seconds=time.perf_counter() - start,
    )


def least_period_multiple(params: FilamentParams, theta, period_multiple: int, options, work=None) -> int:
    """The least ``d`` dividing ``period_multiple`` with ``max |P^d(theta) - theta| <=
    LEAST_PERIOD_TOL``: after how many field periods the gait through ``theta`` repeats.

    ``theta`` is a fixed point of ``P^period_multiple``; a shot over two periods from a
    period-1 gait's neighbourhood converges back to that gait, which this tells. Costs up to
    ``period_multiple / 2`` plain periods (none for ``period_multiple = 1``), counted in ``work``.
    """
    theta = np.asarray(theta, dtype=float)
    if period_multiple == 1:
        return 1
    pmap = PeriodMap(filament_system(params), options, **({} if work is None else {"work": work}))
    image = theta
    for d in range(1, period_multiple // 2 + 1):
        image = pmap(image)
        if period_multiple % d == 0 and np.max(np.abs(image - theta)) <= LEAST_PERIOD_TOL:
            return d
    return period_multiple


@dataclass(frozen=True)
class _Shot:
    """find_orbit's settings, shooting from a start; ``work`` counts every shot."""

    params: FilamentParams
    period_multiple: int
    options: SolverOptions
    tol: float
    method: str
    n_multipliers: int
    jvp: str
    start: float  # perf_counter at find_orbit's start
    work: Work
    mirror_field: bool  # mirror_symmetric_field(params): else no gait is shot on G

    def __call__(
        self, u0, symmetric_guess: bool, asymmetry: float | None, anderson_only: bool = False
    ) -> OrbitResult | None:
        """The orbit from ``u0``: on G first for a symmetric guess or start (the start's
        gait kept only if stable), else on P; ``None`` where ``anderson_only`` and P's
        Anderson periods fall short (:class:`~magfil.orbit.newton.AndersonShort`)."""
        params, options, multiple, work = self.params, self.options, self.period_multiple, self.work
        symmetric_start = asymmetry is not None and asymmetry <= SYMMETRIC_START
        mirrored = (symmetric_guess or symmetric_start) and self.mirror_field
        if mirrored and self.method == "krylov" and multiple == 1:
            orbit = _mirror_symmetric_orbit(
                params, u0, options, self.tol, self.n_multipliers, self.jvp, self.start, work
            )
            # From straight, an unstable symmetric gait is not where the transient settles.
            if orbit is not None and (symmetric_guess or orbit.stable):
                return orbit
        pmap = observed_period_map(params, options, multiple, work=work)
        # difference-product multipliers are computed here, on G where the orbit is symmetric
        own_multipliers = self.method == "krylov" and multiple == 1 and self.jvp == "fd"
        while True:
            try:
                fixed = solve_fixed_point(
                    pmap,
                    u0,
                    tol=self.tol,
                    method=self.method,
                    n_multipliers=0 if own_multipliers else self.n_multipliers,
                    jvp=self.jvp,
                    anderson_only=anderson_only,
                )
                break
            except AndersonShort:
                return None
            except NoiseStall as stall:
                # stalled at the period map's noise: the same solve, tighter, from where it stopped
                options = tighter(options)
                if options is None:
                    raise
                u0 = stall.u
                pmap = observed_period_map(params, options, multiple, work=work)
        state = geometry.pack((0.0, 0.0), fixed.u)
        drift, symmetric = pmap.observed_at(fixed.u)  # dense: one more period (the last was variational)
        multipliers = fixed.multipliers
        if own_multipliers:
            multipliers = _krylov_multipliers(pmap, fixed, symmetric, self.n_multipliers)
        return OrbitResult(
            params=params,
            options=options,
            period_multiple=multiple,
            state=state,
            drift=drift,
            residual=fixed.residual,
            multipliers=multipliers,
            mirror_symmetric=symmetric,
            method=fixed.method,
            work=work.frozen(),
            wall_seconds=time.perf_counter() - self.start,
        )


def _krylov_multipliers(pmap: PeriodMap, fixed, symmetric: bool, count: int) -> np.ndarray:
    """The leading multipliers of the orbit ``fixed`` by Arnoldi on difference products
    (:func:`~magfil.orbit.shooting.floquet_multipliers`: centred near the unit circle).

    On a mirror-symmetric orbit ``P = G o G`` (``G = S o H``, :class:`MirroredMap`), so the
    multipliers are the squares of ``G``'s, and each of ``G``'s products costs half a period:
    used when ``G`` fixes the orbit to within ``SYMMETRY_TOL`` (one more half period, the
    base of the products). Otherwise, and for an asymmetric orbit, on ``P`` around its image.
    """
    u, n = fixed.u, fixed.u.size
    count = min(count, n)
    if symmetric:
        gmap = MirroredMap(pmap.system, pmap.options, work=pmap.work)
        Gu = gmap(u)
        if np.max(np.abs(Gu - u)) <= SYMMETRY_TOL:
            # P's floor on G's multipliers, whose squares they are
            floor = np.sqrt(ARNOLDI_FLOOR)
            mu, _ = floquet_multipliers(gmap, u, count, Gu, floor=floor)
            return sort_multipliers(np.asarray(mu) ** 2)
    mu, _ = floquet_multipliers(pmap, u, count, fixed.image)
    return mu


def _mirror_symmetric_orbit(
    params, u0, options, tol, n_multipliers, jvp, start, work: Work
) -> OrbitResult | None:
    """The mirror-symmetric gait near ``u0`` as a fixed point of the half-period map
    ``G = S o H`` (:class:`~magfil.orbit.shooting.MirroredMap`), or ``None`` if shooting on ``G`` fails.

    Every evaluation and product costs half a period. ``P = G o G``, so the multipliers of
    ``P`` are the squares of ``G``'s, ``P(theta) = G(G(theta))`` gives the residual
    reported (one more half period), and D is twice the half period's (the mirror keeps x).
    """
    from .modemap import solve_on_half_period_map
    from .newton import NewtonError

    try:
        gmap, fixed, drift = solve_on_half_period_map(
            params, u0, options, tol, work=work, method="krylov", n_multipliers=n_multipliers, jvp=jvp
        )
    except NewtonError:
        return None
    residual = float(np.max(np.abs(gmap(fixed.image) - fixed.u)))  # P(theta) - theta, image = G(theta)
    return OrbitResult(
        params=params,
        options=options,
        period_multiple=1,
        state=geometry.pack((0.0, 0.0), fixed.u),
        drift=drift,
        residual=residual,
        multipliers=sort_multipliers(np.asarray(fixed.multipliers) ** 2),
        mirror_symmetric=True,
        method="krylov-half-period",
        work=gmap.work.frozen(),
        wall_seconds=time.perf_counter() - start,
    )


def mirror_multipliers(orbit: OrbitResult, count: int = N_MULTIPLIERS) -> np.ndarray:
    """Multipliers of the symmetric half-period map ``G = S o H`` of a mirror-symmetric gait.

    ``G(theta) = -theta(t = pi)`` from ``theta(0) = theta``; its multipliers square to those of
    ``P`` (module docstring). Dense, for small N.
    """
    if not orbit.mirror_symmetric:
        raise InputError("mirror_multipliers needs a mirror-symmetric gait (theta(t + pi) = -theta(t)).")
    half = PeriodMap(filament_system(orbit.params), orbit.options, duration=PERIOD / 2)
    _, dH = half.monodromy(orbit.theta)
    return sort_multipliers(np.linalg.eigvals(-dH))[:count]


CONTINUABLE = ("sperm_number", "m0_fraction", "mason_number")
SYMBOLS = {"sperm_number": "Sp", "m0_fraction": "M0", "mason_number": "Mn"}  # of CONTINUABLE, for labels


def gait_family(
    params: FilamentParams,
    parameter: str = "sperm_number",
    options: SolverOptions = ORBIT_OPTIONS,
    at: Callable[[float], FilamentParams] | None = None,
):
    """The filament's gaits as a :class:`~magfil.orbit.continuation.Family` in ``parameter``.

    ``parameter`` is one of ``CONTINUABLE``; the observable is ``D`` per field period. With
    ``at``, the family is instead ``at(p)`` along any path through the parameters, named
    ``parameter`` (:mod:`magfil.design.gaits`: the field frequency of a physical design,
    which moves Sp and Mn together); ``params`` is then a point of it, for its checks.
    """
    from ..validation import require_choice
    from .continuation import Family

    if at is None:
        require_choice("parameter", parameter, CONTINUABLE)

        def at(p: float) -> FilamentParams:
            return params.replace(**{parameter: float(p)})

    require_orbit_field(params, None)  # uniform and periodic; the period is the continuation's

    def system(p: float) -> PeriodicSystem:
        return filament_system(at(float(p)))

    cache: dict = {}

    def measured(p: float, u, period_multiple: int) -> tuple[float, bool]:
        key = (float(p), np.asarray(u).tobytes(), period_multiple)
        if key not in cache:
            cache.clear()  # one orbit at a time: D and the symmetry of the newest point
            state = geometry.pack((0.0, 0.0), u)
            cache[key] = orbit_drift(at(float(p)), state, period_multiple, options)[:2]
        return cache[key]

    def drift(p: float, u, period_multiple: int) -> float:
        return measured(p, u, period_multiple)[0]

    def mirror_symmetric(p: float, u, period_multiple: int) -> bool:
        return measured(p, u, period_multiple)[1]

    def observe(p: float, period_multiple: int):
        return drift_observer(at(float(p)), period_multiple)

    def mirror_observe(p: float):
        from .modemap import half_period_drift

        return half_period_drift(at(float(p)))

    def twin(p: float, u) -> np.ndarray:
        return MirroredMap(filament_system(at(float(p))), options)(np.asarray(u, dtype=float))

    mirrored = mirror_symmetric_field(params)  # else no G, no twins
    return Family(
        system,
        parameter,
        drift,
        mirror_symmetric,
        observe=observe,
        mirror_observe=mirror_observe if mirrored else None,
        mirror=twin if mirrored else None,
    )
