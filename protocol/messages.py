"""Wire messages between the mi20 modules: msgpack maps, checked field by field (PROTOCOL.md).

Every message is one msgpack map with ``type`` and ``version``. Field names follow the
RoboCup SSL tracker protocol where one exists (``frame_number``, ``timestamp``, ``robot_id``
as ``id``, ``pos``, ``orientation``, ``vel``, ``vel_angular``, ``visibility``); robots travel
as lists of maps with an ``id`` field, never as int-keyed maps. Units are SI. Decoding never
trusts its input: a message that is too large, not msgpack, of an unknown type or version, or
with a missing, extra, mistyped, non-finite or out-of-range field raises ProtocolError naming
the field. No I/O here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import msgpack

from mi20.geometry import Pose, Velocity
from mi20.world import (
    PROBLEMS,
    Ahead,
    BallDetection,
    BallState,
    BallVisibility,
    CameraStatus,
    Kick,
    RobotRef,
    RobotState,
    Visibility,
    VisionFrame,
    WorldState,
)

VERSION = 1
#: Hard limit on one encoded message (bytes); the transport enforces it as well.
MAX_MESSAGE = 64 * 1024
ROLES = ("camera", "vision", "estimator", "decision", "rf", "sim")
#: Coordinates beyond this (m) are no field's.
MAX_COORDINATE = 10.0
MAX_SPEED = 20.0
MAX_ROBOTS = 32
#: Contact points a world state may carry (the estimator keeps at most 256 a frame).
MAX_CONTACT_POINTS = 256


class ProtocolError(ValueError):
    """A message that cannot be accepted; ``field`` is the dotted path of the culprit."""

    def __init__(self, field: str, message: str) -> None:
        super().__init__(f"{field}: {message}" if field else message)
        self.field = field


@dataclass(frozen=True, slots=True)
class Hello:
    role: str
    name: str


@dataclass(frozen=True, slots=True)
class Heartbeat:
    timestamp: float


@dataclass(frozen=True, slots=True)
class Error:
    code: str
    detail: str


@dataclass(frozen=True, slots=True)
class WheelsMessage:
    """Wheel velocity commands (m/s) for own robots, sent at ``timestamp`` (s)."""

    timestamp: float
    commands: tuple[tuple[int, float, float], ...]  # (id, left, right)
    t_received: float | None = None  # of the vision frame the commands answer


@dataclass(frozen=True, slots=True)
class Reidentify:
    """Asks the estimator to fix its ids: swap two (``swap``), or start the given ids
    afresh at these poses (``poses``); exactly one of the two. The next world state shows
    the change."""

    swap: tuple[int, int] | None = None
    poses: tuple[tuple[int, Pose], ...] = ()
    #: every tracked robot afresh from the latest frame's detections by the start rule
    by_rule: bool = False

    def __post_init__(self) -> None:
        if (self.swap is not None) + bool(self.poses) + self.by_rule != 1:
            raise ValueError("a re-identification swaps two ids, sets poses, or applies the "
                             "start rule: exactly one of the three")


@dataclass(frozen=True, slots=True)
class Reidentified:
    """The estimator's answer to ``Reidentify``: what it did, as of which frame."""

    frame_number: int
    detail: str


@dataclass(frozen=True, slots=True)
class CameraReport:
    """The vision receiver's cameras' health at ``timestamp`` (s, Unix): sent on the
    vision link now and then, beside the frames."""

    timestamp: float
    cameras: tuple[CameraStatus, ...]


Message = (Hello | Heartbeat | Error | VisionFrame | WorldState | WheelsMessage | Reidentify
           | Reidentified | CameraReport)
#: A camera's measured figures, on the wire only once measured (``CameraStatus``).
_CAMERA_FIGURES = ("rate", "nominal", "jitter", "latency", "spread", "clock_offset", "drift")
MAX_CAMERAS = 16


# -- encoding ----------------------------------------------------------------------------
def _pose(p: Pose) -> dict:
    return {"pos": [p.x, p.y], "orientation": p.theta}


