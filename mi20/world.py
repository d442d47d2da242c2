"""What goes into the estimator (a vision frame) and what comes out (the world state)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum

from mi20.geometry import Pose, Velocity


@dataclass(frozen=True, slots=True)
class BallDetection:
    """A ball seen by vision, position in metres."""

    x: float
    y: float


@dataclass(frozen=True, slots=True)
class VisionFrame:
    """One camera frame: anonymous own-colour robots, opponents and balls, in any order;
    ``own_ids`` the ids a vision system gave the own robots (one per entry of ``own``,
    None where it gave none), or empty: anonymous, the paper's case."""

    timestamp: float
    own: tuple[Pose, ...] = ()
    opponents: tuple[Pose, ...] = ()
    balls: tuple[BallDetection, ...] = ()
    frame_number: int = 0
    #: when the vision receiver took the frame in (Unix time, s; None before it did): the
    #: reference the pipeline's per-stage latencies are measured from
    t_received: float | None = None
    own_ids: tuple[int | None, ...] = ()

    def __post_init__(self) -> None:
        """Refuse non-finite numbers here, naming the field, before they reach a filter."""
        if self.own_ids and len(self.own_ids) != len(self.own):
            raise ValueError(f"own_ids has {len(self.own_ids)} entries for {len(self.own)} "
                             "own robots")
        if not math.isfinite(self.timestamp):
            raise ValueError(f"timestamp is not a finite number: {self.timestamp!r}")
        for name in ("own", "opponents", "balls"):
            for k, item in enumerate(getattr(self, name)):
                for axis in item.__slots__:
                    if not math.isfinite(getattr(item, axis)):
                        raise ValueError(f"{name}[{k}].{axis} is not a finite number")


class Visibility(StrEnum):
    """Whether a track took a measurement this frame."""

    SEEN = "seen"
    COASTING = "coasting"  # no measurement, predicted on
    LOST = "lost"  # no measurement for too long: its pose is not to be trusted


@dataclass(frozen=True, slots=True)
class RobotState:
    """A robot's estimate. ``predicted`` is the prediction for this frame as the filter made
    it, ``corrected`` the same after collision correction (the paper's MP and MC refer to
    them); ``collided`` says a collision was corrected this frame."""

    id: int
    pose: Pose
    velocity: Velocity
    visibility: Visibility
    collided: bool
    predicted: Pose
    corrected: Pose


@dataclass(frozen=True, slots=True)
class BallState:
    """The ball's estimate (m, m/s)."""

    x: float
    y: float
    vx: float
    vy: float
    seen: bool


@dataclass(frozen=True, slots=True)
class Ahead:
    """The own robots predicted to when the next command will act, ``horizon`` seconds
    after the frame's capture (latency compensation, ``mi20.runtime.compensation``)."""

    horizon: float
    own: tuple[RobotState, ...]


@dataclass(frozen=True, slots=True)
class WorldState:
    """The estimator's answer for one frame; own robots sorted by id."""

    timestamp: float
    frame_number: int
    own: tuple[RobotState, ...]
    opponents: tuple[RobotState, ...]
    ball: BallState | None
    contacts: int  # contacts the correction resolved this frame
    unmatched_own: int = 0
    t_received: float | None = None  # of the vision frame it answers
    budget_hit: bool = False  # the contact solver ran out of its budget this frame
    ahead: Ahead | None = None  # the own robots when the next command acts, if compensated
    #: where the correction's contacts touched this frame (m; at most 256 are kept)
    contact_points: tuple[tuple[float, float], ...] = ()

    def robot(self, robot_id: int) -> RobotState:
        """The own robot with this id."""
        for robot in self.own:
            if robot.id == robot_id:
                return robot
        raise KeyError(robot_id)
