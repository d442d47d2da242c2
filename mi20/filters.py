"""Extended Kalman filters (filterpy) for one robot or the ball.

x and z are both columns: a column x with a flat z would silently turn x into a 6 x 3 array
inside filterpy's update. The robot's heading residual is wrapped to (-pi, pi].
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from filterpy.kalman import ExtendedKalmanFilter

from mi20.checks import require_positive
from mi20.geometry import Pose, wrap_angle

Transition = Callable[[np.ndarray, object, float], tuple[np.ndarray, np.ndarray]]

_H_ROBOT = np.hstack([np.eye(3), np.zeros((3, 3))])
_H_BALL = np.hstack([np.eye(2), np.zeros((2, 2))])


@dataclass(frozen=True, slots=True)
class RobotNoise:
    """Noise of a robot's filter (standard deviations, SI units).

    ``position``/``heading``: vision's measurement noise; ``acceleration``/``angular_
    acceleration``: process noise (white acceleration); ``initial_*``: the first covariance;
    ``collision_*``: what a corrected collision adds to the covariance (it is less certain).
    """

    position: float = 0.002
    heading: float = 0.02
    acceleration: float = 4.0
    angular_acceleration: float = 40.0
    initial_position: float = 0.02
    initial_heading: float = 0.2
    initial_speed: float = 0.5
    initial_turn_rate: float = 2.0
    collision_position: float = 0.005
    collision_heading: float = 0.05
    collision_speed: float = 0.5
    collision_turn_rate: float = 10.0

    def __post_init__(self) -> None:
        require_positive(self)


@dataclass(frozen=True, slots=True)
class BallNoise:
    """Noise of the ball's filter (standard deviations, SI units)."""

    position: float = 0.002
    acceleration: float = 6.0
    initial_position: float = 0.02
    initial_speed: float = 1.0

    def __post_init__(self) -> None:
        require_positive(self)


class ModelEKF(ExtendedKalmanFilter):
    """filterpy's EKF with a nonlinear time update: ``predict_x`` sets x and its Jacobian F."""

    def __init__(self, dim_x: int, dim_z: int, transition: Transition) -> None:
        super().__init__(dim_x, dim_z)
        self.transition = transition
        self.dt = 0.0

    def predict_x(self, u=0) -> None:
        self.x, self.F = self.transition(self.x, u, self.dt)


def white_acceleration(dt: float, sigmas: tuple[float, ...]) -> np.ndarray:
    """Process noise of (position..., velocity...) driven by white acceleration."""
    n = len(sigmas)
    q = np.zeros((2 * n, 2 * n))
    for k, sigma in enumerate(sigmas):
        var = sigma * sigma
        q[k, k] = dt**4 / 4 * var
        q[k, k + n] = q[k + n, k] = dt**3 / 2 * var
        q[k + n, k + n] = dt**2 * var
    return q


class ProcessNoise:
    """white_acceleration for a filter's sigmas, kept for the last dt: at a steady frame
    rate every step has the same dt, and building Q was a tenth of the predict stage."""

    def __init__(self, sigmas: tuple[float, ...]) -> None:
        self.sigmas = sigmas
        self._dt = math.nan
        self._q = np.zeros((2 * len(sigmas), 2 * len(sigmas)))

    def __call__(self, dt: float) -> np.ndarray:
        if dt != self._dt:
            self._dt, self._q = dt, white_acceleration(dt, self.sigmas)
        return self._q


def _robot_residual(z: np.ndarray, hx: np.ndarray) -> np.ndarray:
    y = z - hx
    y[2, 0] = wrap_angle(y[2, 0])
    return y


def _robot_h(x: np.ndarray) -> np.ndarray:
    return x[:3]


def _robot_jacobian(_x: np.ndarray) -> np.ndarray:
    return _H_ROBOT


