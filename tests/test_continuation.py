"""Pseudo-arclength continuation through a sharp bend with secant tangents (matrix-free).

Truth: the branch of fixed points of ``x' = -(x - g(p))``, ``g(p) = sqrt(p^2 + eps^2)``
(a forced slaved mode ``y`` makes the period map two-dimensional), is ``x = g(p)``; at
``eps = 0.01`` it turns by 90 degrees within ~0.02 of arclength at ``p = 0``. With
difference products the continuation carries the secant of the last step as its tangent,
which is the tangent at the step's middle: after a long step into the bend it is off by
more than the turn test allows however short the next step, unless the true tangent is
taken there (``Continuation.advance``; the filament's M0 = 0.3 branch at N = 20 stalled at
Sp = 1.052 this way).
"""

from __future__ import annotations

import numpy as np

from magfil import SolverOptions
from magfil.orbit import PeriodicSystem
from magfil.orbit.continuation import Continuation, Family

EPS = 0.01


def system(p: float) -> PeriodicSystem:
    g = np.sqrt(p**2 + EPS**2)

    def rhs(t, s):
        return np.array([-(s[0] - g), -(s[1] - s[0]) + 0.1 * np.cos(t)])

    def jac(t, s):
        return np.array([[-1.0, 0.0], [1.0, -1.0]])

    return PeriodicSystem(rhs, jac, 2)


def test_secant_continuation_passes_a_sharp_bend_and_stays_on_the_branch():
    cont = Continuation(
        Family(system, "p"),
        options=SolverOptions(rtol=1e-10, atol=1e-10),
        tol=1e-9,
        method="krylov",
        step=0.05,
        max_step=0.2,
    )
    p0 = -0.5
    g0 = np.sqrt(p0**2 + EPS**2)
    branch = cont.run(cont.start(np.array([g0, g0]), p0, +1), (p0, 0.5), max_points=100)
    assert branch.stop_reason == "left the parameter bounds", branch.stop_reason
    assert branch.parameter.max() > 0.5 and len(branch.points) <= 60
    err = max(abs(pt.u[0] - np.sqrt(pt.parameter**2 + EPS**2)) for pt in branch.points)
    assert err <= 1e-8
    # it went through the bend, not around it: points on both sides close to p = 0
    assert np.min(np.abs(branch.parameter)) <= 0.02
