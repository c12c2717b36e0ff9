"""orbit.marching.march: the q-stepping with midpoint retries of trace_fold and trace_zero."""

from __future__ import annotations

from magfil.errors import ComputationError
from magfil.orbit.marching import march


def test_a_failed_step_is_retried_at_midpoints_until_it_is_short_enough():
    done = [0.0]

    def attempt(q):  # converges only within 0.3 of the last success
        if q - done[-1] > 0.3:
            raise ComputationError("too far")
        done.append(q)

    reason = march([1.0], lambda: done[-1], attempt, max_halvings=2)  # in a row, not in all
    assert reason == "done"
    assert done == [0.0, 0.25, 0.5, 0.75, 1.0]


def test_too_many_halvings_in_a_row_stop_with_the_failure_and_a_refusal_stops_at_once():
    tried = []

    def failing(q):
        tried.append(q)
        raise ValueError("no orbit")

    reason = march([1.0, 2.0], lambda: 0.0, failing, max_halvings=2)
    assert tried == [1.0, 0.5, 0.25] and reason == "at q = 0.25: no orbit"
    reason = march([1.0, 2.0], lambda: 0.0, lambda q: "refused" if q == 2.0 else None, max_halvings=2)
    assert reason == "at q = 2: refused"
