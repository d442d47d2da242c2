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
        return cls(0.0, 0.0)


@dataclass(frozen=True, slots=True)
class DriveController:
    """Go-to-point steering: turn towards the target while driving at ``speed``, slowing
    when the target is off to the side. ``turn_gain`` is rad/s per rad of heading error;
    wheel speeds are scaled down together so neither exceeds ``top_speed``. Driving
    *through* a point (the scripted collisions) keeps the speed up to it; *arriving* at one
    (``goto``) also slows, within ``speed / approach_gain`` metres, in proportion to the
    distance left, so the robot settles on the point instead of overshooting and circling."""

    wheel_base: float = MIROSOT_WHEEL_BASE
    top_speed: float = 2.0
    turn_gain: float = 12.0
    arrive_radius: float = 0.02
    approach_gain: float = 4.0  # when arriving: forward speed (m/s) per metre left
    settle_radius: float = 0.01  # when arriving: stop within this of the point (m)

    def towards(self, pose: Pose, target_x: float, target_y: float, speed: float,
                arrive: bool = False) -> Wheels:
        """Wheels that drive the robot at ``pose`` towards (target_x, target_y); with
        ``arrive``, slowing to stop on it."""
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
