"""Quantities read off a run: displacement, modes, end-to-end geometry, shape metrics.

The one home of what is measured on a :class:`~magfil.simulation.SimulationResult`: the
sweeps, the reproduction of the seed paper (:mod:`magfil.reproduce`) and the tests read
their modes and shape metrics here. ``D`` itself is
:meth:`~magfil.simulation.SimulationResult.displacement_per_cycle` (seed §3: the midpoint's
``x`` displacement over one cycle), and
:meth:`~magfil.simulation.SimulationResult.cycle_displacements` gives it per cycle.

Mode criterion (documented in ``docs/modes.md``), over the last simulated cycle:

* ``"horseshoe"`` - the end tangents point, on average, more than 90 degrees apart
  (``<cos(theta_N - theta_1)> < 0``): the filament is folded into a C so that both
  moments can follow the field; this is checked first, whatever the sign of ``D``;
* otherwise ``"forward"`` if ``D > threshold``, ``"backward"`` if ``D < -threshold``;
* ``"stationary"`` if ``|D| <= threshold`` (for example the antisymmetric ``M0 = 0.5``,
  same polarity). ``threshold`` is ``1e-4`` per cycle by default, ten times the tolerance
  to which ``D`` is converged.
"""

from __future__ import annotations

import numpy as np

MODES = ("forward", "backward", "horseshoe", "stationary")
STATIONARY_THRESHOLD = 1e-4  # |D| per cycle below which a run is called stationary


def end_alignment(angles_last_cycle) -> float:
    """Mean ``cos(theta_N - theta_1)`` over samples ``(T, N)``: 1 straight, -1 folded."""
    a = np.asarray(angles_last_cycle)
    return float(np.mean(np.cos(a[:, -1] - a[:, 0])))


def classify(D: float, alignment: float, threshold: float = STATIONARY_THRESHOLD) -> str:
    """Mode from the displacement per cycle and the end alignment (see module docstring)."""
    if alignment < 0.0:
        return "horseshoe"
    if D > threshold:
        return "forward"
    if D < -threshold:
        return "backward"
    return "stationary"


def last_cycle_angles(result) -> np.ndarray:
    """Link angles over the last cycle of a :class:`~magfil.simulation.SimulationResult`."""
    start = result.cycle_index(result.periods - 1)
    return result.angles[start:]


def classify_mode(result, threshold: float = STATIONARY_THRESHOLD) -> str:
    """Mode of a run (see module docstring)."""
    return classify(result.displacement_per_cycle(), end_alignment(last_cycle_angles(result)), threshold)


# Resolution of the stored gait (sweeps with ``shapes``, the explorer; docs/explorer.md):
SHAPE_FRAMES = 24  # instants over the last cycle, t = (P - 1 + j / 24) T for j = 0..23
SHAPE_NODES = 33  # points along the centreline, s = i / 32 (s = 1/2 is node 16)


def last_cycle_shapes(result, frames: int = SHAPE_FRAMES, nodes: int = SHAPE_NODES) -> np.ndarray:
    """The centreline over the last cycle at modest resolution, ``(frames, nodes, 2)``.

    Frame ``j`` is at ``t = (P - 1 + j / frames) T`` and node ``i`` at ``s = i / (nodes - 1)``,
    both linearly interpolated from the run's samples and links (a display resampling: the
    links of an interpolated frame are not exactly of length ``1/N``). The midpoint
    trajectory of the cycle is ``shapes[:, nodes // 2]`` when ``nodes`` is odd.
    """
    all_nodes = np.asarray(result.nodes)  # (T, N + 1, 2)
    start = result.cycle_index(result.periods - 1)
    cycle = all_nodes[start:]  # (samples_per_period + 1, N + 1, 2), both cycle ends included
    n_samples = cycle.shape[0] - 1
    s_run = np.linspace(0.0, 1.0, cycle.shape[1])
    s_out = np.linspace(0.0, 1.0, nodes)
    t_out = np.arange(frames) * (n_samples / frames)  # fractional sample indices
    lo = np.minimum(np.floor(t_out).astype(int), n_samples - 1)
    w = (t_out - lo)[:, None, None]
    in_time = (1.0 - w) * cycle[lo] + w * cycle[lo + 1]  # (frames, N + 1, 2)
    out = np.empty((frames, nodes, 2))
    for j in range(frames):
        for c in range(2):
            out[j, :, c] = np.interp(s_out, s_run, in_time[j, :, c])
    return out


