"""Latency compensation: the state to act on is where the robots will be when the next
command takes effect, not where the camera saw them (design: ``docs/notes/runtime.md``).
Pure: the caller passes the times in (s, the frame clock).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from mi20.checks import require
from mi20.estimator.motion import DriveModel, constant_velocity, drive
from mi20.geometry import Pose, Velocity
from mi20.runtime.command_history import CommandHistory
from mi20.world import RobotState

#: The longest integration step (s): short next to the motors' lag (50 ms).
MAX_STEP = 0.005
#: The furthest ahead (s) a prediction goes: latencies are tens of milliseconds, and more
#: than this says a clock or a setting is wrong.
MAX_HORIZON = 1.0


@dataclass(frozen=True, slots=True)
class LatencyConfig:
    """Latency compensation's delays: the ``[latency]`` table of a system file.

    Attributes
    ----------
    camera : float
        Capture to the vision receiver (s), at most 1.
    command : float
        A command sent to it acting on the robot (s), at most 1.
    camera_from_clock : bool
        Measure ``camera`` per frame instead, as receipt minus capture (the source stamps
        Unix time on a clock synchronised with this PC's, as SSL-Vision does).
    compensate : bool
        Whether the system compensates: every world state also carries the own robots
        predicted to when the next command acts (the session takes None for off).
    """

    camera: float = 0.0
    command: float = 0.0
    camera_from_clock: bool = False
    compensate: bool = False

    def __post_init__(self) -> None:
        require(0 <= self.camera <= 1.0, "camera", "must lie in [0, 1] s")
        require(0 <= self.command <= 1.0, "command", "must lie in [0, 1] s")


def ahead(robot: RobotState, commands: CommandHistory, start: float, end: float,
          model: DriveModel) -> RobotState:
    """A robot's estimate driven ahead through the commands acting on it.

    Parameters
    ----------
    robot : RobotState
        The estimate at ``start``.
    commands : CommandHistory
        The commands, kept by the time each acts on the robots.
    start, end : float
        From and to when (s, the frame clock).
    model : DriveModel
        The estimator's drive model; a robot without a command keeps its velocity.

    Returns
    -------
    RobotState
        Its pose (also as its predicted and corrected one) and velocity at ``end``, not in
        a collision; its visibility stays.

    Raises
    ------
    ValueError
        If ``end`` lies more than ``MAX_HORIZON`` ahead of ``start``.
    """
    if end - start > MAX_HORIZON:
        raise ValueError(f"{end - start:.3f} s ahead is more than {MAX_HORIZON:g} s")
    x = np.array([robot.pose.x, robot.pose.y, robot.pose.theta,
                  robot.velocity.vx, robot.velocity.vy, robot.velocity.omega],
                 dtype=float).reshape(6, 1)
    segments = commands.between(start, end)
    for k, (t0, controls) in enumerate(segments):
        t1 = segments[k + 1][0] if k + 1 < len(segments) else end
        control = controls.get(robot.id)
        span = t1 - t0
        steps = max(1, int(np.ceil(span / MAX_STEP - 1e-9))) if span > 0 else 0
        for _ in range(steps):
            dt = span / steps
            x = (drive(x, control, dt, model) if control is not None
                 else constant_velocity(x, dt))[0]
    v = x[:, 0].tolist()
    pose = Pose(v[0], v[1], float(np.remainder(v[2] + np.pi, 2 * np.pi) - np.pi))
    return replace(robot, pose=pose, velocity=Velocity(v[3], v[4], v[5]), predicted=pose,
                   corrected=pose, collided=False)
