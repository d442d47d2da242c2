"""One scripted run of the simulated field, recorded frame by frame with its truth, once per
(scenario, seed) so that every correction mode sees identical frames and commands
(``docs/notes/simulation.md``, "Recordings")."""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass, replace

import numpy as np

from mi20.field import Field
from mi20.geometry import Pose
from mi20.sim.camera import Camera, CameraFrame
from mi20.sim.physics import RobotTruth, SimConfig, SimField, Team
from mi20.sim.plans import KickPlan
from mi20.sim.scenarios import Scenario
from mi20.sim.worlds import World
from mi20.team.control import DriveController, Wheels

RobotKey = tuple[Team, int]
#: A kicker reaches the ball if its centre lies this far beyond the robot's front or less
#: (m), within the front's width.
KICK_REACH = 0.015
#: How often a kicker waiting for the ball looks again (s).
KICK_RETRY = 1 / 240
#: A robot whose front meets the ball at this speed or more along the line to the ball's
#: centre (m/s) kicks it the VSS way, by driving into it (a true kick of kind "push").
PUSH_KICK_SPEED = 0.5


@dataclass(frozen=True, slots=True)
class TrueKick:
    """A kick as it happened: the robot, when (s), where the ball was (m) and the velocity
    it left with (m/s); ``kind`` "kicker" (a scripted kick) or "push" (a robot driving into
    the ball at ``PUSH_KICK_SPEED`` or more)."""

    robot: RobotKey
    t: float
    x: float
    y: float
    vx: float
    vy: float
    kind: str = "kicker"


@dataclass(frozen=True, slots=True)
class RecordedFrame:
    """A camera frame, the own robots' wheel commands last sent before it reached the
    estimator, and which pairs of robots were touching (truth) when it was taken."""

    camera: CameraFrame
    wheels: dict[int, Wheels]
    contacts: frozenset[tuple[RobotKey, RobotKey]]


@dataclass(frozen=True, slots=True)
class Recording:
    """A scenario's run for one seed: its field, the own robots' start poses, every frame,
    and the world (physics and camera) the run drew; with a ball, the robots that touched
    it in each camera period (the period's end time (s) and the robots, from pymunk's
    collisions, dropped frames' periods included) and the kicks that happened."""

    scenario: str
    seed: int
    field: Field
    own_start: dict[int, Pose]
    frames: tuple[RecordedFrame, ...]
    world: World
    ball_touches: tuple[tuple[float, frozenset[RobotKey]], ...] = ()
    kicks: tuple[TrueKick, ...] = ()


