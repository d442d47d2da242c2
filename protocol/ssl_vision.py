"""SSL-Vision's packets without I/O: an ``SSL_WrapperPacket`` (one per camera) in, mi20's
vision frames out, and back (for the simulated field's camera).

SSL-Vision speaks millimetres and radians, the field's centre the origin and x along its
length, as mi20 does in metres: this module converts at the edge. Cameras send one packet
each per capture; ``CameraMerger`` makes one frame per capture time of them all, fusing a
robot seen by two cameras in their overlap into one detection.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

from google.protobuf.message import DecodeError

from mi20.geometry import Pose
from mi20.protocol.messages import MAX_COORDINATE, MAX_ROBOTS, ProtocolError
from mi20.protocol.pb.ssl_vision_detection_pb2 import SSL_DetectionFrame
from mi20.protocol.pb.ssl_vision_wrapper_pb2 import SSL_WrapperPacket
from mi20.world import BallDetection, VisionFrame

MM = 1000.0  # millimetres per metre
#: The standard group and port of SSL-Vision's detection and geometry packets.
DEFAULT_GROUP, DEFAULT_PORT = "224.5.23.2", 10006
TEAMS = ("blue", "yellow")
#: The largest packet taken: a UDP datagram's payload.
MAX_PACKET = 65507
#: Balls kept per camera frame (the likeliest): what a vision message carries.
MAX_BALLS = 4


@dataclass(frozen=True, slots=True)
class Detection:
    """One robot as one camera saw it: metres and radians, with SSL-Vision's confidence
    and the robot id in the packet (None if it carried none)."""

    x: float
    y: float
    theta: float
    confidence: float
    robot_id: int | None = None


@dataclass(frozen=True, slots=True)
class CameraFrame:
    """One camera's detection frame, in metres and radians; times in seconds (Unix)."""

    camera_id: int
    frame_number: int
    t_capture: float
    t_sent: float
    blue: tuple[Detection, ...] = ()
    yellow: tuple[Detection, ...] = ()
    balls: tuple[tuple[float, float, float], ...] = ()  # (x, y, confidence)
    #: robots dropped because the packet gave them no orientation
    without_orientation: int = 0


@dataclass(frozen=True, slots=True)
class FieldSize:
    """The field's size from a geometry packet, metres."""

    length: float
    width: float
    goal_width: float
    goal_depth: float
    boundary_width: float


def decode(data: bytes) -> tuple[CameraFrame | None, FieldSize | None]:
    """A wrapper packet's detection frame and field size (either may be absent);
    ProtocolError, saying what is wrong, if the bytes are not one."""
    if len(data) > MAX_PACKET:
        raise ProtocolError("", f"{len(data)} bytes is more than a UDP datagram holds")
    packet = SSL_WrapperPacket()
    try:
        packet.ParseFromString(data)
    except (DecodeError, RuntimeWarning, ValueError) as exc:
        raise ProtocolError("", f"not an SSL_WrapperPacket: {exc}") from None
    if not packet.IsInitialized():  # proto2's required fields, which parsing leaves unchecked
        missing = ", ".join(packet.FindInitializationErrors())
        raise ProtocolError("", f"not an SSL_WrapperPacket: {missing} missing")
    frame = _camera_frame(packet.detection) if packet.HasField("detection") else None
    size = None
    if packet.HasField("geometry"):
        f = packet.geometry.field
        size = FieldSize(f.field_length / MM, f.field_width / MM, f.goal_width / MM,
                         f.goal_depth / MM, f.boundary_width / MM)
    return frame, size


def _finite(name: str, *values: float) -> None:
    """ProtocolError naming ``name`` unless every value is a finite number."""
    for value in values:
        if not math.isfinite(value):
            raise ProtocolError(name, f"not a finite number: {value!r}")


def _on_a_field(name: str, x: float, y: float) -> None:
    """ProtocolError unless (x, y) (m) lies within any field mi20's messages carry."""
    if not (abs(x) <= MAX_COORDINATE and abs(y) <= MAX_COORDINATE):
        raise ProtocolError(name, f"({x:.3g}, {y:.3g}) m is outside ±{MAX_COORDINATE:g} m")