def to_wire(message: Message) -> dict:
    """The message as the plain map that goes on the wire."""
    wire = _to_wire(message)
    received = getattr(message, "t_received", None)
    if received is not None:
        wire["t_received"] = received
    return wire


def _to_wire(message: Message) -> dict:
    head = {"version": VERSION}
    if isinstance(message, Hello):
        return {"type": "hello", **head, "role": message.role, "name": message.name}
    if isinstance(message, Heartbeat):
        return {"type": "heartbeat", **head, "timestamp": message.timestamp}
    if isinstance(message, Error):
        return {"type": "error", **head, "code": message.code, "detail": message.detail}
    if isinstance(message, WheelsMessage):
        return {"type": "wheels", **head, "timestamp": message.timestamp,
                "commands": [{"id": i, "left": left, "right": right}
                             for i, left, right in message.commands]}
    if isinstance(message, Reidentify):
        if message.swap is not None:
            return {"type": "reidentify", **head, "swap": list(message.swap)}
        if message.by_rule:
            return {"type": "reidentify", **head, "by_rule": True}
        return {"type": "reidentify", **head,
                "set": [{"id": i, **_pose(p)} for i, p in message.poses]}
    if isinstance(message, Reidentified):
        return {"type": "reidentified", **head, "frame_number": message.frame_number,
                "detail": message.detail}
    if isinstance(message, CameraReport):
        return {"type": "cameras", **head, "timestamp": message.timestamp,
                "cameras": [_camera_to_wire(c) for c in message.cameras]}
    if isinstance(message, VisionFrame):
        return {"type": "vision", **head, "frame_number": message.frame_number,
                "timestamp": message.timestamp,
                "own": ([_pose(p) for p in message.own] if not message.own_ids else
                        [_pose(p) if i is None else {"id": i, **_pose(p)}
                         for p, i in zip(message.own, message.own_ids, strict=True)]),
                "opponents": [_pose(p) for p in message.opponents],
                "balls": [{"pos": [b.x, b.y]} for b in message.balls]}
    if isinstance(message, WorldState):
        robot = _robot_to_wire
        ball = None
        if message.ball is not None:
            b = message.ball
            ball = {"pos": [b.x, b.y], "vel": [b.vx, b.vy], "visibility": b.visibility.value}
            if b.hidden_by is not None:
                ball["hidden_by"] = _ref_to_wire(b.hidden_by)
        wire = {"type": "world", **head, "frame_number": message.frame_number,
                "timestamp": message.timestamp,
                "robots": [robot(r, "own") for r in message.own]
                + [robot(r, "opponent") for r in message.opponents],
                "ball": ball}
        if message.contacts:  # what the correction did this frame, when it did anything
            wire["contacts"] = message.contacts
        if message.contact_points:
            wire["contact_points"] = [list(p) for p in message.contact_points]
        if message.budget_hit:
            wire["budget_hit"] = True
        if message.in_doubt:  # own robots whose ids are in doubt, when any are
            wire["in_doubt"] = list(message.in_doubt)
        if message.ahead is not None:  # latency compensation's prediction, when asked for
            wire["ahead"] = {"horizon": message.ahead.horizon,
                             "robots": [robot(r, "own") for r in message.ahead.own]}
        if message.possession is not None:  # the robot holding the ball, when one does
            wire["possession"] = _ref_to_wire(message.possession)
        if message.kicks:  # the kicks detected on this frame, when any were
            wire["kicks"] = [_kick_to_wire(k) for k in message.kicks]
        return wire
    raise TypeError(f"not a protocol message: {type(message).__name__}")


_VISIBILITY_TEXT = {v: v.value for v in Visibility}


def _camera_to_wire(c: CameraStatus) -> dict:
    wire = {"camera": c.camera, "dropped": c.dropped, "late": c.late,
            "problems": list(c.problems)}
    for name in _CAMERA_FIGURES:
        if getattr(c, name) is not None:
            wire[name] = getattr(c, name)
    if c.offset is not None:
        wire["offset"] = list(c.offset)
    return wire


