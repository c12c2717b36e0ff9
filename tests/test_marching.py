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


def test_after_a_failure_the_march_keeps_to_the_step_that_worked_and_regrows_it():
    done, failed = [0.0], []

    def attempt(q):  # converges only within 0.3 of the last success
        if abs(q - done[-1]) > 0.3 + 1e-12:
            failed.append(q)
            raise ComputationError("too far")
        done.append(q)

    assert march([1.0, 2.0, 3.0, 4.0, 5.0, 6.0], lambda: done[-1], attempt, max_halvings=3) == "done"
    steps = [b - a for a, b in zip(done, done[1:])]
    assert done[-1] == 6.0 and max(steps) <= 0.3 + 1e-12
    # the old march tried each value 1, 2, ... from a quarter step short of it, failing
    # three times per unit (1.0, 0.5, then 1.0 again from 0.5): 18. Now: the first two,
    # then one per regrowth to 0.5 (after 3 successes at 0.25), the rest at 0.25.
    assert len(failed) <= 8, failed
    assert all(abs(s - 0.25) < 1e-12 for s in steps)


def test_the_step_held_short_doubles_again_after_successes_in_a_row():
    done = [0.0]
    hard = [True]

    def attempt(q):  # only steps of 0.1 or less converge until q = 0.2, then any
        if hard[0] and q - done[-1] > 0.1 + 1e-12:
            raise ComputationError("too far")
        done.append(q)
        hard[0] = q < 0.2 - 1e-12

    assert march([0.4, 10.0], lambda: done[-1], attempt, max_halvings=3, regrow_after=1) == "done"
    steps = [round(b - a, 12) for a, b in zip(done, done[1:])]
    # 0.4 -> 0.2 -> 0.1 held; then 0.1, and the step doubles after each success
    assert steps[:3] == [0.1, 0.1, 0.2] and steps[3] == 0.4 and done[-1] == 10.0