def _camera_frame(detection: SSL_DetectionFrame) -> CameraFrame:
    """A detection frame checked and converted (mm to m); ProtocolError naming the field."""
    _finite("t_capture", detection.t_capture)
    _finite("t_sent", detection.t_sent)
    missing = 0
    teams = {}
    for team in TEAMS:
        robots = []
        listed = getattr(detection, f"robots_{team}")
        if len(listed) > MAX_ROBOTS:
            raise ProtocolError(f"robots_{team}", f"{len(listed)} robots: at most {MAX_ROBOTS}")
        for k, robot in enumerate(listed):
            _finite(f"robots_{team}[{k}]", robot.x, robot.y, robot.confidence)
            _on_a_field(f"robots_{team}[{k}]", robot.x / MM, robot.y / MM)
            if robot.HasField("robot_id") and robot.robot_id > 255:
                raise ProtocolError(f"robots_{team}[{k}].robot_id",
                                    f"{robot.robot_id} is not a radio id (0 to 255)")
            if not robot.HasField("orientation"):
                missing += 1  # a pose needs its heading: counted, not guessed
                continue
            _finite(f"robots_{team}[{k}].orientation", robot.orientation)
            robots.append(Detection(robot.x / MM, robot.y / MM, robot.orientation,
                                    robot.confidence,
                                    robot.robot_id if robot.HasField("robot_id") else None))
        teams[team] = tuple(robots)
    balls = []
    for k, ball in enumerate(detection.balls):
        _finite(f"balls[{k}]", ball.x, ball.y, ball.confidence)
        _on_a_field(f"balls[{k}]", ball.x / MM, ball.y / MM)
        balls.append((ball.x / MM, ball.y / MM, ball.confidence))
    balls = sorted(balls, key=lambda b: -b[2])[:MAX_BALLS]  # the likeliest, as many as a
    # vision message carries
    return CameraFrame(detection.camera_id, detection.frame_number, detection.t_capture,
                       detection.t_sent, teams["blue"], teams["yellow"], tuple(balls), missing)


def encode(frame: CameraFrame, source: int = 1) -> bytes:
    """A wrapper packet carrying ``frame`` (SSL_SOURCE_OTHER unless told otherwise)."""
    packet = SSL_WrapperPacket()
    out = packet.detection
    out.frame_number = frame.frame_number
    out.t_capture = frame.t_capture
    out.t_sent = frame.t_sent
    out.camera_id = frame.camera_id
    for team in TEAMS:
        for robot in getattr(frame, team):
            r = getattr(out, f"robots_{team}").add()
            r.confidence = robot.confidence
            r.x, r.y = robot.x * MM, robot.y * MM
            r.orientation = robot.theta
            r.pixel_x = r.pixel_y = 0.0
            if robot.robot_id is not None:
                r.robot_id = robot.robot_id
    for x, y, confidence in frame.balls:
        b = out.balls.add()
        b.confidence = confidence
        b.x, b.y = x * MM, y * MM
        b.pixel_x = b.pixel_y = 0.0
    packet.source = source
    return packet.SerializeToString()


def encode_geometry(size: FieldSize) -> bytes:
    """A wrapper packet carrying only the field's size (as SSL-Vision sends now and then)."""
    packet = SSL_WrapperPacket()
    f = packet.geometry.field
    f.field_length, f.field_width = round(size.length * MM), round(size.width * MM)
    f.goal_width, f.goal_depth = round(size.goal_width * MM), round(size.goal_depth * MM)
    f.boundary_width = round(size.boundary_width * MM)
    return packet.SerializeToString()


# --- several cameras, one frame -------------------------------------------------------------


