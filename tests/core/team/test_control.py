"""The go-to-point controller, against hand-computed wheel speeds."""

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from mi20.geometry import Pose
from mi20.team.control import DriveController, Wheels

CONTROLLER = DriveController()  # wheel base 0.065 m, top 2 m/s, turn gain 12, approach 4


def test_straight_ahead_far_away_drives_at_the_speed():
    assert CONTROLLER.towards(Pose(0, 0, 0), 1.0, 0.0, 1.5) == Wheels(1.5, 1.5)


def test_arriving_the_speed_falls_with_the_distance_left():
    wheels = CONTROLLER.towards(Pose(0, 0, 0), 0.1, 0.0, 1.5, arrive=True)  # 4 /s * 0.1 m
    assert wheels.left == pytest.approx(0.4) and wheels.right == pytest.approx(0.4)


def test_driving_through_a_point_keeps_the_speed_up_to_it():
    assert CONTROLLER.towards(Pose(0, 0, 0), 0.1, 0.0, 1.5) == Wheels(1.5, 1.5)


def test_a_target_to_the_left_turns_left_and_slows():
    # error 45 degrees: forward 1.0 cos 45 = 0.7071; turn 12 * pi/4 = 9.4248 rad/s,
    # a wheel difference of 9.4248 * 0.065 = 0.6126 m/s
    wheels = CONTROLLER.towards(Pose(0, 0, 0), 1.0, 1.0, 1.0)
    assert wheels.left == pytest.approx(0.70711 - 0.30631, abs=1e-5)
    assert wheels.right == pytest.approx(0.70711 + 0.30631, abs=1e-5)


def test_a_target_behind_turns_on_the_spot():
    wheels = CONTROLLER.towards(Pose(0, 0, 0), -1.0, -0.01, 1.0)
    assert wheels.left == pytest.approx(-wheels.right)  # no forward part
    assert wheels.left > 0  # the target is behind and a little to the right: turn right


def test_within_the_radius_means_stop():
    assert CONTROLLER.towards(Pose(0.5, 0.5, 1.0), 0.515, 0.5, 1.0) == Wheels.stop()
    arriving = CONTROLLER.towards(Pose(0.5, 0.5, 0.0), 0.515, 0.5, 1.0, arrive=True)
    assert arriving.left == pytest.approx(0.06)  # 1.5 cm out: still settling, at 4 * 0.015
    assert CONTROLLER.towards(Pose(0.5, 0.5, 1.0), 0.505, 0.5, 1.0, arrive=True) == Wheels.stop()


def test_wheels_are_scaled_together_to_the_top_speed():
    # forward 2, turn 40 rad/s: 2 -+ 1.3 = 0.7 and 3.3; scaled by 3.3 / 2
    wheels = CONTROLLER.wheels(2.0, 40.0)
    assert wheels.right == pytest.approx(2.0)
    assert wheels.left == pytest.approx(0.7 / 1.65)


@given(st.floats(-1, 1), st.floats(-1, 1), st.floats(-math.pi, math.pi),
       st.floats(-1, 1), st.floats(-1, 1), st.floats(0.1, 3.0))
def test_never_faster_than_the_top_speed(x, y, theta, tx, ty, speed):
    wheels = CONTROLLER.towards(Pose(x, y, theta), tx, ty, speed)
    assert abs(wheels.left) <= 2.0 + 1e-12 and abs(wheels.right) <= 2.0 + 1e-12
