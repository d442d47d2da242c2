"""SSL-Vision's packets without I/O: an ``SSL_WrapperPacket`` (one per camera) in, mi20's
camera frames out, and back (for the simulated field's camera).

SSL-Vision speaks millimetres and radians, the field's centre the origin and x along its
length, as mi20 does in metres: this module converts at the edge. Cameras send one packet
each per capture; ``CameraMerger`` (``mi20.runtime.merge``, re-exported here) makes one
frame per capture time of them all, fusing a robot seen by two cameras in their overlap
into one detection.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from google.protobuf.message import DecodeError

from mi20.protocol.messages import MAX_COORDINATE, MAX_ROBOTS, ProtocolError
from mi20.protocol.pb.ssl_vision_detection_pb2 import SSL_DetectionFrame
from mi20.protocol.pb.ssl_vision_wrapper_pb2 import SSL_WrapperPacket
from mi20.runtime.merge import (  # noqa: F401  (the merge's names, where they were)
    TEAMS,
    CameraFrame,
    CameraMerger,
    Detection,
    MergeConfig,
    fuse,
    split_into_cameras,
)

MM = 1000.0  # millimetres per metre
#: The standard group and port of SSL-Vision's detection and geometry packets.
DEFAULT_GROUP, DEFAULT_PORT = "224.5.23.2", 10006
#: The largest packet taken: a UDP datagram's payload.
MAX_PACKET = 65507
#: Balls kept per camera frame (the likeliest): what a vision message carries.
MAX_BALLS = 4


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
