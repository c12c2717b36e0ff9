"""Run a :class:`~magfil.design.spec.Design` through the sweep engine and read off its answers.

* :func:`frequency_sweep` - the path of ``(Sp, Mn)`` over the design's frequencies, one
  sweep point each, through :func:`magfil.sweep.run_sweep` (parallel, cached in a point
  store shared by every design, resumable, the last cycle's gait kept for
  ``magfil explore``); returns the sweep dataset with ``frequency`` as its dimension and the
  speed ``U = D L f`` in m/s.
* :func:`summarize` - fastest forward and backward frequencies, and the reversal
  frequencies: the sign changes of ``D`` between neighbouring frequencies, located by linear
  interpolation of ``D`` in ``log f`` (in ``f`` for a linear path), stationary points
  (``|D| <= 1e-4``) left out. Where ``D`` jumps (a
  change of mode, as horseshoe -> backward) the interpolated value is only an estimate
  inside its bracket of sampled frequencies, which is reported too: refine the range there.
* :func:`solve` - the reverse question: the length (or ``M0``) in a bracket at which the
  speed at one frequency equals a target (a target of 0 m/s puts a reversal there). A scan
  of ``SCAN_POINTS`` values over the bracket runs as one parallel sweep; the first sign
  change of ``U - target`` is then refined by Brent's method on the same model, one cached
  simulation per step, to ``SOLVE_RTOL`` of the bracket.
"""

from __future__ import annotations

import math
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import ComputationError, InputError
from ..observables import STATIONARY_THRESHOLD
from ..params import SolverOptions
from . import physics
from .spec import Design

if TYPE_CHECKING:
    import xarray as xr

DEFAULT_LINKS = 50  # links of a design run (the seed's 100 moves D by <= 4.4e-4 on the docs example)
DEFAULT_PERIODS = 25  # the seed's protocol, D over the 25th cycle (§3.1)
SAMPLES_PER_PERIOD = 48  # enough for the velocity estimator of D and for 24 frames of gait
SCAN_POINTS = 6  # values of the unknown tried at once before the root is refined
SOLVE_RTOL = 1e-3  # Brent's tolerance, relative to the bracket width
SOLVE_MAXITER = 30
UNKNOWNS = ("length", "m0")


def default_cache() -> Path:
    """The shared point store of designs: ``$MAGFIL_CACHE`` or ``~/.cache/magfil/points``."""
    env = os.environ.get("MAGFIL_CACHE")
    if env:
        return Path(env).expanduser()
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return base / "magfil" / "points"


@dataclass(frozen=True)
class RunSettings:
    """How design points are simulated and where they are cached."""

    n_links: int = DEFAULT_LINKS
    periods: int = DEFAULT_PERIODS
    solver: SolverOptions = SolverOptions()
    cache: Path | None = None  # None: default_cache()
    workers: int | None = None  # local processes (None: all cores)
    progress: bool = False


def _run_path(design_points: list[Design], settings: RunSettings, name: str) -> xr.Dataset:
    """One sweep point per design (each with one frequency): the gathered path dataset."""
    from ..sweep import SweepConfig, run_sweep

    rows = [d.groups()[0] for d in design_points]
    for d in design_points:
        d.check_supported()
    polarity = {d.polarity for d in design_points}
    path: dict[str, list] = {
        "sperm_number": [r["Sp"] for r in rows],
        "mason_number": [r["Mn"] for r in rows],
        "m0_fraction": [r["M0"] for r in rows],
        "drag_ratio": [r["gamma"] for r in rows],
    }
    fixed = {"n_links": settings.n_links, "polarity": polarity.pop()}
    cache = settings.cache if settings.cache is not None else default_cache()
    with tempfile.TemporaryDirectory(prefix="magfil-design-") as tmp:
        config = SweepConfig(
            grid={},
            path={k: tuple(v) for k, v in path.items()},
            fixed=fixed,
            periods=settings.periods,
            samples_per_period=SAMPLES_PER_PERIOD,
            solver=settings.solver,
            output=Path(tmp) / f"{name}.nc",
            name=name,
            shapes=True,
            store=cache,
        )
        ds = run_sweep(config, workers=settings.workers, progress=settings.progress).load()
    return ds


