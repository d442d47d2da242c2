"""Start rules: a kick-off line-up gets its ids from left to right."""

import math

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


def test_robots_on_their_spots_take_their_ids_and_robots_elsewhere_none():
    from mi20.runtime.start import off_spots, on_spots

    spots = {1: Pose(-0.5, 0.0, 0.0), 2: Pose(0.5, 0.0, 0.0)}
    back = [Pose(0.52, 0.03, 0.0), Pose(-0.49, -0.02, 0.0)]
    assert on_spots(back, spots) == {1: back[1], 2: back[0]}
    assert off_spots(back, spots) is None
    in_play = [Pose(0.0, 0.6, 0.0), Pose(0.1, -0.6, 0.0)]  # nowhere near either spot
    assert on_spots(in_play, spots) is None
    assert off_spots(in_play, spots).startswith("no robot stands on robot ")
    assert "m away (at most 0.10 m)" in off_spots(in_play, spots)
    assert off_spots(back[:1], spots) == "1 own robots are seen for 2 start spots"


def test_a_pose_off_the_field_is_named_by_its_axis():
    from mi20.field import Field
    from mi20.geometry import Box
    from mi20.runtime.start import off_field

    field, box = Field(2.2, 1.8), Box(0.0375, 0.0375)
    assert off_field(Pose(0.5, -0.4, 0.0), field, box) is None
    assert off_field(Pose(5.0, 5.0, 0.0), field, box) == (
        "x = 5 m is off the 2.2 x 1.8 m field (a robot's centre heading 0 rad stays within "
        "±1.0625 m, its goals aside)")
    assert off_field(Pose(0.0, 0.9, 0.0), field, box).startswith("y = 0.9 m is off")


def test_a_robot_flush_against_a_wall_or_in_its_goal_stands_on_the_field():
    """A square robot 3.75 cm from the end wall touches it: on the field (the bounding
    circle refused it, where ids get swapped most); turned 45 degrees it needs 5.3 cm; in
    the goal's mouth it may stand up to the goal's back (0.15 m deep), not beside it."""
    from mi20.field import Field
    from mi20.geometry import Box
    from mi20.runtime.start import off_field

    field, box = Field(2.2, 1.8), Box(0.0375, 0.0375)
    assert off_field(Pose(1.0625, 0.5, 0.0), field, box) is None  # flush against the wall
    assert off_field(Pose(-1.06, 0.5, math.pi / 2), field, box) is None
    assert off_field(Pose(0.3, -0.8625, 0.0), field, box) is None  # flush, a side wall
    assert off_field(Pose(1.07, 0.5, 0.0), field, box) is not None  # through the wall
    assert off_field(Pose(1.06, 0.5, math.pi / 4), field, box) is not None  # its corner out
    assert off_field(Pose(1.046, 0.5, math.pi / 4), field, box) is None
    assert off_field(Pose(1.2, 0.0, 0.0), field, box) is None  # in the goal
    assert off_field(Pose(-1.2125, 0.1, 0.0), field, box) is None  # against its back
    assert off_field(Pose(1.22, 0.0, 0.0), field, box) is not None  # through the back
    assert off_field(Pose(1.2, 0.19, 0.0), field, box) is not None  # beside the mouth


def test_boxes_side_by_side_with_a_gap_do_not_overlap_but_closer_ones_do():
    from mi20.geometry import Box
    from mi20.runtime.start import overlapping

    box = Box(0.0375, 0.0375)
    row = [(1, Pose(0.0, 0.0, 0.0)), (2, Pose(0.0, 0.10, 0.0)), (3, Pose(0.0, 0.20, 0.0))]
    assert overlapping(row, box) is None
    assert overlapping([*row, (4, Pose(0.01, 0.27, 0.3))], box) == (3, 4)
