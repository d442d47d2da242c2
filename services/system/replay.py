"""Replaying a recorded run: the estimator started as the log's first message says (or
with another configuration), fed the recorded frames, commands and control requests in
their order and with their receive times, and each world state it gives compared with the
recorded one: bit for bit with the recorded configuration, by pose and id with another."""

from __future__ import annotations

import contextlib
import gzip
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import msgpack

from mi20.estimator.settings import EstimatorConfig, from_mapping
from mi20.evaluation.swaps import SwapCounter
from mi20.geometry import Pose
from mi20.protocol import ssl_log
from mi20.protocol.messages import (
    ProtocolError,
    Reidentify,
    WheelsMessage,
    decode,
    encode,
)
from mi20.runtime.autoreid import AutoReidConfig
from mi20.runtime.session import (
    LatencyConfig,
    NotTracking,
    OffField,
    RuleNotMet,
    Session,
    UnknownRobot,
)
from mi20.world import VisionFrame, WorldState


@dataclass
class ReplayResult:
    """What a replay found. ``identical``: world states equal to the recorded ones byte
    for byte; ``position_differences`` (m) and ``id_differences`` (frames where a robot's
    recorded id is nearer another replayed robot) say how another configuration differs."""

    recorded_config: EstimatorConfig | None = None
    version: str = ""
    frames: int = 0
    commands: int = 0
    controls: int = 0
    states: int = 0
    identical: int = 0
    first_difference: int | None = None  # frame number
    position_differences: list[float] = field(default_factory=list)
    id_differences: int = 0
    compared: int = 0  # world states the replay gave for the recorded one's frame
    first_id_difference: int | None = None  # frame number
    swaps_recorded: SwapCounter = field(default_factory=SwapCounter)
    swaps_replayed: SwapCounter = field(default_factory=SwapCounter)
    truths: int = 0
    duration: float = 0.0  # s between the first and the last message
    recorded_by: str = "estimator"  # or "links" (mi20 record): not bit for bit
    error: str | None = None  # why the log could not be read to its end
    replayed: list[WorldState] = field(default_factory=list)  # with keep: every one
    truth: dict[int, WorldState] = field(default_factory=dict)  # by frame, with keep

    @property
    def all_identical(self) -> bool:
        return self.states > 0 and self.identical == self.states

    @property
    def reproduces(self) -> bool:
        """Every recorded world state was given again, each id on the same robot and every
        position within ``REPRODUCED_WITHIN``: the run as recorded, if not bit for bit."""
        return (self.states > 0 and self.compared == self.states and not self.id_differences
                and max(self.position_differences, default=0.0) <= REPRODUCED_WITHIN)


#: How far (m) a replayed robot may stand from where it was recorded for the replay to
#: reproduce the run (a log heard on the links: commands and frames heard in another order
#: than the estimator took them move the estimate by a few millimetres).
REPRODUCED_WITHIN = 0.01


def read_log(path: Path) -> bytes:
    """A log file's bytes, uncompressed if it is gzip (OSError, EOFError, gzip's
    BadGzipFile if it cannot be read)."""
    data = path.read_bytes()
    if data[:2] == b"\x1f\x8b":
        try:
            data = gzip.decompress(data)
        except EOFError:  # a compressed log cut short: replay what came through
            with gzip.open(path, "rb") as stream:
                data = _read_until_cut(stream)
    return data


def _read_until_cut(stream) -> bytes:
    chunks = []
    try:
        while chunk := stream.read(65536):
            chunks.append(chunk)
    except EOFError:
        pass
    return b"".join(chunks)


def _meta(record: ssl_log.Record) -> tuple[EstimatorConfig, dict, str]:
    raw = msgpack.unpackb(record.data, raw=False)
    if not isinstance(raw, dict) or "estimator" not in raw:
        raise ssl_log.LogError(record.offset, "the mi20 meta message is not a table of the "
                                              "run's settings")
    config = from_mapping(EstimatorConfig, raw["estimator"], "the log's meta message")
    return config, raw, str(raw.get("mi20", "?"))


def _session(config: EstimatorConfig, raw: dict) -> Session:
    own = raw.get("own")
    poses = None if own is None else {int(i): Pose(x, y, t) for i, x, y, t in own}
    # a log holds the compensation's and the detector's settings only when they were used
    comp = raw.get("compensation")
    compensation = None if comp is None else LatencyConfig(**{**comp, "compensate": True})
    reid = raw.get("autoreid")
    if reid is not None and "max_lag" not in reid:  # recorded when only one lag was tried
        reid = {**reid, "max_lag": reid.get("lag", AutoReidConfig().lag)}
    autoreid = None if reid is None else AutoReidConfig(**{**reid, "enabled": True})
    return Session(config, poses, int(raw.get("line_up", 0)), bool(raw.get("from_ids")),
                   compensation, autoreid)


