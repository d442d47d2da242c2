"""The ``play`` policy and the score, on hand-made positions (the 5 v 5 field: 2.2 x 1.8 m,
goals 0.4 m wide at x = +-1.1)."""

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from mi20.field import Field
from mi20.geometry import Pose, Velocity
from mi20.team.control import Wheels
from mi20.team.decision import Decision, DecisionConfig
from mi20.team.play import Aim, PlayConfig, Score, Unstick, aims, striker_aim
from mi20.world import BallState, RobotState, Visibility, WorldState

FIELD = Field.named("5x5")


def test_behind_the_ball_but_off_its_line_the_striker_goes_to_the_point_behind_it():
    # ball at the centre, goal at (1.1, 0): the line runs along +x, the point behind the
    # ball is 0.1 m back on it; the robot is 0.5 m behind and 0.3 m off the line, outside
    # the cone (0.04 + 0.2 * 0.5 = 0.14 m wide there)
    assert striker_aim(Pose(-0.5, 0.3, 0.0), (0.0, 0.0), FIELD, 1.0) == Aim(-0.1, 0.0, True)


def test_in_the_cone_behind_the_ball_the_striker_drives_through_it():
    # 0.2 m behind, 0.01 m off the line (the cone is 0.08 m wide there): aim 0.4 m beyond
    assert striker_aim(Pose(-0.2, 0.01, 0.0), (0.0, 0.0), FIELD, 1.0) == Aim(0.4, 0.0, False)


def test_behind_a_ball_on_the_wall_the_striker_there_pushes_it_from_where_it_stands():
    # the ball against the top wall (y = 0.9): the point behind it, (-0.1 * ux, 0.88 -
    # 0.1 * uy) with u the unit vector to (1.1, 0), lies above y = 0.85 (the striker's 0.05 m
    # off the wall): kept at 0.85; standing there, the robot aims through the ball from
    # where it is, 0.4 m beyond
    norm = math.hypot(1.1, 0.88)
    ux = 1.1 / norm
    at = Pose(-0.1 * ux, 0.85, 0.0)
    assert striker_aim(Pose(at.x - 0.05, 0.85, 0.0), (0.0, 0.88), FIELD, 1.0) == Aim(
        pytest.approx(at.x), 0.85, True)  # not there yet: it goes there
    aim = striker_aim(at, (0.0, 0.88), FIELD, 1.0)
    dx, dy = -at.x, 0.88 - 0.85
    reach = math.hypot(dx, dy)
    assert aim == Aim(pytest.approx(0.4 * dx / reach), 0.85, False)  # y kept off the wall


def test_the_line_runs_from_the_ball_to_the_goal_it_attacks():
    # ball at (0.5, 0.3): the opponents' goal line centre (-1.1, 0) is 1.6 m back and 0.3 m
    # down: the unit vector (-1.6, -0.3) / 1.6279; the point behind is 0.1 m the other way
    aim = striker_aim(Pose(1.0, 0.9 - 0.2, 0.0), (0.5, 0.3), FIELD, -1.0)
    norm = math.hypot(1.6, 0.3)
    assert aim.arrive and aim.x == pytest.approx(0.5 + 0.1 * 1.6 / norm)
    assert aim.y == pytest.approx(0.3 + 0.1 * 0.3 / norm)


def test_level_with_the_ball_or_ahead_of_it_the_striker_goes_round_it_on_its_own_side():
    # ahead of the ball and above the line: beside it, 0.05 m back and 0.15 m up
    assert striker_aim(Pose(0.2, 0.05, 0.0), (0.0, 0.0), FIELD, 1.0) == Aim(-0.05, 0.15, False)
    assert striker_aim(Pose(0.2, -0.05, 0.0), (0.0, 0.0), FIELD, 1.0) == Aim(-0.05, -0.15, False)


def test_round_a_ball_against_the_wall_it_goes_the_other_side():
    # the ball 0.05 m off the top wall (y = 0.9): the robot above the line would be sent
    # to y = 0.85 + 0.15, off the field, so it goes round below
    aim = striker_aim(Pose(0.2, 0.87, 0.0), (0.0, 0.85), FIELD, 1.0)
    norm = math.hypot(1.1, 0.85)
    ux, uy = 1.1 / norm, -0.85 / norm
    assert aim == Aim(pytest.approx(-0.05 * ux + 0.15 * uy), pytest.approx(0.85 - 0.05 * uy
                      - 0.15 * ux), False)


def test_the_others_keep_goal_and_support_the_striker():
    robots = [(1, Pose(0.0, 0.12, 0.0)), (2, Pose(-0.9, 0.0, 0.0)), (3, Pose(0.4, 0.6, 0.0)),
              (4, Pose(0.5, -0.6, 0.0))]
    out = aims(robots, (0.2, 0.1), FIELD, 1.0)
    assert out[1].arrive is False  # 1 is nearest: in the cone behind the ball, it pushes
    # 2, nearest the own goal (x = -1.1): in front of it (0.08 + 0.12 m out), level with
    # the ball within the mouth (+-0.12 m)
    assert out[2] == Aim(pytest.approx(-0.9), 0.1, True)
    # 3 and 4, in id order: 0.35 m behind the ball, 0.35 m to either side
    assert out[3] == Aim(pytest.approx(-0.15), pytest.approx(0.45), True)
    assert out[4] == Aim(pytest.approx(-0.15), pytest.approx(-0.25), True)


