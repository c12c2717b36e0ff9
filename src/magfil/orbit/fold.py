"""Folds of periodic orbits and their curves in two parameters; knows nothing of filaments.

A fold (limit point) of a branch of fixed points of ``P(u; p)`` is where the branch turns
back in ``p``: ``M - I`` (``M = dP/du``) is singular there and the branch's tangent is its
null vector ``v`` (no ``p`` component). Parametrise the branch near the fold by its
coordinate along a fixed direction ``w`` close to ``v``,

    a = w . (u - u_ref),

which is regular through the fold (the bordered matrix ``[[M - I, F_p], [w^T, 0]]`` is
non-singular when ``w . v != 0`` and ``F_p`` is not in the range of ``M - I``, which is the
fold's non-degeneracy condition). Then ``p(a)`` has an extremum at the fold,
``p(a) = p* + c (a - a*)^2 / 2 + O((a - a*)^3)`` (Kuznetsov, *Elements of Applied
Bifurcation Theory*, §3.2 and §10.2), and the fold is located by successive parabolic
interpolation of that extremum. Each sample is one corrector solve of the continuation
(:meth:`~magfil.orbit.continuation.Continuation.correct`, ``F = 0`` on the hyperplane
``a = const``, ``p`` free). The reported ``p*`` is the corrected ``p`` of the last sample,
whose error is ``c (a - a*)^2 / 2``: quadratically small in the error of ``a*``.

This is the fold's *defining system* ``{F = 0, dp/da = 0}`` solved by a derivative-free
outer iteration instead of Newton on a minimally augmented system (Govaerts, *Numerical
Methods for Bifurcations of Dynamical Equilibria*, ch. 4): Newton there needs the
derivatives of the test function, i.e. second derivatives of the period map, which with
shooting means differences of difference products (noisy at ``~1e-6``). The parabola needs
only converged orbits; each costs one corrector of a continuation step.

:func:`trace_fold` continues the fold in a second parameter ``q``: a secant predictor in
``q`` for ``(u*, p*)`` through the last two folds, the previous fold's tangent as ``w``, and
:func:`locate_fold` as the corrector (the two-parameter continuation of the fold by locating
it at a sequence of ``q``; Kuznetsov §10.2.2). :func:`degenerate_end` extrapolates where the
fold curve of a branch born at a pitchfork ends on the pitchfork curve (the degenerate
pitchfork): there the fold's distance to the symmetric branch vanishes as
``A^2 ~ (q* - q)`` (normal form ``x' = mu x + lambda x^3 - x^5``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..errors import ComputationError
from .continuation import Continuation
from .marching import march

FOLD_TOL = 1e-7  # |p - p*| the located fold is good to (from the parabola's curvature)
FOLD_MAXITER = 14  # corrector solves per fold
SPACING = 0.02  # first spacing of the samples in a, relative to max(1, |u|) / sqrt(n)
REFINE = 1  # times the samples are redone closer once the vertex has settled
REFINE_FACTOR = 4.0  # ... each time this much closer
# The located fold's sample lies within this many refined spacings of the refined parabola's
# vertex in a (so its orbit, D and asymmetry are the fold's, not only its p), after at most
# PLACEMENTS samples placed at that vertex (on a very flat fold the vertex's position is
# only as good as the samples' p over p'' h, and the placements stop there).
POSITION = 1e-3
PLACEMENTS = 3
MAX_HALVINGS = 3  # a failed fold is retried this many times at half the q step
Q_FD = 1e-5  # relative step of the forward difference F_q of the first prediction in q


@dataclass(frozen=True)
class FoldPoint:
    """A located fold of a branch: ``p*``, the orbit, and the branch's tangent there."""

    parameter: float
    u: np.ndarray  # (n,) the orbit at the fold
    tangent: np.ndarray  # (n,) unit: the branch's direction at the fold (null vector of M - I)
    curvature: float  # d^2 p / da^2 along a = w . u (its sign: which side the branch lies on)
    samples: int  # corrector solves used
    spacing: float  # the first (coarse) spacing of the samples in a
    error: float  # bound on |p - p*|: |curvature| (a - a*)^2 / 2 at the reported sample
    offset: float = 0.0  # |a - a*|: the refined vertex's distance from the reported sample along w

    @property
    def state(self) -> np.ndarray:
        """``(u*, p*)`` as one vector, ``(n + 1,)``."""
        return np.concatenate([self.u, [self.parameter]])


