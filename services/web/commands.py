"""What the field view's page may ask, checked: a re-identification for the estimator
(swap two ids, set one robot's pose, every id again by the start rule) or, playing a log,
play, pause and seek. Anything else is refused with a reason the page shows."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

from mi20.geometry import Pose
from mi20.protocol.messages import MAX_COORDINATE, Reidentify

#: The longest request a page sends (bytes); the WebSocket refuses longer ones.
MAX_REQUEST = 4096


class BadCommand(ValueError):
    """A page's request that is not one of the commands, with what is wrong."""


@dataclass(frozen=True, slots=True)
class Playback:
    """Play, pause, or show frame ``index`` of a log."""

    action: str  # "play", "pause" or "seek"
    index: int = 0


def parse(text: str) -> Reidentify | Playback:
    """A page's request from its JSON text (BadCommand saying what is wrong)."""
    try:
        raw = json.loads(text)
    except ValueError as exc:
        raise BadCommand(f"not JSON: {exc}") from None
    except RecursionError:  # nested deeper than the parser goes, within the size limit
        raise BadCommand("not JSON: nested too deep") from None
    if not isinstance(raw, dict) or not isinstance(raw.get("type"), str):
        raise BadCommand("expected a map with a 'type'")
    kind = raw["type"]
    if kind == "swap":
        ids = raw.get("ids")
        if not isinstance(ids, list) or len(ids) != 2:
            raise BadCommand("swap: expected 'ids': [a, b]")
        a, b = (_robot_id(value, "swap") for value in ids)
        if a == b:
            raise BadCommand(f"swap: robot {a} cannot swap with itself")
        return Reidentify(swap=(a, b))
    if kind == "set":
        robot_id = _robot_id(raw.get("id"), "set")
        x, y, theta = (_number(raw.get(key), f"set.{key}", limit)
                       for key, limit in (("x", MAX_COORDINATE), ("y", MAX_COORDINATE),
                                          ("theta", 4 * math.pi)))
        return Reidentify(poses=((robot_id, Pose(x, y, theta)),))
    if kind == "reidentify":
        return Reidentify(by_rule=True)
    if kind in ("play", "pause"):
        return Playback(kind)
    if kind == "seek":
        index = raw.get("index")
        if isinstance(index, bool) or not isinstance(index, int) or index < 0:
            raise BadCommand("seek: expected a frame 'index' of 0 or more")
        return Playback("seek", index)
    raise BadCommand(f"unknown request {kind!r} (swap, set, reidentify, play, pause, seek)")


def _robot_id(value, where: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= 255:
        raise BadCommand(f"{where}: {value!r} is not a robot id (0 to 255)")
    return value


def _number(value, where: str, limit: float) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) \
            or not math.isfinite(value) or abs(value) > limit:
        raise BadCommand(f"{where}: {value!r} is not a number within ±{limit:g}")
    return float(value)
