"""The gaits of a physical design as periodic orbits, continued in the field frequency.

Time-stepping from the straight filament (:func:`~magfil.design.study.frequency_sweep`)
tells which gait that one start falls onto at each frequency. Where the gait changes
abruptly, the change is a bifurcation of the periodic gait (docs/bifurcations.md), and
between a subcritical pitchfork and its fold two stable gaits coexist: the swimmer's
direction then depends on the history of the field. This module answers that in Hz.

A frequency ``f`` fixes every group of the design at once (``Sp ~ f^(1/4)``, ``Mn ~ 1/f``,
:class:`~magfil.design.spec.Design`), so the gaits form a one-parameter family along that
path through ``(Sp, Mn)``: :func:`~magfil.orbit.gait.gait_family` with ``at``. It is
continued in ``ln f`` (a log-spaced range is then uniform in arclength) from the lowest
frequency, off each branch point and period doubling found, and the located transitions
and windows of coexisting stable gaits are reported in Hz.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..params import FilamentParams, SolverOptions
from . import physics
from .spec import Design

PARAMETER = "log_frequency"  # ln(f / Hz): the continued parameter
STEP, MAX_STEP = 0.05, 0.2  # arclength steps, as magfil continue's
MAX_POINTS = 300  # per branch
# a transition this near one already found (in ln f, and in D) is the same one, from another branch
SAME_LOG_F, SAME_D = 1e-4, 1e-3
MIN_WINDOW = 1e-4  # in ln f: two stable runs that overlap by less only touch at a transition
HELD_D = 2e-3  # the straight start's gait is on a traced branch if its D is this near the branch's


@dataclass(frozen=True)
class Transition:
    """A located bifurcation of a gait of the design, in physical units."""

    kind: str  # "fold", "branch_point", "period_doubling" or "torus" (orbit.continuation.KINDS)
    frequency: float  # Hz
    sperm_number: float
    mason_number: float
    D: float  # per cycle, in L
    speed: float  # U = D L f, m/s
    multiplier: complex
    branch: str  # the label of the branch it was found on
    # a pitchfork of the mirror-symmetric gait, classified in ln f (criticality=True):
    # "subcritical" or "supercritical", "" if not; c2 of ln f - ln f* = c2 s^2 along the pair
    criticality: str = ""
    c2: float = float("nan")
    c2_error: float = float("nan")
    # ln f - ln f* per squared amplitude of the pair (independent of the coordinate s; the
    # number to compare between runs, docs/bifurcations.md, *Tighter samples*)
    amplitude_coefficient: float = float("nan")

    def to_dict(self) -> dict:
        out = {
            "kind": self.kind,
            "f": self.frequency,
            "Sp": self.sperm_number,
            "Mn": self.mason_number,
            "D": self.D,
            "speed": self.speed,
            "multiplier": [float(np.real(self.multiplier)), float(np.imag(self.multiplier))],
            "branch": self.branch,
        }
        if self.criticality:
            out |= {"criticality": self.criticality, "c2": self.c2, "c2_error": self.c2_error}
            out["amplitude_coefficient"] = self.amplitude_coefficient
        return out


@dataclass(frozen=True)
class Coexistence:
    """A frequency window in which two stable gaits coexist, with their speed ranges."""

    f_lo: float  # Hz
    f_hi: float
    speeds: tuple[tuple[float, float], tuple[float, float]]  # (min, max) m/s of each gait there
    branches: tuple[str, str]

    def to_dict(self) -> dict:
        return {
            "f": [self.f_lo, self.f_hi],
            "speeds": [list(s) for s in self.speeds],
            "branches": list(self.branches),
        }


@dataclass
class DesignGaits:
    """The continued branches (label, :class:`~magfil.orbit.continuation.Branch`), their
    transitions and the windows of coexisting stable gaits."""

    n_links: int
    branches: list = field(default_factory=list)
    transitions: list[Transition] = field(default_factory=list)
    coexistence: list[Coexistence] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)  # what was not traced, and why
    unclassified: list[str] = field(default_factory=list)  # criticality: the pitchforks that failed

    def to_dict(self) -> dict:
        return {
            "n_links": self.n_links,
            "branches": [
                {
                    "label": label,
                    "points": len(b.points),
                    "f": [float(math.exp(b.parameter.min())), float(math.exp(b.parameter.max()))],
                    "stable_points": int(np.sum(b.stable)),
                    "stop_reason": b.stop_reason,
                }
                for label, b in self.branches
            ],
            "transitions": [t.to_dict() for t in self.transitions],
            "coexistence": [c.to_dict() for c in self.coexistence],
            "skipped": list(self.skipped),
        }


def params_at(design: Design, frequency: float, n_links: int) -> FilamentParams:
    """The dimensionless filament of ``design`` at ``frequency`` (Hz)."""
    g = design.with_frequencies([frequency]).groups()[0]
    return FilamentParams(
        sperm_number=g["Sp"],
        mason_number=g["Mn"],
        m0_fraction=g["M0"],
        polarity=design.polarity,
        n_links=n_links,
        drag_ratio=g["gamma"],
    )


def design_gaits(
    design: Design,
    n_links: int,
    options: SolverOptions | None = None,
    tol: float | None = None,
    max_points: int = MAX_POINTS,
    switch: bool = True,
    on_point=None,
    criticality: bool = False,
    check: bool = False,
    precise: bool = False,
) -> DesignGaits:
    """Continue the gaits of ``design`` over its frequency range (module docstring).

    From the gait the straight start falls onto at the lowest frequency, up to the highest.
    Then at each of the design's frequencies the straight start's gait is shot again; one
    that no branch so far holds (another stable gait, not connected to those within the
    range) starts a branch of its own, continued both ways. With ``switch``, also the branch
    born at each branch point and period doubling found (one level), away from it to the
    end of the range; where an asymmetric branch met the symmetric one at its pitchfork, the
    symmetric branch both ways. ``on_point(label, point)`` is called with each new point (a
    progress bar). With ``criticality``, each pitchfork of the mirror-symmetric gait is
    classified as sub- or supercritical in ``ln f``
    (:func:`~magfil.orbit.modemap.located_pitchfork_criticality` along the design's path;
    ``check``: with the spacing checked; ``precise``: at the tighter tolerances); one that
    cannot be is named in ``skipped`` and ``unclassified``.
    """
    from ..errors import ComputationError, InputError
    from ..orbit.continuation import Continuation, ContinuationError
    from ..orbit.gait import ORBIT_OPTIONS, ORBIT_TOL, find_orbit, gait_family, orbit_method

    options = ORBIT_OPTIONS if options is None else options
    tol = ORBIT_TOL if tol is None else tol
    frequencies = sorted(design.frequencies)
    if not frequencies[-1] > frequencies[0]:
        raise InputError(
            "the gaits are continued over a frequency range: give --freq as a range such as 0.05-2Hz."
        )
    bounds = (math.log(frequencies[0]), math.log(frequencies[-1]))
    base = params_at(design, frequencies[0], n_links)

    def at(p: float) -> FilamentParams:
        return params_at(design, math.exp(p), n_links)

    family = gait_family(base, PARAMETER, options, at=at)
    out = DesignGaits(n_links=n_links)

    def continuation(symmetric: bool) -> Continuation:
        return Continuation(
            family,
            options=options,
            tol=tol,
            method=orbit_method(base),
            step=STEP,
            max_step=MAX_STEP,
            half_period=symmetric,
        )

    pitchforks = {}  # index in out.transitions: the Bifurcation, for criticality

    def follow(label, c, first):
        """Continue one branch from ``first`` and record it and its transitions."""
        branch = c.run(
            first,
            bounds,
            max_points=max_points,
            on_point=None if on_point is None else (lambda point, _found: on_point(label, point)),
        )
        out.branches.append((label, branch))
        for b in branch.bifurcations:
            t = _transition(design, b, label)
            known = [k for k, other in enumerate(out.transitions) if _same(t, other)]
            if not known:  # else the start of a switched branch
                out.transitions.append(t)
                known = [len(out.transitions) - 1]
            # on the symmetric branch (continued on G) or where an asymmetric one met it
            if b.kind == "branch_point" and (c.half_period or b.meets == "mirror-symmetric"):
                pitchforks.setdefault(known[0], b)
        return branch

    def run(label, c, first):
        """A branch from a start of its own, and (``switch``) those born on it."""
        branch = follow(label, c, first)
        for bif, toward in branch.switches(bounds) if switch else ():
            label_k = f"off the {bif.kind.replace('_', ' ')} at f = {math.exp(bif.parameter):.5g} Hz"
            if bif.meets:  # met from the asymmetric side: the symmetric branch, both ways from it
                label_k += f", the symmetric gait {'up' if toward > bif.parameter else 'down'}"
            try:
                other, first_k = c.switch_branch(bif, toward=toward)
            except ContinuationError as exc:
                out.skipped.append(f"{label_k}: {exc}")
                continue
            follow(label_k, other, first_k)

    for k, f in enumerate(frequencies):
        p = math.log(f)
        try:  # a failure here loses one start, not what is traced already
            orbit = find_orbit(params_at(design, f, n_links), options=options, tol=tol)
            if k > 0 and (not orbit.stable or _held(out.branches, p, orbit.drift)):
                continue
            label = "from the lowest frequency" if k == 0 else f"from f = {f:.5g} Hz"
            for direction in (+1,) if k == 0 else (-1, +1):  # a gait no branch holds: both ways
                if direction > 0 and p >= bounds[1]:
                    continue
                c = continuation(orbit.mirror_symmetric)
                run(
                    label if k == 0 else f"{label} {'up' if direction > 0 else 'down'}",
                    c,
                    c.start(orbit.theta, p, direction),
                )
        except ComputationError as exc:
            out.skipped.append(f"the straight start's gait at f = {f:.5g} Hz: {exc}")
    out.coexistence = coexisting_gaits(design, out.branches)
    if criticality:
        _classify(out, pitchforks, at, check, precise)
    return out


def _classify(out: DesignGaits, pitchforks: dict, at, check: bool, precise: bool = False) -> None:
    """Classify in place the pitchforks of ``out.transitions`` (``pitchforks``: index ->
    Bifurcation) in ``ln f``, along the design's path ``at(ln f)``."""
    from dataclasses import replace

    from ..errors import MagfilError
    from ..orbit.modemap import located_pitchfork_criticality

    for k, b in sorted(pitchforks.items()):
        t = out.transitions[k]
        where = f"the pitchfork at f = {t.frequency:.5g} Hz"
        try:
            gait, crit = located_pitchfork_criticality(
                at(b.parameter),
                b.u,
                parameter=PARAMETER,
                check=check,
                at=at,
                value=b.parameter,
                precise=precise,
            )
        except MagfilError as exc:
            out.unclassified.append(where)
            out.skipped.append(f"{where} not classified: {exc}")
            continue
        if crit is None:
            out.skipped.append(
                f"{where} not classified: it is no pitchfork of the mirror-symmetric gait (its "
                f"half-period map's multiplier is {gait.flip - 1:+.4f} there, not -1)"
            )
            continue
        out.transitions[k] = replace(
            t,
            criticality=crit.kind,
            c2=crit.coefficient,
            c2_error=crit.error,
            amplitude_coefficient=crit.amplitude_coefficient,
        )
        # and on each branch it was found on, for the page and figure (the Bifurcation's fields)
        found = {"criticality": crit.kind, "c2": crit.coefficient, "c2_error": crit.error}
        found |= {
            "amplitude_coefficient": crit.amplitude_coefficient,
            "c2_spacing_change": crit.spacing_change,
            "c2_precise": precise,
        }
        for i, (label, branch) in enumerate(out.branches):
            bifurcations = tuple(
                replace(other, **found) if _same(t, _transition_of(t, other)) else other
                for other in branch.bifurcations
            )
            out.branches[i] = (label, replace(branch, bifurcations=bifurcations))