def _interpolate(a_nodes, X_nodes, a):
    """Lagrange interpolation of the vectors ``X_nodes`` at ``a`` (nodes nearest ``a`` first)."""
    out = np.zeros_like(X_nodes[0])
    for i, (ai, Xi) in enumerate(zip(a_nodes, X_nodes, strict=True)):
        weight = 1.0
        for j, aj in enumerate(a_nodes):
            if j != i:
                weight *= (a - aj) / (ai - aj)
        out = out + weight * Xi
    return out


def _derivative(a_nodes, X_nodes, a):
    """Derivative at ``a`` of the quadratic through three nodes."""
    (a0, a1, a2), (X0, X1, X2) = a_nodes, X_nodes
    return (
        X0 * ((a - a1) + (a - a2)) / ((a0 - a1) * (a0 - a2))
        + X1 * ((a - a0) + (a - a2)) / ((a1 - a0) * (a1 - a2))
        + X2 * ((a - a0) + (a - a1)) / ((a2 - a0) * (a2 - a1))
    )


def _vertex(a, p):
    """Vertex abscissa and curvature ``p''`` of the parabola through three points ``(a, p)``.

    Newton's divided differences: well conditioned for close abscissae, where a Vandermonde
    fit (``np.polyfit``) is not.
    """
    (a0, a1, a2), (p0, p1, p2) = np.asarray(a, float), np.asarray(p, float)
    d01, d12 = (p1 - p0) / (a1 - a0), (p2 - p1) / (a2 - a1)
    half_curvature = (d12 - d01) / (a2 - a0)
    if half_curvature == 0.0 or not np.isfinite(half_curvature):
        return float("nan"), 0.0
    # p(a) = p0 + d01 (a - a0) + half_curvature (a - a0) (a - a1): p'(a) = 0 at
    return float(0.5 * (a0 + a1) - d01 / (2.0 * half_curvature)), float(2.0 * half_curvature)