def test_supporters_are_kept_off_the_walls():
    robots = [(1, Pose(0.0, -0.7, 0.0)), (2, Pose(-1.0, 0.0, 0.0)), (3, Pose(0.3, 0.0, 0.0)),
              (4, Pose(0.5, 0.0, 0.0))]
    out = aims(robots, (0.0, -0.8), FIELD, 1.0)
    # 3 and 4 level (y = 0): the lower id takes the lower point, kept off the wall
    assert out[3] == Aim(pytest.approx(-0.35), pytest.approx(-0.82), True)  # not -1.15
    assert out[4] == Aim(pytest.approx(-0.35), pytest.approx(-0.45), True)


@given(st.lists(st.tuples(st.floats(-1.0, 1.0), st.floats(-0.8, 0.8), st.floats(-3, 3)),
                min_size=1, max_size=6),
       st.floats(-1.08, 1.08), st.floats(-0.88, 0.88), st.sampled_from([1.0, -1.0]))
def test_every_robot_gets_a_point_on_the_field_off_the_walls(poses, bx, by, attack):
    robots = [(k + 1, Pose(x, y, t)) for k, (x, y, t) in enumerate(poses)]
    out = aims(robots, (bx, by), FIELD, attack)
    margin = PlayConfig().striker_margin  # the striker's; the others' are further off
    assert set(out) == {r for r, _ in robots}
    for aim in out.values():
        assert abs(aim.x) <= 1.1 - margin + 1e-12 and abs(aim.y) <= 0.9 - margin + 1e-12
        assert FIELD.clearance(aim.x, aim.y) > 0.02  # in a cut corner too


def robot(robot_id, x, y, theta=0.0, visibility=Visibility.SEEN):
    pose = Pose(x, y, theta)
    return RobotState(robot_id, pose, Velocity(0, 0, 0), visibility, False, pose, pose)


def test_play_is_the_default_and_the_nearest_robot_drives_to_the_point_behind_the_ball():
    decision = Decision(DecisionConfig())
    assert decision.config.policy == "play"
    # robot 1, 0.5 m below the point behind the ball (-0.1, 0), faces it: full speed
    # ahead (arriving slows only within 1.5 / 4 = 0.375 m)
    world = WorldState(0.1, 7, (robot(1, -0.1, -0.5, math.pi / 2), robot(2, 0.9, 0.7)), (),
                       BallState(0.0, 0.0, 0.0, 0.0), 0)
    assert decision.wheels(world)[1] == Wheels(1.5, 1.5)


def test_play_holds_before_the_ball_was_seen_and_stops_lost_robots():
    decision = Decision(DecisionConfig("play"))
    world = WorldState(0.1, 7, (robot(1, 0.0, 0.0),), (), None, 0)
    assert decision.wheels(world) == {1: Wheels.stop()}
    lost = WorldState(0.1, 7, (robot(1, -0.3, 0.0, visibility=Visibility.LOST),
                               robot(2, -0.1, -0.5, math.pi / 2)), (),
                      BallState(0.0, 0.0, 0.0, 0.0), 0)
    wheels = decision.wheels(lost)
    assert wheels[1] == Wheels.stop() and wheels[2] == Wheels(1.5, 1.5)  # 2 is the striker


def test_a_goal_is_the_ball_fully_inside_a_goal_mouth():
    r = 0.02
    assert FIELD.goal_at(1.1 + r + 1e-9, 0.0, r) == 1
    assert FIELD.goal_at(1.1 + r - 1e-9, 0.0, r) == 0  # on the line: not yet
    assert FIELD.goal_at(-1.2, 0.2 - r, r) == -1
    assert FIELD.goal_at(-1.2, 0.2 - r + 1e-9, r) == 0  # against the post's side
    assert Field(2.2, 1.8, goal_depth=0.0).goal_at(1.2, 0.0) == 0  # no goals


def test_the_score_counts_a_goal_once_until_the_ball_leaves_the_goal():
    score = Score()
    assert score.take(FIELD, 1.15, 0.0, 0.02) == "own"  # the goal at +x is the opponents'
    assert score.take(FIELD, 1.2, 0.0, 0.02) is None  # still in it
    assert score.take(FIELD, 0.0, 0.0, 0.02) is None
    assert score.take(FIELD, -1.15, 0.0, 0.02) == "opponent"
    assert (score.own, score.opponents, str(score)) == (1, 1, "1:1")


def test_a_robot_that_does_not_move_while_told_to_drive_backs_off_for_a_while():
    unstick, ahead, still = Unstick(), Wheels(1.0, 1.0), Pose(0.0, 0.0, 0.0)
    assert unstick.wheels(1, still, 0.0, ahead) == ahead
    assert unstick.wheels(1, Pose(0.01, 0.0, 0.0), 1.0, ahead) == ahead  # 1 s, not more
    back = unstick.wheels(1, Pose(0.01, 0.0, 0.0), 1.01, ahead)
    assert back == Wheels(-0.5, -0.25)  # reversing, turning
    assert unstick.wheels(1, Pose(0.0, 0.0, 0.0), 1.4, ahead) == back  # for 0.4 s
    assert unstick.wheels(1, Pose(0.0, 0.0, 0.0), 1.42, ahead) == ahead  # then on again


def test_a_robot_that_moves_or_was_told_to_stop_is_not_stuck():
    unstick, ahead = Unstick(), Wheels(1.0, 1.0)
    for k in range(30):  # 3 s, moving 3 cm every 0.1 s
        assert unstick.wheels(1, Pose(0.03 * k, 0.0, 0.0), 0.1 * k, ahead) == ahead
    for k in range(30):  # 3 s still, told to stop
        assert unstick.wheels(2, Pose(0.0, 0.0, 0.0), 0.1 * k, Wheels.stop()) == Wheels.stop()
