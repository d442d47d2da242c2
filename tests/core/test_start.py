"""Start rules: a kick-off line-up gets its ids from left to right."""

from mi20.geometry import Pose
from mi20.start import line_up


def test_a_line_up_gets_ids_from_left_to_right():
    row = [Pose(0.3, 0.0, 0.0), Pose(-0.6, 0.1, 1.0), Pose(0.0, -0.2, 2.0)]
    assert line_up(row, 3) == {1: row[1], 2: row[2], 3: row[0]}


def test_a_tie_in_x_is_broken_by_y():
    row = [Pose(0.0, 0.5, 0.0), Pose(0.0, -0.5, 0.0)]
    assert line_up(row, 2) == {1: row[1], 2: row[0]}


def test_a_line_up_with_a_robot_missing_or_extra_is_no_line_up():
    row = [Pose(0.3, 0.0, 0.0), Pose(-0.6, 0.1, 1.0)]
    assert line_up(row, 3) is None and line_up(row, 1) is None
