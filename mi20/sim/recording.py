"""One scripted run of the simulated field, recorded frame by frame with its truth, once per
(scenario, seed) so that every correction mode sees identical frames and commands
(``docs/notes/simulation.md``, "Recordings")."""

from __future__ import annotations

import bisect
from dataclasses import dataclass, replace

import numpy as np

from mi20.field import Field
from mi20.geometry import Pose
from mi20.sim.camera import Camera, CameraFrame
from mi20.sim.physics import SimConfig, SimField, Team
from mi20.sim.scenarios import Scenario
from mi20.sim.worlds import World
from mi20.team.control import DriveController, Wheels

RobotKey = tuple[Team, int]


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
    and the world (physics and camera) the run drew."""

    scenario: str
    seed: int
    field: Field
    own_start: dict[int, Pose]
    frames: tuple[RecordedFrame, ...]
    world: World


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
    sim = SimField(field_, setup.start_poses(Team.OWN), setup.start_poses(Team.OPPONENT),
                   setup.ball, sim_config, robots=world.robots)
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
        sim.advance(camera.period)
    times = [t for t, _ in sent]
    frames = []
    for frame, contacts in captured:
        # the last commands sent strictly before the frame arrived (at no latency, those
        # sent after the picture are not yet known)
        known = sent[bisect.bisect_left(times, frame.delivered_at) - 1][1]
        frames.append(RecordedFrame(frame, dict(known), contacts))
    return Recording(scenario.name, seed, field_, setup.start_poses(Team.OWN), tuple(frames),
                     world)