def frequency_sweep(design: Design, settings: RunSettings = RunSettings()) -> xr.Dataset:
    """Simulate ``design`` at each of its frequencies (module docstring); dims ``("frequency",)``."""
    points = [design.with_frequencies([f]) for f in design.frequencies]
    ds = _run_path(points, settings, "design")
    f = np.asarray(design.frequencies)
    ds = ds.assign_coords(frequency=("point", f)).swap_dims({"point": "frequency"}).drop_vars("point")
    ds["frequency"].attrs.update(long_name="field frequency f", units="Hz")
    ds["speed"] = (
        ("frequency",),
        physics.speed(ds["D"].values, design.length, f),
        {"long_name": "mean swimming speed U = D L f (+x: forward)", "units": "m/s"},
    )
    ds.attrs["design"] = _json(design.to_dict())
    ds.attrs["gamma_source"] = design.gamma_source
    ds.attrs["n_links"] = settings.n_links
    return ds


def _json(data: Any) -> str:
    import json

    return json.dumps(data, allow_nan=False)


def sign_changes(x: np.ndarray, y: np.ndarray, log: bool = True) -> list[float]:
    """Where ``y(x)`` changes sign between neighbours, by linear interpolation (in ``log x``).

    Examples
    --------
    >>> sign_changes(np.array([1.0, 2.0, 3.0]), np.array([1.0, -1.0, -2.0]), log=False)
    [1.5]
    """
    return [r for r, _ in _sign_changes(x, y, log)]


def _sign_changes(x, y, log: bool) -> list[tuple[float, tuple[float, float]]]:
    """Each sign change of ``y`` with the pair of ``x`` it lies between."""
    out = []
    u = np.log(x) if log else np.asarray(x, dtype=float)
    for i in range(len(x) - 1):
        a, b = y[i], y[i + 1]
        if not (np.isfinite(a) and np.isfinite(b)) or a * b > 0 or a == b:
            continue
        if a == 0 and i > 0:  # counted once, at the interval that ends on it
            continue
        t = a / (a - b)
        ui = u[i] + t * (u[i + 1] - u[i])
        out.append((float(np.exp(ui) if log else ui), (float(x[i]), float(x[i + 1]))))
    return out


def summarize(ds: xr.Dataset, threshold: float = STATIONARY_THRESHOLD) -> dict[str, Any]:
    """Fastest forward and backward frequencies and speeds, and the reversal frequencies.

    Points with ``|D| <= threshold`` (the stationary criterion of
    :mod:`magfil.observables`) count neither as swimming nor for the sign of ``D``: round-off
    around ``D = 0`` makes no fastest speed and no reversal.
    """
    f = ds["frequency"].values
    U = ds["speed"].values
    moving = np.abs(ds["D"].values) > threshold
    ok = np.isfinite(U) & moving
    out: dict[str, Any] = {"fastest_forward": None, "fastest_backward": None}
    if np.any(ok & (U > 0)):
        i = int(np.nanargmax(np.where(ok, U, -np.inf)))
        out["fastest_forward"] = {"f": float(f[i]), "speed": float(U[i]), "mode": str(ds["mode"].values[i])}
    if np.any(ok & (U < 0)):
        i = int(np.nanargmin(np.where(ok, U, np.inf)))
        out["fastest_backward"] = {"f": float(f[i]), "speed": float(U[i]), "mode": str(ds["mode"].values[i])}
    spacing_log = len(f) < 3 or not np.allclose(np.diff(f), f[1] - f[0])
    changes = _sign_changes(f[moving], ds["D"].values[moving], log=spacing_log)
    out["reversals"] = [r for r, _ in changes]
    out["reversal_brackets"] = [list(b) for _, b in changes]  # the sampled frequencies around each
    return out


# ---------------------------------------------------------------------- the reverse question
@dataclass(frozen=True)
class Solution:
    """The value of the unknown that meets the target, with the run there."""

    unknown: str  # "length" (m) or "m0" (M0)
    value: float
    frequency: float
    target_speed: float  # m/s
    speed: float  # m/s, at the solution
    D: float
    mode: str
    design: Design
    evaluations: int  # simulations run or read from the cache
    scan: list[dict[str, float]]

    def to_dict(self) -> dict[str, Any]:
        return {
            "unknown": self.unknown,
            "value": self.value,
            "frequency": self.frequency,
            "target_speed": self.target_speed,
            "speed": self.speed,
            "D": self.D,
            "mode": self.mode,
            "groups": self.design.groups()[0],
            "evaluations": self.evaluations,
            "scan": self.scan,
            "design": self.design.to_dict(),
        }


