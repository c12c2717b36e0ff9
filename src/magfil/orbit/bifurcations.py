"""Detection and location of bifurcations between points of a continued branch.

Split from :mod:`~magfil.orbit.continuation` (whose docstring gives the test functions):
:class:`BifurcationLocator` is the part of
:class:`~magfil.orbit.continuation.Continuation` that compares consecutive points
(``detect``), evaluates a test function (``test_function``) and locates its zero on the
secant's arclength (``locate``, Illinois). It uses the continuation's ``correct``,
``linearise``, ``tangent``, ``_point``, ``_secant`` and ``n_multipliers``.
"""

from __future__ import annotations

import functools
from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .continuation import Bifurcation, BranchPoint  # noqa: F401 (annotations)

LOCATE_MAXITER = 30  # Illinois steps to locate a bifurcation
# ... until the bracket is this narrow: in the parameter, or for a fold in the arclength
# (along which a fold's parameter is quadratic but its critical multiplier linear)
LOCATE_TOL = 1e-5


class BifurcationLocator:
    """Mixin of :class:`~magfil.orbit.continuation.Continuation`: bifurcations on a branch."""

    def detect(self, a: BranchPoint, b: BranchPoint) -> list[str]:
        """Kinds of bifurcation between consecutive points ``a`` and ``b``."""
        kinds = []
        fold = np.sign(a.tangent[-1]) != np.sign(b.tangent[-1])
        if fold:
            kinds.append("fold")
        ca, cb = _crossings(a.multipliers), _crossings(b.multipliers)
        if ca["plus"] != cb["plus"] and not fold:
            kinds.append("branch_point")
        if ca["minus"] != cb["minus"]:
            kinds.append("period_doubling")
        if ca["complex"] != cb["complex"]:
            kinds.append("torus")
        return kinds

    def test_function(self, kind: str, point: BranchPoint) -> float:
        if kind == "fold":
            return float(point.tangent[-1])
        mu = point.multipliers
        if kind == "torus":
            cplx = mu[np.abs(mu.imag) > 1e-9 * np.maximum(1, np.abs(mu))]
            return float(np.max(np.abs(cplx)) - 1.0) if cplx.size else -1.0
        real = mu[np.abs(mu.imag) <= 1e-9 * np.maximum(1, np.abs(mu))].real
        target = 1.0 if kind == "branch_point" else -1.0
        if real.size == 0:
            return float("nan")
        nearest = real[np.argmin(np.abs(real - target))]
        return float(nearest - target) if target > 0 else float(-(nearest - target))

    def locate(
        self,
        kind: str,
        a: BranchPoint,
        b: BranchPoint,
        index: int,
        before: BranchPoint | None = None,
        test=None,
    ) -> Bifurcation:
        """The bifurcation of ``kind`` between ``a`` and ``b`` by Illinois on the arclength.

        Points in between are corrected on the hyperplane ``tau_a . (X - X_a) = s``. ``test``
        (a function of a point) replaces ``kind``'s test function, whose zero is located.

        A fold flagged by secant tangents (matrix-free continuation) is bracketed with the
        true tangents at ``a`` and ``b`` instead: a secant is the direction of the step
        before its point, so it turns up to a step late, and the fold may lie between
        ``before`` (the point before ``a``) and ``a`` - where it is then located.
        """
        from .continuation import Bifurcation  # the module that imports this one

        Xa, Xb = (np.concatenate([pt.u, [pt.parameter]]) for pt in (a, b))
        direction = a.tangent
        if test is None:
            test = functools.partial(self.test_function, kind)
        f_lo, f_hi = test(a), test(b)
        if kind == "fold" and self._secant(b):
            direction = self._true_tangent(a)
            f_lo, f_hi = float(direction[-1]), float(self._true_tangent(b)[-1])
            if np.sign(f_lo) == np.sign(f_hi) and before is not None:
                f_before = float(self._true_tangent(before)[-1])
                if np.sign(f_before) != np.sign(f_lo):  # behind a: the bracket from a back to before
                    Xb, f_hi = np.concatenate([before.u, [before.parameter]]), f_before
                    index -= 1
        lo, hi = 0.0, float((Xb - Xa) @ direction)
        best, lin_best = b, None
        side = 0
        for _ in range(LOCATE_MAXITER):
            if not (np.isfinite(f_lo) and np.isfinite(f_hi)) or f_lo == f_hi:
                break
            s = (lo * f_hi - hi * f_lo) / (f_hi - f_lo)
            out = self.correct(Xa + s * direction, direction)
            if out is None:
                break
            X, lin, it = out
            tau = self.tangent(lin, direction)
            point = self._point(X, lin, tau, it, s)
            best, lin_best = point, lin
            f = test(point)
            if np.sign(f) == np.sign(f_lo):
                lo, f_lo = s, f
                if side == -1:
                    f_hi *= 0.5
                side = -1
            else:
                hi, f_hi = s, f
                if side == 1:
                    f_lo *= 0.5
                side = 1
            width = abs(hi - lo) * (1.0 if kind == "fold" else max(abs(direction[-1]), 1e-3))
            if abs(f) < 1e-9 or width < LOCATE_TOL:
                break
        if kind == "fold" and self._secant(b):
            polished = self._fold_extremum(best)
            if polished is not None:
                best, lin_best = polished
        multiplier, vector = _critical(kind, best, lin_best, self.n_multipliers)
        return Bifurcation(kind, best.parameter, best.u, best.observable, multiplier, index, vector)

    def _fold_extremum(self, point: BranchPoint):
        """``(point, linearisation)`` at the fold as the extremum of the parameter along the
        branch (:func:`~magfil.orbit.fold.locate_fold`), from Illinois's ``point``; ``None``
        where that fails or finds another extremum than ``point``'s.

        With difference products Illinois's zero of ``tau_p`` is only as good as ``tau_p``
        (~1e-6 in it, ~1e-4 in the arclength at the filament's folds): the parameter is
        quadratic there and fine, but the orbit and its observable are off along the branch
        (N = 20, M0 = 0.05: D 1.7e-4 off). The extremum needs converged orbits only.
        """
        from ..errors import ComputationError
        from .fold import locate_fold

        try:
            fold = locate_fold(self, point.u, point.parameter, point.tangent[:-1])
        except ComputationError:
            return None
        if abs(fold.parameter - point.parameter) > LOCATE_TOL * max(1.0, abs(point.parameter)):
            return None
        lin = self.linearise(fold.u, fold.parameter)
        return self._point(fold.state, lin, self.tangent(lin, point.tangent), 0, point.step), lin

    def _true_tangent(self, point: BranchPoint) -> np.ndarray:
        """``point``'s tangent: its own, or where that is a secant, the null vector of the
        linearisation there (one bordered solve)."""
        if not self._secant(point):
            return point.tangent
        lin = self.linearise(point.u, point.parameter, central=True)
        return self.tangent(lin, point.tangent)


