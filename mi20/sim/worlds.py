"""Worlds that are not the estimator's model: the physics and camera a scenario's runs draw
from its ranges with their seeds, independently of how the estimator is configured
(``docs/notes/simulation.md``, "Mismatched worlds")."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field

import numpy as np

from mi20.sim.camera import CameraConfig
from mi20.sim.physics import SimBallConfig, SimRobotConfig, Team

RobotKey = tuple[Team, int]
#: Width of a robot whose wheels stand proud of its sides (m), its length staying 7.5 cm.
WIDE_BODY = 0.080


@dataclass(frozen=True, slots=True)
class Span:
    """A range to draw a value from, uniformly; ``lo == hi`` is a fixed value."""

    lo: float
    hi: float | None = None

    def __post_init__(self) -> None:
        if self.hi is None:
            object.__setattr__(self, "hi", self.lo)
        if self.hi < self.lo:
            raise ValueError(f"a span's end {self.hi} lies below its start {self.lo}")

    @property
    def fixed(self) -> bool:
        """Whether the span is one value."""
        return self.lo == self.hi

    def draw(self, rng: np.random.Generator) -> float:
        """A value from the span (a fixed one draws nothing from ``rng``)."""
        return self.lo if self.fixed else float(rng.uniform(self.lo, self.hi))


@dataclass(frozen=True, slots=True)
class BallRanges:
    """Where a ball scenario's ball and the camera's view of it come from; by default the
    estimator's ``[ball]`` model, fixed, and a camera that sees the ball everywhere.

    Attributes
    ----------
    rolling_deceleration : Span
        The carpet's (m/s^2).
    robot_restitution, wall_restitution : Span
        The bounce off a robot and off a wall (of the normal speed).
    robot_friction : Span
        pymunk's friction coefficient between ball and robot (the tangential grip).
    noise : Span
        The ball's detection noise (standard deviation, m).
    hidden_within : Span
        The camera loses the ball within this distance of a robot's centre (m; 0: never).
    """

    rolling_deceleration: Span = Span(0.4)
    robot_restitution: Span = Span(0.35)
    wall_restitution: Span = Span(0.6)
    robot_friction: Span = Span(0.2)
    noise: Span = Span(0.0015)
    hidden_within: Span = Span(0.0)

    def draw(self, rng: np.random.Generator) -> tuple[SimBallConfig, float, float]:
        """One run's ball physics, its detection noise and the camera's hiding distance."""
        ball = SimBallConfig(rolling_deceleration=self.rolling_deceleration.draw(rng),
                             robot_restitution=self.robot_restitution.draw(rng),
                             wall_restitution=self.wall_restitution.draw(rng),
                             robot_friction=self.robot_friction.draw(rng))
        return ball, self.noise.draw(rng), self.hidden_within.draw(rng)


#: The ball of the mismatched (``-mm``) ball scenarios (docs/evaluation.md, "The ball").
MISMATCHED_BALL = BallRanges(
    rolling_deceleration=Span(0.1, 0.8),
    robot_restitution=Span(0.0, 0.7),
    wall_restitution=Span(0.4, 0.8),
    robot_friction=Span(0.0, 0.6),
    noise=Span(0.0, 0.003),
    hidden_within=Span(0.06, 0.08),
)


@dataclass(frozen=True, slots=True)
class WorldRanges:
    """Where a scenario's worlds come from; by default the estimator's model, fixed.

    Attributes
    ----------
    mass, motor_time_constant, top_speed : Span
        Drawn for each robot (kg, s, m/s).
    tyre_friction, body_friction, elasticity : Span
        Drawn once for the whole field (``tyre_friction`` is the floor's grip).
    wide : float
        The chance that the robots are 7.5 x 8.0 cm, their wheels proud of the body.
    command_delay : Span
        The radio's delay (s).
    camera_latency, camera_rate, drop_rate : Span
        The camera's latency (s), frames per second and share of dropped frames.
    position_noise, heading_noise : Span
        The camera's noise (standard deviations, m and rad).
    ball : BallRanges or None
        A ball scenario's ball (drawn after everything else); None: pymunk's default ball.
    """

    mass: Span = Span(0.5)
    motor_time_constant: Span = Span(0.05)
    top_speed: Span = Span(2.0)
    tyre_friction: Span = Span(0.8)
    body_friction: Span = Span(0.2)
    elasticity: Span = Span(0.0)
    wide: float = 0.0
    command_delay: Span = Span(0.0)
    camera_latency: Span = Span(0.0)
    camera_rate: Span = Span(30.0)
    drop_rate: Span = Span(0.0)
    position_noise: Span = Span(0.0015)
    heading_noise: Span = Span(math.radians(1.0))
    ball: BallRanges | None = None

    def draw(self, rng: np.random.Generator, robots: Iterable[RobotKey],
             pinned: Mapping[RobotKey, Mapping[str, float]] | None = None) -> World:
        """One run's world for these robots.

        Parameters
        ----------
        rng : numpy.random.Generator
            The run's world generator (``Scenario.world_rng``).
        robots : iterable of (Team, int)
            The robots to draw physics for.
        pinned : mapping, optional
            Values fixed for some robots, by robot and ``SimRobotConfig`` field name (a
            scenario of light against heavy robots, say), whatever the ranges say.

        Returns
        -------
        World
            Every robot's physics and the camera.
        """
        wide = rng.random() < self.wide
        shared = {name: getattr(self, name).draw(rng)
                  for name in ("tyre_friction", "body_friction", "elasticity", "command_delay")}
        configs = {}
        for key in sorted(robots):
            own = {name: getattr(self, name).draw(rng)
                   for name in ("mass", "motor_time_constant", "top_speed")}
            own.update((pinned or {}).get(key, {}))
            configs[key] = SimRobotConfig(width=WIDE_BODY if wide else 0.075,
                                          **{**shared, **own})
        camera = CameraConfig(rate=self.camera_rate.draw(rng),
                              position_noise=self.position_noise.draw(rng),
                              heading_noise=self.heading_noise.draw(rng),
                              latency=self.camera_latency.draw(rng),
                              drop_rate=self.drop_rate.draw(rng))
        if self.ball is None:
            return World(configs, camera)
        ball, noise, hidden = self.ball.draw(rng)
        camera = dataclasses.replace(camera, ball_noise=noise, ball_hidden_within=hidden)
        return World(configs, camera, ball)

    def mismatched(self) -> WorldRanges:
        """These ranges with every value the scenario left at the model's widened to the
        mismatched world's range (what a scenario pins, such as a slippery floor, stays). A
        ball scenario's ball is widened likewise, and its frames dropped up to 20 %."""
        model, wide = WorldRanges(), MISMATCHED
        changes = {f.name: getattr(wide, f.name) for f in dataclasses.fields(self)
                   if f.name != "ball" and getattr(self, f.name) == getattr(model, f.name)}
        if self.ball is not None:
            if "drop_rate" in changes:
                changes["drop_rate"] = BALL_DROP_RATE
            ball_model = BallRanges()
            changes["ball"] = dataclasses.replace(self.ball, **{
                f.name: getattr(MISMATCHED_BALL, f.name) for f in dataclasses.fields(ball_model)
                if getattr(self.ball, f.name) == getattr(ball_model, f.name)})
        return dataclasses.replace(self, **changes)


#: The ranges of the mismatched (``-mm``) scenarios.
MISMATCHED = WorldRanges(
    mass=Span(0.4, 0.65),
    motor_time_constant=Span(0.03, 0.12),
    top_speed=Span(1.5, 2.5),
    tyre_friction=Span(0.3, 1.0),
    body_friction=Span(0.1, 0.6),
    elasticity=Span(0.0, 0.3),
    wide=0.5,
    command_delay=Span(0.0, 0.06),
    camera_latency=Span(0.0, 0.04),
    camera_rate=Span(20.0, 60.0),
    drop_rate=Span(0.0, 0.3),
    position_noise=Span(0.0, 0.003),
    heading_noise=Span(0.0, math.radians(2.0)),
)
#: The share of frames a mismatched ball scenario drops.
BALL_DROP_RATE = Span(0.0, 0.2)


@dataclass(frozen=True, slots=True)
class World:
    """One run's world: every robot's physics, the camera and the ball."""

    robots: dict[RobotKey, SimRobotConfig] = field(default_factory=dict)
    camera: CameraConfig = field(default_factory=CameraConfig)
    ball: SimBallConfig = field(default_factory=SimBallConfig)

    def as_dict(self) -> dict:
        """The draw as results.json records it: camera, then each robot by team and id (and
        the ball, where a ball scenario drew it)."""
        extra = {}
        if self.ball != SimBallConfig():
            extra["ball"] = {f.name: _rounded(getattr(self.ball, f.name))
                             for f in dataclasses.fields(self.ball)}
        return {
            "camera": {f.name: _rounded(getattr(self.camera, f.name))
                       for f in dataclasses.fields(self.camera)},
            "robots": [{"team": str(team), "id": rid,
                        **{f.name: round(getattr(cfg, f.name), 6)
                           for f in dataclasses.fields(cfg)}}
                       for (team, rid), cfg in sorted(self.robots.items())],
            **extra,
        }


def _rounded(value: float | None) -> float | None:
    """A drawn value as results.json has it (6 decimals; None stays None)."""
    return None if value is None else round(value, 6)
