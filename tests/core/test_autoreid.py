"""Automatic re-identification by commanded motion: crossed labels found from command and
response, and none found where the motion cannot tell or the labels are right."""

import math

import pytest

from mi20.autoreid import AutoReidSettings, SwapDetector
from mi20.checks import InvalidSetting
from mi20.geometry import Pose, Velocity
from mi20.motion import Control
from mi20.world import RobotState, Visibility, WorldState

FPS = 30.0
TURNING, STRAIGHT = Control(0.3, 2.0), Control(0.5, 0.0)  # robot 2 turns, robot 3 runs


def _robot(robot_id, pose, control, collided=False):
    velocity = Velocity(control.v * math.cos(pose.theta), control.v * math.sin(pose.theta),
                        control.omega)
    return RobotState(robot_id, pose, velocity, Visibility.SEEN, collided, pose, pose)


def _frames(detector, motion_of, commands, seconds=1.0, collided=False):
    """Feed frames where the robot labelled i moves as ``motion_of[i]`` (its pose driven
    on at that speed and turn rate); the first suspicion, and the frame it came in."""
    poses = {i: Pose(0.0, 0.2 * i, 0.0) for i in motion_of}
    for k in range(int(seconds * FPS)):
        world = WorldState(k / FPS, k, tuple(_robot(i, poses[i], c, collided)
                                             for i, c in sorted(motion_of.items())), (),
                           None, 0)
        found = detector.observe(world, commands)
        if found is not None:
            return found, k
        for i, c in motion_of.items():  # on to the next frame's poses
            p, dt = poses[i], 1 / FPS
            heading = p.theta + c.omega * dt / 2
            poses[i] = Pose(p.x + c.v * dt * math.cos(heading),
                            p.y + c.v * dt * math.sin(heading), p.theta + c.omega * dt)
    return None, None


def test_labels_that_move_as_each_other_was_told_are_found_crossed():
    detector = SwapDetector()
    # robot 2 was told to turn, robot 3 to run straight: the track labelled 2 runs straight
    found, frame = _frames(detector, {2: STRAIGHT, 3: TURNING}, {2: TURNING, 3: STRAIGHT})
    assert (found.first, found.second) == (2, 3) and found.confidence > 0.9
    assert frame == AutoReidSettings().min_samples  # as soon as the window allows


def test_labels_that_move_as_told_are_left_alone():
    found, _ = _frames(SwapDetector(), {2: TURNING, 3: STRAIGHT}, {2: TURNING, 3: STRAIGHT},
                       seconds=3.0)
    assert found is None


def test_robots_told_the_same_cannot_be_told_apart():
    found, _ = _frames(SwapDetector(), {2: STRAIGHT, 3: STRAIGHT}, {2: STRAIGHT, 3: STRAIGHT},
                       seconds=3.0)
    assert found is None


def test_robots_in_a_collision_are_pushed_not_driven_and_do_not_count():
    found, _ = _frames(SwapDetector(), {2: STRAIGHT, 3: TURNING}, {2: TURNING, 3: STRAIGHT},
                       collided=True)
    assert found is None


def test_a_third_robot_does_not_hide_the_crossed_pair():
    found, _ = _frames(SwapDetector(), {1: Control(0.0, 0.0), 2: STRAIGHT, 3: TURNING},
                       {1: Control(0.0, 0.0), 2: TURNING, 3: STRAIGHT})
    assert (found.first, found.second) == (2, 3)


def test_bad_settings_are_refused_naming_the_key():
    with pytest.raises(InvalidSetting, match="ratio"):
        AutoReidSettings(ratio=1.5)
