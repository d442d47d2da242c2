"""Scripted collision scenarios on the simulated field, randomised from a seed.

Every robot follows a plan (a start pose, a point to drive through, a speed, when to go and
when to stop) steered by a go-to-point controller on its true pose. The controls never
depend on the estimator, so every correction mode sees exactly the same frames.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from mi20.control import DriveController, Wheels
from mi20.field import Field
from mi20.geometry import Pose
from mi20.sim.camera import CameraConfig
from mi20.sim.physics import RobotTruth, Team

#: How far short of a wall a start pose keeps (m) ...
_WALL_MARGIN = 0.08
#: ... and how far apart robots start at the least: clear of each other at any heading.
_START_GAP = 0.12


@dataclass(frozen=True, slots=True)
class Plan:
    """One robot's script: drive through ``through`` at ``speed`` from ``go`` to ``stop``."""

    start: Pose
    through: tuple[float, float]
    speed: float
    go: float
    stop: float


@dataclass(frozen=True, slots=True)
class Setup:
    """A scenario's randomised start: every robot's plan, and the ball."""

    plans: dict[tuple[Team, int], Plan]
    ball: tuple[float, float] | None = None
    duration: float = 2.0

    def start_poses(self, team: Team) -> dict[int, Pose]:
        return {rid: p.start for (t, rid), p in self.plans.items() if t is team}

    def commands(self, now: float, truth: list[RobotTruth],
                 controller: DriveController) -> dict[tuple[Team, int], Wheels]:
        """Wheel commands for every robot at time ``now`` from the true poses."""
        out = {}
        for robot in truth:
            plan = self.plans[(robot.team, robot.id)]
            if plan.go <= now < plan.stop:
                out[(robot.team, robot.id)] = controller.towards(robot.pose, *plan.through,
                                                                 plan.speed)
            else:
                out[(robot.team, robot.id)] = Wheels.stop()
        return out


@dataclass(frozen=True, slots=True)
class Scenario:
    """A named scenario: its field, its camera and how a seed turns into a setup."""

    name: str
    field_size: str
    description: str
    build: Callable[[np.random.Generator, Field], Setup]
    camera: CameraConfig = field(default_factory=CameraConfig)

    @property
    def field(self) -> Field:
        return Field.named(self.field_size)

    def setup(self, seed: int) -> Setup:
        """The setup for one run: drawn again (from the same generator, so still determined
        by the seed) until no two robots start closer than ``_START_GAP``."""
        rng = np.random.default_rng([seed, _stable_hash(self.name)])
        for _ in range(1000):
            setup = self.build(rng, self.field)
            starts = [p.start for p in setup.plans.values()]
            if all(math.dist((a.x, a.y), (b.x, b.y)) >= _START_GAP
                   for k, a in enumerate(starts) for b in starts[k + 1:]):
                return setup
        raise RuntimeError(f"{self.name}: no setup without overlapping robots for seed {seed}")


def _stable_hash(text: str) -> int:
    return sum((k + 1) * ord(c) for k, c in enumerate(text))


def _room(field_: Field, x: float, y: float, heading: float) -> float:
    """How far one can go back from (x, y) against ``heading`` before the wall margin."""
    dx, dy = -math.cos(heading), -math.sin(heading)
    limits = []
    hx, hy = field_.length / 2 - _WALL_MARGIN, field_.width / 2 - _WALL_MARGIN
    if dx > 1e-9:
        limits.append((hx - x) / dx)
    if dx < -1e-9:
        limits.append((-hx - x) / dx)
    if dy > 1e-9:
        limits.append((hy - y) / dy)
    if dy < -1e-9:
        limits.append((-hy - y) / dy)
    return max(0.0, min(limits))


def _converge(
    rng: np.random.Generator,
    field_: Field,
    meet: tuple[float, float],
    headings: list[float],
    speeds: list[float],
    team_ids: list[tuple[Team, int]],
    lead: float = 0.6,
    push: float = 0.9,
    jitter: float = 0.08,
) -> Setup:
    """Robots that all reach ``meet`` about ``lead`` s after the start, each along its
    heading at its speed, and keep pushing through it for ``push`` s."""
    plans = {}
    latest = 0.0
    for key, heading, speed in zip(team_ids, headings, speeds, strict=True):
        arrive = lead + rng.uniform(0.0, jitter)
        run = min(speed * arrive, _room(field_, *meet, heading))
        go = max(0.0, arrive - run / speed)
        start = Pose(meet[0] - run * math.cos(heading), meet[1] - run * math.sin(heading),
                     heading)
        through = (meet[0] + 0.6 * math.cos(heading), meet[1] + 0.6 * math.sin(heading))
        plans[key] = Plan(start, through, speed, go, arrive + push)
        latest = max(latest, arrive + push)
    return Setup(plans, duration=latest + 0.4)