def _crossings(mu) -> dict[str, int]:
    """Counts of multipliers outside the unit circle: real > 1, real < -1, complex."""
    mu = np.asarray(mu)
    real = np.abs(mu.imag) <= 1e-9 * np.maximum(1, np.abs(mu))
    out = np.abs(mu) > 1.0
    return {
        "plus": int(np.sum(out & real & (mu.real > 0))),
        "minus": int(np.sum(out & real & (mu.real < 0))),
        "complex": int(np.sum(out & ~real)),
    }


def _critical(kind, point: BranchPoint, lin, count):
    """The critical multiplier at a located point and its eigenvector (dense or Ritz).

    Matrix-free with difference products, the multipliers there are computed again from
    exact (variational) products: at the located point the critical multiplier is the
    bifurcation's own test. Centred difference products leave ~1e-6 of noise in a simple
    multiplier, but near a degenerate pitchfork two multipliers near 1 turn an error e of
    the products into ~sqrt(e) in them (a fold at N = 10: 1.5e-4 off by Arnoldi on forward
    products, 3e-8 from exact ones against the dense monodromy). Each exact product costs
    ~26 periods at N = 100, once per bifurcation (a few seconds, against ~10 s to locate it).
    """
    if lin is not None and lin.M is None and lin.jvp == "fd":
        lin = replace(lin, jvp="variational")
    mu, vecs = lin.multipliers(count) if lin is not None else (point.multipliers, None)
    if kind == "torus":
        k = int(np.argmin(np.abs(np.abs(mu) - 1.0) + 10.0 * (np.abs(mu.imag) < 1e-12)))
    else:
        k = int(np.argmin(np.abs(mu - (-1.0 if kind == "period_doubling" else 1.0))))
    return complex(mu[k]), None if vecs is None else vecs[:, k]
