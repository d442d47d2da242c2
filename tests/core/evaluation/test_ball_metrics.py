"""The ball evaluation's measures, each on a case computed by hand."""

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from mi20.evaluation import ballmetrics as m
from mi20.geometry import Pose


def test_rmse_and_p95_by_hand():
    assert m.rmse([3.0, 4.0]) == pytest.approx(math.sqrt(12.5))
    # numpy's linear interpolation: 95 % of the way from the 19th to the 20th of 0..20
    assert m.p95([float(k) for k in range(21)]) == pytest.approx(19.0)
    assert m.p95([0.0, 10.0]) == pytest.approx(9.5)
    assert math.isnan(m.rmse([])) and math.isnan(m.p95([]))


@given(st.lists(st.floats(0.0, 10.0), min_size=1, max_size=50))
def test_p95_lies_between_the_smallest_and_largest(values):
    assert min(values) - 1e-9 <= m.p95(values) <= max(values) + 1e-9


def test_the_window_after_a_contact_covers_0_3_s_from_it():
    times = [0.0, 0.1, 0.2, 0.5, 0.55, 0.9, 1.0]
    assert m.after_contact(times, [0.1, 0.6]) == [False, True, True, False, False, True,
                                                  False]
    assert m.after_contact(times, []) == [False] * len(times)


def test_the_ball_at_a_robots_front_is_held_and_beside_it_is_not():
    robot = ("own", 1)
    facing_x = [(robot, Pose(0.0, 0.0, 0.0), 0.075, 0.075)]
    radius = 0.02135
    resting = 0.0375 + radius
    assert m.holder((resting + 0.001, 0.0), facing_x, radius) == robot
    assert m.holder((resting + 0.014, 0.03), facing_x, radius) == robot  # within the front
    assert m.holder((resting + 0.02, 0.0), facing_x, radius) is None  # rolled off
    assert m.holder((resting, 0.04), facing_x, radius) is None  # wider than the front
    assert m.holder((-resting, 0.0), facing_x, radius) is None  # at its back
    assert m.holder((0.0, resting), facing_x, radius) is None  # at its side
    # turned to face +y, the front is up
    facing_y = [(robot, Pose(0.0, 0.0, math.pi / 2), 0.075, 0.075)]
    assert m.holder((0.0, resting + 0.005), facing_y, radius) == robot


def test_the_nearer_of_two_fronts_holds_the_ball():
    a, b = ("own", 1), ("opponent", 1)
    robots = [(a, Pose(-0.0600, 0.0, 0.0), 0.075, 0.075),
              (b, Pose(0.0605, 0.0, math.pi), 0.075, 0.075)]
    assert m.holder((0.0, 0.0), robots, 0.02135) == a


def test_the_first_frame_at_or_after_a_kick():
    assert m.first_frame_after(0.5, 30.0) == 15  # frame 15 is taken at 0.5 s
    assert m.first_frame_after(0.51, 30.0) == 16
    assert m.first_frame_after(0.0, 60.0) == 0


def test_kicks_match_the_first_detection_within_the_window():
    # true kicks at frames 10 and 40; reported at 11 (delay 1), 13 (a second report of the
    # first kick: false), 49 (delay 9: too late, false) and 5 (before any kick: false)
    match = m.match_kicks([10, 40], [11, 13, 49, 5])
    assert match.delays == (1, None)
    assert match.matched == (0, None, None, None)
    match = m.match_kicks([40, 10], [48, 10])  # any order: delays per true kick
    assert match.delays == (8, 0)
    assert match.matched == (0, 1)
    assert m.match_kicks([], [3]).matched == (None,)
    assert m.match_kicks([3], []).delays == (None,)