def locate_fold(
    cont: Continuation,
    u0,
    p0: float,
    direction,
    spacing: float | None = None,
    tol: float = FOLD_TOL,
    maxiter: int = FOLD_MAXITER,
    guess_slope=None,
) -> FoldPoint:
    """The fold of the branch of ``cont.family`` that passes near ``(u0, p0)``.

    ``direction (n,)`` is ``w``, a guess of the branch's tangent at the fold (e.g. the
    tangent of a nearby continuation point, or the previous fold's on a fold curve); ``a``
    is measured along it from ``u0``. Three samples ``a = -spacing, 0, +spacing`` are
    corrected (the predictor extrapolates the samples already found; ``guess_slope``,
    ``dX/da (n + 1,)`` at ``u0``, seeds the first one), then each next sample is the vertex
    of the parabola through the three samples nearest the latest one, moved at most two
    (first) spacings (a fold is a single extremum; the step is kept local). Once that vertex
    is within two spacings and ``sqrt(2 tol / |p''|)`` of the latest sample (its ``p`` within
    ``tol`` of the parabola's), two samples ``REFINE_FACTOR`` times closer are added and the
    iteration goes on (``REFINE`` times): the cubic term misplaces the vertex of a parabola
    through samples ``h`` apart by ``O(h^2)``, hence ``p`` by ``O(h^4)``. It stops once the
    refined vertex is within ``POSITION`` refined spacings of the latest sample in ``a``
    too: on a flat fold (small ``p''``) ``p`` is within ``tol`` of ``p*`` far from the fold
    along the branch, where the orbit, its observables and its tangent are not the fold's.

    Raises
    ------
    ComputationError
        If a corrector fails, ``p(a)`` shows no extremum, or ``maxiter`` solves do not reach ``tol``.
    """
    u0 = np.asarray(u0, dtype=float)
    n = u0.size
    w = np.asarray(direction, dtype=float)
    w = w / np.linalg.norm(w)
    row = np.concatenate([w, [0.0]])
    X0 = np.concatenate([u0, [float(p0)]])
    if spacing is None:
        spacing = SPACING * max(1.0, float(np.linalg.norm(u0)) / np.sqrt(n))
    slope = np.concatenate([w, [0.0]]) if guess_slope is None else np.asarray(guess_slope, float)
    a_done: list[float] = []
    X_done: list[np.ndarray] = []

    def sample(a: float) -> None:
        if not a_done:
            pred = X0 + a * slope
        else:
            order = np.argsort(np.abs(np.array(a_done) - a))[:3]
            nodes = [a_done[i] for i in order]
            values = [X_done[i] for i in order]
            if len(nodes) == 1:
                pred = values[0] + (a - nodes[0]) * slope
            else:
                pred = _interpolate(nodes, values, a)
        # exactly on the hyperplane (interpolation already is, since a is linear in X;
        # a guess_slope need not be)
        pred = pred + (a - row @ (pred - X0)) * row
        out = cont.correct(pred, row)
        if out is None:
            raise ComputationError(
                f"the orbit on the fold's hyperplane a = {a:.3g} did not converge near "
                f"{cont.family.name} = {pred[-1]:.6g}."
            )
        X, _, _ = out
        a_done.append(float(row @ (X - X0)))
        X_done.append(X)

    for a in (0.0, spacing, -spacing):
        sample(a)
    coarse, shrinks, placements = spacing, 0, 0
    reach, last_clipped = 2.0 * spacing, 0
    best_a, curvature, error = 0.0, 0.0, float("inf")
    for _ in range(maxiter - 3):
        a_arr = np.array(a_done)
        p_arr = np.array([X[-1] for X in X_done])
        near = np.argsort(np.abs(a_arr - best_a))[:3]
        vertex, curvature = _vertex(a_arr[near] - best_a, p_arr[near])
        if not np.isfinite(vertex):
            raise ComputationError(f"p(a) shows no extremum near {cont.family.name} = {p_arr[near[0]]:.6g}.")
        # the best sample's p is this far from the parabola's extremum (the vertex, not the
        # step towards it: on a flat fold p is within tol long before a is near a*)
        error = 0.5 * abs(curvature) * vertex**2
        if error <= tol and shrinks < REFINE and abs(vertex) <= 2.0 * coarse:
            # The parabola through samples `spacing` apart misplaces the vertex by
            # O(spacing^2) (the cubic term), hence p by O(spacing^4): resample closer.
            shrinks += 1
            spacing /= REFINE_FACTOR
            for a in (best_a + spacing, best_a - spacing):
                sample(a)
            continue
        # done once a sample placed by the refined parabola (or already much closer in p) is
        # the fold in a as well as in p - its orbit, D and asymmetry are the fold's - or the
        # placements end at the samples' noise in a (|p - p*| is still bounded by tol)
        placed = placements >= 1 or error <= 0.01 * tol
        located = abs(vertex) <= POSITION * spacing or placements >= PLACEMENTS
        if error <= tol and shrinks == REFINE and placed and located:
            break
        step = float(np.clip(vertex, -reach, reach))
        # a walk towards a far vertex (a flat fold, a poor guess) doubles its reach while the
        # parabolas keep pointing the same way beyond it; a step within reach resets it
        clipped = 0 if step == vertex else int(np.sign(step))
        reach = 2.0 * reach if clipped and clipped == last_clipped else 2.0 * coarse
        last_clipped = clipped
        sample(best_a + step)
        best_a = a_done[-1]
        placements += shrinks == REFINE
    else:
        raise ComputationError(
            f"the fold near {cont.family.name} = {X_done[-1][-1]:.6g} was not located to {tol:g} "
            f"in {maxiter} corrector solves (last |p - p*| bound {error:.2g})."
        )
    a_arr = np.array(a_done)
    k = int(np.argmin(np.abs(a_arr - best_a)))
    near = np.argsort(np.abs(a_arr - a_arr[k]))[:3]
    tangent = _derivative(list(a_arr[near]), [X_done[i] for i in near], a_arr[k])[:n]
    tangent /= np.linalg.norm(tangent)
    if tangent @ w < 0:
        tangent = -tangent
    X = X_done[k]
    return FoldPoint(
        float(X[-1]), X[:n].copy(), tangent, float(curvature), len(a_done), coarse, error, abs(vertex)
    )


@dataclass
class FoldCurve:
    """Folds ``p*(q)`` located along a second parameter ``q``."""

    q: list[float] = field(default_factory=list)
    folds: list[FoldPoint] = field(default_factory=list)
    stop_reason: str = "done"

    @property
    def p(self) -> np.ndarray:
        return np.array([f.parameter for f in self.folds])


