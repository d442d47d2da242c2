"""mi20's world state as the SSL tracker protocol's ``TrackerWrapperPacket``, without I/O,
so that AIs and tools written for SSL trackers read mi20's estimate. Own robots carry the
estimator's ids in the own team's colour, opponents their stable track ids in the other.
Units are the protocol's own: metres, radians, seconds."""

from __future__ import annotations

import uuid as uuid_module
from dataclasses import dataclass

from google.protobuf.message import DecodeError

from mi20.protocol.messages import ProtocolError
from mi20.protocol.pb.ssl_vision_detection_tracked_pb2 import (
    CAPABILITY_DETECT_KICKED_BALLS,
    TEAM_COLOR_BLUE,
    TEAM_COLOR_YELLOW,
)
from mi20.protocol.pb.ssl_vision_wrapper_tracked_pb2 import TrackerWrapperPacket
from mi20.world import BallVisibility, Kick, RobotState, Visibility, WorldState

#: The standard group and port of tracker packets.
DEFAULT_GROUP, DEFAULT_PORT = "224.5.23.2", 10010
SOURCE_NAME = "mi20"
COLOURS = {"blue": TEAM_COLOR_BLUE, "yellow": TEAM_COLOR_YELLOW}
#: How visible a track is, as the protocol's 0 (not seen) to 1 (seen).
VISIBILITY = {Visibility.SEEN: 1.0, Visibility.COASTING: 0.5, Visibility.LOST: 0.0}
#: The ball's: seen 1; not seen but predicted (hidden beside a robot, or out in the open)
#: 0.5; lost 0.
BALL_VISIBILITY = {BallVisibility.SEEN: 1.0, BallVisibility.OCCLUDED: 0.5,
                   BallVisibility.COASTING: 0.5, BallVisibility.LOST: 0.0}
#: What mi20's tracker does of what the protocol names: kicked balls, not flying balls nor
#: several balls.
CAPABILITIES = (CAPABILITY_DETECT_KICKED_BALLS,)


@dataclass(frozen=True, slots=True)
class TrackerSource:
    """Who publishes: a UUID kept while the source runs, our team's colour, and the time
    (s) to add to the estimator's timestamps to make them Unix time."""

    uuid: str
    own: str = "blue"
    clock_offset: float = 0.0

    @classmethod
    def new(cls, own: str = "blue", clock_offset: float = 0.0) -> TrackerSource:
        if own not in COLOURS:
            raise ValueError(f"own must be one of {tuple(COLOURS)}, not {own!r}")
        return cls(str(uuid_module.uuid4()), own, clock_offset)


def encode(world: WorldState, source: TrackerSource, captured: float | None = None,
           kicked: Kick | None = None) -> bytes:
    """The world state as one tracker packet, stamped ``captured`` (Unix time of the
    frame's capture, s) if given, else its timestamp plus the source's clock offset.

    ``kicked``: the kick the ball still rolls from (``KickDetector.rolling``), as the
    packet's ``kicked_ball``, its times on the packet's clock (Unix time). The protocol has
    no place for who holds the ball: possession is not sent."""
    packet = TrackerWrapperPacket()
    packet.uuid = source.uuid
    packet.source_name = SOURCE_NAME
    frame = packet.tracked_frame
    frame.frame_number = world.frame_number
    frame.timestamp = (captured if captured is not None
                       else world.timestamp + source.clock_offset)
    frame.capabilities.extend(CAPABILITIES)
    other = "yellow" if source.own == "blue" else "blue"
    for robots, colour in ((world.own, source.own), (world.opponents, other)):
        for robot in robots:
            _robot(frame.robots.add(), robot, COLOURS[colour])
    if world.ball is not None:
        ball = frame.balls.add()
        ball.pos.x, ball.pos.y, ball.pos.z = world.ball.x, world.ball.y, 0.0
        ball.vel.x, ball.vel.y, ball.vel.z = world.ball.vx, world.ball.vy, 0.0
        ball.visibility = BALL_VISIBILITY[world.ball.visibility]
    if kicked is not None:
        _kicked(frame.kicked_ball, kicked, frame.timestamp - world.timestamp, source)
    return packet.SerializeToString()


def _kicked(out, kick: Kick, offset: float, source: TrackerSource) -> None:
    """A kick as the protocol's ``KickedBall``: where and when it started, the velocity it
    left with, where and when it stops; its kicker in its team's colour, if one was near."""
    out.pos.x, out.pos.y = kick.x, kick.y
    out.vel.x, out.vel.y, out.vel.z = kick.vx, kick.vy, 0.0
    out.start_timestamp = kick.t + offset
    out.stop_timestamp = kick.stop_t + offset
    out.stop_pos.x, out.stop_pos.y = kick.stop_x, kick.stop_y
    if kick.robot is not None:
        other = "yellow" if source.own == "blue" else "blue"
        out.robot_id.id = kick.robot.id
        out.robot_id.team_color = COLOURS[source.own if kick.robot.team == "own" else other]


def _robot(out, robot: RobotState, colour: int) -> None:
    out.robot_id.id = robot.id
    out.robot_id.team_color = colour
    out.pos.x, out.pos.y = robot.pose.x, robot.pose.y
    out.orientation = robot.pose.theta
    out.vel.x, out.vel.y = robot.velocity.vx, robot.velocity.vy
    out.vel_angular = robot.velocity.omega
    out.visibility = VISIBILITY[robot.visibility]


def decode(data: bytes) -> TrackerWrapperPacket:
    """A tracker packet (for clients and tests); ProtocolError if the bytes are not one."""
    packet = TrackerWrapperPacket()
    try:
        packet.ParseFromString(data)
    except DecodeError as exc:
        raise ProtocolError("", f"not a TrackerWrapperPacket: {exc}") from None
    if not packet.IsInitialized():
        missing = ", ".join(packet.FindInitializationErrors())
        raise ProtocolError("", f"not a TrackerWrapperPacket: {missing} missing")
    return packet