def _robot_to_wire(r: RobotState, team: str) -> dict:
    """One robot of a world state as its map (built in one literal: ten or more a frame)."""
    pose, velocity = r.pose, r.velocity
    wire = {"id": r.id, "team": team, "pos": [pose.x, pose.y], "orientation": pose.theta,
            "vel": [velocity.vx, velocity.vy], "vel_angular": velocity.omega,
            "visibility": _VISIBILITY_TEXT[r.visibility], "collided": r.collided}
    if r.collided:  # the paper's MP and MC: the prediction before and after
        wire["predicted"] = _pose(r.predicted)
        wire["corrected"] = _pose(r.corrected)
    return wire


def encode(message: Message) -> bytes:
    """The message's msgpack bytes (floats as float64, so encoding is exact)."""
    data = msgpack.packb(to_wire(message), use_bin_type=True, use_single_float=False)
    if len(data) > MAX_MESSAGE:
        raise ProtocolError("", f"message of {len(data)} bytes is over {MAX_MESSAGE}")
    return data


# -- decoding ----------------------------------------------------------------------------
def decode(data: bytes) -> Message:
    """Check and decode one message; ProtocolError names what is wrong."""
    if len(data) > MAX_MESSAGE:
        raise ProtocolError("", f"message of {len(data)} bytes is over {MAX_MESSAGE}")
    try:
        raw = msgpack.unpackb(data, raw=False, strict_map_key=True)
    except (msgpack.UnpackException, ValueError, TypeError, OverflowError) as exc:
        raise ProtocolError("", f"not a msgpack message ({exc.__class__.__name__})") from None
    if not isinstance(raw, dict):
        raise ProtocolError("", "a message is a map")
    kind = _text(raw, "type", "")
    version = _integer(raw, "version", "", 0, 1 << 31)
    if version != VERSION:
        raise ProtocolError("version", f"version {version} is not spoken here "
                                       f"(this is version {VERSION})")
    parser = _PARSERS.get(kind)
    if parser is None:
        raise ProtocolError("type", f"unknown message type {kind!r} "
                                    f"(known: {', '.join(_PARSERS)})")
    return parser(raw)


def _fields(raw: dict, where: str, required: set[str], optional: set[str] = frozenset()):
    if raw.keys() == required:  # the usual case, decided without building sets
        return
    present = set(raw)
    for key in sorted(required - present):
        raise ProtocolError(_path(where, key), "missing")
    for key in sorted(present - required - optional):
        raise ProtocolError(_path(where, str(key)), "unknown field")


def _path(where: str, key: str | int) -> str:
    if isinstance(key, int):
        return f"{where}[{key}]"
    return f"{where}.{key}" if where else key


def _get(raw: dict | list, key: str | int, where: str):
    """A map's field, or a list's item (``key`` an index)."""
    if isinstance(raw, list):
        if not isinstance(key, int) or not 0 <= key < len(raw):
            raise ProtocolError(_path(where, key), "missing")
        return raw[key]
    if key not in raw:
        raise ProtocolError(_path(where, key), "missing")
    return raw[key]


def _number(raw, key, where, low=-math.inf, high=math.inf) -> float:
    # the paths of the errors are built only for an error: a world state checks ~200 numbers
    value = _get(raw, key, where) if isinstance(key, str) else raw[key]
    kind = type(value)
    if kind is not float and (kind is bool or not isinstance(value, int | float)):
        raise ProtocolError(_path(where, key), f"expected a number, got {kind.__name__}")
    value = float(value)
    if not low <= value <= high:  # also false for nan; inf is outside unless a bound is
        if not math.isfinite(value):
            raise ProtocolError(_path(where, key), "not a finite number")
        raise ProtocolError(_path(where, key), f"{value} is outside [{low}, {high}]")
    if not math.isfinite(value):  # within infinite bounds
        raise ProtocolError(_path(where, key), "not a finite number")
    return value