def fuse(detections: Sequence[tuple[int, Detection]], radius: float,
         by_id: bool) -> list[Detection]:
    """One detection per robot from (camera, detection) pairs: detections from different
    cameras within ``radius`` (m) of each other (or, ``by_id``, with the same robot id) are
    the same robot, averaged with their confidences as weights (the heading as a mean of
    unit vectors). Two detections of one camera are two robots."""
    groups: list[tuple[set[int], list[Detection]]] = []
    for camera, detection in sorted(detections, key=lambda cd: -cd[1].confidence):
        for cameras, group in groups:
            head = group[0]
            if camera in cameras:
                continue
            same = (detection.robot_id == head.robot_id if by_id and head.robot_id is not None
                    else math.dist((detection.x, detection.y), (head.x, head.y)) <= radius)
            if same:
                group.append(detection)
                cameras.add(camera)
                break
        else:
            groups.append(({camera}, [detection]))
    return [_average(group) for _, group in groups]


def _average(group: list[Detection]) -> Detection:
    """One detection for a robot several cameras saw: confidence-weighted."""
    if len(group) == 1:
        return group[0]
    weights = [max(d.confidence, 1e-6) for d in group]
    total = sum(weights)
    x = sum(w * d.x for w, d in zip(weights, group, strict=True)) / total
    y = sum(w * d.y for w, d in zip(weights, group, strict=True)) / total
    theta = math.atan2(sum(w * math.sin(d.theta) for w, d in zip(weights, group, strict=True)),
                       sum(w * math.cos(d.theta) for w, d in zip(weights, group, strict=True)))
    return Detection(x, y, theta, max(d.confidence for d in group), group[0].robot_id)


@dataclass(slots=True)
class _Window:
    """The cameras' frames of one capture, as they come."""

    start: float
    frames: dict[int, CameraFrame] = field(default_factory=dict)


@dataclass(frozen=True, slots=True)
class MergeConfig:
    """``own``: the team colour that is ours; ``window`` (s): frames of different cameras
    captured within it are one capture; ``fuse_radius`` (m): two cameras' detections
    closer than it are one robot; ``by_id``: robots are told apart by the ids in the
    packets (identity ``vision``), else by place alone (``anonymous``)."""

    own: str = "blue"
    window: float = 0.008
    fuse_radius: float = 0.05
    by_id: bool = False
    min_confidence: float = 0.1
    forget_after: float = 0.5  # s: a camera silent this long is no longer waited for


