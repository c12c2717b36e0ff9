"""Marching a located object (a fold, a zero of a test function) along a second parameter.

:func:`march` is the loop that :func:`magfil.orbit.fold.trace_fold` and
:func:`magfil.orbit.modemap.trace_zero` share: take the values of ``q`` in turn, and retry a
value whose computation fails at the midpoint between the last success and it.
"""

from __future__ import annotations

from collections.abc import Callable

from ..errors import ComputationError


def march(
    q_values, last_q: Callable[[], float], attempt: Callable[[float], str | None], max_halvings: int
) -> str:
    """Call ``attempt(q)`` for each of ``q_values``; the reason it stopped, ``"done"`` if it did not.

    ``attempt(q)`` records its result and returns ``None``, or returns a sentence that ends
    the march (a result it refuses), or raises :class:`~magfil.errors.ComputationError` or
    ``ValueError`` (it failed at ``q``). A failed ``q`` is retried at the midpoint between
    ``last_q()`` (the last success) and ``q``, at most ``max_halvings`` times in a row.
    """
    targets = [float(q) for q in q_values]
    halvings = 0
    while targets:
        q = targets[0]
        try:
            refused = attempt(q)
        except (ComputationError, ValueError) as exc:
            if halvings >= max_halvings:
                return f"at q = {q:g}: {exc}"
            halvings += 1
            targets.insert(0, 0.5 * (last_q() + q))
            continue
        if refused is not None:
            return f"at q = {q:g}: {refused}"
        halvings = 0
        targets.pop(0)
    return "done"