def _integer(raw, key, where, low, high) -> int:
    value = _get(raw, key, where)
    if isinstance(value, bool) or not isinstance(value, int):
        raise ProtocolError(_path(where, key),
                            f"expected an integer, got {type(value).__name__}")
    if not low <= value <= high:
        raise ProtocolError(_path(where, key), f"{value} is outside [{low}, {high}]")
    return value


def _text(raw, key, where, choices: tuple[str, ...] | None = None, limit: int = 200) -> str:
    value = _get(raw, key, where)
    if not isinstance(value, str):
        raise ProtocolError(_path(where, key), f"expected a string, got {type(value).__name__}")
    if len(value) > limit:
        raise ProtocolError(_path(where, key), f"longer than {limit} characters")
    if choices is not None and value not in choices:
        raise ProtocolError(_path(where, key), f"{value!r} is not one of {', '.join(choices)}")
    return value


def _list(raw, key, where, limit: int) -> list:
    value = _get(raw, key, where)
    if not isinstance(value, list):
        raise ProtocolError(_path(where, key), f"expected a list, got {type(value).__name__}")
    if len(value) > limit:
        raise ProtocolError(_path(where, key), f"{len(value)} entries: at most {limit}")
    return value


def _map(value, path) -> dict:
    if not isinstance(value, dict):
        raise ProtocolError(path, f"expected a map, got {type(value).__name__}")
    return value


def _pair(raw, key, where, limit) -> tuple[float, float]:
    values = raw.get(key)
    if type(values) is list and len(values) == 2:  # the usual case: two floats in range
        x, y = values  # (nan and inf fail the range test and take the checked path)
        if type(x) is float and type(y) is float and -limit <= x <= limit \
                and -limit <= y <= limit:
            return x, y
    values = _list(raw, key, where, 2)
    path = _path(where, key)
    if len(values) != 2:
        raise ProtocolError(path, "expected two numbers [x, y]")
    return (_number(values, 0, path, -limit, limit), _number(values, 1, path, -limit, limit))


_DETECTION = frozenset({"pos", "orientation"})
_ROBOT_FIELDS = frozenset({"id", "team", "pos", "orientation", "vel", "vel_angular",
                           "visibility", "collided"})
_CONTACT_POSES = frozenset({"predicted", "corrected"})  # sent with a robot that collided
_VISIBILITY = {v.value: v for v in Visibility}
_HEADING = 4 * math.pi


def _detection(value, path) -> Pose:
    raw = _map(value, path)
    _fields(raw, path, _DETECTION)
    x, y = _pair(raw, "pos", path, MAX_COORDINATE)
    theta = raw["orientation"]
    if type(theta) is not float or not -_HEADING <= theta <= _HEADING:
        theta = _number(raw, "orientation", path, -_HEADING, _HEADING)  # says what is wrong
    return Pose(x, y, theta)


def _timestamp(raw) -> float:
    return _number(raw, "timestamp", "", 0.0, 1e10)


def _received(raw) -> float | None:
    """The optional ``t_received`` stamp (Unix time, s)."""
    return _number(raw, "t_received", "", 0.0, 1e10) if "t_received" in raw else None


def _parse_hello(raw) -> Hello:
    _fields(raw, "", {"type", "version", "role", "name"})
    return Hello(_text(raw, "role", "", ROLES), _text(raw, "name", ""))


def _parse_heartbeat(raw) -> Heartbeat:
    _fields(raw, "", {"type", "version", "timestamp"})
    return Heartbeat(_timestamp(raw))


def _parse_error(raw) -> Error:
    _fields(raw, "", {"type", "version", "code", "detail"})
    return Error(_text(raw, "code", ""), _text(raw, "detail", "", limit=2000))


