"""Marching a located object (a fold, a zero of a test function) along a second parameter.

:func:`march` is the loop that :func:`magfil.orbit.fold.trace_fold` and
:func:`magfil.orbit.modemap.trace_zero` share: take the values of ``q`` in turn, retry a
value whose computation fails at the midpoint between the last success and it, and then
keep to the step that worked instead of trying the failed length again at every value.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from ..errors import ComputationError

# Successes in a row at a step held short (after a failure) before it may double again
REGROW_AFTER = 3


def march(
    q_values,
    last_q: Callable[[], float],
    attempt: Callable[[float], str | None],
    max_halvings: int,
    regrow_after: int = REGROW_AFTER,
) -> str:
    """Call ``attempt(q)`` for each of ``q_values``; the reason it stopped, ``"done"`` if it did not.

    ``attempt(q)`` records its result and returns ``None``, or returns a sentence that ends
    the march (a result it refuses), or raises :class:`~magfil.errors.ComputationError` or
    ``ValueError`` (it failed at ``q``). A failed ``q`` is retried at the midpoint between
    ``last_q()`` (the last success) and ``q``, at most ``max_halvings`` times in a row.

    The step that succeeded after a failure becomes the longest one tried: later values
    are approached in equal steps no longer than that (extra points in between), and the length
    doubles after ``regrow_after`` successes in a row. Without this, a stretch where only
    short steps converge pays the failed long attempts again at every value of ``q``.
    """
    targets = [float(q) for q in q_values]
    halvings = 0
    longest = math.inf  # the step to keep to; inf until a step has failed
    streak = 0
    while targets:
        here = last_q()
        gap = targets[0] - here
        if abs(gap) > longest:  # equal steps, none longer than the one that worked
            targets.insert(0, here + gap / math.ceil(abs(gap) / longest))
        q = targets[0]
        try:
            refused = attempt(q)
        except (ComputationError, ValueError) as exc:
            if halvings >= max_halvings:
                return f"at q = {q:g}: {exc}"
            halvings += 1
            targets.insert(0, 0.5 * (here + q))
            continue
        if refused is not None:
            return f"at q = {q:g}: {refused}"
        if halvings:
            longest, streak = abs(q - here), 0
        elif math.isfinite(longest):
            streak += 1
            if streak >= regrow_after:
                longest, streak = 2.0 * longest, 0
        halvings = 0
        targets.pop(0)
    return "done"
