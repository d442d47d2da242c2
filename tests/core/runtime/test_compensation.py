"""Latency compensation: the own robots driven from the frame's capture to when the next
command acts, through the commands in force (hand-computed cases), and its measured effect
on the simulated field."""

import math

import pytest

from mi20.checks import InvalidSetting
from mi20.estimator.motion import Control, DriveModel
from mi20.evaluation import latency as latency_eval
from mi20.geometry import Pose, Velocity
from mi20.runtime.command_history import CommandHistory
from mi20.runtime.compensation import LatencyConfig, ahead
from mi20.world import RobotState, Visibility


def _robot(robot_id=1, v=1.0, theta=0.0):
    pose = Pose(0.0, 0.0, theta)
    return RobotState(robot_id, pose, Velocity(v * math.cos(theta), v * math.sin(theta), 0.0),
                      Visibility.SEEN, True, pose, pose)


def test_a_robot_without_a_command_keeps_its_velocity():
    moved = ahead(_robot(v=0.5, theta=math.pi / 2), CommandHistory(), 1.0, 1.06, DriveModel())
    assert moved.pose.x == pytest.approx(0.0, abs=1e-12)
    assert moved.pose.y == pytest.approx(0.03)  # 0.5 m/s for 60 ms
    assert moved.collided is False and moved.visibility is Visibility.SEEN


def test_a_steady_command_at_the_robot_s_speed_drives_it_straight_on():
    commands = CommandHistory()
    commands.record(0.0, {1: Control(1.0, 0.0)})
    moved = ahead(_robot(v=1.0), commands, 0.5, 0.56, DriveModel())
    assert moved.pose.x == pytest.approx(0.06) and moved.pose.y == pytest.approx(0.0)
    assert moved.velocity.vx == pytest.approx(1.0)


def test_a_stop_acting_halfway_is_taken_from_when_it_acts():
    commands = CommandHistory()
    commands.record(0.0, {1: Control(1.0, 0.0)})
    commands.record(0.53, {1: Control(0.0, 0.0)})
    moved = ahead(_robot(v=1.0), commands, 0.5, 0.56, DriveModel())
    # 30 ms at 1 m/s, then 30 ms braking: less than 60 mm, more than 30 mm
    assert 0.03 < moved.pose.x < 0.06
    assert moved.velocity.vx < 1.0
    assert commands.between(0.5, 0.56) == [(0.5, {1: Control(1.0, 0.0)}),
                                           (0.53, {1: Control(0.0, 0.0)})]


@pytest.mark.parametrize(("changes", "key"), [({"camera": -0.01}, "camera"),
                                              ({"camera": 1.5}, "camera"),
                                              ({"command": -0.01}, "command"),
                                              ({"command": 2.0}, "command")])
def test_a_delay_out_of_range_names_its_key(changes, key):
    with pytest.raises(InvalidSetting) as caught:
        LatencyConfig(**changes)
    assert caught.value.key == key and "must lie in [0, 1] s" in caught.value.message


def test_no_time_ahead_leaves_the_pose_alone():
    robot = _robot(v=1.0)
    assert ahead(robot, CommandHistory(), 2.0, 2.0, DriveModel()).pose == robot.pose


def test_compensation_makes_the_acted_on_state_three_times_truer_at_1_5_m_per_s():
    """40 ms camera, 20 ms command delay, on pymunk's robot (not the estimator's model)."""
    plain = latency_eval.run(1.5, False, seconds=5.0)
    compensated = latency_eval.run(1.5, True, seconds=5.0)
    assert len(plain.errors) > 100 and len(compensated.errors) > 100
    assert plain.mean > 0.04  # ~ 1.5 m/s x 60 ms, and the filter's own lag
    assert compensated.mean * 3 < plain.mean
