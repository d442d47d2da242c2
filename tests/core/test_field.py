"""The real field: goals and corner triangles as one boundary polygon, walls as boxes."""

import math

import pytest

from mi20.collision.sat import penetration
from mi20.estimator.settings import ConfigError, FieldConfig, from_mapping
from mi20.field import FIELD_SIZES, WALL_THICKNESS, Field
from mi20.geometry import Box, Pose

FIELD = Field.named("5x5")


def test_the_league_fields():
    # (length, width, goal mouth, goal depth, corner legs), m
    assert {name: (s.length, s.width, s.goal_width, s.goal_depth, s.corner)
            for name, s in FIELD_SIZES.items()} == {
        "3x3": (1.50, 1.30, 0.40, 0.10, 0.07),
        "5x5": (2.20, 1.80, 0.40, 0.15, 0.07),
        "7x7": (2.80, 2.20, 0.40, 0.15, 0.07),
    }


def test_the_boundary_has_goals_and_cut_corners():
    points = FIELD.boundary
    assert len(points) == 16  # 4 sides, 4 corner cuts, 2 goals of 3 walls each, 2 end walls
    assert (1.25, -0.2) in points and (1.25, 0.2) in points  # the right goal's back corners
    assert [tuple(round(c, 9) for c in p) for p in points[:3]] == [
        (-1.03, -0.9), (1.03, -0.9), (1.1, -0.83)]
    area = sum(points[k - 1][0] * p[1] - p[0] * points[k - 1][1]
               for k, p in enumerate(points)) / 2
    # counter-clockwise; the rectangle, less four 7 cm triangles, plus two goals
    assert area == pytest.approx(2.2 * 1.8 - 4 * 0.07**2 / 2 + 2 * 0.4 * 0.15)


def test_inside_and_outside():
    assert FIELD.contains(0.0, 0.0)
    assert FIELD.contains(1.2, 0.1)  # in the goal
    assert not FIELD.contains(1.2, 0.3)  # behind the end wall, beside the goal
    assert not FIELD.contains(1.09, -0.89)  # in the corner's triangle
    assert FIELD.contains(1.1, 0.5)  # on the wall counts as in
    assert FIELD.clearance(0.0, 0.0) == pytest.approx(0.9)
    assert FIELD.clearance(1.2, 0.3) == pytest.approx(-0.1)


def test_every_wall_box_lies_behind_its_edge():
    for wall in FIELD.walls:
        assert math.hypot(*wall.inward) == pytest.approx(1.0)
        middle = ((wall.start[0] + wall.end[0]) / 2, (wall.start[1] + wall.end[1]) / 2)
        assert wall.clearance(*middle) == pytest.approx(0.0)
        centre = (wall.pose.x, wall.pose.y)
        assert wall.clearance(*centre) == pytest.approx(-WALL_THICKNESS / 2)
        assert not FIELD.contains(*centre)
        # the box's inner face is the edge: a small box on it touches, 1 mm in overlaps
        probe = Box(0.01, 0.01)
        on = Pose(middle[0] + 0.01 * wall.inward[0], middle[1] + 0.01 * wall.inward[1],
                  math.atan2(wall.inward[1], wall.inward[0]))
        touching = penetration(probe, on, wall.box, wall.pose)
        assert touching is None or touching.depth < 1e-12
        into = Pose(on.x - 0.001 * wall.inward[0], on.y - 0.001 * wall.inward[1], on.theta)
        assert penetration(probe, into, wall.box, wall.pose).depth == pytest.approx(0.001)


def test_closed_square_field_is_the_old_rectangle():
    square = Field(2.2, 1.8, goal_depth=0.0, corner=0.0)
    assert square.boundary == ((-1.1, -0.9), (1.1, -0.9), (1.1, 0.9), (-1.1, 0.9))
    assert len(square.walls) == 4


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"length": 0.0}, r"positive length"),
    ({"goal_width": 1.8}, "narrower than the end wall"),
    ({"corner": 1.0}, "smaller than half the field"),
    ({"goal_depth": -0.1}, "cannot be negative"),
])
def test_impossible_fields_are_refused(kwargs, message):
    with pytest.raises(ValueError, match=message):
        Field(**{"length": 2.2, "width": 1.8, **kwargs})


def test_the_config_sets_any_dimension_and_names_a_bad_one():
    field = from_mapping(FieldConfig, {"size": "3x3", "goal_depth": 0.12}, "f.toml").build()
    assert (field.length, field.goal_width, field.goal_depth) == (1.5, 0.4, 0.12)
    with pytest.raises(ConfigError, match=r"f.toml: size: with these dimensions: .*narrower"):
        from_mapping(FieldConfig, {"goal_width": 2.0}, "f.toml")
    with pytest.raises(ConfigError, match=r"f\.toml: corner: cannot be negative"):
        from_mapping(FieldConfig, {"corner": -0.01}, "f.toml")
