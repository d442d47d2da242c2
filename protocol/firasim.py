"""FIRASim's packets (the VSS league's simulator) without I/O: its ``Environment`` frames
in as mi20 vision frames, mi20's wheel commands out as its ``Packet``, and both the other
way round for the simulated field and for tests' fake FIRASim.

FIRASim speaks metres and radians, the field's centre the origin, as mi20 does; its wheel
speeds are the wheels' angular speeds (rad/s), so commands convert with the wheel radius.
Its robots are numbered from 0, mi20's from 1 (``ID_OFFSET``). ``FiraFrame`` keeps
FIRASim's numbers; ``to_vision`` and the commands speak mi20's.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

from google.protobuf.message import DecodeError, Message

from mi20.geometry import Pose
from mi20.protocol.messages import MAX_COORDINATE, MAX_ROBOTS, MAX_SPEED, ProtocolError
from mi20.protocol.pb.firasim_packet_pb2 import Environment, Packet
from mi20.world import BallDetection, VisionFrame

#: FIRASim's standard vision group and port, and the port it takes commands on.
VISION_GROUP, VISION_PORT, COMMAND_PORT = "224.0.0.1", 10002, 20011
#: The wheel radius (m) of FIRASim's default team (its config/Parsian.ini), unless told
#: otherwise.
WHEEL_RADIUS = 0.02
#: FIRASim numbers a team's robots from 0, mi20's radio ids start at 1: mi20's robot n is
#: FIRASim's robot n - ID_OFFSET, in frames and in commands.
ID_OFFSET = 1
TEAMS = ("blue", "yellow")
MAX_PACKET = 65507


@dataclass(frozen=True, slots=True)
class FiraFrame:
    """One FIRASim frame: its step (FIRASim's simulated time, ms), each team's robots
    (FIRASim's id, from 0, and pose) and the ball."""

    step: int
    blue: tuple[tuple[int, Pose], ...] = ()
    yellow: tuple[tuple[int, Pose], ...] = ()
    ball: tuple[float, float] | None = None


def _parse(message: Message, data: bytes, name: str) -> Message:
    """``message`` parsed from ``data``; ProtocolError naming ``name`` if it is not one."""
    if len(data) > MAX_PACKET:
        raise ProtocolError("", f"{len(data)} bytes is more than a UDP datagram holds")
    try:
        message.ParseFromString(data)
    except (DecodeError, ValueError) as exc:
        raise ProtocolError("", f"not a FIRASim {name}: {exc}") from None
    return message


def _finite(path: str, *values: float) -> None:
    """ProtocolError naming ``path`` unless every value is a finite number."""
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
        listed = getattr(env.frame, f"robots_{team}")
        if len(listed) > MAX_ROBOTS:
            raise ProtocolError(f"frame.robots_{team}",
                                f"{len(listed)} robots: at most {MAX_ROBOTS}")
        for k, robot in enumerate(listed):
            _finite(f"frame.robots_{team}[{k}]", robot.x, robot.y, robot.orientation)
            if not (abs(robot.x) <= MAX_COORDINATE and abs(robot.y) <= MAX_COORDINATE):
                raise ProtocolError(f"frame.robots_{team}[{k}]",
                                    f"outside ±{MAX_COORDINATE:g} m")
            if robot.robot_id + ID_OFFSET > 255:
                raise ProtocolError(f"frame.robots_{team}[{k}].robot_id",
                                    f"{robot.robot_id} makes no radio id (0 to 254)")
            robots.append((robot.robot_id, Pose(robot.x, robot.y, robot.orientation)))
        teams[team] = tuple(robots)
    ball = None
    if env.frame.HasField("ball"):
        _finite("frame.ball", env.frame.ball.x, env.frame.ball.y)
        if not (abs(env.frame.ball.x) <= MAX_COORDINATE
                and abs(env.frame.ball.y) <= MAX_COORDINATE):
            raise ProtocolError("frame.ball", f"outside ±{MAX_COORDINATE:g} m")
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
                       own_ids=tuple(i + ID_OFFSET for i, _ in ours) if with_ids else ())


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
    """A ``Packet`` commanding these robots (mi20's ids, from 1): (left, right) wheel
    speeds in m/s, sent as FIRASim's wheel angular speeds (rad/s) to its robots from 0."""
    packet = Packet()
    for robot_id, (left, right) in sorted(commands.items()):
        if robot_id < ID_OFFSET:
            raise ValueError(f"robot {robot_id} has no FIRASim robot (mi20's ids start at "
                             f"{ID_OFFSET})")
        command = packet.cmd.robot_commands.add()
        command.id = robot_id - ID_OFFSET
        command.yellowteam = yellow
        command.wheel_left = left / wheel_radius
        command.wheel_right = right / wheel_radius
    return packet.SerializeToString()


def decode_commands(data: bytes, yellow: bool,
                    wheel_radius: float = WHEEL_RADIUS) -> dict[int, tuple[float, float]]:
    """One team's wheel speeds (m/s) by mi20's ids from a ``Packet`` (the other team's
    are left out); ProtocolError if the bytes are not one or a speed is out of range."""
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
        out[command.id + ID_OFFSET] = (left, right)
    return out
