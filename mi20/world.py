"""What goes into the estimator (a vision frame) and what comes out (the world state), as
``docs/design/estimator.md`` section 1 has them; and a camera's health, as the vision
receiver reports it (``mi20.runtime.camera_health``)."""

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
    """One camera frame: anonymous own-colour robots, opponents and balls, in any order.

    Attributes
    ----------
    timestamp : float
        When the picture was taken (s).
    own, opponents : tuple of Pose
        The robots seen of each colour.
    balls : tuple of BallDetection
        The balls seen.
    frame_number : int
        The camera's count of its frames.
    t_received : float or None
        When the vision receiver took the frame in (Unix time, s; None before it did): the
        reference the pipeline's per-stage latencies are measured from.
    own_ids : tuple of int or None
        The ids a vision system gave the own robots (one per entry of ``own``, None where it
        gave none), or empty: anonymous, the paper's case.
    """

    timestamp: float
    own: tuple[Pose, ...] = ()
    opponents: tuple[Pose, ...] = ()
    balls: tuple[BallDetection, ...] = ()
    frame_number: int = 0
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
    """A robot's estimate for one frame.

    ``predicted`` is the prediction for this frame as the filter made it, ``corrected`` the
    same after collision correction (the paper's MP and MC refer to them; the loop of
    ``docs/design/estimator.md`` section 2); ``collided`` says a collision was corrected
    this frame.
    """

    id: int
    pose: Pose
    velocity: Velocity
    visibility: Visibility
    collided: bool
    predicted: Pose
    corrected: Pose


class BallVisibility(StrEnum):
    """Whether the ball was seen this frame, and if not, why it may be missing."""

    SEEN = "seen"
    OCCLUDED = "occluded"  # not seen, but it can be hidden beside or under a robot
    COASTING = "coasting"  # not seen, out in the open: predicted on
    LOST = "lost"  # not seen for too long: found again by the first plausible detection


@dataclass(frozen=True, slots=True)
class RobotRef:
    """A robot on the field: an own robot by its id, or an opponent by its track id."""

    team: str  # "own" or "opponent"
    id: int

    def __post_init__(self) -> None:
        if self.team not in ("own", "opponent"):
            raise ValueError(f"team must be 'own' or 'opponent', not {self.team!r}")


@dataclass(frozen=True, slots=True)
class BallState:
    """The ball's estimate (m, m/s), how it was seen, and, while occluded, the robot
    hiding it."""

    x: float
    y: float
    vx: float
    vy: float
    visibility: BallVisibility = BallVisibility.SEEN
    hidden_by: RobotRef | None = None

    @property
    def seen(self) -> bool:
        """Whether a detection updated it this frame."""
        return self.visibility is BallVisibility.SEEN


@dataclass(frozen=True, slots=True)
class Kick:
    """A kick: the ball's velocity changed at a robot beyond what rolling, the walls and
    the contact model explain. Where and when it started (m, s on the frame clock), the
    velocity it left with (m/s), and where and when it is predicted to stop rolling."""

    robot: RobotRef | None  # the kicker, None if no robot was near enough to name
    t: float
    x: float
    y: float
    vx: float
    vy: float
    stop_t: float
    stop_x: float
    stop_y: float


@dataclass(frozen=True, slots=True)
class Ahead:
    """The own robots predicted to when the next command will act, ``horizon`` seconds
    after the frame's capture (latency compensation, ``mi20.runtime.compensation``)."""

    horizon: float
    own: tuple[RobotState, ...]


@dataclass(frozen=True, slots=True)
class WorldState:
    """The estimator's answer for one frame.

    Attributes
    ----------
    timestamp : float
        The vision frame's (s).
    frame_number : int
        The vision frame's.
    own : tuple of RobotState
        The own robots, sorted by id.
    opponents : tuple of RobotState
        The opponents' tracks.
    ball : BallState or None
        The ball, None before it was ever seen.
    contacts : int
        Contacts the correction resolved this frame.
    unmatched_own : int
        Own-colour detections no own robot took.
    t_received : float or None
        When the vision frame it answers was received (Unix time, s).
    budget_hit : bool
        Whether the contact solver ran out of its budget this frame.
    ahead : Ahead or None
        The own robots when the next command acts, if latency is compensated.
    contact_points : tuple of (float, float)
        Where the correction's contacts touched this frame (m; at most 256 are kept).
    in_doubt : tuple of int
        Own robots whose ids are in doubt (sorted): all were lost and came back without a
        frame that met the start rule, until they are re-identified.
    possession : RobotRef or None
        The robot whose front holds the ball, if one does.
    kicks : tuple of Kick
        The kicks detected on this frame.
    """

    timestamp: float
    frame_number: int
    own: tuple[RobotState, ...]
    opponents: tuple[RobotState, ...]
    ball: BallState | None
    contacts: int
    unmatched_own: int = 0
    t_received: float | None = None
    budget_hit: bool = False
    ahead: Ahead | None = None
    contact_points: tuple[tuple[float, float], ...] = ()
    in_doubt: tuple[int, ...] = ()
    possession: RobotRef | None = None
    kicks: tuple[Kick, ...] = ()

    def robot(self, robot_id: int) -> RobotState:
        """The own robot with this id."""
        for robot in self.own:
            if robot.id == robot_id:
                return robot
        raise KeyError(robot_id)


#: The problems a camera is flagged for, and what each means (the status's words).
PROBLEMS = {
    "offset": "calibration offset against the cameras it overlaps",
    "overlap": "disagrees with a camera it overlaps, and which of the two is off is unknown",
    "rate": "frame rate below its nominal rate",
    "lag": "latency (t_sent - t_capture) above the other cameras'",
    "clock": "clock offset against the other cameras",
    "drift": "clock drifting against the other cameras",
    "drops": "frames missing (gaps in its frame numbers)",
    "late": "frames arriving after their capture was merged",
}


@dataclass(frozen=True, slots=True)
class CameraStatus:
    """One camera's health now. Rates in frames/s, times in s, offsets in m; None where
    not measured yet (too few frames, no overlap, no receipt times)."""

    camera: int
    rate: float | None
    nominal: float | None
    jitter: float | None  # standard deviation of the intervals between its captures
    latency: float | None  # median t_sent - t_capture
    dropped: int
    late: int
    offset: tuple[float, float] | None  # its calibration offset, median of the overlaps
    spread: float | None  # the overlaps' median absolute deviation
    clock_offset: float | None  # against the other cameras' clocks
    drift: float | None  # s/s, likewise
    problems: tuple[str, ...] = ()

    @property
    def flagged(self) -> bool:
        return bool(self.problems)
