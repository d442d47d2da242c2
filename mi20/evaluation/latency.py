"""Latency compensation on the simulated field: the error of the state a late decision acts on,
against the truth when its command acts, with and without compensation
(docs/notes/evaluation.md, "Latency compensation").
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence
from dataclasses import asdict, dataclass

import numpy as np

from mi20.estimator.loop import Estimator
from mi20.estimator.motion import Control
from mi20.estimator.settings import EstimatorConfig
from mi20.evaluation.base import Verdict
from mi20.geometry import Pose
from mi20.runtime.command_history import CommandHistory
from mi20.runtime.compensation import LatencyConfig, ahead
from mi20.sim.camera import Camera, CameraConfig
from mi20.sim.physics import SimField, Team
from mi20.team.control import DriveController

#: The tour's corners (m): straights and quarter turns, inside a 5x5 field.
TOUR = ((0.6, -0.4), (0.6, 0.4), (-0.6, 0.4), (-0.6, -0.4))
#: The paper-sized delays the issue asks about: 40 ms camera, 20 ms command.
DEFAULT_LATENCIES = LatencyConfig(camera=0.04, command=0.02)
CAMERA_RATE = 60.0
STEP = 1 / 600  # s between looks at the queues: the camera's and the delays' common grid
SETTLE = 2.0  # s before errors count: the robot is up to speed on its tour
CORNER_REACHED = 0.15  # m from a corner: the tour turns to the next one
#: The speeds (m/s) the tour is driven at, slowest first, and for how long (s of field time).
SPEEDS = (0.5, 1.0, 1.5)
SECONDS = 20.0
#: The goal: at the fastest speed, the error with compensation this many times smaller.
GOAL_RATIO = 3.0


@dataclass(frozen=True, slots=True)
class LatencyRun:
    """One run's errors (m): the acted-on state against the truth when the command acted."""

    speed: float
    compensated: bool
    errors: tuple[float, ...]

    @property
    def mean(self) -> float:
        """The mean error (m), nan without any."""
        return float(np.mean(self.errors)) if self.errors else math.nan

    @property
    def p95(self) -> float:
        """The 95th percentile of the errors (m), nan without any."""
        return float(np.percentile(self.errors, 95)) if self.errors else math.nan


def run(speed: float, compensated: bool, latencies: LatencyConfig = DEFAULT_LATENCIES,
        seconds: float = SECONDS, seed: int = 0,
        config: EstimatorConfig | None = None) -> LatencyRun:
    """Drive the tour for ``seconds`` of field time; the errors after the first ``SETTLE``.

    Parameters
    ----------
    speed : float
        The speed (m/s) the robot is told to drive its tour at.
    compensated : bool
        Whether the decision acts on the compensated estimate (``compensation.ahead``) or on
        the plain one (the frame's capture time).
    latencies : LatencyConfig
        The camera's latency and the commands' delay (s).
    seconds : float
        Field time driven (s).
    seed : int
        Seeds the camera's noise.
    config : EstimatorConfig, optional
        The estimator's configuration (default: built-in).

    Returns
    -------
    LatencyRun
        The error of every decision made after ``SETTLE``.
    """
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
            if math.dist((robot.pose.x, robot.pose.y), target) < CORNER_REACHED:
                corner = (corner + 1) % len(TOUR)
                target = TOUR[corner]
            wheels = controller.towards(robot.pose, *target, speed)
            acting.record(acts_at, {1: Control.from_wheels(wheels.left, wheels.right,
                                                           config.robot.wheel_base)})
            commands.append((acts_at, wheels))
        sim.advance(STEP)
    return LatencyRun(speed, compensated, tuple(errors))


@dataclass(frozen=True, slots=True)
class LatencyRow:
    """One speed: the errors (m) without compensation and with it, and how much smaller."""

    speed: float
    samples: int  # decisions measured without compensation
    without_mean_m: float
    without_p95_m: float
    with_mean_m: float
    with_p95_m: float
    ratio: float  # mean without / mean with (inf for no error with)


@dataclass(frozen=True, slots=True)
class LatencySummary:
    """The rows per speed, and the delays and time they were measured with."""

    latencies: LatencyConfig
    seconds: float
    rows: tuple[LatencyRow, ...]

    def as_dict(self) -> dict:
        """The summary as latency.json has it."""
        return {"camera_latency_s": self.latencies.camera,
                "command_delay_s": self.latencies.command,
                "seconds": self.seconds, "rows": [asdict(r) for r in self.rows]}


@dataclass(frozen=True, slots=True)
class LatencyEvaluation:
    """Every speed of ``speeds`` driven without compensation, then with it.

    Attributes
    ----------
    config : EstimatorConfig
        The estimator's configuration.
    seconds : float
        Field time driven per run (s).
    seed : int
        Seeds every run's camera noise (the same in each).
    latencies : LatencyConfig
        The camera's latency and the commands' delay (s).
    speeds : tuple of float
        The speeds (m/s), slowest first.
    """

    config: EstimatorConfig
    seconds: float = SECONDS
    seed: int = 0
    latencies: LatencyConfig = DEFAULT_LATENCIES
    speeds: tuple[float, ...] = SPEEDS

    def jobs(self) -> list[tuple[float, bool]]:
        """(speed, compensated) for each speed, without compensation first."""
        return [(speed, compensated) for speed in self.speeds for compensated in (False, True)]

    def run(self, job: tuple[float, bool]) -> LatencyRun:
        """One speed's run, without or with compensation (module-level ``run``)."""
        speed, compensated = job
        return run(speed, compensated, self.latencies, self.seconds, self.seed, self.config)

    def summarise(self, results: Sequence[LatencyRun]) -> LatencySummary:
        """A row per speed, in the order of the speeds."""
        by_job = {(r.speed, r.compensated): r for r in results}
        speeds = dict.fromkeys(r.speed for r in results)
        return LatencySummary(self.latencies, self.seconds,
                              tuple(_row(by_job[v, False], by_job[v, True]) for v in speeds))

    def judge(self, summary: LatencySummary) -> Verdict:
        """Met if at the fastest speed the error is at least ``GOAL_RATIO`` times smaller."""
        fastest = max(summary.rows, key=lambda r: r.speed)
        return Verdict(fastest.ratio >= GOAL_RATIO,
                       f"at {fastest.speed:g} m/s the error is {fastest.ratio:.1f}x smaller "
                       f"with compensation (goal: {GOAL_RATIO:g}x)")


def _row(plain: LatencyRun, compensated: LatencyRun) -> LatencyRow:
    """One speed's row from its two runs."""
    ratio = plain.mean / compensated.mean if compensated.mean > 0 else math.inf
    return LatencyRow(plain.speed, len(plain.errors), plain.mean, plain.p95,
                      compensated.mean, compensated.p95, ratio)