def _variant(design: Design, unknown: str, value: float, frequency: float) -> Design:
    d = design.with_length(value) if unknown == "length" else design.with_m0_fraction(value)
    return d.with_frequencies([frequency])


def solve(
    design: Design,
    unknown: str,
    bracket: tuple[float, float],
    frequency: float,
    target_speed: float = 0.0,
    settings: RunSettings = RunSettings(),
) -> Solution:
    """The ``unknown`` (``"length"`` in m, or ``"m0"``) in ``bracket`` giving ``target_speed`` at ``frequency``.

    ``target_speed = 0`` asks for a reversal of the swimming direction at ``frequency``.
    Raises :class:`~magfil.errors.InputError` when the speed does not cross the target in
    the bracket (the scan is in the message, so a better bracket can be chosen).
    """
    from scipy.optimize import brentq

    if unknown not in UNKNOWNS:
        raise InputError(f"--solve must be 'length' or 'm0', got {unknown!r}.")
    lo, hi = bracket
    if unknown == "m0" and not 0.0 <= lo < hi <= 1.0:
        raise InputError(f"--within for m0 must satisfy 0 <= lo < hi <= 1, got {lo:g}-{hi:g}.")
    if not lo < hi:
        raise InputError(f"--within needs lo < hi, got {lo:g} and {hi:g}.")
    values = np.linspace(lo, hi, SCAN_POINTS)
    variants = [_variant(design, unknown, v, frequency) for v in values]
    ds = _run_path(variants, settings, "design-scan")
    speeds = [
        physics.speed(float(D), d.length, frequency) for D, d in zip(ds["D"].values, variants, strict=True)
    ]
    scan = [
        {"value": float(v), "speed": s, "D": float(D)}
        for v, s, D in zip(values, speeds, ds["D"].values, strict=True)
    ]
    g = np.asarray(speeds) - target_speed
    evaluations = len(values)
    crossing = next(
        (i for i in range(len(g) - 1) if np.isfinite(g[i : i + 2]).all() and g[i] * g[i + 1] <= 0), None
    )
    if crossing is None:
        table = ", ".join(f"{r['value']:.4g}: {r['speed'] * 1e3:+.4g} mm/s" for r in scan)
        raise InputError(
            f"the speed at {frequency:g} Hz does not reach {target_speed * 1e3:g} mm/s for {unknown} in "
            f"[{lo:.4g}, {hi:.4g}] (scan: {table}); widen --within."
        )
    cache: dict[float, tuple[float, Any]] = {}

    def residual(x: float) -> float:
        nonlocal evaluations
        d = _variant(design, unknown, x, frequency)
        run = _run_path([d], settings, "design-solve")
        evaluations += 1
        D = float(run["D"].values[0])
        if not math.isfinite(D):
            raise ComputationError(
                f"the simulation at {unknown} = {x:.6g} failed: {run['message'].values[0]}"
            )
        cache[x] = (D, str(run["mode"].values[0]))
        return physics.speed(D, d.length, frequency) - target_speed

    a, b = values[crossing], values[crossing + 1]
    if g[crossing] == 0:
        root = float(a)
        residual(root)
    elif g[crossing + 1] == 0:
        root = float(b)
        residual(root)
    else:
        root = float(brentq(residual, a, b, xtol=SOLVE_RTOL * (hi - lo), maxiter=SOLVE_MAXITER))
        if root not in cache:
            residual(root)
    D, mode = cache[root]
    solved = _variant(design, unknown, root, frequency)
    return Solution(
        unknown=unknown,
        value=root,
        frequency=frequency,
        target_speed=target_speed,
        speed=physics.speed(D, solved.length, frequency),
        D=D,
        mode=mode,
        design=solved,
        evaluations=evaluations,
        scan=scan,
    )