def _transition_of(t: Transition, b) -> Transition:
    """``b`` as far as :func:`_same` compares it with ``t``: its kind, frequency and D."""
    from dataclasses import replace

    return replace(t, kind=b.kind, frequency=math.exp(b.parameter), D=float(b.observable))


def _held(branches, p: float, D: float) -> bool:
    """Whether a stable stretch of one of ``branches`` passes ``p`` with ``D`` there to
    ``HELD_D`` (linear between its points; a mirror twin, of the same D, counts)."""
    for _, b in branches:
        q, d, stable = b.parameter, b.observable, b.stable
        for i in range(len(q) - 1):
            lo, hi = sorted((q[i], q[i + 1]))
            if lo <= p <= hi and (stable[i] or stable[i + 1]):
                w = 0.0 if hi == lo else (p - q[i]) / (q[i + 1] - q[i])
                if abs(d[i] + w * (d[i + 1] - d[i]) - D) <= HELD_D:
                    return True
    return False


def _same(a: Transition, b: Transition) -> bool:
    """The same transition, found from two branches (a pitchfork from either side)."""
    return (
        a.kind == b.kind
        and abs(math.log(a.frequency / b.frequency)) <= SAME_LOG_F
        and abs(a.D - b.D) <= SAME_D
    )


def _transition(design: Design, bif, label: str) -> Transition:
    f = math.exp(bif.parameter)
    g = design.with_frequencies([f]).groups()[0]
    return Transition(
        kind=bif.kind,
        frequency=f,
        sperm_number=g["Sp"],
        mason_number=g["Mn"],
        D=float(bif.observable),
        speed=float(physics.speed(bif.observable, design.length, f)),
        multiplier=complex(bif.multiplier),
        branch=label,
    )


