"""Time-update models f(x, u, dt) with their Jacobians, for the Extended Kalman filters.

Robot state x = (x, y, theta, vx, vy, omega), ball state (x, y, vx, vy)
(``docs/design/estimator.md``, section 1). Each model returns the predicted state and the
Jacobian F = df/dx; the arithmetic is compiled in ``mi20.estimator._motion_kernels``, loaded
on first use so that light processes never load numba.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from mi20.checks import require, require_positive
from mi20.field import Wall


@dataclass(frozen=True, slots=True)
class Control:
    """Commanded linear (m/s) and angular (rad/s) velocity of an own robot."""

    v: float
    omega: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.v) and math.isfinite(self.omega)):
            raise ValueError(f"control is not finite: v={self.v!r}, omega={self.omega!r}")

    @classmethod
    def from_wheels(cls, v_left: float, v_right: float, wheel_base: float) -> Control:
        """c_v = (v_r + v_l) / 2, c_omega = (v_r - v_l) / b (``docs/design/estimator.md``,
        section 1), for wheel speeds (m/s) and the wheel base b (m)."""
        return cls((v_right + v_left) / 2.0, (v_right - v_left) / wheel_base)


@dataclass(frozen=True, slots=True)
class DriveModel:
    """A differential-drive robot whose motors follow the command with a first-order lag.

    ``motor_time_constant`` (s) is the lag of speed and turn rate towards the command; what
    the tyres can transmit limits the change to ``max_acceleration`` (m/s^2) and
    ``max_angular_acceleration`` (rad/s^2), and brakes a sideways slide after a shove at
    ``lateral_deceleration`` (m/s^2). The defaults are a 0.5 kg MiroSoT robot on tyres with a
    friction coefficient of 0.8 (0.8 g = 7.85 m/s^2).
    """

    motor_time_constant: float = 0.05
    max_acceleration: float = 7.85
    max_angular_acceleration: float = 270.0
    lateral_deceleration: float = 7.85

    def __post_init__(self) -> None:
        require_positive(self)

    @property
    def parameters(self) -> tuple[float, float, float, float]:
        """The model as the compiled kernels take it."""
        return (self.motor_time_constant, self.max_acceleration, self.max_angular_acceleration,
                self.lateral_deceleration)


def drive_batch(x: np.ndarray, commands: np.ndarray, dt: float,
                model: DriveModel) -> tuple[np.ndarray, np.ndarray]:
    """Own robots driven by their commands (``_motion_kernels.drive_row``).

    Speed along the heading and turn rate lag towards the command, the sideways velocity
    decays, and the pose integrates at the midpoint.

    Parameters
    ----------
    x : numpy.ndarray, shape (n, 6)
        The robots' states.
    commands : numpy.ndarray, shape (n, 2)
        Each robot's (c_v, c_omega).
    dt : float
        The step (s).
    model : DriveModel

    Returns
    -------
    x : numpy.ndarray, shape (n, 6)
        The new states.
    F : numpy.ndarray, shape (n, 6, 6)
        Their Jacobians.
    """
    from mi20.estimator import _motion_kernels as motion_kernels  # compiled on first use

    return motion_kernels.drive_rows(np.ascontiguousarray(x, dtype=float),
                                   np.ascontiguousarray(commands, dtype=float), dt,
                                   *model.parameters)


def drive(
    x: np.ndarray, control: Control, dt: float, model: DriveModel
) -> tuple[np.ndarray, np.ndarray]:
    """``drive_batch`` for one robot's state column (6, 1) and its control: (x, F)."""
    new, jac = drive_batch(x.reshape(1, 6), np.array([[control.v, control.omega]]), dt, model)
    return new.reshape(6, 1), jac[0]