class CameraMerger:
    """Per-camera frames in, one mi20 vision frame per capture out (``add``).

    A capture is complete once every camera seen so far has sent its frame of it, or when
    a frame of a later capture arrives (a camera that went quiet delays nothing for
    long). Frames of a capture already emitted come too late and are counted, not used.
    The merged frame's time is the capture's, its number the cameras' where they agree
    (always rising).
    """

    def __init__(self, settings: MergeConfig | None = None) -> None:
        self.settings = settings or MergeConfig()
        if self.settings.own not in TEAMS:
            raise ValueError(f"own must be one of {TEAMS}, not {self.settings.own!r}")
        self._heard: dict[int, float] = {}  # camera -> its latest capture time
        self.latest = -math.inf  # the latest capture time heard from any camera
        self._open: _Window | None = None
        self._last_emitted = -math.inf
        self._number = -1  # the last merged frame's number
        self.late = 0  # camera frames that came after their capture was emitted
        self.without_orientation = 0
        self.restarts = 0  # times the cameras' clock went back (or a bogus time came)

    def add(self, frame: CameraFrame) -> list[VisionFrame]:
        """Take one camera's frame; the captures it completes, oldest first. A frame more
        than ``forget_after`` older than the last capture emitted means the cameras' clock
        went back (SSL-Vision restarted, or a packet carried a bogus time before): the
        merger starts afresh, rather than calling every later frame late."""
        if frame.t_capture < self._last_emitted - self.settings.forget_after:
            self._open, self._last_emitted, self._heard = None, -math.inf, {}
            self.latest = -math.inf
            self.restarts += 1
        self._heard[frame.camera_id] = max(frame.t_capture,
                                           self._heard.get(frame.camera_id, -math.inf))
        self.latest = max(self.latest, frame.t_capture)
        self.without_orientation += frame.without_orientation
        if frame.t_capture <= self._last_emitted + self.settings.window / 2:
            self.late += 1
            return []
        out = []
        window = self._open
        if window is not None and (frame.t_capture - window.start > self.settings.window
                                   or frame.camera_id in window.frames):
            out.append(self._emit(window))  # a later capture began: this one is over
            window = None
        if window is None:
            window = self._open = _Window(frame.t_capture)
        window.frames[frame.camera_id] = frame
        if self.cameras(frame.t_capture) <= set(window.frames):
            out.append(self._emit(window))
        return out

    def cameras(self, now: float) -> set[int]:
        """The cameras waited for at capture time ``now``: those heard lately."""
        return {camera for camera, heard in self._heard.items()
                if now - heard <= self.settings.forget_after}

    def flush(self) -> list[VisionFrame]:
        """The capture still open, if any (at the end of a stream)."""
        return [self._emit(self._open)] if self._open is not None else []

    def _emit(self, window: _Window) -> VisionFrame:
        self._open = None
        frames = list(window.frames.values())
        t_capture = max(f.t_capture for f in frames)
        self._last_emitted = t_capture
        s = self.settings
        other = "yellow" if s.own == "blue" else "blue"

        def team(name: str) -> list[Detection]:
            seen = [(f.camera_id, d) for f in frames for d in getattr(f, name)
                    if d.confidence >= s.min_confidence]
            return fuse(seen, s.fuse_radius, s.by_id)

        balls = [(f.camera_id, Detection(x, y, 0.0, c)) for f in frames for x, y, c in f.balls
                 if c >= s.min_confidence]
        fused_balls = fuse(balls, s.fuse_radius, by_id=False)
        # the cameras' own number where they agree (the simulated field's do), kept rising
        self._number = max(self._number + 1, max(f.frame_number for f in frames))
        ours = team(s.own)
        ids = tuple(d.robot_id for d in ours) if s.by_id else ()
        return VisionFrame(t_capture, tuple(Pose(d.x, d.y, d.theta) for d in ours),
                           tuple(Pose(d.x, d.y, d.theta) for d in team(other)),
                           tuple(BallDetection(b.x, b.y) for b in fused_balls), self._number,
                           own_ids=ids if any(i is not None for i in ids) else ())


def split_into_cameras(frame: VisionFrame, own: str, cameras: int, overlap: float,
                       length: float, t_sent: float, confidence: float = 0.9,
                       ids: Iterable[int | None] | None = None) -> list[CameraFrame]:
    """A whole-field frame as ``cameras`` cameras side by side along x would see it, each
    covering its strip plus ``overlap`` (m) into its neighbours' (so a robot near a seam is
    seen twice): how the simulated field speaks SSL-Vision."""
    if own not in TEAMS:
        raise ValueError(f"own must be one of {TEAMS}, not {own!r}")
    other = "yellow" if own == "blue" else "blue"
    strip = length / cameras
    ids = list(ids) if ids is not None else [None] * len(frame.own)
    out = []
    for camera in range(cameras):
        low = -length / 2 + camera * strip - (overlap if camera > 0 else math.inf)
        high = -length / 2 + (camera + 1) * strip + (overlap if camera < cameras - 1
                                                     else math.inf)

        def inside(x: float, low: float = low, high: float = high) -> bool:
            return low <= x < high

        teams = {
            own: tuple(Detection(p.x, p.y, p.theta, confidence, i)
                       for p, i in zip(frame.own, ids, strict=True) if inside(p.x)),
            other: tuple(Detection(p.x, p.y, p.theta, confidence) for p in frame.opponents
                         if inside(p.x)),
        }
        out.append(CameraFrame(camera, frame.frame_number, frame.timestamp, t_sent,
                               teams["blue"], teams["yellow"],
                               tuple((b.x, b.y, confidence) for b in frame.balls
                                     if inside(b.x))))
    return out