# ----------------------------------------------------------------------------- shape metrics
def shape_metrics(result, field=None) -> dict[str, float]:
    """Scalar descriptors of the last cycle's gait, as the seed's §3 words them.

    Returns a dict with

    * ``bend_spread_deg`` - the largest end-to-end spread of the link angles over the cycle
      (a nearly straight filament has a few degrees: seed §3.1, "nearly straight");
    * ``right_bend_fraction`` - the share of the time-averaged joint bending ``|θ_{i+1} - θ_i|``
      in the last 30 % of the length (near the driven end ``s = 1``);
    * ``free_end_ratio`` - the standard deviation of the free end's angle over that of the
      driven end: how far the actuation penetrates (seed §3.1, "localized near the end");
    * ``symmetry_defect`` - ``max |θ(s) - θ(1 - s)|`` over the largest bend: zero for the
      point-symmetric gait of ``M0 = 0.5``, same polarity (seed §3.1);
    * ``align_left``, ``align_right`` - the mean cosine between each end's moment (along the
      end tangent, reversed at the left end for opposite polarity) and the field ``B(t)``:
      both near 1 in the horseshoe mode (seed §3.2);
    * ``end_alignment`` - :func:`end_alignment` of the cycle.

    ``field`` is the uniform field ``B(t)`` (an object with ``value(t)``); by default the
    paper's, :data:`~magfil.model.fields.PAPER_FIELD`.
    """
    if field is None:
        from .model.fields import PAPER_FIELD as field
    params = result.params
    theta = last_cycle_angles(result)  # (samples + 1, N)
    t = result.times[result.cycle_index(result.periods - 1) :]
    kappa = np.abs(np.diff(theta, axis=1)).mean(axis=0)  # time-averaged |joint bend|, (N - 1,)
    s_joint = np.arange(1, params.n_links) / params.n_links
    bend = theta - theta.mean(axis=1, keepdims=True)
    defect = np.abs(theta - theta[:, ::-1]).max() / max(np.abs(bend).max(), 1e-300)
    b = np.array([field.value(float(ti)) for ti in t])  # (samples + 1, 2)
    b /= np.linalg.norm(b, axis=1, keepdims=True)
    sign_left = 1.0 if params.polarity == "same" else -1.0
    t1 = np.stack([np.cos(theta[:, 0]), np.sin(theta[:, 0])], axis=1)
    tn = np.stack([np.cos(theta[:, -1]), np.sin(theta[:, -1])], axis=1)
    return {
        "bend_spread_deg": float(np.degrees((theta.max(axis=1) - theta.min(axis=1)).max())),
        "right_bend_fraction": float(kappa[s_joint > 0.7].sum() / max(kappa.sum(), 1e-300)),
        "free_end_ratio": float(theta[:, 0].std() / max(theta[:, -1].std(), 1e-300)),
        "symmetry_defect": float(defect),
        "align_left": float(np.mean(sign_left * np.sum(t1 * b, axis=1))),
        "align_right": float(np.mean(np.sum(tn * b, axis=1))),
        "end_alignment": end_alignment(theta),
    }


def heading(result) -> dict[str, float]:
    """Where the filament points over the last cycle, in degrees in ``(-180, 180]``.

    ``mean_angle_deg`` is the mean link angle; ``left_angle_deg`` the circular mean of the
    left-end link's angle, near ``±180`` once a filament started along ``+x`` has turned
    around (seed §3.2, ``M0 = 0.7``, opposite polarity).
    """
    theta = last_cycle_angles(result)
    left = theta[:, 0]
    return {
        "mean_angle_deg": float((np.degrees(theta.mean()) + 180.0) % 360.0 - 180.0),
        "left_angle_deg": float(np.degrees(np.arctan2(np.sin(left).mean(), np.cos(left).mean()))),
    }