def _parse_wheels(raw) -> WheelsMessage:
    _fields(raw, "", {"type", "version", "timestamp", "commands"}, {"t_received"})
    commands, ids = [], set()
    for k, value in enumerate(_list(raw, "commands", "", MAX_ROBOTS)):
        usual = _usual_command(value)
        if usual is not None and usual[0] not in ids:
            ids.add(usual[0])
            commands.append(usual)
            continue
        path = f"commands[{k}]"
        c = _map(value, path)
        _fields(c, path, {"id", "left", "right"})
        robot_id = _integer(c, "id", path, 0, 255)
        if robot_id in ids:
            raise ProtocolError(_path(path, "id"), f"robot {robot_id} commanded twice")
        ids.add(robot_id)
        commands.append((robot_id, _number(c, "left", path, -MAX_SPEED, MAX_SPEED),
                         _number(c, "right", path, -MAX_SPEED, MAX_SPEED)))
    return WheelsMessage(_timestamp(raw), tuple(commands), _received(raw))


_COMMAND = frozenset({"id", "left", "right"})


def _usual_command(c) -> tuple[int, float, float] | None:
    """One robot's wheel command of the usual shape (an int id, two floats, in range) in one
    pass; None for any other, left to the checked path."""
    if type(c) is not dict or c.keys() != _COMMAND:
        return None
    robot_id, left, right = c["id"], c["left"], c["right"]
    if type(robot_id) is int and type(left) is float and type(right) is float \
            and 0 <= robot_id <= 255 and -MAX_SPEED <= left <= MAX_SPEED \
            and -MAX_SPEED <= right <= MAX_SPEED:
        return robot_id, left, right
    return None


def _parse_vision(raw) -> VisionFrame:
    _fields(raw, "", {"type", "version", "frame_number", "timestamp", "own", "opponents",
                      "balls"}, {"t_received"})
    own, ids = [], []
    for k, value in enumerate(_list(raw, "own", "", MAX_ROBOTS)):
        path = f"own[{k}]"
        if isinstance(value, dict) and "id" in value:  # labelled by the vision system
            ids.append(_integer(value, "id", path, 0, 255))
            value = {key: item for key, item in value.items() if key != "id"}
        else:
            ids.append(None)
        own.append(_detection(value, path))
    own_ids = tuple(ids) if any(i is not None for i in ids) else ()
    opponents = tuple(_detection(v, f"opponents[{k}]")
                      for k, v in enumerate(_list(raw, "opponents", "", MAX_ROBOTS)))
    balls = []
    for k, value in enumerate(_list(raw, "balls", "", 4)):
        path = f"balls[{k}]"
        b = _map(value, path)
        _fields(b, path, {"pos"})
        balls.append(BallDetection(*_pair(b, "pos", path, MAX_COORDINATE)))
    return VisionFrame(_timestamp(raw), tuple(own), opponents, tuple(balls),
                       _integer(raw, "frame_number", "", 0, 1 << 62), _received(raw), own_ids)


_TEAMS = ("own", "opponent")


def _usual_robot(r) -> tuple[str, RobotState] | None:
    """A robot of the usual shape (no contact poses, every field a float, int, str or bool
    of the right type and in range) decoded in one pass; None for any other, which the
    checked path then decodes or names the culprit of. A world state carries ten or more
    robots, and checking each field through the general helpers cost most of its decode."""
    if type(r) is not dict or r.keys() != _ROBOT_FIELDS:
        return None
    robot_id, team, pos, theta = r["id"], r["team"], r["pos"], r["orientation"]
    vel, omega, visibility, collided = r["vel"], r["vel_angular"], r["visibility"], \
        r["collided"]
    if type(robot_id) is not int or not 0 <= robot_id <= 1 << 31 or type(team) is not str \
            or team not in _TEAMS or type(collided) is not bool \
            or type(visibility) is not str or visibility not in _VISIBILITY:
        return None
    if type(pos) is not list or len(pos) != 2 or type(vel) is not list or len(vel) != 2:
        return None
    (x, y), (vx, vy) = pos, vel
    if type(x) is not float or type(y) is not float or type(theta) is not float \
            or type(vx) is not float or type(vy) is not float or type(omega) is not float:
        return None
    if not (-MAX_COORDINATE <= x <= MAX_COORDINATE and -MAX_COORDINATE <= y <= MAX_COORDINATE
            and -_HEADING <= theta <= _HEADING and -MAX_SPEED <= vx <= MAX_SPEED
            and -MAX_SPEED <= vy <= MAX_SPEED and -1000.0 <= omega <= 1000.0):
        return None  # (nan fails every comparison: the checked path says which)
    pose = Pose(x, y, theta)
    return team, RobotState(robot_id, pose, Velocity(vx, vy, omega), _VISIBILITY[visibility],
                            collided, pose, pose)