def stable_segments(branch) -> list[tuple[float, float, np.ndarray, np.ndarray]]:
    """``(p_lo, p_hi, p, D)`` of each run of two or more consecutive stable points of
    ``branch``: its ends carried to the bifurcations located where the run starts or ends,
    and the parameters and D of its points."""
    stable, p, D = branch.stable, branch.parameter, branch.observable
    located = {b.index: b.parameter for b in branch.bifurcations}  # between index - 1 and index
    met = [b.index for b in branch.bifurcations if b.meets]
    if met:  # past where it met the symmetric branch, a branch is its own twin, near the pitchfork
        stable, p, D = stable[: met[0]], p[: met[0]], D[: met[0]]
    segments, i = [], 0
    while i < len(p):
        if not stable[i]:
            i += 1
            continue
        j = i
        while j + 1 < len(p) and stable[j + 1]:
            j += 1
        if j == i:  # one marginal point (a switched branch's first, at its bifurcation): no run
            i += 1
            continue
        ends = [p[i], p[j]]
        if i > 0 and i in located:
            ends.append(located[i])
        if j + 1 < len(p) and j + 1 in located:
            ends.append(located[j + 1])
        segments.append((min(ends), max(ends), p[i : j + 1], D[i : j + 1]))
        i = j + 1
    return segments


