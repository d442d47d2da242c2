"""The filterpy EKFs: shapes, angle wrapping, collision uncertainty, process noise."""

import math

import numpy as np
import pytest

from mi20.filters import BallFilter, BallNoise, RobotFilter, RobotNoise, white_acceleration
from mi20.geometry import Pose
from mi20.motion import constant_velocity


def _cv(x, _u, dt):
    return constant_velocity(x, dt)


def test_white_acceleration_by_hand():
    q = white_acceleration(0.1, (2.0,))
    assert q == pytest.approx(np.array([[0.1**4 / 4 * 4, 0.1**3 / 2 * 4],
                                        [0.1**3 / 2 * 4, 0.1**2 * 4]]))


def test_state_keeps_its_shape_through_update():
    f = RobotFilter(Pose(0, 0, 0), RobotNoise(), _cv)
    f.predict(1 / 30)
    f.update(Pose(0.01, 0.0, 0.0))
    assert f.ekf.x.shape == (6, 1)
    assert f.ekf.P.shape == (6, 6)


def test_heading_residual_is_wrapped():
    # the robot points at almost +pi; vision sees almost -pi: 0.02 rad apart, not 2 pi
    f = RobotFilter(Pose(0, 0, math.pi - 0.01), RobotNoise(), _cv)
    f.predict(1 / 30)
    f.update(Pose(0, 0, -math.pi + 0.01))
    assert abs(f.pose.theta) > math.pi - 0.02
    assert abs(f.state[5]) < 1.0  # no phantom spin from a 2 pi residual


def test_measurement_pulls_the_estimate():
    f = RobotFilter(Pose(0, 0, 0), RobotNoise(), _cv)
    for k in range(1, 31):
        f.predict(1 / 30)
        f.update(Pose(k / 30, 0, 0))  # 1 m/s along x
    assert f.state[3] == pytest.approx(1.0, abs=0.05)
    assert f.pose.x == pytest.approx(1.0, abs=0.005)


def test_a_collision_makes_the_state_less_certain():
    noise = RobotNoise()
    f = RobotFilter(Pose(0, 0, 0), noise, _cv)
    before = f.ekf.P.copy()
    f.replace(Pose(0.1, 0.2, 0.3), 1.0, 2.0, 3.0, collided=True)
    assert f.state == pytest.approx([0.1, 0.2, 0.3, 1.0, 2.0, 3.0])
    grown = np.diag(f.ekf.P - before)
    assert grown[0] == pytest.approx(noise.collision_position**2)
    assert grown[2] == pytest.approx(noise.collision_heading**2)
    assert grown[3] == pytest.approx(noise.collision_speed**2)
    assert grown[5] == pytest.approx(noise.collision_turn_rate**2)


def test_innovation_covariance():
    noise = RobotNoise()
    f = RobotFilter(Pose(0, 0, 0), noise, _cv)
    z_hat, s_inv = f.innovation()
    assert z_hat == pytest.approx([0, 0, 0])
    expected = np.diag([noise.initial_position**2 + noise.position**2] * 2
                       + [noise.initial_heading**2 + noise.heading**2])
    assert np.linalg.inv(s_inv) == pytest.approx(expected)


def test_ball_filter_tracks_a_rolling_ball():
    ball = BallFilter(0.0, 0.0, BallNoise(), lambda x, _u, dt: constant_velocity4(x, dt))
    for k in range(1, 31):
        ball.predict(1 / 30)
        ball.update(0.5 * k / 30, 0.0)
    assert ball.state[2] == pytest.approx(0.5, abs=0.05)
    assert ball.distance_to(0.5, 0.0) < 0.005


def constant_velocity4(x, dt):
    jac = np.eye(4)
    jac[0, 2] = jac[1, 3] = dt
    return jac @ x, jac


def test_noise_must_be_positive():
    with pytest.raises(ValueError, match="position"):
        RobotNoise(position=0.0)


def test_process_noise_is_rebuilt_when_dt_changes():
    from mi20.filters import ProcessNoise

    q = ProcessNoise((2.0,))
    assert q(0.1) == pytest.approx(white_acceleration(0.1, (2.0,)))
    assert q(0.1) is q(0.1)
    assert q(0.2) == pytest.approx(white_acceleration(0.2, (2.0,)))
