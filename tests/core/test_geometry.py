"""SAT overlap, projections and angles, on hand-computed boxes."""

import math

import pytest

from mi20.collision.sat import penetration
from mi20.geometry import Box, Pose, circles_may_touch, interpolate, wrap_angle

CUBE = Box()  # 7.5 cm MiroSoT robot


@pytest.mark.parametrize(
    ("angle", "wrapped"),
    [(0.0, 0.0), (math.pi, math.pi), (-math.pi, math.pi), (3 * math.pi / 2, -math.pi / 2),
     (-7.0, -7.0 + 2 * math.pi), (4 * math.pi + 0.1, 0.1)],
)
def test_wrap_angle(angle, wrapped):
    assert wrap_angle(angle) == pytest.approx(wrapped, abs=1e-12)


def test_projection_radius_of_a_rotated_box():
    box = Box(0.05, 0.02)
    assert box.projection_radius(0.0, 1.0, 0.0) == pytest.approx(0.05)
    assert box.projection_radius(0.0, 0.0, 1.0) == pytest.approx(0.02)
    # at 45 degrees: l |cos 45| + w |sin 45| on the x axis
    assert box.projection_radius(math.pi / 4, 1.0, 0.0) == pytest.approx(0.07 / math.sqrt(2))


def test_corners_counter_clockwise():
    corners = Box(0.2, 0.1).corners(Pose(1.0, 2.0, math.pi / 2))
    expected = [(0.9, 2.2), (0.9, 1.8), (1.1, 1.8), (1.1, 2.2)]
    for got, want in zip(corners, expected, strict=True):
        assert got == pytest.approx(want)


def test_separated_boxes():
    assert penetration(CUBE, Pose(0, 0, 0), CUBE, Pose(0.1, 0, 0)) is None


def test_touching_boxes_do_not_overlap():
    assert penetration(CUBE, Pose(0, 0, 0), CUBE, Pose(0.075, 0, 0)) is None
    # corner of a 45-degree robot touching a face: centre distance l + l*sqrt(2)
    assert penetration(CUBE, Pose(0, 0, 0), CUBE, Pose(0.0375 + 0.0375 * math.sqrt(2), 0,
                                                        math.pi / 4)) is None


def test_overlapping_boxes_give_depth_and_normal():
    hit = penetration(CUBE, Pose(0, 0, 0), CUBE, Pose(0.07, 0.01, 0))
    assert hit is not None
    assert hit.depth == pytest.approx(0.005)
    assert hit.normal == pytest.approx((1.0, 0.0))
    # B on the other side: the normal still points from A towards B
    hit = penetration(CUBE, Pose(0, 0, 0), CUBE, Pose(-0.01, -0.072, 0))
    assert hit.depth == pytest.approx(0.003)
    assert hit.normal == pytest.approx((0.0, -1.0))


def test_rotated_overlap_uses_the_axis_of_least_overlap():
    # a diamond's corner 2 mm into the face of a square: the square's x axis separates least
    x = 0.0375 + 0.0375 * math.sqrt(2) - 0.002
    hit = penetration(CUBE, Pose(0, 0, 0), CUBE, Pose(x, 0, math.pi / 4))
    assert hit.depth == pytest.approx(0.002)
    assert hit.normal == pytest.approx((1.0, 0.0))
    assert hit.owner == 0


def test_boxes_that_pass_the_circle_test_can_still_be_apart():
    # bounding circles overlap, but the separating axis n_a shows a gap
    assert circles_may_touch((0, 0), CUBE.bounding_radius, (0.07, 0.07), CUBE.bounding_radius)
    assert penetration(CUBE, Pose(0, 0, 0), CUBE, Pose(0.07, 0.08, 0)) is None
    assert not circles_may_touch((0, 0), 0.05, (0.2, 0), 0.05)


def test_interpolate_turns_the_short_way():
    mid = interpolate(Pose(0, 0, math.pi - 0.1), Pose(1, 2, -math.pi + 0.1), 0.5)
    assert (mid.x, mid.y) == (0.5, 1.0)
    assert abs(wrap_angle(mid.theta)) == pytest.approx(math.pi)
