"""A game-like run of the simulated field, for the benchmark: robots at work, not in a script.

Both teams' robots drive to random points, meeting now and then on the way, but each team's
robot nearest the ball drives at it, each team for 2 s of every 4 and both at once in
between for ``BOTH_CHASE`` s, so that the ball is pushed, bounced, squeezed between two and
hidden beside them (the camera loses it within ``BALL_HIDDEN_WITHIN`` of a robot), as in a
game; for half a second every 8 s they all rush the ball, piling up around it. The frames
and the own robots' wheel commands are kept, as the estimator would receive them.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from mi20.field import Field
from mi20.geometry import Pose
from mi20.sim.camera import Camera, CameraConfig
from mi20.sim.physics import SimField, Team
from mi20.team.control import DriveController, Wheels
from mi20.world import VisionFrame

#: The camera loses the ball within this distance of a robot's centre (m: the middle of the
#: ball suite's 6-8 cm).
BALL_HIDDEN_WITHIN = 0.07
#: How long both teams' chasers go for the ball together when the turn passes (s).
BOTH_CHASE = 0.5


@dataclass(frozen=True, slots=True)
class GameFrame:
    """A vision frame and the own robots' wheel commands (m/s) sent before it."""

    frame: VisionFrame
    wheels: dict[int, Wheels]


@dataclass(frozen=True, slots=True)
class Game:
    """A recorded game: the field, the own robots' start poses and the frames."""

    field: Field
    own_start: dict[int, Pose]
    frames: tuple[GameFrame, ...]


def kick_off(per_team: int, field_: Field, side: float) -> dict[int, Pose]:
    """A team of ``per_team`` robots in rows on its half (``side`` -1 left, +1 right), facing
    the other half: their start poses by id, from 1."""
    hy = field_.width / 2 - 0.15
    rows = math.ceil(per_team / 2)
    return {k + 1: Pose(side * (0.25 + 0.3 * (k // rows)),
                        -hy + (k % rows + 0.5) * 2 * hy / rows, 0.0 if side < 0 else math.pi)
            for k in range(per_team)}


def record_game(per_team: int, field_: Field, n_frames: int,
                tick: Callable[[], None] = lambda: None, rate: float = 60.0,
                seed: int = 7) -> Game:
    """Camera frames of a game of ``per_team`` against ``per_team`` plus the ball.

    Parameters
    ----------
    per_team : int
        Robots per team.
    field_ : Field
        The field played on.
    n_frames : int
        How many frames to record (dropped ones not counted).
    tick : callable
        Called after every frame (a progress bar's).
    rate : float
        The camera's frames per second.
    seed : int
        Seed of the robots' targets and the camera's noise.

    Returns
    -------
    Game
        The field, the own robots' start poses and the frames.
    """
    rng = np.random.default_rng(seed)
    hx, hy = field_.length / 2 - 0.15, field_.width / 2 - 0.15

    def spot() -> tuple[float, float]:
        return rng.uniform(-hx, hx), rng.uniform(-hy, hy)

    own = kick_off(per_team, field_, -1.0)
    sim = SimField(field_, own, kick_off(per_team, field_, 1.0), ball=(0.0, 0.0))
    camera = Camera(CameraConfig(rate=rate, ball_hidden_within=BALL_HIDDEN_WITHIN), rng)
    controller = DriveController(wheel_base=sim.config.robot.wheel_base)
    targets = {(team, rid): spot() for team in Team for rid in range(1, per_team + 1)}
    wheels = {rid: Wheels.stop() for rid in own}
    frames = []
    while len(frames) < n_frames:
        captured = camera.capture(sim)
        if captured is not None:
            frames.append(GameFrame(captured.frame, dict(wheels)))
            tick()
        rushing = (sim.time % 8.0) > 7.5
        ball = sim.ball()
        robots = sim.robots()
        chasers = {team: min((r for r in robots if r.team is team), key=lambda r: math.dist(
            (r.pose.x, r.pose.y), (ball.x, ball.y))).id for team in Team}
        for truth in robots:
            key = (truth.team, truth.id)
            if math.dist((truth.pose.x, truth.pose.y), targets[key]) < 0.05:
                targets[key] = spot()
            phase = sim.time % 4.0
            turn = Team.OWN if phase < 2.0 else Team.OPPONENT
            chasing = rushing or (truth.id == chasers[truth.team] and (
                truth.team is turn or phase % 2.0 > 2.0 - BOTH_CHASE))
            goal = (ball.x, ball.y) if chasing else targets[key]
            command = controller.towards(truth.pose, *goal, 1.5)
            sim.command(truth.team, truth.id, command.left, command.right)
            if truth.team is Team.OWN:
                wheels[truth.id] = command
        sim.advance(camera.period)
    return Game(field_, own, tuple(frames))