# ----------------------------------------------------------------------------- power and efficiency
def _last_cycle(result, model):
    """``(model, t (S,), states (S, N + 2))`` of the run's last cycle; ``model`` defaults to
    :meth:`~magfil.model.filament.FilamentModel.from_params` of the run's parameters."""
    if model is None:
        from .model.filament import FilamentModel

        model = FilamentModel.from_params(result.params)
    start = result.cycle_index(result.periods - 1)
    return model, np.asarray(result.times[start:], float), np.asarray(result.states[start:], float)


def cycle_power(result, model=None) -> dict[str, float]:
    """Mean powers over the last cycle: ``input``, ``dissipation`` and ``elastic_rate``.

    ``dissipation`` is :meth:`~magfil.model.filament.FilamentModel.power_balance`'s at the
    run's samples, averaged over the cycle by the trapezoidal rule. ``elastic_rate`` is the
    change of the elastic energy ``k/2 sum (dtheta)^2`` between the cycle's ends over its
    length, and ``input = dissipation + elastic_rate`` (the balance ``power_balance``
    satisfies at every instant to round-off). Over a periodic cycle ``elastic_rate`` is ~0.

    Why not average the sampled input and elastic rate: they contain the angular
    velocities of the stiff, short-wave modes, which the solver resolves only to ``lambda *
    atol`` (``lambda`` up to ``~k N^2``); at the default tolerance that error averaged to
    25 % of the dissipation (Sp 2.5, N 50, 20 samples per period), falling to 1e-3 at
    ``rtol = 1e-9`` and 3e-6 at ``1e-11`` while the energy difference and the dissipation
    did not move (``tests/test_observables.py``). ``model`` is the model the run used
    (default :meth:`~magfil.model.filament.FilamentModel.from_params`).
    """
    from scipy.integrate import trapezoid  # numpy < 2 has no np.trapezoid

    from .model.elastic import elastic_energy

    model, t, states = _last_cycle(result, model)
    span = t[-1] - t[0]
    dissipation = [
        model.power_balance(float(ti), yi)["dissipation"] for ti, yi in zip(t, states, strict=True)
    ]
    mean_dissipation = float(trapezoid(dissipation, t) / span)
    energy = elastic_energy(states[:, 2:], model.spring_constant)
    elastic_rate = float((energy[-1] - energy[0]) / span)
    return {
        "input": mean_dissipation + elastic_rate,
        "dissipation": mean_dissipation,
        "elastic_rate": elastic_rate,
    }


def sampled_cycle_power(result, model=None) -> dict[str, float]:
    """:func:`cycle_power`'s three means taken naively, each by the trapezoidal rule over the
    samples of ``power_balance``: accurate only at tight tolerances (see :func:`cycle_power`)."""
    from scipy.integrate import trapezoid

    model, t, states = _last_cycle(result, model)
    rows = [model.power_balance(float(ti), yi) for ti, yi in zip(t, states, strict=True)]
    span = t[-1] - t[0]
    return {key: float(trapezoid([r[key] for r in rows], t) / span) for key in rows[0]}


def efficiency(result, model=None) -> float:
    """Lighthill's efficiency over the last cycle: ``xi_par L U^2 / <P>``.

    ``U = D / T`` is the mean swimming speed, ``xi_par L U^2`` the power needed to tow the
    straight filament (drag ``xi_par`` per length, length ``L = 1``) along its axis at ``U``,
    and ``<P>`` the mean dissipation of :func:`cycle_power`. Zero for a filament that does not
    swim; well below 1 for any flexible swimmer.
    """
    if model is None:
        from .model.filament import FilamentModel

        model = FilamentModel.from_params(result.params)
    from .simulation import PERIOD

    speed = result.displacement_per_cycle() / PERIOD
    return float(model.drag.xi_par * speed**2 / cycle_power(result, model)["dissipation"])
