"""FIRASim's packets (the VSS league's simulator) without I/O: its ``Environment`` frames
in as mi20 vision frames, mi20's wheel commands out as its ``Packet``, and both the other
way round for the simulated field and for tests' fake FIRASim.

FIRASim speaks metres and radians, the field's centre the origin, as mi20 does; its wheel
speeds are the wheels' angular speeds (rad/s), so commands convert with the wheel radius.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

from google.protobuf.message import DecodeError

from mi20.geometry import Pose
from mi20.protocol.messages import MAX_SPEED, ProtocolError
from mi20.protocol.pb.firasim_packet_pb2 import Environment, Packet
from mi20.world import BallDetection, VisionFrame

#: FIRASim's standard vision group and port, and the port it takes commands on.
VISION_GROUP, VISION_PORT, COMMAND_PORT = "224.0.0.1", 10002, 20011
#: The VSS robots' wheel radius (m) FIRASim simulates, unless told otherwise.
WHEEL_RADIUS = 0.026
TEAMS = ("blue", "yellow")
MAX_PACKET = 65507


@dataclass(frozen=True, slots=True)
class FiraFrame:
    """One FIRASim frame: its step number, each team's robots (id, pose) and the ball."""

    step: int
    blue: tuple[tuple[int, Pose], ...] = ()
    yellow: tuple[tuple[int, Pose], ...] = ()
    ball: tuple[float, float] | None = None


def _parse(message, data: bytes, name: str):
    if len(data) > MAX_PACKET:
        raise ProtocolError("", f"{len(data)} bytes is more than a UDP datagram holds")
    try:
        message.ParseFromString(data)
    except (DecodeError, ValueError) as exc:
        raise ProtocolError("", f"not a FIRASim {name}: {exc}") from None
    return message


def _finite(path: str, *values: float) -> None:
    for value in values:
        if not math.isfinite(value):
            raise ProtocolError(path, f"not a finite number: {value!r}")


def decode_environment(data: bytes) -> FiraFrame:
    """A FIRASim ``Environment``'s frame; ProtocolError, saying what is wrong, if the bytes
    are not one or carry no frame."""
    env = _parse(Environment(), data, "Environment")
    if not env.HasField("frame"):
        raise ProtocolError("frame", "missing: an Environment without a frame")
    teams = {}
    for team in TEAMS:
        robots = []
        for k, robot in enumerate(getattr(env.frame, f"robots_{team}")):
            _finite(f"frame.robots_{team}[{k}]", robot.x, robot.y, robot.orientation)
            robots.append((robot.robot_id, Pose(robot.x, robot.y, robot.orientation)))
        teams[team] = tuple(robots)
    ball = None
    if env.frame.HasField("ball"):
        _finite("frame.ball", env.frame.ball.x, env.frame.ball.y)
        ball = (env.frame.ball.x, env.frame.ball.y)
    return FiraFrame(env.step, teams["blue"], teams["yellow"], ball)


def to_vision(frame: FiraFrame, own: str, timestamp: float,
              with_ids: bool = False) -> VisionFrame:
    """The frame as mi20's camera frame: our colour's robots anonymous (their ids dropped:
    identical robots) unless ``with_ids``, the other team's as opponents, at ``timestamp``
    (s)."""
    other = "yellow" if own == "blue" else "blue"
    balls = (BallDetection(*frame.ball),) if frame.ball is not None else ()
    ours = getattr(frame, own)
    return VisionFrame(timestamp, tuple(p for _, p in ours),
                       tuple(p for _, p in getattr(frame, other)), balls, frame.step,
                       own_ids=tuple(i for i, _ in ours) if with_ids else ())


def encode_environment(frame: FiraFrame) -> bytes:
    """An ``Environment`` carrying ``frame`` (the simulated field speaking FIRASim)."""
    env = Environment()
    env.step = frame.step
    for team in TEAMS:
        for robot_id, pose in getattr(frame, team):
            robot = getattr(env.frame, f"robots_{team}").add()
            robot.robot_id = robot_id
            robot.x, robot.y, robot.orientation = pose.x, pose.y, pose.theta
    if frame.ball is not None:
        env.frame.ball.x, env.frame.ball.y = frame.ball
    return env.SerializeToString()


def encode_commands(commands: Mapping[int, tuple[float, float]], yellow: bool,
                    wheel_radius: float = WHEEL_RADIUS) -> bytes:
    """A ``Packet`` commanding these robots: (left, right) wheel speeds in m/s, sent as
    FIRASim's wheel angular speeds (rad/s)."""
    packet = Packet()
    for robot_id, (left, right) in sorted(commands.items()):
        command = packet.cmd.robot_commands.add()
        command.id = robot_id
        command.yellowteam = yellow
        command.wheel_left = left / wheel_radius
        command.wheel_right = right / wheel_radius
    return packet.SerializeToString()


def decode_commands(data: bytes, yellow: bool,
                    wheel_radius: float = WHEEL_RADIUS) -> dict[int, tuple[float, float]]:
    """One team's wheel speeds (m/s) from a ``Packet`` (the other team's are left out);
    ProtocolError if the bytes are not one or a speed is out of range."""
    packet = _parse(Packet(), data, "Packet")
    out = {}
    for k, command in enumerate(packet.cmd.robot_commands):
        if command.yellowteam != yellow:
            continue
        path = f"cmd.robot_commands[{k}]"
        _finite(path, command.wheel_left, command.wheel_right)
        left, right = command.wheel_left * wheel_radius, command.wheel_right * wheel_radius
        if max(abs(left), abs(right)) > MAX_SPEED:
            raise ProtocolError(path, f"a wheel speed over {MAX_SPEED} m/s")
        out[command.id] = (left, right)
    return out
