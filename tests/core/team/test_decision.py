"""The decision stub's policies, on hand-made world states."""

import math

import pytest

from mi20.checks import InvalidSetting
from mi20.geometry import Pose, Velocity
from mi20.team.control import Wheels
from mi20.team.decision import PROBE_ID, Decision, DecisionConfig, Target
from mi20.world import BallState, RobotState, Visibility, WorldState


def robot(robot_id, x, y, theta=0.0, visibility=Visibility.SEEN):
    pose = Pose(x, y, theta)
    return RobotState(robot_id, pose, Velocity(0, 0, 0), visibility, False, pose, pose)


def world(*robots, ball=None, frame=7):
    return WorldState(0.1, frame, tuple(robots), (), ball, 0)


def test_hold_stops_everyone():
    wheels = Decision(DecisionConfig("hold")).wheels(world(robot(1, 0, 0), robot(2, 1, 0)))
    assert wheels == {1: Wheels.stop(), 2: Wheels.stop()}


def test_goto_drives_each_robot_to_its_own_point_and_holds_the_others():
    decision = Decision(DecisionConfig("goto", 1.0, targets=(Target(1, 1.0, 0.0),
                                                            Target(3, 0.1, 0.0))))
    wheels = decision.wheels(world(robot(1, 0, 0), robot(2, 0.5, 0.5), robot(3, 0, 0)))
    assert wheels[1] == Wheels(1.0, 1.0)  # straight ahead, far away
    assert wheels[2] == Wheels.stop()  # no target
    assert wheels[3].left == pytest.approx(0.4)  # 0.1 m from its point: slowing to arrive


def test_chase_goes_for_the_ball_and_stops_without_one():
    decision = Decision(DecisionConfig("chase", 1.0))
    ball = BallState(0.0, 1.0, 0, 0)
    towards = decision.wheels(world(robot(1, 0, 0, math.pi / 2), ball=ball))[1]
    assert towards == Wheels(1.0, 1.0)  # facing the ball
    assert decision.wheels(world(robot(1, 0, 0)))[1] == Wheels.stop()


def test_collide_drives_each_pair_at_each_other():
    decision = Decision(DecisionConfig("collide", 1.5))
    wheels = decision.wheels(world(robot(1, -0.45, 0, 0.0), robot(2, 0.45, 0, math.pi)))
    assert wheels[1] == Wheels(1.5, 1.5) and wheels[2] == Wheels(1.5, 1.5)


def test_a_robot_without_a_partner_holds_in_collide():
    wheels = Decision(DecisionConfig("collide")).wheels(world(robot(1, 0, 0)))
    assert wheels[1] == Wheels.stop()


def test_circle_drives_unequal_wheels():
    wheels = Decision(DecisionConfig("circle", 1.0)).wheels(world(robot(1, 0, 0)))
    assert wheels[1] == Wheels(0.8, 1.2)


def test_lost_robots_are_stopped_whatever_the_policy():
    lost = robot(1, 0, 0, visibility=Visibility.LOST)
    wheels = Decision(DecisionConfig("circle", 1.0)).wheels(world(lost))
    assert wheels[1] == Wheels.stop()


def test_the_probe_carries_the_frame_number():
    wheels = Decision(DecisionConfig("hold", probe=True)).wheels(world(frame=20123))
    assert wheels[PROBE_ID] == Wheels(0.123, 0.0)  # frame number mod 20000, in thousandths


def test_an_unknown_policy_is_refused():
    with pytest.raises(ValueError, match="policy 'dance' is not one of"):
        DecisionConfig("dance")


@pytest.mark.parametrize(("changes", "key"), [
    ({"speed": 0.0}, "speed"), ({"speed": 3.5}, "speed"),
    ({"targets": (Target(1, 0.0, 0.0), Target(1, 0.5, 0.0))}, "targets[1].id"),
    ({"wiggle_rate": 25.0}, "wiggle_rate"), ({"wiggle_turn": 0.0}, "wiggle_turn"),
    ({"wiggle_rest": -1.0}, "wiggle_rest"),
])
def test_a_bad_setting_names_its_key(changes, key):
    with pytest.raises(InvalidSetting) as caught:
        DecisionConfig(**changes)
    assert caught.value.key == key


def test_the_turn_is_made_with_the_configured_wheel_base():
    from mi20.team.control import DriveController

    config = DecisionConfig("goto", 1.0, targets=(Target(1, 0.0, 1.0),))
    wide = Decision(config, wheel_base=0.13)
    narrow = Decision(config)
    state = world(robot(1, 0, 0))
    wide_wheels, narrow_wheels = wide.wheels(state)[1], narrow.wheels(state)[1]
    # the same turn rate needs twice the wheel difference on twice the wheel base
    assert (wide_wheels.right - wide_wheels.left) == pytest.approx(
        2 * (narrow_wheels.right - narrow_wheels.left))
    assert DriveController().wheel_base == narrow.controller.wheel_base


def test_with_compensation_the_robots_are_taken_where_they_will_be():
    from mi20.world import Ahead

    decision = Decision(DecisionConfig("goto", 1.0, targets=(Target(1, 1.0, 0.0),)))
    now = world(robot(1, 0.0, 0.0))
    # the prediction says the robot will stand 5 cm from its point: slowing to arrive
    later = WorldState(0.1, 7, now.own, (), None, 0, ahead=Ahead(0.06, (robot(1, 0.95, 0),)))
    assert decision.wheels(now)[1] == Wheels(1.0, 1.0)
    assert decision.wheels(later)[1].left == pytest.approx(0.2)