def replay(data: bytes, config: EstimatorConfig | None = None,
           pace: Callable[[float], None] | None = None, keep: bool = False) -> ReplayResult:
    """Replay a whole log (``data``, uncompressed); ``config`` instead of the recorded
    estimator configuration; ``pace(seconds)`` called with each message's time since the
    first (to play it at its speed); ``keep``: every replayed world state and the truth
    kept in the result (to show them). A log that cannot be read on ends the replay with
    ``error`` set, everything before it replayed."""
    result = ReplayResult()
    session: Session | None = None
    replayed: WorldState | None = None
    truths: dict[int, WorldState] = {}
    first_ns: int | None = None
    try:
        for record in ssl_log.read(data):
            first_ns = record.timestamp if first_ns is None else first_ns
            result.duration = (record.timestamp - first_ns) / 1e9
            if pace is not None:
                pace(result.duration)
            now = record.timestamp / 1e9
            if record.type == ssl_log.MI20_META:
                recorded, raw, result.version = _meta(record)
                result.recorded_by = str(raw.get("recorded_by", "estimator"))
                result.recorded_config = recorded
                session = _session(config or recorded, raw)
                continue
            if record.type not in (ssl_log.MI20_VISION, ssl_log.MI20_WHEELS,
                                   ssl_log.MI20_WORLD, ssl_log.MI20_CONTROL,
                                   ssl_log.MI20_TRUTH):
                continue  # SSL-Vision and tracker packets: for the league's tools
            if session is None:
                raise ssl_log.LogError(record.offset, "an mi20 message before the meta "
                                                      "message that says how to replay it")
            try:
                message = decode(record.data)
            except ProtocolError as exc:
                raise ssl_log.LogError(record.offset, f"a bad {ssl_log.NAMES[record.type]} "
                                                      f"message: {exc}") from None
            if record.type == ssl_log.MI20_WHEELS and isinstance(message, WheelsMessage):
                session.command(message.timestamp, message.commands, now)
                result.commands += 1
            elif record.type == ssl_log.MI20_VISION and isinstance(message, VisionFrame):
                replayed = session.track(message, now)
                result.frames += 1
                if keep and replayed is not None:
                    result.replayed.append(replayed)
            elif record.type == ssl_log.MI20_CONTROL and isinstance(message, Reidentify):
                # refused now as it was then, or because this estimator differs
                with contextlib.suppress(NotTracking, UnknownRobot, RuleNotMet, OffField):
                    session.reidentify(message.swap, message.poses, message.by_rule)
                result.controls += 1
            elif record.type == ssl_log.MI20_TRUTH and isinstance(message, WorldState):
                truths[message.frame_number] = message
                result.truths += 1
            elif record.type == ssl_log.MI20_WORLD and isinstance(message, WorldState):
                _compare(result, message, replayed, truths.get(message.frame_number))
    except ssl_log.LogError as exc:
        result.error = str(exc)
    if keep:
        result.truth = truths
    return result


def _compare(result: ReplayResult, recorded: WorldState, replayed: WorldState | None,
             truth: WorldState | None) -> None:
    result.states += 1
    if replayed is None or replayed.frame_number != recorded.frame_number:
        if result.first_difference is None:
            result.first_difference = recorded.frame_number
        return
    result.compared += 1
    if encode(replayed) == encode(recorded):
        result.identical += 1
    elif result.first_difference is None:
        result.first_difference = recorded.frame_number
    mine = {r.id: r.pose for r in replayed.own}
    theirs = {r.id: r.pose for r in recorded.own}
    for robot_id, pose in theirs.items():
        if robot_id in mine:
            result.position_differences.append(
                math.dist((pose.x, pose.y), (mine[robot_id].x, mine[robot_id].y)))
    for robot_id, pose in theirs.items():  # is the recorded robot nearest its own id?
        if mine and min(mine, key=lambda i, p=pose: math.dist((p.x, p.y),
                                                              (mine[i].x, mine[i].y))) \
                != robot_id:
            result.id_differences += 1
            if result.first_id_difference is None:
                result.first_id_difference = recorded.frame_number
            break
    if truth is not None:
        true = {r.id: r.pose for r in truth.own}
        result.swaps_recorded.update(true, theirs)
        result.swaps_replayed.update(true, mine)
