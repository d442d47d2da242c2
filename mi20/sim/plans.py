"""Scripted driving for the simulated field: every robot follows a plan, steered on the truth.

A plan is a start pose, then either a point to drive through at a speed (steered by the
go-to-point controller on the robot's true pose) or a fixed wheel command (turning on the
spot, backing up), from a start time to a stop time. The controls never depend on the
estimator, so every correction mode sees exactly the same frames.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from mi20.field import Field
from mi20.geometry import Pose
from mi20.sim.physics import RobotTruth, Team
from mi20.team.control import DriveController, Wheels

RobotKey = tuple[Team, int]
#: How far short of a wall a start pose keeps (m).
WALL_MARGIN = 0.08
#: What a robot loses in getting up to speed from rest (s): the motor's lag, about 50 ms,
#: and v / 2a at the tyres' 0.8 g, so robots that are to meet leave that much earlier.
_MOTOR_LAG = 0.05
_TRACTION = 0.8 * 9.81


@dataclass(frozen=True, slots=True)
class Plan:
    """One robot's script: from ``go`` to ``stop`` (s), drive through ``through`` at ``speed``
    (m/s), or, with ``wheels``, hold that wheel command (m/s) instead; with ``then`` (an end
    time and a wheel command), hold that command from ``stop`` to the end (reversing after
    a hit, say)."""

    start: Pose
    through: tuple[float, float] = (0.0, 0.0)
    speed: float = 0.0
    go: float = 0.0
    stop: float = 0.0
    wheels: Wheels | None = None
    then: tuple[float, Wheels] | None = None


@dataclass(frozen=True, slots=True)
class KickPlan:
    """A kicker firing: from time ``t`` (s) until ``until`` (s; ``t`` if None), the first
    moment the ball lies at ``robot``'s front, it leaves along the robot's heading at
    ``speed`` (m/s)."""

    robot: RobotKey
    t: float
    speed: float
    until: float | None = None


@dataclass(frozen=True, slots=True)
class Setup:
    """A scenario's randomised start: every robot's plan, the ball, how long the run lasts
    (s), and robots whose physics the scenario fixes (``pinned``: a light and a heavy
    robot, say), by field name of ``SimRobotConfig``; the ball's velocity at the start
    (m/s) and the kicks fired during the run."""

    plans: dict[RobotKey, Plan]
    ball: tuple[float, float] | None = None
    duration: float = 2.0
    pinned: dict[RobotKey, dict[str, float]] = field(default_factory=dict)
    ball_velocity: tuple[float, float] = (0.0, 0.0)
    kicks: tuple[KickPlan, ...] = ()

    def start_poses(self, team: Team) -> dict[int, Pose]:
        """Where one team's robots start, by id."""
        return {rid: p.start for (t, rid), p in self.plans.items() if t is team}

    def commands(self, now: float, truth: list[RobotTruth],
                 controller: DriveController) -> dict[RobotKey, Wheels]:
        """Every robot's wheel command at time ``now``, steered on its true pose.

        Parameters
        ----------
        now : float
            The simulated time (s).
        truth : list of RobotTruth
            Every robot's true pose.
        controller : DriveController
            The go-to-point controller that steers robots driving through a point.

        Returns
        -------
        dict of (Team, int) to Wheels
            Each robot's command: stopped outside its plan's ``go`` to ``stop``.
        """
        out = {}
        for robot in truth:
            key = (robot.team, robot.id)
            plan = self.plans[key]
            if plan.then is not None and plan.stop <= now < plan.then[0]:
                out[key] = plan.then[1]
            elif not plan.go <= now < plan.stop:
                out[key] = Wheels.stop()
            elif plan.wheels is not None:
                out[key] = plan.wheels
            else:
                out[key] = controller.towards(robot.pose, *plan.through, plan.speed)
        return out


def room(field_: Field, x: float, y: float, heading: float) -> float:
    """How far one can go back from (x, y) against ``heading`` before the wall margin (m),
    the field taken as its rectangle."""
    dx, dy = -math.cos(heading), -math.sin(heading)
    limits = []
    hx, hy = field_.length / 2 - WALL_MARGIN, field_.width / 2 - WALL_MARGIN
    if dx > 1e-9:
        limits.append((hx - x) / dx)
    if dx < -1e-9:
        limits.append((-hx - x) / dx)
    if dy > 1e-9:
        limits.append((hy - y) / dy)
    if dy < -1e-9:
        limits.append((-hy - y) / dy)
    return max(0.0, min(limits))


def converge(
    rng: np.random.Generator,
    field_: Field,
    meet: tuple[float, float],
    headings: list[float],
    speeds: list[float],
    keys: list[RobotKey],
    lead: float = 0.6,
    push: float = 0.9,
    jitter: float = 0.08,
) -> Setup:
    """Robots that all reach ``meet`` about ``lead`` s after the start, each along its
    heading at its speed (leaving early enough to get up to speed), and keep pushing
    through it for ``push`` s.

    Parameters
    ----------
    rng : numpy.random.Generator
        Draws each robot's arrival, up to ``jitter`` s after ``lead``.
    field_ : Field
        The field, whose walls limit how far back a robot starts.
    meet : tuple of float
        The meeting point (m).
    headings, speeds : list of float
        Each robot's heading of travel (rad) and speed (m/s).
    keys : list of (Team, int)
        The robots, in the order of ``headings`` and ``speeds``.
    lead, push, jitter : float
        When they arrive, how long they push on, and the spread of their arrivals (s).

    Returns
    -------
    Setup
        The robots' plans, the run lasting until 0.4 s after the last stops pushing.
    """
    plans = {}
    latest = 0.0
    for key, heading, speed in zip(keys, headings, speeds, strict=True):
        arrive = lead + rng.uniform(0.0, jitter)
        spin_up = _MOTOR_LAG + speed / (2 * _TRACTION)
        run = min(speed * (arrive - spin_up), room(field_, *meet, heading))
        go = max(0.0, arrive - spin_up - run / speed)
        start = Pose(meet[0] - run * math.cos(heading), meet[1] - run * math.sin(heading),
                     heading)
        through = (meet[0] + 0.6 * math.cos(heading), meet[1] + 0.6 * math.sin(heading))
        plans[key] = Plan(start, through, speed, go, arrive + push)
        latest = max(latest, arrive + push)
    return Setup(plans, duration=latest + 0.4)


def own(n: int) -> list[RobotKey]:
    """Own robots 1 to n."""
    return [(Team.OWN, k) for k in range(1, n + 1)]


def along(origin: tuple[float, float], heading: float, distance: float,
          sideways: float = 0.0) -> tuple[float, float]:
    """The point ``distance`` ahead of ``origin`` along ``heading`` and ``sideways`` to its
    left (m)."""
    c, s = math.cos(heading), math.sin(heading)
    return origin[0] + distance * c - sideways * s, origin[1] + distance * s + sideways * c