def _robot_state(value, path: str) -> tuple[str, RobotState]:
    """One robot of a world state: its team and its state."""
    usual = _usual_robot(value)
    if usual is not None:
        return usual
    r = _map(value, path)
    _fields(r, path, _ROBOT_FIELDS, _CONTACT_POSES)
    robot_id = _integer(r, "id", path, 0, 1 << 31)
    team = _text(r, "team", path, ("own", "opponent"))
    x, y = _pair(r, "pos", path, MAX_COORDINATE)
    pose = Pose(x, y, _number(r, "orientation", path, -_HEADING, _HEADING))
    vx, vy = _pair(r, "vel", path, MAX_SPEED)
    omega = _number(r, "vel_angular", path, -1000.0, 1000.0)
    visibility = _VISIBILITY.get(r["visibility"]) if type(r["visibility"]) is str else None
    if visibility is None:  # say what is wrong with it
        visibility = Visibility(_text(r, "visibility", path, tuple(_VISIBILITY)))
    collided = _get(r, "collided", path)
    if not isinstance(collided, bool):
        raise ProtocolError(_path(path, "collided"), "expected true or false")
    predicted = corrected = pose
    if "predicted" in r or "corrected" in r:
        if not collided:
            raise ProtocolError(_path(path, "predicted"), "only a robot that collided "
                                                          "carries its predictions")
        predicted = _detection(_get(r, "predicted", path), _path(path, "predicted"))
        corrected = _detection(_get(r, "corrected", path), _path(path, "corrected"))
    return team, RobotState(robot_id, pose, Velocity(vx, vy, omega), visibility, collided,
                            predicted, corrected)


def _parse_ahead(raw) -> Ahead:
    """The own robots predicted to when the next command acts (``ahead``)."""
    a = _map(raw["ahead"], "ahead")
    _fields(a, "ahead", {"horizon", "robots"})
    robots, seen = [], set()
    for k, value in enumerate(_list(a, "robots", "ahead", MAX_ROBOTS)):
        path = f"ahead.robots[{k}]"
        team, state = _robot_state(value, path)
        if team != "own":
            raise ProtocolError(_path(path, "team"), "only own robots are predicted ahead")
        if state.id in seen:
            raise ProtocolError(_path(path, "id"), f"own robot {state.id} listed twice")
        seen.add(state.id)
        robots.append(state)
    return Ahead(_number(a, "horizon", "ahead", 0.0, 10.0), tuple(robots))


def _ref_to_wire(ref: RobotRef) -> dict:
    return {"team": ref.team, "id": ref.id}


def _kick_to_wire(kick: Kick) -> dict:
    wire = {"t": kick.t, "pos": [kick.x, kick.y], "vel": [kick.vx, kick.vy],
            "stop_t": kick.stop_t, "stop_pos": [kick.stop_x, kick.stop_y]}
    if kick.robot is not None:
        wire["robot"] = _ref_to_wire(kick.robot)
    return wire


def _parse_ref(value, path: str) -> RobotRef:
    ref = _map(value, path)
    _fields(ref, path, {"team", "id"})
    return RobotRef(_text(ref, "team", path, ("own", "opponent")),
                    _integer(ref, "id", path, 0, 1 << 31))


def _parse_ball(value) -> BallState:
    b = _map(value, "ball")
    _fields(b, "ball", {"pos", "vel", "visibility"}, {"hidden_by"})
    x, y = _pair(b, "pos", "ball", MAX_COORDINATE)
    vx, vy = _pair(b, "vel", "ball", MAX_SPEED)
    visibility = BallVisibility(_text(b, "visibility", "ball", _BALL_VISIBILITY))
    hidden_by = None
    if "hidden_by" in b:
        if visibility is not BallVisibility.OCCLUDED:
            raise ProtocolError("ball.hidden_by", "only an occluded ball is hidden by a robot")
        hidden_by = _parse_ref(b["hidden_by"], "ball.hidden_by")
    return BallState(x, y, vx, vy, visibility, hidden_by)


