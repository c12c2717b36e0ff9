"""The slow-sweep protocol of an experiment: time-stepping up a parameter, then down.

Each run starts from the shape the previous one ended in (its left end moved back to the
origin), as when the field's frequency is changed slowly: where two stable gaits coexist,
the way up and the way down end on different ones, and the Sp where they disagree is the
hysteresis loop (docs/bifurcations.md). The continuation of :mod:`~magfil.orbit.continuation`
says which gaits exist; this says which one a filament is on.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from ..model import geometry
from ..params import FilamentParams, SolverOptions
from ..simulation import simulate
from ..validation import require_int

SAMPLES = 8  # per period: the shape half a period before the end is a sample


@dataclass(frozen=True)
class SweepStep:
    """One run of a sweep: where, D of its last period, and how asymmetric its gait is."""

    direction: str  # "up" or "down"
    value: float
    drift: float  # D of the run's last period (simulate's displacement_per_cycle)
    # max |theta(t_end) + theta(t_end - T/2)| (angles modulo 2 pi): ~0 on a mirror-symmetric gait
    asymmetry: float


def sweep_up_down(
    params: FilamentParams,
    values,
    parameter: str = "sperm_number",
    periods: int = 40,
    options: SolverOptions = SolverOptions(),
    done=(),
    state=None,
    on_step: Callable[[SweepStep, np.ndarray], None] | None = None,
) -> list[SweepStep]:
    """Runs of ``periods`` at each of ``values`` in order, then in reverse, each from the last.

    The first run starts straight. Returns the ``2 len(values)`` steps in the order run.
    A sweep resumes from its first ``done`` steps and the ``state`` the last of them ended
    in; ``on_step(step, state)`` sees each new step and its final state (left end at the
    origin), e.g. to save them.
    """
    periods = require_int("periods", periods, 2)
    values = [float(v) for v in values]
    steps = list(done)
    if steps and state is None:
        raise ValueError("a sweep resumed from its done steps needs the state the last one ended in.")
    runs = [(d, v) for d, grid in (("up", values), ("down", values[::-1])) for v in grid]
    for direction, value in runs[len(steps) :]:
        run = simulate(
            params.replace(**{parameter: value}),
            periods=periods,
            samples_per_period=SAMPLES,
            options=options,
            initial_state=state,
        )
        state = run.states[-1].copy()
        state[:2] = 0.0
        end, half = geometry.unpack(run.states[-1])[1], geometry.unpack(run.states[-1 - SAMPLES // 2])[1]
        asymmetry = float(np.max(np.abs(np.angle(np.exp(1j * (end + half))))))
        steps.append(SweepStep(direction, value, run.displacement_per_cycle(), asymmetry))
        if on_step is not None:
            on_step(steps[-1], state)
    return steps


def disagreements(steps: list[SweepStep], tol: float = 1e-3) -> list[tuple[float, float, float]]:
    """``(value, D up, D down)`` where the way up and the way down differ by more than ``tol``."""
    up = {s.value: s.drift for s in steps if s.direction == "up"}
    down = {s.value: s.drift for s in steps if s.direction == "down"}
    return [(v, up[v], down[v]) for v in sorted(up) if v in down and abs(up[v] - down[v]) > tol]


SWEEP_FORMAT = "magfil-sweep-1"  # the "format" key of save_sweep's JSON


def save_sweep(path, steps: list[SweepStep], state, meta: dict) -> Path:
    """Write a sweep's steps so far, the state the last one ended in and what it was run
    for (``meta``: parameters, grid, periods) to ``path`` (JSON, atomically replaced)."""
    path = Path(path)
    data = {
        "format": SWEEP_FORMAT,
        "meta": meta,
        "steps": [asdict(s) for s in steps],
        "state": None if state is None else [float(x) for x in state],
    }
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(data))
    os.replace(tmp, path)
    return path


def load_sweep(path, meta: dict) -> tuple[list[SweepStep], np.ndarray | None]:
    """``(steps, state)`` of a file of :func:`save_sweep` written for ``meta``; no steps where
    the file is absent, unreadable or was written for another sweep."""
    try:
        data = json.loads(Path(path).read_text())
    except (OSError, ValueError):
        return [], None
    if not isinstance(data, dict) or data.get("format") != SWEEP_FORMAT:
        return [], None
    if data.get("meta") != json.loads(json.dumps(meta)) or data.get("state") is None:
        return [], None
    return [SweepStep(**s) for s in data["steps"]], np.array(data["state"], dtype=float)