def trace_fold(
    continuation_at: Callable[[float], Continuation],
    q_values,
    start: FoldPoint,
    tol: float = FOLD_TOL,
    max_halvings: int = MAX_HALVINGS,
    on_point: Callable[[FoldCurve], None] | None = None,
    accept: Callable[[float, FoldPoint], bool] | None = None,
) -> FoldCurve:
    """Continue the fold ``start`` (at ``q_values[0]``) along ``q_values``.

    ``continuation_at(q)`` is the one-parameter :class:`Continuation` in ``p`` at ``q``.
    Each fold is predicted by the secant in ``q`` through the last two (the first one by
    :func:`slope_in_q`, the branch's linear move in ``q`` at the start) and located by :func:`locate_fold` with the previous tangent as its
    hyperplane normal and the previous spacing. A fold that fails is retried at the midpoint
    in ``q``, at most ``max_halvings`` times in a row; then the trace stops
    (``stop_reason``; typically the fold curve's end, e.g. a degenerate pitchfork).
    ``accept(q, fold)``, if given, vets each located fold; one it refuses is retried at the
    midpoint like a failed one, and after ``max_halvings`` refusals or failures in a row the
    trace stops with the last reason. Past a degenerate pitchfork the extremum of ``p`` that
    :func:`locate_fold` finds is the pitchfork itself (``p`` is even in the asymmetry
    there), not a fold: a test of the orbit's asymmetry tells them apart. Before the end the
    corrector can also land there from a prediction too far off (N = 40, M0 0.0975 -> 0.1,
    wedge 1.2e-4 wide): the shorter step finds the fold again, and near the end the halvings
    bracket it more closely.
    """
    q_values = [float(q) for q in q_values]
    curve = FoldCurve([q_values[0]], [start])
    if on_point:
        on_point(curve)
    slope = None  # dX/dq at the start, for the first prediction (computed on first use)

    def attempt(q: float) -> None:
        nonlocal slope
        last = curve.folds[-1]
        if len(curve.folds) == 1:
            if slope is None:
                slope = slope_in_q(continuation_at, q_values[0], start, q)
            pred = last.state + (q - curve.q[-1]) * slope
        else:
            q1, q0 = curve.q[-1], curve.q[-2]
            pred = last.state + (q - q1) / (q1 - q0) * (last.state - curve.folds[-2].state)
        fold = locate_fold(
            continuation_at(q), pred[:-1], pred[-1], last.tangent, spacing=last.spacing, tol=tol
        )
        if accept is not None and not accept(q, fold):
            raise ComputationError(f"the extremum found (p = {fold.parameter:.7g}) was refused")
        curve.q.append(q)
        curve.folds.append(fold)
        if on_point:
            on_point(curve)

    curve.stop_reason = march(q_values[1:], lambda: curve.q[-1], attempt, max_halvings)
    return curve


def slope_in_q(continuation_at: Callable[[float], Continuation], q0: float, fold: FoldPoint, towards: float):
    """``dX/dq (n + 1,)`` at ``fold`` along the hyperplane ``a = w . u`` (``w`` its tangent).

    The branch's first-order move in the second parameter at fixed ``a``: the bordered
    system ``[[M - I, F_p], [w^T, 0]] dX = (-F_q, 0)`` (regular at the fold), with ``F_q``
    by a forward difference of ``P - I`` towards ``towards`` (relative step ``Q_FD``; one
    period, the linearisation two). It predicts a fold curve's first step, where no secant
    in ``q`` exists yet: a constant prediction leaves the corrector out of reach where the
    orbit's shape at ``t = 0`` is sensitive to the parameters (N = 100, M0 = 0.05, one twin
    of the mirror pair: ``|dP/dSp| ~ 5e3``; residual 0.8 at the first iterate 6e-4 away).
    """
    dq = Q_FD * max(1.0, abs(q0)) * (1.0 if towards >= q0 else -1.0)
    lin = continuation_at(q0).linearise(fold.u, fold.parameter)
    shifted = continuation_at(q0 + dq).linearise(fold.u, fold.parameter)
    Fq = (shifted.F - lin.F) / dq
    row = np.concatenate([fold.tangent, [0.0]])
    return lin.bordered_solve(row, -Fq, 0.0)


def degenerate_end(q, amplitude, count: int = 3) -> tuple[float, float]:
    """Where a fold curve born at a pitchfork ends: ``A^2 = k (q* - q)`` through the last points.

    ``amplitude`` is the fold's distance from the symmetric branch (any measure linear in
    it near the pitchfork). Least squares over the last ``count`` points; returns
    ``(q*, spread)`` with ``spread`` the change of ``q*`` when the oldest of them is dropped
    (a rough error estimate; ``nan`` with fewer than three points).
    """
    q = np.asarray(q, dtype=float)
    a2 = np.asarray(amplitude, dtype=float) ** 2
    if q.size < 2:
        raise ComputationError("extrapolating a fold curve's end needs at least two folds.")

    def root(qs, ys):
        slope, intercept = np.polyfit(qs, ys, 1)
        return -intercept / slope

    k = min(count, q.size)
    q_star = float(root(q[-k:], a2[-k:]))
    spread = float(abs(root(q[-2:], a2[-2:]) - q_star)) if k >= 3 else float("nan")
    return q_star, spread
