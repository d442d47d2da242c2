"""The ball's contact model against balls that bounce harder or softer than it: a ball shot
at a still robot in pymunk, whose restitution off the robot is not the model's, tracked
with the contact off, on without doubting the bounce, and on as configured
(``docs/notes/ball.md``, "Robustness"); ``mi20 bounce`` prints the table."""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np

from mi20.estimator.loop import Estimator
from mi20.estimator.motion import Control
from mi20.estimator.settings import EstimatorConfig
from mi20.field import Field
from mi20.geometry import Pose
from mi20.sim.physics import SimBallConfig, SimConfig, SimField, SimRobotConfig
from mi20.world import BallDetection, VisionFrame

RATE = 60.0
WINDOW = 0.3  # s after the contact
NOISE = 0.001  # m, the camera's
VARIANTS = ("off", "on, no doubt", "on")


def _variant(name: str) -> EstimatorConfig:
    base = EstimatorConfig()
    ball = {"off": {"robots": False}, "on, no doubt": {"restitution_spread": 0.0},
            "on": {}}[name]
    return dataclasses.replace(base, ball=dataclasses.replace(base.ball, **ball))


def _world(restitution: float, offset: float, speed: float) -> SimField:
    """A still robot at the centre and a ball shot at it from 0.4 m, whose restitution off
    the robot is ``restitution`` (pymunk multiplies the two bodies' elasticities)."""
    ball_elasticity = max(0.6, restitution)
    config = SimConfig(robot=SimRobotConfig(elasticity=restitution / ball_elasticity),
                       ball=SimBallConfig(elasticity=ball_elasticity))
    sim = SimField(Field.named("5x5"), {1: Pose(0.0, 0.0, 0.0)}, ball=(-0.4, offset),
                   config=config)
    sim.kick_ball(speed, 0.0)
    return sim


def run(restitution: float, offset: float, speed: float, seed: int,
        variants: Sequence[str] = VARIANTS) -> dict[str, np.ndarray]:
    """Per variant, the errors (m, m/s, m) of position, velocity and the one-frame-ahead
    prediction in the window after the first contact, one row per frame."""
    rng = np.random.default_rng(seed)
    sim = _world(restitution, offset, speed)
    frames, truth = [], []
    for k in range(int(1.2 * RATE)):
        ball, robot = sim.ball(), sim.robots()[0]
        noisy = lambda v: float(v + rng.normal(0.0, NOISE))  # noqa: E731
        frames.append(VisionFrame(k / RATE, own=(Pose(noisy(robot.pose.x), noisy(robot.pose.y),
                                                      robot.pose.theta),),
                                  balls=(BallDetection(noisy(ball.x), noisy(ball.y)),),
                                  frame_number=k))
        truth.append((ball.x, ball.y, ball.vx, ball.vy))
        sim.advance(1.0 / RATE)
    truth_ = np.array(truth)
    contact = int(np.argmax(truth_[:, 2] < 0.8 * truth_[0, 2]))
    window = range(contact, min(contact + int(WINDOW * RATE) + 1, len(frames)))
    out = {}
    for name in variants:
        estimator = Estimator(_variant(name), {1: Pose(0.0, 0.0, 0.0)})
        rows = []
        for k, frame in enumerate(frames):
            prediction = estimator.predict(frame.timestamp, {1: Control(0.0, 0.0)})
            corrected = estimator.correct(prediction)
            ahead = estimator.ball_bank.x[0, :2].copy() if len(estimator.ball_bank) else None
            association = estimator.associate(frame, corrected)
            updated = estimator.update(frame, association, prediction.models)
            world = estimator.world_state(frame, prediction, corrected, association, updated)
            if k in window:
                t, b = truth_[k], world.ball
                rows.append((np.hypot(b.x - t[0], b.y - t[1]), np.hypot(b.vx - t[2], b.vy - t[3]),
                             np.hypot(*(ahead - t[:2]))))
        out[name] = np.array(rows)
    return out


#: The true restitutions off the robot the model (0.35) meets.
RESTITUTIONS = (0.0, 0.35, 0.7)


def measure(runs: int = 20) -> list[tuple[float, str, np.ndarray]]:
    """Per true restitution and variant, the p95 of each error (position m, velocity m/s,
    one frame ahead m) over ``runs`` shots, offsets and speeds drawn per restitution."""
    out = []
    for restitution in RESTITUTIONS:
        rng = np.random.default_rng(int(restitution * 100))
        errors: dict[str, list[np.ndarray]] = {name: [] for name in VARIANTS}
        for seed in range(runs):
            offset, speed = rng.uniform(-0.03, 0.03), rng.uniform(1.0, 2.0)
            for name, rows in run(restitution, offset, speed, seed).items():
                errors[name].append(rows)
        for name in VARIANTS:
            out.append((restitution, name,
                        np.percentile(np.concatenate(errors[name]), 95, axis=0)))
    return out


def markdown(rows: list[tuple[float, str, np.ndarray]]) -> str:
    """``measure``'s rows as the Markdown table of ``docs/notes/ball.md``."""
    lines = ["| true restitution | variant | position p95 (mm) | velocity p95 (m/s) "
             "| one frame ahead p95 (mm) |", "|---|---|---|---|---|"]
    for restitution, name, p95 in rows:
        lines.append(f"| {restitution} | {name} | {p95[0] * 1000:.1f} | {p95[1]:.2f} "
                     f"| {p95[2] * 1000:.1f} |")
    return "\n".join(lines)