_BALL_VISIBILITY = tuple(v.value for v in BallVisibility)
MAX_KICKS = 4  # kicks detected on one frame


def _parse_kicks(raw) -> tuple[Kick, ...]:
    listed = _list(raw, "kicks", "", MAX_KICKS)
    if not listed:
        raise ProtocolError("kicks", "leave it out when there are none")
    kicks = []
    for k, value in enumerate(listed):
        path = f"kicks[{k}]"
        kick = _map(value, path)
        _fields(kick, path, {"t", "pos", "vel", "stop_t", "stop_pos"}, {"robot"})
        t = _number(kick, "t", path, 0.0, 1e10)
        stop_t = _number(kick, "stop_t", path, t, 1e10)
        robot = _parse_ref(kick["robot"], f"{path}.robot") if "robot" in kick else None
        kicks.append(Kick(robot, t, *_pair(kick, "pos", path, MAX_COORDINATE),
                          *_pair(kick, "vel", path, MAX_SPEED), stop_t,
                          *_pair(kick, "stop_pos", path, MAX_COORDINATE)))
    return tuple(kicks)


def _parse_world(raw) -> WorldState:
    _fields(raw, "", {"type", "version", "frame_number", "timestamp", "robots", "ball"},
            {"t_received", "contacts", "budget_hit", "ahead", "contact_points", "in_doubt",
             "possession", "kicks"})
    own, opponents, seen = [], [], set()
    for k, value in enumerate(_list(raw, "robots", "", 2 * MAX_ROBOTS)):
        team, state = _usual_robot(value) or _robot_state(value, f"robots[{k}]")
        key = (team, state.id)
        if key in seen:
            raise ProtocolError(f"robots[{k}].id", f"{team} robot {state.id} listed twice")
        seen.add(key)
        (own if team == "own" else opponents).append(state)
    ball = raw["ball"]
    if ball is not None:
        ball = _parse_ball(ball)
    contacts = _integer(raw, "contacts", "", 1, 1 << 31) if "contacts" in raw else 0
    budget_hit = False
    if "budget_hit" in raw:
        if raw["budget_hit"] is not True:
            raise ProtocolError("budget_hit", "only true is sent; leave it out for false")
        budget_hit = True
    ahead = _parse_ahead(raw) if "ahead" in raw else None
    points = ()
    if "contact_points" in raw:
        listed = _list(raw, "contact_points", "", MAX_CONTACT_POINTS)
        if not listed:
            raise ProtocolError("contact_points", "leave it out when there are none")
        points = tuple(_point(value, f"contact_points[{k}]")
                       for k, value in enumerate(listed))
    return WorldState(_timestamp(raw), _integer(raw, "frame_number", "", 0, 1 << 62),
                      tuple(own), tuple(opponents), ball, contacts, t_received=_received(raw),
                      budget_hit=budget_hit, ahead=ahead, contact_points=points,
                      in_doubt=_in_doubt(raw, {r.id for r in own}) if "in_doubt" in raw else (),
                      possession=(_parse_ref(raw["possession"], "possession")
                                  if "possession" in raw else None),
                      kicks=_parse_kicks(raw) if "kicks" in raw else ())


def _in_doubt(raw, own: set[int]) -> tuple[int, ...]:
    """The ids in doubt: own robots of this world state, each once, sorted."""
    listed = _list(raw, "in_doubt", "", MAX_ROBOTS)
    if not listed:
        raise ProtocolError("in_doubt", "leave it out when no id is in doubt")
    ids = []
    for k, value in enumerate(listed):
        if not isinstance(value, int) or isinstance(value, bool) or value not in own:
            raise ProtocolError(f"in_doubt[{k}]", "must be the id of an own robot listed")
        ids.append(value)
    if ids != sorted(set(ids)):
        raise ProtocolError("in_doubt", "ids must be distinct and sorted")
    return tuple(ids)


