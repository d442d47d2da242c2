"""The soak's goals, judged on made-up runs: each goal tips where it says, and a run too
short to judge a goal has it said not judged."""

import math

import pytest

from mi20.evaluation.soak import (
    GROWTH_GOAL,
    MIN_JUDGED,
    MIN_WINDOW,
    STEADY_GOAL,
    WARM_UP,
    judge_lost,
    judge_memory,
    judge_steadiness,
    memory_growth,
    steadiness,
    verdict,
)


def _memory(seconds: float, mb_per_h: float, warm_up_mb: float = 0.0):
    """Samples every 10 s: ``warm_up_mb`` gained in the warm-up, then a steady slope."""
    return [(t, 100.0 + (warm_up_mb if t >= WARM_UP else warm_up_mb * t / WARM_UP)
             + mb_per_h * max(0.0, t - WARM_UP) / 3600.0)
            for t in range(0, int(seconds) + 1, 10)]


def test_steadiness_is_the_worst_window_over_the_first():
    assert steadiness([1.0, 1.5, 1.2]) == 1.5
    assert steadiness([2.0, math.nan, 5.0]) == 2.5  # a window without latencies is skipped
    assert steadiness([]) == math.inf
    assert steadiness([0.0, 1.0]) == math.inf


def test_growth_is_the_slope_after_the_warm_up_in_mb_an_hour():
    # 50 MB gained during the warm-up does not count; then 60 MB/h
    growth, span = memory_growth(_memory(WARM_UP + 1200, 60.0, warm_up_mb=50.0))
    assert growth == pytest.approx(60.0) and span == pytest.approx(1200.0)


def test_a_flat_memory_passes_and_a_growing_one_fails():
    flat = judge_memory(_memory(WARM_UP + MIN_JUDGED, 0.0, warm_up_mb=50.0))
    assert flat.met is True and flat.said.startswith("memory grew +0.0 MB/h")
    growing = judge_memory(_memory(WARM_UP + MIN_JUDGED, GROWTH_GOAL + 0.5))
    assert growing.met is False
    assert growing.said == (f"memory grew +{GROWTH_GOAL + 0.5:.1f} MB/h over 10 min after "
                            f"the warm-up (goal < {GROWTH_GOAL:g})")


def test_a_short_run_is_not_judged_on_memory_and_says_why():
    # mi20 soak --minutes 1 gained under 1 MB in 48 s: 60 MB/h if extrapolated
    short = judge_memory([(0.0, 100.0), (10.0, 100.3), (48.0, 100.8)])
    assert short.met is None
    assert short.said == (f"memory not judged: 0 s of samples after the {WARM_UP:.0f} s "
                          f"warm-up (48 s run), at least {MIN_JUDGED:.0f} s needed")
    almost = judge_memory(_memory(WARM_UP + MIN_JUDGED - 10, 100.0))
    assert almost.met is None
    assert judge_memory([]).met is None


def test_frames_lost_and_steadiness_tip_where_they_say():
    assert judge_lost(0, 1000).met is True
    assert judge_lost(3, 1000).said == "3 of 1000 frames lost (goal 0)"
    long = MIN_WINDOW
    assert judge_steadiness([(long, 2.0), (long, 2.0 * STEADY_GOAL)]).met is True
    unsteady = judge_steadiness([(long, 2.0), (long, 2.0 * STEADY_GOAL + 0.1)])
    assert unsteady.met is False and unsteady.said.startswith("p99 at most 2.05x")
    # windows too short (or only one) are not judged; a short last window is left out
    assert judge_steadiness([(long - 1, 1.0), (long - 1, 9.0)]).met is None
    assert judge_steadiness([(long, 1.0)]).met is None
    assert judge_steadiness([(long, 1.0), (long, 1.5), (5.0, 9.0)]).met is True


def test_the_verdict_is_fail_on_any_miss_pass_when_all_are_met_else_not_judged():
    met, missed, unknown = (judge_lost(0, 1), judge_lost(1, 1),
                            judge_memory([(0.0, 100.0)]))
    assert verdict([met, met]) == "PASS"
    assert verdict([met, missed, unknown]) == "FAIL"
    assert verdict([met, unknown]) == "NOT JUDGED"
