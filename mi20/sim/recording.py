"""One scripted run of the simulated field, recorded frame by frame with its truth.

A recording is made once per (scenario, seed) and then fed to the estimator in every mode,
so the modes are compared on identical frames and controls.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mi20.control import DriveController
from mi20.field import Field
from mi20.geometry import Pose
from mi20.motion import Control
from mi20.sim.camera import Camera, CameraFrame
from mi20.sim.physics import SimConfig, SimField, Team
from mi20.sim.scenarios import Scenario

RobotKey = tuple[Team, int]


@dataclass(frozen=True, slots=True)
class RecordedFrame:
    """A camera frame, the controls the own robots were driving with until it was taken,
    and which pairs of robots were touching (truth) when it was taken."""

    camera: CameraFrame
    controls: dict[int, Control]
    contacts: frozenset[tuple[RobotKey, RobotKey]]


@dataclass(frozen=True, slots=True)
class Recording:
    scenario: str
    seed: int
    field: Field
    own_start: dict[int, Pose]
    frames: tuple[RecordedFrame, ...]


def record(scenario: Scenario, seed: int, sim_config: SimConfig | None = None) -> Recording:
    """Run one randomised instance of the scenario and keep every frame."""
    setup = scenario.setup(seed)
    sim_config = sim_config or SimConfig()
    field_ = scenario.field
    sim = SimField(field_, setup.start_poses(Team.OWN), setup.start_poses(Team.OPPONENT),
                   setup.ball, sim_config)
    camera = Camera(scenario.camera, np.random.default_rng([seed, 1]))
    wheel_base = sim_config.robot.wheel_base
    controller = DriveController(wheel_base=wheel_base, top_speed=sim_config.robot.top_speed)
    controls: dict[int, Control] = {rid: Control(0.0, 0.0) for rid in setup.start_poses(Team.OWN)}
    frames = []
    for _ in range(round(setup.duration * scenario.camera.rate)):
        captured = camera.capture(sim)
        if captured is not None:
            frames.append(RecordedFrame(captured, dict(controls), frozenset(sim.contacts())))
        for (team, rid), wheels in setup.commands(sim.time, sim.robots(), controller).items():
            sim.command(team, rid, wheels.left, wheels.right)
            if team is Team.OWN:
                controls[rid] = Control.from_wheels(wheels.left, wheels.right, wheel_base)
        sim.advance(camera.period)
    return Recording(scenario.name, seed, field_, setup.start_poses(Team.OWN), tuple(frames))
