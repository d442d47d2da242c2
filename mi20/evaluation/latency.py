"""Measuring latency compensation on the simulated field: one robot driven round a
rectangle at a given speed, its camera ``Compensation.camera`` late and its commands acting
``Compensation.command`` after they are sent, with the decision made on the plain estimate
(the frame's capture time) or on the compensated one (``compensation.ahead``). The error
is the distance between the state the decision acted on and the robot's true position at
the time its command acted. The field is pymunk's, not the estimator's drive model.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from mi20.estimator.loop import Estimator
from mi20.estimator.motion import Control
from mi20.estimator.settings import EstimatorConfig
from mi20.geometry import Pose
from mi20.runtime.command_history import CommandHistory
from mi20.runtime.compensation import Compensation, ahead
from mi20.sim.camera import Camera, CameraConfig
from mi20.sim.physics import SimField, Team
from mi20.team.control import DriveController

#: The tour's corners (m): straights and quarter turns, inside a 5x5 field.
TOUR = ((0.6, -0.4), (0.6, 0.4), (-0.6, 0.4), (-0.6, -0.4))
#: The paper-sized delays the issue asks about: 40 ms camera, 20 ms command.
DEFAULT_LATENCIES = Compensation(camera=0.04, command=0.02)
CAMERA_RATE = 60.0
STEP = 1 / 600  # s between looks at the queues: the camera's and the delays' common grid
SETTLE = 2.0  # s before errors count: the robot is up to speed on its tour


@dataclass(frozen=True, slots=True)
class LatencyRun:
    """One run's errors (m): the acted-on state against the truth when the command acted."""

    speed: float
    compensated: bool
    errors: tuple[float, ...]

    @property
    def mean(self) -> float:
        return float(np.mean(self.errors)) if self.errors else math.nan

    @property
    def p95(self) -> float:
        return float(np.percentile(self.errors, 95)) if self.errors else math.nan


def run(speed: float, compensated: bool, latencies: Compensation = DEFAULT_LATENCIES,
        seconds: float = 20.0, seed: int = 0,
        config: EstimatorConfig | None = None) -> LatencyRun:
    """Drive the tour for ``seconds`` of field time; the errors after the first two."""
    config = config or EstimatorConfig()
    start = Pose(-0.6, -0.4, 0.0)
    sim = SimField(config.field.build(), {1: start})
    camera = Camera(CameraConfig(rate=CAMERA_RATE, latency=latencies.camera),
                    np.random.default_rng(seed))
    estimator = Estimator(config, {1: start})
    controller = DriveController(wheel_base=config.robot.wheel_base)
    acting = CommandHistory(256)  # by the time each command acts on the robot
    commands: deque = deque()  # (acts at, wheels) on their way to the robot
    frames: deque = deque()  # (delivered at, frame) on their way to the estimator
    checks: deque = deque()  # (when the command acts, the pose it was decided on)
    errors: list[float] = []
    corner, next_capture = 0, 0.0
    eps = STEP / 10
    while sim.time < seconds:
        now = sim.time
        while commands and commands[0][0] <= now + eps:
            _, wheels = commands.popleft()
            sim.command(Team.OWN, 1, wheels.left, wheels.right)
        if now >= next_capture - eps:
            next_capture += 1 / CAMERA_RATE
            shot = camera.capture(sim)
            if shot is not None:
                frames.append((shot.delivered_at, shot.frame))
        while checks and checks[0][0] <= now + eps:
            _, pose = checks.popleft()
            truth = sim.robots()[0].pose
            if now >= SETTLE:
                errors.append(math.dist((pose.x, pose.y), (truth.x, truth.y)))
        while frames and frames[0][0] <= now + eps:
            _, frame = frames.popleft()
            world = estimator.step(frame, acting.at(frame.timestamp))
            acts_at = now + latencies.command
            robot = world.robot(1)
            if compensated:
                robot = ahead(robot, acting, frame.timestamp, acts_at, config.drive)
            checks.append((acts_at, robot.pose))
            target = TOUR[corner]
            if math.dist((robot.pose.x, robot.pose.y), target) < 0.15:
                corner = (corner + 1) % len(TOUR)
                target = TOUR[corner]
            wheels = controller.towards(robot.pose, *target, speed)
            acting.record(acts_at, {1: Control.from_wheels(wheels.left, wheels.right,
                                                           config.robot.wheel_base)})
            commands.append((acts_at, wheels))
        sim.advance(STEP)
    return LatencyRun(speed, compensated, tuple(errors))


def measure(speeds: tuple[float, ...] = (0.5, 1.0, 1.5),
            latencies: Compensation = DEFAULT_LATENCIES, seconds: float = 20.0,
            seed: int = 0) -> list[tuple[LatencyRun, LatencyRun]]:
    """For each speed, the run without compensation and the run with it."""
    return [(run(v, False, latencies, seconds, seed), run(v, True, latencies, seconds, seed))
            for v in speeds]
