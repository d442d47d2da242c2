"""The ball against moving robot boxes (``mi20.collision.ball_contact``): hand-computed
contacts, pushes and pinches, and the ball never left inside a box."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mi20.collision.ball_contact import (
    BallContactModel,
    advance,
    box_distance,
    contact_covariance,
    hold_inside,
    near,
    rolled,
    wall_rows,
)

# a ball of 2 cm, robots of 8 cm square: round numbers for the hand computations
MODEL = BallContactModel(radius=0.02, deceleration=0.0, restitution=0.5, friction=0.2,
                         half_length=0.04, half_width=0.04)
STILL = np.array([[0.0, 0.0, 0.0]])


def _run(ball, dt, starts, ends, model=MODEL, walls=None):
    ball = np.array(ball, dtype=float)
    return advance(ball, np.array(rolled(ball, dt, model.deceleration)), dt,
                   np.array(starts, dtype=float), np.array(ends, dtype=float), model,
                   walls=walls)


def test_box_distance_outside_inside_and_at_a_corner():
    assert box_distance(0.1, 0.0, (0.0, 0.0, 0.0), 0.04, 0.04) == pytest.approx(
        (0.06, 1.0, 0.0, 0.04, 0.0))
    assert box_distance(0.0, 0.03, (0.0, 0.0, 0.0), 0.04, 0.04) == pytest.approx(
        (-0.01, 0.0, 1.0, 0.0, 0.04))
    d, nx, ny, qx, qy = box_distance(0.07, 0.08, (0.0, 0.0, 0.0), 0.04, 0.04)
    assert (d, nx, ny, qx, qy) == pytest.approx((0.05, 0.6, 0.8, 0.04, 0.04))
    # turned a quarter: the box's x axis is the world's y
    assert box_distance(0.0, 0.1, (0.0, 0.0, math.pi / 2), 0.05, 0.01)[0] == pytest.approx(
        0.05)


def test_head_on_at_one_metre_a_second_with_restitution_one_half():
    # it touches when its centre is 0.06 m from the robot's: after 0.14 s, then goes back at
    # 0.5 m/s for the 0.06 s left
    path = _run([-0.2, 0.0, 1.0, 0.0], 0.2, STILL, STILL)
    (hit,) = path.hits
    assert hit.t == pytest.approx(0.14, abs=1e-9)
    assert hit.normal == pytest.approx((-1.0, 0.0))
    assert hit.point == pytest.approx((-0.04, 0.0))
    assert hit.after == pytest.approx((-0.5, 0.0))
    assert path.state == pytest.approx([-0.09, 0.0, -0.5, 0.0])
    assert not path.budget_hit


def test_contact_time_of_a_slowing_ball_is_exact():
    # x(t) = -0.2 + t - 0.25 t^2 reaches -0.06 at t = 2 (1 - sqrt(0.86))
    model = BallContactModel(0.02, 0.5, 0.5, 0.2, 0.04, 0.04)
    path = _run([-0.2, 0.0, 1.0, 0.0], 0.2, STILL, STILL, model)
    t = 2.0 * (1.0 - math.sqrt(0.86))
    assert path.hits[0].t == pytest.approx(t, abs=1e-9)
    assert path.hits[0].before == pytest.approx((1.0 - 0.5 * t, 0.0), abs=1e-9)
    assert path.hits[0].after == pytest.approx((-0.5 * (1.0 - 0.5 * t), 0.0), abs=1e-9)


def test_glancing_hit_loses_a_fifth_of_its_sliding_speed():
    # it meets the face x = -0.04 at y = 0 after 0.14 s: normal speed 1 -> -0.5 (jn 1.5),
    # tangential 0.5 -> 0.4 (the loss 0.2 * 0.5 is within 0.2 * jn)
    path = _run([-0.2, -0.07, 1.0, 0.5], 0.2, STILL, STILL)
    assert path.hits[0].t == pytest.approx(0.14, abs=1e-9)
    assert path.hits[0].after == pytest.approx((-0.5, 0.4))
    assert path.hits[0].kept == pytest.approx(0.8)


def test_friction_is_coulomb_limited_on_a_shallow_hit():
    # approach 0.2 m/s, jn = 0.3: the tangential 1.0 loses 0.2 * 0.3, not 0.2 * 1.0
    path = _run([-0.2, -0.7, 0.2, 1.0], 1.0, STILL, STILL)
    assert path.hits[0].t == pytest.approx(0.7, abs=1e-9)
    assert path.hits[0].after == pytest.approx((-0.1, 0.94))


def test_robot_driving_into_a_still_ball():
    # the front (x + 0.04) reaches 0.08 at t = 0.04; the ball leaves at (1 + 0.5) * 1 m/s
    path = _run([0.1, 0.0, 0.0, 0.0], 0.1, STILL, [[0.1, 0.0, 0.0]])
    assert path.hits[0].t == pytest.approx(0.04, abs=1e-9)
    assert path.hits[0].after == pytest.approx((1.5, 0.0))
    assert path.state == pytest.approx([0.19, 0.0, 1.5, 0.0])


def test_a_spinning_robot_hits_with_its_surface_speed():
    # turning at 1 rad/s, the face point 0.04 m from the centre moves at 0.04 m/s: too slow
    # to bounce (a push), so the ball leaves at the surface's normal speed
    dt = 0.1
    path = _run([0.0, 0.06, 0.0, 0.0], dt, STILL, [[0.0, 0.0, dt]])
    assert path.pushed or path.hits
    d = box_distance(path.state[0], path.state[1], (0.0, 0.0, dt), 0.04, 0.04)[0]
    assert d >= 0.02 - 1e-7


def test_a_pushed_ball_moves_with_the_robot_at_contact_distance():
    # a ball against the front of a robot driving at 0.6 m/s, frame after frame, rolling with
    # friction: it stays at 0.06 m from the centre at the robot's speed
    model = BallContactModel(0.02, 0.4, 0.5, 0.2, 0.04, 0.04)
    dt, speed = 1 / 60, 0.6
    ball = np.array([0.06, 0.0, speed, 0.0])
    for k in range(120):
        start, end = [[k * speed * dt, 0.0, 0.0]], [[(k + 1) * speed * dt, 0.0, 0.0]]
        path = advance(ball, np.array(rolled(ball, dt, model.deceleration)), dt,
                       np.array(start), np.array(end), model)
        ball = path.state
        assert ball[0] - end[0][0] == pytest.approx(0.06, abs=1e-9)
        assert ball[2] == pytest.approx(speed, abs=1e-9)
        # a resting contact: at most one a frame, without a bounce
        assert len(path.hits) <= 1 and all(h.restitution == 0.0 for h in path.hits)


def test_a_push_from_rest_is_a_hit_then_no_jitter():
    # the first frame the robot starts at 0.6 m/s from touching: the ball bounces ahead at
    # 0.9 m/s; then the robot catches up only if faster
    dt = 1 / 60
    path = _run([0.06, 0.0, 0.0, 0.0], dt, STILL, [[0.01, 0.0, 0.0]])
    assert path.hits[0].t == 0.0
    assert path.hits[0].after == pytest.approx((0.9, 0.0))


def test_a_ball_squeezed_between_two_robots_stays_between_them():
    # both close on it by 0.015 m: their faces are 0.03 apart, less than the ball
    dt = 1 / 60
    path = _run([0.0, 0.0, 0.0, 0.0], dt, [[-0.07, 0.0, 0.0], [0.07, 0.0, 0.0]],
                [[-0.055, 0.0, 0.0], [0.055, 0.0, 0.0]])
    assert path.hits
    assert -0.055 < path.state[0] < 0.055
    assert abs(path.state[1]) < 1e-9


def test_a_ball_squeezed_between_a_robot_and_a_wall_stays_between_them():
    # a wall at x = 0.5 (inward -x); the robot drives its front to 0.47, 0.03 from it
    walls = wall_rows((np.array([[0.5, -1.0]]), np.array([[-1.0, 0.0]]),
                       np.array([[0.0, 1.0]]), np.array([2.0])))
    path = _run([0.45, 0.0, 0.0, 0.0], 1 / 60, [[0.39, 0.0, 0.0]], [[0.43, 0.0, 0.0]],
                walls=walls)
    assert path.hits
    assert 0.43 < path.state[0] <= 0.5


def test_no_robot_near_leaves_the_prediction_alone():
    ball = np.array([1.0, 1.0, 0.5, 0.0])
    assert not near(ball, 1 / 60, STILL, STILL, 0.02, 0.04 * math.sqrt(2))
    # the robot's path passes the ball: near, though it starts and ends far from it
    assert near(ball, 1 / 60, np.array([[0.5, 1.0, 0.0]]), np.array([[1.5, 1.0, 0.0]]),
                0.02, 0.04 * math.sqrt(2)) == [0]
    predicted = np.array([1.5, 1.5, 0.1, 0.2])  # whatever the filter said
    path = advance(ball, predicted, 1 / 60, STILL, STILL, MODEL)
    assert not path.hits and not path.pushed
    assert np.array_equal(path.state, predicted)


def test_budget_of_contacts_a_frame():
    # squeezed with room to bounce between two still robots: it rattles until the budget
    model = BallContactModel(0.02, 0.0, 1.0, 0.0, 0.04, 0.04, budget=3)
    robots = [[-0.07, 0.0, 0.0], [0.07, 0.0, 0.0]]
    path = _run([0.0, 0.0, 1.0, 0.0], 0.2, robots, robots, model)
    assert len(path.hits) == 3 and path.budget_hit
    assert [h.robot for h in path.hits] == [1, 0, 1]


def test_covariance_after_a_hit_doubts_the_normal_speed():
    # head on (normal -x) at 1 m/s with restitution 0.5, 0.06 s left, spread 0.35: the
    # normal velocity's variance becomes 0.25 * 1 + 0.35^2, the position's 0.021^2 added
    path = _run([-0.2, 0.0, 1.0, 0.0], 0.2, STILL, STILL)
    P = contact_covariance(np.eye(4), path.hits, 0.2, 0.35)
    assert P[2, 2] == pytest.approx(0.25 + 0.35**2)
    assert P[3, 3] == pytest.approx(1.0)  # head on: no tangential speed to lose
    assert P[0, 0] == pytest.approx(1.0 + (0.35 * 0.06) ** 2)
    assert P[0, 2] == pytest.approx(0.35 * 0.06 * 0.35)


finite = st.floats(-1.0, 1.0, allow_nan=False)


@settings(max_examples=300, deadline=None)
@given(st.tuples(st.floats(-0.3, 0.3), st.floats(-0.3, 0.3), st.floats(-2.0, 2.0),
                 st.floats(-2.0, 2.0)),
       st.tuples(finite, finite, st.floats(-3.0, 3.0)),
       st.tuples(st.floats(-0.05, 0.05), st.floats(-0.05, 0.05), st.floats(-0.3, 0.3)))
def test_the_ball_never_ends_inside_a_robot(ball, start, step):
    start = np.array([start[0] * 0.1, start[1] * 0.1, start[2]])
    end = start + np.array(step)
    model = BallContactModel(0.02135, 0.4, 0.35, 0.2, 0.0375, 0.0375)
    path = _run(ball, 1 / 60, [start], [end], model)
    d = box_distance(path.state[0], path.state[1], tuple(end), 0.0375, 0.0375)[0]
    assert d - 0.02135 >= -1e-6
    assert np.isfinite(path.state).all()


@settings(max_examples=200, deadline=None)
@given(st.floats(0.0, 0.0105), st.floats(0.0, 0.0105), st.floats(-0.01, 0.01),
       st.floats(-1.0, 1.0))
def test_a_pinched_ball_never_passes_through_either_robot(left, right, y, vx):
    # two robots 0.14 m apart close on a ball between them, leaving it room (>= 0.0427 m):
    # it ends outside both boxes, between their centres
    model = BallContactModel(0.02135, 0.4, 0.35, 0.2, 0.0375, 0.0375)
    starts = [[-0.07, 0.0, 0.0], [0.07, 0.0, 0.0]]
    ends = [[-0.07 + left, 0.0, 0.0], [0.07 - right, 0.0, 0.0]]
    path = _run([0.0, y, vx, 0.0], 1 / 60, starts, ends, model)
    for end in ends:
        d = box_distance(path.state[0], path.state[1], tuple(end), 0.0375, 0.0375)[0]
        assert d - 0.02135 >= -1e-6
    assert ends[0][0] < path.state[0] < ends[1][0]


def test_a_ball_squeezed_against_a_wall_is_held_at_it_not_pushed_through():
    # a wall along y = 0.1 facing -y; the ball (r 0.02) at y 0.075, before a box (half
    # 0.04) that drives from y 0 to 0.05 in the frame: its front reaches 0.09, leaving the
    # ball no room (it needs 0.04 between the front and the wall). The wall holds it: set
    # a hair inside it, y = 0.1 - 0.02 - 1e-7, with no speed across it either way
    walls = wall_rows((np.array([[-1.0, 0.1]]), np.array([[0.0, -1.0]]),
                       np.array([[1.0, 0.0]]), np.array([2.0])))
    path = _run([0.0, 0.075, 0.0, 0.0], 1 / 60, [[0.0, 0.0, 0.0]], [[0.0, 0.05, 0.0]],
                walls=walls)
    assert path.state[1] == pytest.approx(0.1 - 0.02 - 1e-7, abs=1e-12)
    assert path.state[3] == 0.0
    assert path.pushed


def test_a_ball_a_box_pushes_past_a_wall_without_a_contact_is_held_at_the_wall():
    # the wall along y = 0.1 facing -y; the ball (r 0.02) at y 0.07 rolls into it at 1 m/s
    # (no deceleration) followed by a box (half 0.04) from y 0.005 to 0.025 in 0.02 s, at
    # the same speed: no contact on the open floor. The filter's roll bounced it off the
    # wall (e 0.6) at t 0.01 to y 0.074 at -0.6 m/s, 0.011 into the box's end pose (front
    # at 0.065): pushed out to 0.085, past the wall's touching line (0.08), the wall holds
    # it a hair inside, with no speed across it
    walls = wall_rows((np.array([[-1.0, 0.1]]), np.array([[0.0, -1.0]]),
                       np.array([[1.0, 0.0]]), np.array([2.0])))
    path = advance(np.array([0.0, 0.07, 0.0, 1.0]), np.array([0.0, 0.074, 0.0, -0.6]), 0.02,
                   np.array([[0.0, 0.005, math.pi / 2]]), np.array([[0.0, 0.025, math.pi / 2]]),
                   MODEL, walls=walls)
    assert not path.hits
    assert path.state.tolist() == pytest.approx([0.0, 0.1 - 0.02 - 1e-7, 0.0, 0.0], abs=1e-12)
    assert path.pushed


def test_a_ball_pinched_between_two_robots_moves_with_both():
    # two boxes (half 0.04) close from x -/+0.07 to -/+0.05 in 1/60 s (1.2 m/s each) while
    # both drift 0.01 m in y (0.6 m/s): 0.02 m is left between their faces for a ball of
    # 0.04. Held by both, it leaves at the mean of their velocities, (0, 0.6) m/s, not shot
    # out of the pinch by bounces from one to the other
    path = _run([0.0, 0.0, 0.0, 0.0], 1 / 60, [[-0.07, 0.0, 0.0], [0.07, 0.0, 0.0]],
                [[-0.05, 0.01, 0.0], [0.05, 0.01, 0.0]])
    assert path.state[2:] == pytest.approx([0.0, 0.6], abs=1e-9)


def test_a_ball_held_between_two_robots_without_room_is_carried_not_squeezed_out():
    # two boxes (half 0.04) side by side at x -/+0.055 leave 0.03 m between their faces
    # for a ball of 0.04 (estimated boxes too big for the real gap): both drive 0.01 m in
    # y in 1/60 s. Held at the start and the end, the ball is carried with the pair, from
    # (0, 0) to (0, 0.01) at (0, 0.6) m/s, not pushed out of the pair's side
    path = _run([0.0, 0.0, 0.0, 0.0], 1 / 60, [[-0.055, 0.0, 0.0], [0.055, 0.0, 0.0]],
                [[-0.055, 0.01, 0.0], [0.055, 0.01, 0.0]])
    assert path.state == pytest.approx([0.0, 0.01, 0.0, 0.6], abs=1e-9)


def test_a_ball_held_past_a_wall_is_set_a_hair_inside_with_no_speed_across_it():
    # a wall along y = 0.1 facing -y; a ball (r 0.02) whose centre lies 0.005 past it,
    # moving (0.3, 0.4): set at y = 0.1 - 0.02 - 1e-7, its 0.4 across the wall gone and its
    # 0.3 along it kept; a ball 0.015 clear of touching (more than AT_WALL times its
    # radius, 0.002) is left alone
    walls = wall_rows((np.array([[-1.0, 0.1]]), np.array([[0.0, -1.0]]),
                       np.array([[1.0, 0.0]]), np.array([2.0])))
    ball = np.array([0.2, 0.105, 0.3, 0.4])
    assert hold_inside(ball, 0.02, walls)
    assert ball.tolist() == pytest.approx([0.2, 0.1 - 0.02 - 1e-7, 0.3, 0.0], abs=1e-12)
    clear = np.array([0.2, 0.065, 0.3, 0.4])
    assert not hold_inside(clear, 0.02, walls)
    assert clear.tolist() == [0.2, 0.065, 0.3, 0.4]


def test_a_held_ball_at_a_wall_loses_its_speed_into_it_not_away():
    # the wall along y = 0.1 facing -y, the ball (r 0.02) 0.001 clear of touching it
    # (y = 0.079, within AT_WALL times its radius, 0.002): moving (0.3, 0.4), into the
    # wall, it keeps (0.3, 0) where it is; moving (0.3, -0.4), away from it, all of it
    walls = wall_rows((np.array([[-1.0, 0.1]]), np.array([[0.0, -1.0]]),
                       np.array([[1.0, 0.0]]), np.array([2.0])))
    into = np.array([0.2, 0.079, 0.3, 0.4])
    assert hold_inside(into, 0.02, walls)
    assert into.tolist() == [0.2, 0.079, 0.3, 0.0]
    away = np.array([0.2, 0.079, 0.3, -0.4])
    assert not hold_inside(away, 0.02, walls)
    assert away.tolist() == [0.2, 0.079, 0.3, -0.4]
