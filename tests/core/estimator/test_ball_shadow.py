"""The hidden ball held in the shadow of the robot hiding it (``ball_shadow``): the box's
reach by hand, the ball moved onto it with the robot's motion, and left alone where the
robots cannot explain a missed detection."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from mi20.collision.ball_contact import box_distance
from mi20.estimator.ball_shadow import Shadow, emerging, hide, slid, surface_distance

HALF = 0.0375
RADIUS = 0.02135
GATE = 9.21  # chi-square, 2 dof, 99 %


def _robots(*rows):
    return np.array(rows, dtype=float)


def test_a_ball_touches_a_face_at_half_the_box_and_its_radius():
    assert surface_distance(1.0, 0.0, HALF, HALF, RADIUS) == pytest.approx(0.05885)
    assert surface_distance(0.0, -1.0, 0.05, HALF, RADIUS) == pytest.approx(0.05885)
    assert surface_distance(-1.0, 0.0, 0.05, HALF, RADIUS) == pytest.approx(0.07135)


def test_a_ball_touches_a_corner_at_its_distance_and_the_radius():
    u = 1.0 / math.sqrt(2.0)
    assert surface_distance(u, u, HALF, HALF, RADIUS) == pytest.approx(
        math.hypot(HALF, HALF) + RADIUS)


def test_a_ball_off_a_face_near_the_corner_touches_the_rounding():
    # along (0.8, 0.6): the grown face x = 0.05885 is met at y = 0.0441 > 0.0375, past the
    # corner, so the ball touches the corner's rounding: |t u - (0.0375, 0.0375)| = r
    # t = 0.0525 + sqrt(0.0525^2 - 2 * 0.0375^2 + 0.02135^2) = 0.0525 + 0.019989 = 0.072489
    # (check: t u - corner = (0.020491, 0.005993), of length 0.02135)
    assert surface_distance(0.8, 0.6, HALF, HALF, RADIUS) == pytest.approx(0.072489, abs=1e-6)


def test_a_ball_within_a_robots_reach_is_left_where_it_is():
    ball = np.array([0.05, 0.03, 1.0, 0.0])
    shadow = hide(ball, np.eye(4) * 1e-4, _robots((0, 0, 0, 0, 0, 0), (0.5, 0, 0, 0, 0, 0)),
                  0.09, GATE)
    assert shadow == Shadow(0, False)
    assert ball.tolist() == [0.05, 0.03, 1.0, 0.0]


def test_a_ball_out_of_reach_is_set_on_its_edge_moving_with_the_robot():
    # robot at the origin driving at 1 m/s along x and turning at 2 rad/s; the ball 0.2 m
    # ahead, uncertain by 0.1 m: 0.11 m short of the reach is (0.11 / 0.1)^2 = 1.21 < gate
    ball = np.array([0.2, 0.0, 3.0, 0.5])
    shadow = hide(ball, np.diag([0.01, 0.01, 1.0, 1.0]), _robots((0, 0, 0, 1.0, 0.7, 2.0)),
                  0.09, GATE)
    assert shadow == Shadow(0, True)
    # on the edge, at the robot's velocity, its turn left out (not 0.7 + 2 x 0.09)
    assert ball.tolist() == pytest.approx([0.09, 0.0, 1.0, 0.7])


def test_a_ball_held_off_a_diagonal_lies_on_the_line_from_the_centre():
    # the ball at (0.1, 0.1), 0.141 m out: set at 0.09 along (1, 1) / sqrt 2
    ball = np.array([0.1, 0.1, 1.0, -1.0])
    hide(ball, np.eye(4) * 0.01, _robots((0, 0, 0, 0.5, 0, 0)), 0.09, GATE)
    r = 0.09 / math.sqrt(2.0)
    assert ball.tolist() == pytest.approx([r, r, 0.5, 0.0])


def test_with_the_box_the_reach_is_touching_plus_the_margin():
    ball = np.array([0.0, 0.08, 0.0, -1.0])
    hide(ball, np.eye(4) * 1e-3, _robots((0, 0, 0, 0, 0, 0)), 0.09, GATE,
         (HALF, HALF, RADIUS, 0.005))
    assert ball.tolist() == pytest.approx([0.0, 0.06385, 0.0, 0.0])


def test_the_slide_along_a_surface_is_the_velocity_less_its_normal_part():
    assert slid(0.3, -0.4, 0.0, 1.0) == pytest.approx((0.3, 0.0))
    # n = (0.6, 0.8): w . n = 0.18 - 0.32 = -0.14; w + 0.14 n = (0.384, -0.288), across n 0
    assert slid(0.3, -0.4, 0.6, 0.8) == pytest.approx((0.384, -0.288))


def test_a_ball_first_held_slides_on_along_the_face_with_the_robot():
    # a still robot at the origin facing +x; the ball at (0.02, 0.08) moving (0.25, 0.4):
    # along (0.2425, 0.9701) it touches the +y face at 0.05885 / 0.970142 = 0.060661, so it
    # is set at 0.065661 along that line, (0.015925, 0.063701), off the +y face (normal
    # (0, 1)): the bounce away (0.4) goes, the slide along the face (0.25) stays
    box = (HALF, HALF, RADIUS, 0.005)
    point = [0.02 * 0.065661 / math.hypot(0.02, 0.08), 0.08 * 0.065661 / math.hypot(0.02, 0.08)]
    ball = np.array([0.02, 0.08, 0.25, 0.4])
    hide(ball, np.eye(4) * 1e-3, _robots((0, 0, 0, 0, 0, 0)), 0.09, GATE, box, slide=True)
    assert ball.tolist() == pytest.approx([*point, 0.25, 0.0], abs=1e-6)
    # a robot creeping at (0.03, -0.04) (0.05 m/s: still): the ball's slide relative to it,
    # (0.22, 0.44) less the normal part, (0.22, 0), on top of the robot's velocity
    ball = np.array([0.02, 0.08, 0.25, 0.4])
    hide(ball, np.eye(4) * 1e-3, _robots((0, 0, 0, 0.03, -0.04, 0)), 0.09, GATE, box,
         slide=True)
    assert ball.tolist() == pytest.approx([*point, 0.25, -0.04], abs=1e-6)
    # a robot driving (0.1, -0.2) (0.22 m/s), or no slide asked: the robot's velocity
    for robot, slide in (((0, 0, 0, 0.1, -0.2, 0), True), ((0, 0, 0, 0.03, -0.04, 0), False)):
        ball = np.array([0.02, 0.08, 0.25, 0.4])
        hide(ball, np.eye(4) * 1e-3, _robots(robot), 0.09, GATE, box, slide=slide)
        assert ball.tolist() == pytest.approx([*point, *robot[3:5]], abs=1e-6)


def test_a_robot_the_ball_cannot_plausibly_be_hidden_by_is_not_taken():
    # 0.11 m short with 5 mm of doubt: (0.11 / 0.005)^2 = 484, far past the gate
    ball = np.array([0.2, 0.0, 3.0, 0.0])
    assert hide(ball, np.eye(4) * 0.005 ** 2, _robots((0, 0, 0, 0, 0, 0)), 0.09, GATE) is None
    assert ball.tolist() == [0.2, 0.0, 3.0, 0.0]
    assert hide(ball, np.eye(4), _robots(), 0.09, GATE) is None


def test_of_two_robots_the_likeliest_under_the_covariance_hides_it():
    # robot 0 is nearer (0.16 m short of its reach, robot 1 0.21 m), but the ball's doubt
    # lies along y: (0.16 / 0.01)^2 = 256 against (0.21 / 0.2)^2 = 1.1
    ball = np.array([0.0, 0.0, 0.0, 0.0])
    robots = _robots((0.25, 0.0, 0, 0, 0, 0), (0.0, 0.3, 0, 0, 0, 0))
    shadow = hide(ball, np.diag([1e-4, 0.04, 1.0, 1.0]), robots, 0.09, GATE)
    assert shadow == Shadow(1, True)
    assert ball[:2].tolist() == pytest.approx([0.0, 0.21])


@given(st.floats(-1, 1), st.floats(-1, 1), st.floats(-math.pi, math.pi),
       st.floats(0.0, 0.02), st.floats(0.001, 0.5))
def test_a_moved_ball_lies_on_its_robots_reach(x, y, theta, margin, spread):
    ball = np.array([x, y, 0.5, -0.5])
    robots = _robots((0.0, 0.0, theta, 0.3, 0.1, 1.0), (0.4, -0.2, -theta, 0, 0, 0))
    before = ball.copy()
    shadow = hide(ball, np.eye(4) * spread ** 2, robots, 0.09, GATE,
                  (HALF, HALF, RADIUS, margin))
    if shadow is None or not shadow.moved:
        assert ball.tolist() == before.tolist()
        return
    gap = math.hypot(*(ball[:2] - robots[shadow.robot, :2]))
    assert surface_distance(1.0, 0.0, HALF, HALF, RADIUS) - 1e-9 <= gap <= 0.09 + 1e-9
    # on the line from the robot's centre through where the ball was
    a, b = before[:2] - robots[shadow.robot, :2], ball[:2] - robots[shadow.robot, :2]
    assert a[0] * b[1] - a[1] * b[0] == pytest.approx(0.0, abs=1e-9)


def test_a_ball_first_seen_at_a_robot_driving_at_it_moves_as_the_robot():
    # robot at the origin facing +x, driving at (0.5, 0.1) m/s and turning; the ball 1 cm
    # off its front face: the normal is +x, along which the robot moves at 0.5 > 0
    robots = _robots((0, 0, 0, 0.5, 0.1, 3.0))
    assert emerging(0.0375 + RADIUS + 0.01, 0.0, robots, 0.09, (HALF, HALF)) == (0.5, 0.1)


def test_a_ball_first_seen_at_a_robot_driving_off_or_past_it_is_still():
    front = 0.0375 + RADIUS + 0.01
    away = _robots((0, 0, 0, -0.5, 0.0, 0.0))  # backing off the ball
    past = _robots((0, 0, 0, 0.0, 0.5, 0.0))  # sliding along its front: v . n = 0
    assert emerging(front, 0.0, away, 0.09, (HALF, HALF)) == (0.0, 0.0)
    assert emerging(front, 0.0, past, 0.09, (HALF, HALF)) == (0.0, 0.0)


def test_a_ball_first_seen_beyond_every_robots_reach_is_still():
    robots = _robots((0, 0, 0, 0.5, 0.0, 0.0))
    assert emerging(0.091, 0.0, robots, 0.09, (HALF, HALF)) == (0.0, 0.0)
    assert emerging(0.05, 0.0, robots[:0], 0.09, (HALF, HALF)) == (0.0, 0.0)


def test_at_a_corner_the_normal_is_the_corners_and_the_nearest_robot_is_taken():
    # the ball at (0.06, 0.06) off the corner (0.0375, 0.0375): normal (1, 1)/sqrt(2); a
    # robot driving (0.3, -0.2) moves along it at 0.1/sqrt(2) > 0, one driving (-0.3, 0.2)
    # at -0.1/sqrt(2). A second robot farther off (0.2 m) driving at the ball is not taken.
    other = (0.26, 0.06, math.pi, -1.0, 0.0, 0.0)
    towards = _robots((0, 0, 0, 0.3, -0.2, 0.0), other)
    off = _robots((0, 0, 0, -0.3, 0.2, 0.0), other)
    assert emerging(0.06, 0.06, towards, 0.09, (HALF, HALF)) == (0.3, -0.2)
    assert emerging(0.06, 0.06, off, 0.09, (HALF, HALF)) == (0.0, 0.0)


@given(st.floats(-0.1, 0.1), st.floats(-0.1, 0.1), st.floats(-math.pi, math.pi),
       st.floats(-2.0, 2.0), st.floats(-2.0, 2.0))
def test_a_started_ball_never_has_its_robot_driving_into_it(x, y, theta, vx, vy):
    # whatever it starts with, the robot's translation does not close on it along the normal
    # from its box: (v_robot - v_ball) . n <= 0, and it is still or the robot's velocity
    robots = _robots((0, 0, theta, vx, vy, 1.0))
    v = emerging(x, y, robots, 0.09, (HALF, HALF))
    assert v in ((0.0, 0.0), (vx, vy))
    if 0 < math.hypot(x, y) <= 0.09:
        _, nx, ny, _, _ = box_distance(x, y, (0.0, 0.0, theta), HALF, HALF)
        assert (vx - v[0]) * nx + (vy - v[1]) * ny <= 0.0
