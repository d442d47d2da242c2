"""Differential-drive control: from a pose and a target point to two wheel velocities."""

from __future__ import annotations

import math
from dataclasses import dataclass

from mi20.geometry import MIROSOT_WHEEL_BASE, Pose, wrap_angle


@dataclass(frozen=True, slots=True)
class Wheels:
    """Wheel velocity command (m/s), as the radio sends it."""

    left: float
    right: float

    @classmethod
    def stop(cls) -> Wheels:
        """Both wheels still."""
        return cls(0.0, 0.0)


@dataclass(frozen=True, slots=True)
class DriveController:
    """Go-to-point steering: turn towards the target while driving, slowing when it is off
    to the side, and, arriving at it, as it nears (design: ``docs/notes/runtime.md``).

    Attributes
    ----------
    wheel_base : float
        The robot's (m).
    top_speed : float
        Wheel speeds are scaled down together so that neither exceeds it (m/s).
    turn_gain : float
        Turn rate per heading error (rad/s per rad).
    arrive_radius : float
        Driving through a point: stop within this of it (m).
    approach_gain : float
        Arriving: forward speed (m/s) per metre left.
    settle_radius : float
        Arriving: stop within this of the point (m).
    """

    wheel_base: float = MIROSOT_WHEEL_BASE
    top_speed: float = 2.0
    turn_gain: float = 12.0
    arrive_radius: float = 0.02
    approach_gain: float = 4.0
    settle_radius: float = 0.01

    def towards(self, pose: Pose, target_x: float, target_y: float, speed: float,
                arrive: bool = False) -> Wheels:
        """Wheels that drive a robot towards a point.

        Parameters
        ----------
        pose : Pose
            The robot's.
        target_x, target_y : float
            The point (m).
        speed : float
            The forward speed wanted (m/s).
        arrive : bool
            Slow to stop on the point, instead of driving through it.

        Returns
        -------
        Wheels
            The command, within ``top_speed``; still within the stopping radius.
        """
        dx, dy = target_x - pose.x, target_y - pose.y
        distance = math.hypot(dx, dy)
        if distance < (self.settle_radius if arrive else self.arrive_radius):
            return Wheels.stop()
        error = wrap_angle(math.atan2(dy, dx) - pose.theta)
        if arrive:
            speed = min(speed, self.approach_gain * distance)
        forward = speed * max(0.0, math.cos(error))
        turn = self.turn_gain * error
        return self.wheels(forward, turn)

    def wheels(self, forward: float, turn: float) -> Wheels:
        """Wheel speeds for a forward speed (m/s) and turn rate (rad/s), within top speed."""
        left = forward - turn * self.wheel_base / 2
        right = forward + turn * self.wheel_base / 2
        scale = max(1.0, abs(left) / self.top_speed, abs(right) / self.top_speed)
        return Wheels(left / scale, right / scale)