def record(scenario: Scenario, seed: int, sim_config: SimConfig | None = None) -> Recording:
    """Run one randomised instance of the scenario and keep every frame.

    Parameters
    ----------
    scenario : Scenario
        What to run.
    seed : int
        Draws the setup, the world and the camera's noise.
    sim_config : SimConfig, optional
        The physics world; its defaults if None. The camera's rate is rounded to a whole
        number of its steps.

    Returns
    -------
    Recording
        The frames, each with the wheel commands known when it reached the estimator.
    """
    setup = scenario.setup(seed)
    world = scenario.world.draw(scenario.world_rng(seed), setup.plans, setup.pinned)
    # the camera takes a picture every whole number of physics steps: its rate is that
    physics_rate = (sim_config or SimConfig()).physics_rate
    steps = max(1, round(physics_rate / world.camera.rate))
    world = replace(world, camera=replace(world.camera, rate=physics_rate / steps))
    field_ = scenario.field
    if scenario.world.ball is not None:  # a ball scenario draws its ball's physics
        sim_config = replace(sim_config or SimConfig(), ball=world.ball)
    sim = SimField(field_, setup.start_poses(Team.OWN), setup.start_poses(Team.OPPONENT),
                   setup.ball, sim_config, robots=world.robots)
    if setup.ball_velocity != (0.0, 0.0):
        sim.kick_ball(*setup.ball_velocity)
    pending = sorted(setup.kicks, key=lambda k: k.t)
    touches, kicks, touched_before = [], [], frozenset()
    camera = Camera(world.camera, np.random.default_rng([seed, 1]))
    controller = DriveController()
    own_ids = sorted(setup.start_poses(Team.OWN))
    sent: list[tuple[float, dict[int, Wheels]]] = [(-1.0, {i: Wheels.stop() for i in own_ids})]
    captured = []
    for _ in range(round(setup.duration * world.camera.rate)):
        truth = sim.robots()
        frame = camera.capture(sim, truth)
        if frame is not None:
            captured.append((frame, frozenset(sim.contacts())))
        commands = setup.commands(sim.time, truth, controller)
        for (team, rid), wheels in commands.items():
            sim.command(team, rid, wheels.left, wheels.right)
        sent.append((sim.time, {rid: w for (team, rid), w in commands.items()
                                if team is Team.OWN}))
        end = sim.time + camera.period
        while pending and pending[0].t < end:  # a kicker fires between two frames
            plan = pending.pop(0)
            sim.advance(max(0.0, plan.t - sim.time))
            kick = _kick(sim, plan)
            if kick is not None:
                kicks.append(kick)
            elif plan.until is not None and plan.t + KICK_RETRY <= plan.until:
                pending.insert(0, replace(plan, t=plan.t + KICK_RETRY))  # the ball not yet there
        sim.advance(end - sim.time)
        if setup.ball is not None:
            approaches = sim.ball_approaches()
            touched = frozenset(approaches)
            kicks += _push_kicks(sim, touched - touched_before, approaches)
            touches.append((sim.time, touched))
            touched_before = touched
    times = [t for t, _ in sent]
    frames = []
    for frame, contacts in captured:
        # the last commands sent strictly before the frame arrived (at no latency, those
        # sent after the picture are not yet known)
        known = sent[bisect.bisect_left(times, frame.delivered_at) - 1][1]
        frames.append(RecordedFrame(frame, dict(known), contacts))
    return Recording(scenario.name, seed, field_, setup.start_poses(Team.OWN), tuple(frames),
                     world, tuple(touches), tuple(kicks))


def _front(robot: RobotTruth, sim: SimField) -> tuple[float, float, float]:
    """The ball's place relative to the robot's front: (beyond the front, across it, half
    the robot's width) (m), in the robot's frame."""
    ball, cfg = sim.ball(), sim.config_of(robot.team, robot.id)
    c, s = math.cos(robot.pose.theta), math.sin(robot.pose.theta)
    dx, dy = ball.x - robot.pose.x, ball.y - robot.pose.y
    ahead = c * dx + s * dy - cfg.length / 2 - sim.config.ball.radius
    return ahead, -s * dx + c * dy, cfg.width / 2


def _kick(sim: SimField, plan: KickPlan) -> TrueKick | None:
    """The kicker fires if the ball lies at the robot's front: the ball leaves along the
    robot's heading at the plan's speed; the kick as it happened (None: the ball was not
    there)."""
    robot = next((r for r in sim.robots() if (r.team, r.id) == plan.robot), None)
    if robot is None or sim.ball() is None:
        return None
    ahead, across, half = _front(robot, sim)
    if not (-0.002 <= ahead <= KICK_REACH and abs(across) <= half):
        return None
    vx, vy = plan.speed * math.cos(robot.pose.theta), plan.speed * math.sin(robot.pose.theta)
    sim.kick_ball(vx, vy)
    ball = sim.ball()
    return TrueKick(plan.robot, sim.time, ball.x, ball.y, vx, vy)


def _push_kicks(sim: SimField, new: frozenset[RobotKey],
                approaches: dict[RobotKey, float]) -> list[TrueKick]:
    """The robots that began touching the ball this period driving into it at
    ``PUSH_KICK_SPEED`` or more: their centre's velocity along the line to the ball's
    centre when they met it (``SimField.ball_approaches``, read in the physics steps of
    the contact before the collision slows them), not at the period's end, by when a robot
    stopped by the ball, or by a second robot squeezing it, has lost that speed."""
    out, ball = [], sim.ball()
    for robot in sim.robots():
        key = (robot.team, robot.id)
        if key in new and approaches[key] >= PUSH_KICK_SPEED:
            out.append(TrueKick(key, sim.time, ball.x, ball.y, ball.vx, ball.vy, "push"))
    return out