def coexisting_gaits(design: Design, branches) -> list[Coexistence]:
    """The frequency windows where stable runs of two branches (or of one branch that turns
    back, at two folds) overlap: two stable gaits at the same frequency. Each gait's speed
    range is that of its points inside the window (the nearest point, where none is)."""
    runs = [(label, seg) for label, b in branches for seg in stable_segments(b)]

    def speeds(seg, lo, hi) -> tuple[float, float]:
        _, _, p, D = seg
        inside = (p >= lo) & (p <= hi)
        if not inside.any():
            inside = np.abs(p - 0.5 * (lo + hi)) == np.min(np.abs(p - 0.5 * (lo + hi)))
        U = [physics.speed(d, design.length, math.exp(q)) for q, d in zip(p[inside], D[inside], strict=True)]
        return (float(min(U)), float(max(U)))

    windows = []
    for a in range(len(runs)):
        for b in range(a + 1, len(runs)):
            (la, sa), (lb, sb) = runs[a], runs[b]
            lo, hi = max(sa[0], sb[0]), min(sa[1], sb[1])
            if hi - lo > MIN_WINDOW:  # narrower: the points that meet at a transition
                windows.append(
                    Coexistence(
                        math.exp(lo), math.exp(hi), (speeds(sa, lo, hi), speeds(sb, lo, hi)), (la, lb)
                    )
                )
    return _merged(sorted(windows, key=lambda w: w.f_lo))


def _merged(windows: list[Coexistence]) -> list[Coexistence]:
    """Windows that touch or overlap, one after the other, as one: a gait traced as two
    branches from a start inside the range (down and up from it) splits its window there.
    The gaits of the two are paired by the sign of their speed, else in order."""
    out: list[Coexistence] = []
    for w in windows:
        if out and w.f_lo <= out[-1].f_hi * (1 + 1e-12):
            last = out[-1]
            pairs = list(w.speeds)
            if np.sign(pairs[0][0]) != np.sign(last.speeds[0][0]):
                pairs.reverse()
            speeds = tuple(
                (min(a[0], b[0]), max(a[1], b[1])) for a, b in zip(last.speeds, pairs, strict=True)
            )
            out[-1] = Coexistence(last.f_lo, max(last.f_hi, w.f_hi), speeds, last.branches)
        else:
            out.append(w)
    return out