def _own(n: int) -> list[tuple[Team, int]]:
    return [(Team.OWN, k) for k in range(1, n + 1)]


def _center(rng: np.random.Generator, field_: Field) -> Setup:
    meet = (rng.uniform(-0.2, 0.2), rng.uniform(-0.15, 0.15))
    base = rng.uniform(0.0, math.tau)
    headings = [base + k * math.tau / 3 + rng.uniform(-0.6, 0.6) for k in range(3)]
    # heading of travel points *into* the meeting point: robots come from opposite sides
    speeds = list(rng.uniform(0.7, 1.9, 3))
    return _converge(rng, field_, meet, headings, speeds, _own(3))


def _bottom(rng: np.random.Generator, field_: Field) -> Setup:
    meet = (rng.uniform(-0.5, 0.5), -field_.width / 2 + rng.uniform(0.06, 0.15))
    # both come down towards the wall, from the left and from the right
    headings = [-rng.uniform(0.1, 0.8), math.pi + rng.uniform(0.1, 0.8)]
    speeds = list(rng.uniform(0.8, 2.0, 2))
    return _converge(rng, field_, meet, headings, speeds, _own(2))


def _side(rng: np.random.Generator, field_: Field) -> Setup:
    meet = (field_.length / 2 - rng.uniform(0.06, 0.15), rng.uniform(-0.5, 0.5))
    # one from below, one from above, both heading out towards the side wall
    headings = [rng.uniform(0.6, 1.5), -rng.uniform(0.6, 1.5)]
    speeds = list(rng.uniform(0.8, 2.0, 2))
    return _converge(rng, field_, meet, headings, speeds, _own(2))


def _fast(rng: np.random.Generator, field_: Field) -> Setup:
    meet = (rng.uniform(-0.3, 0.3), rng.uniform(-0.2, 0.2))
    first = rng.uniform(0.0, math.tau)
    headings = [first, first + math.pi + rng.uniform(-0.5, 0.5)]
    return _converge(rng, field_, meet, headings, [2.0, 2.0], _own(2), lead=0.7)


def _scrum(rng: np.random.Generator, field_: Field) -> Setup:
    ball = (rng.uniform(-0.3, 0.3), rng.uniform(-0.2, 0.2))
    # own robots come from the left half, opponents from the right half
    own = [rng.uniform(-math.pi / 2.5, math.pi / 2.5) for _ in range(5)]
    opp = [math.pi + rng.uniform(-math.pi / 2.5, math.pi / 2.5) for _ in range(5)]
    keys = _own(5) + [(Team.OPPONENT, k) for k in range(1, 6)]
    setup = _converge(rng, field_, ball, own + opp, list(rng.uniform(1.0, 2.0, 10)), keys,
                      lead=0.8, push=1.2, jitter=0.25)
    return replace(setup, ball=ball)


SCENARIOS: dict[str, Scenario] = {
    s.name: s
    for s in (
        Scenario("center-5x5", "5x5", "three robots colliding near the centre (paper case 1)",
                 _center),
        Scenario("bottom-5x5", "5x5", "two robots colliding near the bottom wall (case 2)",
                 _bottom),
        Scenario("side-7x7", "7x7", "a collision at the side of the 7x7 field (case 3)", _side),
        Scenario("scrum-5x5", "5x5", "five own and five opponent robots converging on the ball",
                 _scrum),
        Scenario("fast-5x5", "5x5", "two robots at 2 m/s each: closing speeds up to 4 m/s",
                 _fast),
        Scenario("noisy-5x5", "5x5", "case 1 with three times the noise and 10 % dropped frames",
                 _center, CameraConfig(position_noise=0.0045, heading_noise=math.radians(3.0),
                                       drop_rate=0.10)),
        Scenario("center-5x5-60fps", "5x5", "case 1 seen at 60 frames/s", _center,
                 CameraConfig(rate=60.0)),
    )
}

#: The paper's three scenarios, the default evaluation.
PAPER_SCENARIOS = ("center-5x5", "bottom-5x5", "side-7x7")