class RobotFilter:
    """EKF of one robot, state (x, y, theta, vx, vy, omega), measurement (x, y, theta)."""

    def __init__(self, pose: Pose, noise: RobotNoise, transition: Transition) -> None:
        self.noise = noise
        self.ekf = ModelEKF(6, 3, transition)
        self.ekf.x = np.array([[pose.x], [pose.y], [pose.theta], [0.0], [0.0], [0.0]])
        self.ekf.P = np.diag(
            [
                noise.initial_position**2,
                noise.initial_position**2,
                noise.initial_heading**2,
                noise.initial_speed**2,
                noise.initial_speed**2,
                noise.initial_turn_rate**2,
            ]
        )
        self.ekf.R = np.diag([noise.position**2, noise.position**2, noise.heading**2])
        self._process = ProcessNoise((noise.acceleration, noise.acceleration,
                                      noise.angular_acceleration))

    @property
    def state(self) -> np.ndarray:
        """The state as a flat array (x, y, theta, vx, vy, omega)."""
        return self.ekf.x[:, 0]

    @property
    def pose(self) -> Pose:
        x = self.ekf.x
        return Pose(float(x[0, 0]), float(x[1, 0]), float(x[2, 0]))

    def predict(self, dt: float, control: object = None) -> None:
        """Time update over dt (s) with the control, if the model takes one."""
        self.ekf.dt = dt
        self.ekf.Q = self._process(dt)
        self.ekf.predict(u=control)
        self.ekf.x[2, 0] = wrap_angle(self.ekf.x[2, 0])

    def update(self, pose: Pose) -> None:
        """Measurement update with a pose from vision."""
        z = np.array([[pose.x], [pose.y], [pose.theta]])
        self.ekf.update(z, _robot_jacobian, _robot_h, residual=_robot_residual)
        self.ekf.x[2, 0] = wrap_angle(self.ekf.x[2, 0])

    def innovation(self) -> tuple[np.ndarray, np.ndarray]:
        """Predicted measurement (flat) and the inverse of its covariance S = H P H' + R."""
        s = self.ekf.P[:3, :3] + self.ekf.R
        return self.ekf.x[:3, 0].copy(), np.linalg.inv(s)

    def replace(self, pose: Pose, vx: float, vy: float, omega: float, collided: bool) -> None:
        """Take a corrected prediction; a collision makes the state less certain."""
        self.ekf.x = np.array(
            [[pose.x], [pose.y], [wrap_angle(pose.theta)], [vx], [vy], [omega]]
        )
        if collided:
            n = self.noise
            self.ekf.P = self.ekf.P + np.diag(
                [
                    n.collision_position**2,
                    n.collision_position**2,
                    n.collision_heading**2,
                    n.collision_speed**2,
                    n.collision_speed**2,
                    n.collision_turn_rate**2,
                ]
            )

    def halt(self) -> None:
        """Forget the velocity (a lost robot is not assumed to keep driving)."""
        self.ekf.x[3:, 0] = 0.0


def _ball_h(x: np.ndarray) -> np.ndarray:
    return x[:2]


def _ball_jacobian(_x: np.ndarray) -> np.ndarray:
    return _H_BALL


class BallFilter:
    """EKF of the ball, state (x, y, vx, vy), measurement (x, y)."""

    def __init__(self, x: float, y: float, noise: BallNoise, transition: Transition) -> None:
        self.ekf = ModelEKF(4, 2, transition)
        self.ekf.x = np.array([[x], [y], [0.0], [0.0]])
        self.ekf.P = np.diag(
            [noise.initial_position**2] * 2 + [noise.initial_speed**2] * 2
        )
        self.ekf.R = np.eye(2) * noise.position**2
        self._process = ProcessNoise((noise.acceleration, noise.acceleration))

    @property
    def state(self) -> np.ndarray:
        return self.ekf.x[:, 0]

    def predict(self, dt: float) -> None:
        self.ekf.dt = dt
        self.ekf.Q = self._process(dt)
        self.ekf.predict()

    def update(self, x: float, y: float) -> None:
        self.ekf.update(np.array([[x], [y]]), _ball_jacobian, _ball_h)

    def distance_to(self, x: float, y: float) -> float:
        return math.hypot(x - self.ekf.x[0, 0], y - self.ekf.x[1, 0])
