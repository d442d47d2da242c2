"""The soak's goals, judged on made-up runs: each goal tips where it says."""

import math

from mi20.evaluation.soak import GROWTH_GOAL, STEADY_GOAL, misses, steadiness


def test_steadiness_is_the_worst_window_over_the_first():
    assert steadiness([1.0, 1.5, 1.2]) == 1.5
    assert steadiness([2.0, math.nan, 5.0]) == 2.5  # a window without latencies is skipped
    assert steadiness([]) == math.inf
    assert steadiness([0.0, 1.0]) == math.inf


def test_a_run_that_meets_every_goal_misses_none():
    assert misses(GROWTH_GOAL - 0.1, 0, 1000, STEADY_GOAL) == []


def test_each_goal_tips_where_it_says():
    assert misses(GROWTH_GOAL, 0, 1000, 1.0) == [
        f"memory grew {GROWTH_GOAL:.1f} MB/h (goal < {GROWTH_GOAL:g})"]
    assert misses(math.nan, 0, 1000, 1.0) != []  # no fit is no pass
    assert misses(0.0, 3, 1000, 1.0) == ["3 of 1000 frames lost (goal 0)"]
    assert misses(0.0, 0, 1000, STEADY_GOAL + 0.01) == [
        f"p99 rose to {STEADY_GOAL + 0.01:.1f}x the first window's (goal <= {STEADY_GOAL:g}x)"]