def constant_velocity_batch(x: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Robots whose control is unknown (opponents, own robots without a command) keep their
    velocity: the new states (n, 6) of x (n, 6), and the Jacobians (n, 6, 6)."""
    new = x.copy()
    new[:, :3] += dt * x[:, 3:]
    jac = np.broadcast_to(_cv_jacobian(dt), (x.shape[0], 6, 6))
    return new, jac


def _cv_jacobian(dt: float) -> np.ndarray:
    """F of constant velocity over dt."""
    jac = np.eye(6)
    jac[0, 3] = jac[1, 4] = jac[2, 5] = dt
    return jac


def constant_velocity(x: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """``constant_velocity_batch`` for one robot's state column (6, 1): (x, F)."""
    new, jac = constant_velocity_batch(x.reshape(1, 6), dt)
    return new.reshape(6, 1), jac[0]


@dataclass(frozen=True, slots=True)
class BallModel:
    """A rolling golf ball: constant rolling deceleration (m/s^2), bouncy walls, and
    (``robots``) contact with the robots' boxes: a bounce that keeps ``robot_restitution``
    of the normal speed and loses ``robot_friction`` of the tangential one (at most
    ``robot_friction`` times the normal speed's change: Coulomb), after which the filter
    doubts the normal speed by ``restitution_spread`` (the real restitution's standard
    deviation about the model's) times the approach speed. A ball unseen within
    ``occlusion_distance`` (m) of a robot's centre is occluded, not lost, and held there at
    most ``occlusion_margin`` (m) beyond touching the robot's box; unseen for
    ``lost_after`` s it is lost, found again by the first plausible detection
    (``docs/notes/ball.md``)."""

    radius: float = 0.02135
    rolling_deceleration: float = 0.4
    wall_restitution: float = 0.6
    robots: bool = True
    robot_restitution: float = 0.35
    robot_friction: float = 0.2
    occlusion_distance: float = 0.09
    occlusion_margin: float = 0.005
    restitution_spread: float = 0.35
    lost_after: float = 1.0

    def __post_init__(self) -> None:
        require(self.radius > 0, "radius", "must be positive")
        require(self.rolling_deceleration >= 0, "rolling_deceleration", "cannot be negative")
        require(0.0 <= self.wall_restitution <= 1.0, "wall_restitution", "must lie in [0, 1]")
        require(0.0 <= self.robot_restitution <= 1.0, "robot_restitution",
                "must lie in [0, 1]")
        require(0.0 <= self.robot_friction <= 1.0, "robot_friction", "must lie in [0, 1]")
        require(self.occlusion_distance >= 0, "occlusion_distance", "cannot be negative")
        require(self.occlusion_margin >= 0, "occlusion_margin", "cannot be negative")
        require(self.restitution_spread >= 0, "restitution_spread", "cannot be negative")
        require(self.lost_after > 0, "lost_after", "must be positive")


def roll(
    x: np.ndarray, dt: float, model: BallModel, walls: Sequence[Wall] | WallLines
) -> tuple[np.ndarray, np.ndarray]:
    """The ball rolling with friction, reflected by the walls it reaches during the step
    (``_motion_kernels.roll_row``); it rolls into a goal's mouth, where only the goal's own
    walls stop it.

    Parameters
    ----------
    x : numpy.ndarray, shape (4, 1)
        The ball's state column.
    dt : float
        The step (s).
    model : BallModel
    walls : sequence of Wall or WallLines
        ``Field.walls``, or those walls as arrays.

    Returns
    -------
    x : numpy.ndarray, shape (4, 1)
        The new state.
    F : numpy.ndarray, shape (4, 4)
        Its Jacobian.
    """
    from mi20.estimator import _motion_kernels as motion_kernels  # compiled on first use

    lines = walls if isinstance(walls, WallLines) else WallLines.of(walls)
    new, jac = np.empty(4), np.empty((4, 4))
    motion_kernels.roll_row(np.ascontiguousarray(x[:, 0], dtype=float), dt,
                          model.rolling_deceleration, model.radius, model.wall_restitution,
                          lines.start, lines.inward, lines.direction, lines.length, new, jac)
    return new.reshape(4, 1), jac


@dataclass(frozen=True, slots=True)
class WallLines:
    """The walls as arrays for the ball's bounce: each edge's start (m, 2), unit inward
    normal (m, 2), unit direction (m, 2) and length (m,). Built once per field."""

    start: np.ndarray
    inward: np.ndarray
    direction: np.ndarray
    length: np.ndarray

    @classmethod
    def of(cls, walls: Sequence[Wall]) -> WallLines:
        """The arrays of these walls."""
        start = np.array([w.start for w in walls], dtype=float).reshape(-1, 2)
        end = np.array([w.end for w in walls], dtype=float).reshape(-1, 2)
        length = np.hypot(*(end - start).T)
        return cls(start, np.array([w.inward for w in walls], dtype=float).reshape(-1, 2),
                   (end - start) / length[:, None], length)
