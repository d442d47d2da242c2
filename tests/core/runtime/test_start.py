"""Start rules: a kick-off line-up gets its ids from left to right."""

from mi20.geometry import Pose
from mi20.runtime.start import line_up


def test_a_line_up_gets_ids_from_left_to_right():
    row = [Pose(0.3, 0.0, 0.0), Pose(-0.6, 0.1, 1.0), Pose(0.0, -0.2, 2.0)]
    assert line_up(row, 3) == {1: row[1], 2: row[2], 3: row[0]}


def test_a_tie_in_x_is_broken_by_y():
    row = [Pose(0.0, 0.5, 0.0), Pose(0.0, -0.5, 0.0)]
    assert line_up(row, 2) == {1: row[1], 2: row[0]}


def test_a_line_up_with_a_robot_missing_or_extra_is_no_line_up():
    row = [Pose(0.3, 0.0, 0.0), Pose(-0.6, 0.1, 1.0)]
    assert line_up(row, 3) is None and line_up(row, 1) is None


def test_vision_s_labels_start_the_robots_only_when_every_one_is_labelled():
    from mi20.runtime.start import labelled

    row = [Pose(0.3, 0.0, 0.0), Pose(-0.6, 0.1, 1.0)]
    assert labelled(row, (4, 2), 2) == {4: row[0], 2: row[1]}
    assert labelled(row, (4, None), 2) is None  # one robot unlabelled
    assert labelled(row, (4, 4), 2) is None  # two robots, one id
    assert labelled(row, (4, 2), 3) is None  # a robot missing