def _point(value, path: str) -> tuple[float, float]:
    """A point [x, y] on the field (m)."""
    if not isinstance(value, list) or len(value) != 2:
        raise ProtocolError(path, "expected two numbers [x, y]")
    return (_number(value, 0, path, -MAX_COORDINATE, MAX_COORDINATE),
            _number(value, 1, path, -MAX_COORDINATE, MAX_COORDINATE))


def _robot_id(raw, key, path) -> int:
    return _integer(raw, key, path, 0, 255)


def _parse_reidentify(raw) -> Reidentify:
    if "by_rule" in raw:
        _fields(raw, "", {"type", "version", "by_rule"})
        if raw["by_rule"] is not True:
            raise ProtocolError("by_rule", "only true is sent")
        return Reidentify(by_rule=True)
    if "swap" in raw:
        _fields(raw, "", {"type", "version", "swap"})
        values = _list(raw, "swap", "", 2)
        if len(values) != 2:
            raise ProtocolError("swap", "expected two robot ids [a, b]")
        a, b = _robot_id(values, 0, "swap"), _robot_id(values, 1, "swap")
        if a == b:
            raise ProtocolError("swap", f"robot {a} cannot swap with itself")
        return Reidentify(swap=(a, b))
    _fields(raw, "", {"type", "version", "set"})
    poses, ids = [], set()
    for k, value in enumerate(_list(raw, "set", "", MAX_ROBOTS)):
        path = f"set[{k}]"
        entry = _map(value, path)
        _fields(entry, path, {"id", "pos", "orientation"})
        robot_id = _robot_id(entry, "id", path)
        if robot_id in ids:
            raise ProtocolError(_path(path, "id"), f"robot {robot_id} set twice")
        ids.add(robot_id)
        poses.append((robot_id, _detection({"pos": entry["pos"],
                                            "orientation": entry["orientation"]}, path)))
    if not poses:
        raise ProtocolError("set", "no robot to set")
    return Reidentify(poses=tuple(poses))


def _parse_reidentified(raw) -> Reidentified:
    _fields(raw, "", {"type", "version", "frame_number", "detail"})
    return Reidentified(_integer(raw, "frame_number", "", 0, 1 << 62),
                        _text(raw, "detail", "", limit=2000))


def _parse_cameras(raw) -> CameraReport:
    _fields(raw, "", {"type", "version", "timestamp", "cameras"})
    cameras = []
    for k, value in enumerate(_list(raw, "cameras", "", MAX_CAMERAS)):
        path = f"cameras[{k}]"
        c = _map(value, path)
        _fields(c, path, {"camera", "dropped", "late", "problems"},
                {*_CAMERA_FIGURES, "offset"})
        figures = {name: _number(c, name, path) for name in _CAMERA_FIGURES if name in c}
        listed = _list(c, "problems", path, len(PROBLEMS))
        problems = tuple(_text(listed, j, f"{path}.problems", tuple(PROBLEMS))
                         for j in range(len(listed)))
        cameras.append(CameraStatus(
            _integer(c, "camera", path, 0, 1 << 31),
            figures.get("rate"), figures.get("nominal"), figures.get("jitter"),
            figures.get("latency"), _integer(c, "dropped", path, 0, 1 << 62),
            _integer(c, "late", path, 0, 1 << 62),
            _pair(c, "offset", path, MAX_COORDINATE) if "offset" in c else None,
            figures.get("spread"), figures.get("clock_offset"), figures.get("drift"),
            problems))
    return CameraReport(_timestamp(raw), tuple(cameras))


_PARSERS = {
    "cameras": _parse_cameras,
    "hello": _parse_hello,
    "heartbeat": _parse_heartbeat,
    "error": _parse_error,
    "wheels": _parse_wheels,
    "vision": _parse_vision,
    "world": _parse_world,
    "reidentify": _parse_reidentify,
    "reidentified": _parse_reidentified,
}
