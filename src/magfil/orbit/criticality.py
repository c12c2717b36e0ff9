"""Which way a pitchfork of periodic orbits opens, and where that changes; knows nothing of filaments.

At a symmetry-breaking pitchfork of fixed points of ``P(u; p)`` the symmetric branch meets
a pair of asymmetric ones, mapped into each other by the symmetry. Along that pair, with
``s`` its coordinate along the critical null vector ``v`` (``M v = v``, ``M = dP/du``),

    p(s) = p* + c2 s^2 + c3 s^3 + c4 s^4 + ...,

and the sign of the cubic normal-form coefficient ``c2`` decides the pitchfork's kind
(Kuznetsov, *Elements of Applied Bifurcation Theory*, §7.4; Golubitsky & Schaeffer,
*Singularities and Groups in Bifurcation Theory* I, ch. VI): the pair opens towards the
side where the symmetric branch is stable (``subcritical``: the pair is unstable there and
turns back at a fold, a bistable wedge between it and the pitchfork) or towards the side
where it is unstable (``supercritical``: the pair inherits the stability and no wedge).
Where ``c2`` changes sign along a second parameter ``q`` is the **degenerate pitchfork**:
near it, with ``c4`` of the opposite sign, the fold sits at ``s^2 = -c2 / (2 c4)`` and the
wedge is ``c2^2 / (4 |c4|)`` wide, so the fold curve ends there tangentially on the
pitchfork curve.

:func:`pitchfork_criticality` measures ``c2`` from the asymmetric pair itself: the orbit is
corrected on the hyperplanes ``r . (X - X*) = +-s_k`` (``X = (u, p)``, ``r`` the critical
direction made orthogonal to the symmetric branch's tangent, so that the symmetric branch
does not cross them near ``X*``), ``k = 1..4`` at ``s_k = k h``, by the continuation's
own corrector. The even part ``E(s) = (p(s) + p(-s)) / 2 = p* + c2 s^2 + c4 s^4 + ...``
(the symmetry maps ``s`` to ``-s + O(s^2)``, so the odd terms drop out of it, whatever the
symmetry's action) is fitted by least squares in ``(p*, c2, c4)``; the change of ``c2``
when ``c6`` is fitted too is the stated error. ``p*`` comes out as a location of the
pitchfork that needs neither its test function nor its multipliers.

Why not the fold curve's end (:func:`magfil.orbit.fold.degenerate_end`): near the end the
wedge is ``O(c2^2)``, below the ~1e-7 to which a fold or a pitchfork is located, and the
extremum of ``p`` along the branch that is left there is the pitchfork itself once ``c2``
has changed sign (a minimum of ``p`` where the fold was one too). ``c2`` itself is
``O(q - q*)``, a root that a secant resolves.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from ..errors import ComputationError
from .fold import _interpolate

AMPLITUDES = 4  # pairs of samples, at s = h, 2h, ..., on both sides
ROOT_TOL = 1e-5  # |q - q*| at which the degenerate pitchfork is accepted
UNRESOLVED = 3  # |c2| within this many fit errors of 0: the kind is not resolved
# with the spacing checked: the coarse fit's error this many times the fine one's is the
# truncation of the series in s (c2's error c6 h^4: x16 per halving), and the fine fit is taken;
# below it the samples' noise (c2's error ~ noise / h^2: x1/4) or neither, and the coarse one is
TRUNCATION_RATIO = 4.0


def kind_resolved(c2: float, error: float) -> bool:
    """Whether ``c2`` lies more than ``UNRESOLVED`` fit errors from 0, so that its sign (the
    pitchfork's kind) is resolved; near a degenerate pitchfork it is not."""
    return abs(c2) > UNRESOLVED * error


ROOT_MAXITER = 10  # criticality evaluations of its root, after the bracket


@dataclass(frozen=True)
class Criticality:
    """``p(s) = p* + c2 s^2 + c4 s^4`` along a pitchfork's asymmetric pair of branches."""

    parameter: float  # p*, the even part's value at s = 0 (the pitchfork, from the pair)
    coefficient: float  # c2
    quartic: float  # c4
    error: float  # c2's stated error: fit_error, or with the spacing checked (see fit_error)
    amplitudes: np.ndarray  # (2 k,) the samples' s, +-h ... +-k h
    stable_side: int  # +1: the symmetric branch is stable for p > p*, -1: for p < p*
    states: np.ndarray  # (2 k, n + 1) the samples' (u, p): orbits of the asymmetric pair
    # s per unit amplitude A, half the distance between the pair's two orbits at one |s| (at
    # t = 0, Euclidean in the state): s / A at s -> 0, fitted in s^2. The hyperplanes' s
    # depends on the critical vector and on the tangent it was made orthogonal to; A on neither
    scale: float = 1.0
    spacing: float = float("nan")  # h, the samples' spacing in s
    # |c2 - c2 with c6 fitted too|; ``error`` is this, or with ``check`` at least the change
    # from the other spacing's c2 (over 2^4 - 1 where the fine fit is taken)
    fit_error: float = float("nan")
    other: Criticality | None = None  # with ``check``: the fit at the other spacing (h or h / 2)

    @property
    def spacing_change(self) -> float:
        """``|c2 - c2 at the other spacing|`` (``nan`` unchecked)."""
        return float("nan") if self.other is None else abs(self.coefficient - self.other.coefficient)

    @property
    def parameters(self) -> np.ndarray:
        """``(2 k,)`` the samples' p."""
        return self.states[:, -1]

    @property
    def corrector_solves(self) -> int:
        """One per sample (a failed one raises)."""
        return len(self.states)

    @property
    def amplitude_coefficient(self) -> float:
        """``c2 scale^2``: ``p - p*`` per squared amplitude ``A`` of the pair, half the
        distance between its two orbits at one parameter (their states at ``t = 0``,
        Euclidean; ``A = |a|`` for ``X = X* +- a v + O(a^2)`` with ``|v| = 1``). Unlike ``c2``
        it depends neither on the critical vector used nor on the tangent the hyperplanes
        were made orthogonal to, so the coefficients of one pitchfork crossed in two
        parameters ``p`` and ``q`` are related by the pitchfork curve's slope alone:
        ``a_q = -a_p / (dp*/dq)``."""
        return self.coefficient * self.scale**2

    @property
    def kind(self) -> str:
        """``"subcritical"`` if the pair opens towards the symmetric branch's stable side."""
        return "subcritical" if np.sign(self.coefficient) == self.stable_side else "supercritical"

    @property
    def odd(self) -> np.ndarray:
        """``(p(s) - p(-s)) / 2`` at each ``s > 0``: ``O(s^3)`` (the symmetry's nonlinear action)."""
        k = self.amplitudes.size // 2
        return 0.5 * (self.parameters[:k] - self.parameters[k:])


def pitchfork_criticality(
    correct: Callable,
    u,
    p: float,
    critical,
    tangent,
    stable_side: int,
    spacing: float,
    count: int = AMPLITUDES,
    check: bool = False,
) -> Criticality:
    """``c2`` of the pitchfork at ``(u, p)`` from its asymmetric pair, sampled ``spacing`` apart.

    ``correct(X_pred, row, offset)`` is a continuation's corrector
    (:meth:`~magfil.orbit.continuation.Continuation.correct`: Newton on ``F = 0`` and
    ``row . X = row . X_pred + offset``, ``None`` if it fails). ``critical (n,)``: the null
    vector of ``M - I`` that leaves the symmetric subspace; ``tangent (n + 1,)``: the
    symmetric branch's tangent at ``(u, p)``; ``stable_side``: the side of ``p`` on which the
    symmetric branch is stable. Each side's samples are predicted by the quadratic through
    the pitchfork and that side's samples so far (the first along ``critical``).

    ``check``: also fit the samples at half the spacing (``count`` pairs at ``s = k h / 2``;
    those at ``h`` and ``2 h`` are shared, so ``count - 2`` more pairs, ``6 / 4`` of the work),
    the other fit kept as :attr:`Criticality.other`. Truncation of the series in ``s`` puts
    ``c6 h^4`` on ``c2`` (16 times less per halving), the samples' noise ``~ noise / h^2`` (4
    times more): where the coarse fit's error is at least ``TRUNCATION_RATIO`` times the fine
    one's (near a degenerate pitchfork, docs/bifurcations.md, *Checking the spacing*) the fine
    fit is returned, its error at least the change between the two over ``2^4 - 1``;
    otherwise the coarse one, its error at least the change. If a sample beyond
    ``count h / 2`` does not converge (the pair's fold within reach), the fine fit alone is
    returned, unchecked.

    Raises
    ------
    ComputationError
        If a corrector fails (e.g. ``spacing`` reaches past the pair's fold).
    """
    if count < 4:
        raise ValueError(
            f"count must be at least 4 pairs of samples (c2, c4 and c6 are fitted), got {count}."
        )
    u = np.asarray(u, dtype=float)
    X0 = np.concatenate([u, [float(p)]])
    V = np.concatenate([np.asarray(critical, float), [0.0]])
    t = np.asarray(tangent, float) / np.linalg.norm(tangent)
    row = V - (V @ t) * t
    row /= np.linalg.norm(row)
    steps = np.arange(1, count + 1)
    if not check:
        sides = [_sample_side(correct, X0, V, row, side * spacing * steps, p, spacing) for side in (1, -1)]
        return _fit(*_pair(sides, [range(count)] * 2), spacing, stable_side)
    # the fine nodes first (both sides), then the coarse ones beyond them, each side's in order
    # of |s| so that the predictor extrapolates as without the check
    half = 0.5 * spacing
    sides = [_sample_side(correct, X0, V, row, side * half * steps, p, half) for side in (1, -1)]
    fine = _fit(*_pair(sides, [range(count)] * 2), half, stable_side)
    beyond = steps[steps > count / 2]
    try:
        for side, sampled in zip((1, -1), sides, strict=True):
            _sample_side(correct, X0, V, row, side * spacing * beyond, p, spacing, sampled)
    except ComputationError:
        return fine  # the pair's fold within reach of the coarse samples: unchecked
    # the coarse samples: those at s = h, 2h, ... among the fine ones, then the ones beyond
    shared = [i for i in range(count) if (i + 1) % 2 == 0]
    coarse_index = shared + list(range(count, count + beyond.size))
    coarse = _fit(*_pair(sides, [coarse_index] * 2), spacing, stable_side)
    change = abs(fine.coefficient - coarse.coefficient)
    if coarse.fit_error >= TRUNCATION_RATIO * fine.fit_error:
        # truncation: c2's error is c6 h^4 + ..., so the fine one's is change / (2^4 - 1)
        return replace(fine, error=max(fine.fit_error, change / 15.0), other=coarse)
    # noise (c2's error ~ noise / h^2: the fine fit's fit error the larger) or both resolved
    return replace(coarse, error=max(coarse.fit_error, change), other=fine)


def _sample_side(correct, X0, V, row, s_values, p, spacing, sampled=None):
    """Extend ``sampled = (nodes, states)`` (from the pitchfork alone by default) with the
    corrected orbits at ``s_values``, in order; returns it."""
    nodes, values = sampled if sampled is not None else ([0.0], [X0])
    for s in s_values:
        if len(nodes) == 1:
            pred = X0 + s * V / (row @ V)
        else:
            pred = _interpolate(nodes[-3:], values[-3:], s)
        out = correct(pred, row, s - row @ (pred - X0))
        if out is None:
            raise ComputationError(
                f"the asymmetric orbit at s = {s:.3g} off the pitchfork at p = {p:.7g} did not "
                f"converge; a smaller spacing than {spacing:.3g} may reach it."
            )
        X = out[0]
        nodes.append(float(row @ (X - X0)))
        values.append(X)
    return nodes, values


def _pair(sides, index):
    """``(amplitudes, states)`` of the samples ``index`` of each side (the pitchfork itself,
    node 0, left out): the ``+`` side's, then the ``-`` side's."""
    amplitudes = [sides[j][0][1 + i] for j in (0, 1) for i in index[j]]
    states = [sides[j][1][1 + i] for j in (0, 1) for i in index[j]]
    return np.array(amplitudes), np.array(states)


def _fit(amplitudes, states, spacing, stable_side) -> Criticality:
    """The even part's fit in ``(p*, c2, c4)`` over samples ``spacing`` apart (``k`` at ``+s``,
    then ``k`` at ``-s``)."""
    parameters = states[:, -1]
    k = amplitudes.size // 2
    # in x = (s / spacing)^2, so that the columns are of one size (in s^2 the s^6 column is
    # 1e-14 of the first and lstsq's cut-off drops it); the hyperplanes hold s exactly, so
    # the two sides' |s| agree
    x = (amplitudes[:k] / spacing) ** 2
    even = 0.5 * (parameters[:k] + parameters[k:])
    fit = np.linalg.lstsq(np.vander(x, 3, increasing=True), even, rcond=None)[0]
    finer = np.linalg.lstsq(np.vander(x, 4, increasing=True), even, rcond=None)[0]
    # the two orbits at +-s: u* +- a v + a^2 w + O(a^3) on either side, with s = sigma a +
    # O(a^2), so half their distance is s / sigma (1 + O(s^2))
    half = 0.5 * np.linalg.norm(states[:k, :-1] - states[k:, :-1], axis=1)
    sigma = np.linalg.lstsq(np.vander(x, 2, increasing=True), amplitudes[:k] / half, rcond=None)[0][0]
    error = float(abs(finer[1] - fit[1]) / spacing**2)
    return Criticality(
        float(fit[0]),
        float(fit[1] / spacing**2),
        float(fit[2] / spacing**4),
        error,
        amplitudes,
        int(stable_side),
        states,
        float(sigma),
        float(spacing),
        error,
    )


@dataclass
class DegeneratePitchfork:
    """Where ``c2(q)`` changes sign: the pitchfork turns from subcritical to supercritical."""

    q: float = float("nan")
    parameter: float = float("nan")  # p* of the pitchfork there (interpolated)
    bracket: tuple[float, float] = (float("nan"), float("nan"))  # the last two evaluated q around it
    error: float = float("nan")  # c2's error over its slope in q, plus the last step
    evaluated: list = field(default_factory=list)  # (q, Criticality) in the order computed


def degenerate_pitchfork(
    criticality_at: Callable[[float], Criticality],
    q_values,
    tol: float = ROOT_TOL,
    maxiter: int = ROOT_MAXITER,
) -> DegeneratePitchfork:
    """The zero of ``c2(q)``: ``criticality_at(q)`` along ``q_values`` until ``c2`` changes
    sign, then Illinois (regula falsi, the end kept twice in a row halved) until the bracket
    is below ``2 tol`` or the step between iterates below ``tol``. ``q*`` is the linear
    interpolation of ``c2`` between the last two ends.

    Raises
    ------
    ComputationError
        If ``c2`` keeps its sign along ``q_values`` or ``maxiter`` steps do not reach ``tol``.
    """
    result = DegeneratePitchfork()

    def evaluate(q: float) -> float:
        crit = criticality_at(float(q))
        result.evaluated.append((float(q), crit))
        return crit.coefficient

    q_values = [float(q) for q in q_values]
    a, fa = q_values[0], evaluate(q_values[0])
    for b in q_values[1:]:
        fb = evaluate(b)
        if np.sign(fb) != np.sign(fa):
            slope = abs(fb - fa) / abs(b - a)  # c2's slope in q, over the first bracket
            break
        a, fa = b, fb
    else:
        raise ComputationError(
            f"the pitchfork's coefficient c2 keeps its sign ({np.sign(fa):+.0f}) for q in "
            f"[{q_values[0]:g}, {q_values[-1]:g}]: no degenerate pitchfork there."
        )
    stale, previous = 0, None
    for _ in range(maxiter):
        q = b - fb * (b - a) / (fb - fa)
        fq = evaluate(q)
        if np.sign(fq) == np.sign(fb):
            b, fb = q, fq
            stale += 1
            if stale >= 2:  # Illinois: the end kept twice in a row counts half
                fa *= 0.5
        else:
            a, fa, b, fb = b, fb, q, fq
            stale = 0
        step = float("inf") if previous is None else abs(q - previous)
        previous = q
        if abs(b - a) <= 2 * tol or step <= tol or fq == 0.0:
            break
    else:
        raise ComputationError(
            f"no zero of c2 to {tol:g} in q after {maxiter} steps (bracket [{a:g}, {b:g}])."
        )
    crit = {qq: c for qq, c in result.evaluated}
    ca, cb = crit[a].coefficient, crit[b].coefficient
    w = ca / (ca - cb)
    result.q = float(a + w * (b - a))
    result.parameter = float(crit[a].parameter + w * (crit[b].parameter - crit[a].parameter))
    result.bracket = (min(a, b), max(a, b))
    # c2's own error moves its zero by error / |dc2/dq| (the slope over the first bracket:
    # over the last one, 1e-7 wide, the samples' noise in c2 shows)
    result.error = float(max(crit[a].error, crit[b].error) / slope + min(step, abs(b - a)))
    return result
