"""The field view's requests from a page: each command parsed, anything else refused with
what is wrong."""

import json
import math

import pytest

from mi20.geometry import Pose
from mi20.protocol.messages import Reidentify
from mi20.services.web.commands import BadCommand, Playback, parse


@pytest.mark.parametrize(("request_", "command"), [
    ({"type": "swap", "ids": [1, 2]}, Reidentify(swap=(1, 2))),
    ({"type": "set", "id": 3, "x": 0.25, "y": -0.5, "theta": 1},
     Reidentify(poses=((3, Pose(0.25, -0.5, 1.0)),))),
    ({"type": "reidentify"}, Reidentify(by_rule=True)),
    ({"type": "play"}, Playback("play")),
    ({"type": "pause"}, Playback("pause")),
    ({"type": "seek", "index": 42}, Playback("seek", 42)),
])
def test_each_command_is_understood(request_, command):
    assert parse(json.dumps(request_)) == command


@pytest.mark.parametrize(("text", "why"), [
    ("{", "not JSON"),
    ("[1, 2]", "a map with a 'type'"),
    ('{"type": 3}', "a map with a 'type'"),
    ('{"type": "explode"}', "unknown request 'explode'"),
    ('{"type": "swap", "ids": [1]}', "expected 'ids': \\[a, b\\]"),
    ('{"type": "swap", "ids": [2, 2]}', "cannot swap with itself"),
    ('{"type": "swap", "ids": [1, 256]}', "256 is not a robot id"),
    ('{"type": "swap", "ids": [true, 2]}', "True is not a robot id"),
    ('{"type": "set", "id": 1, "x": 0, "y": 0}', "set.theta: None"),
    ('{"type": "set", "id": 1, "x": 11, "y": 0, "theta": 0}', "set.x: 11 is not a number"),
    ('{"type": "set", "id": 1, "x": NaN, "y": 0, "theta": 0}', "set.x: nan"),
    ('{"type": "seek", "index": -1}', "index' of 0 or more"),
    ('{"type": "seek", "index": 1.5}', "index' of 0 or more"),
])
def test_anything_else_is_refused_saying_what_is_wrong(text, why):
    with pytest.raises(BadCommand, match=why):
        parse(text)


def test_a_pose_at_the_limits_is_taken():
    command = parse(json.dumps({"type": "set", "id": 0, "x": -10, "y": 10,
                                "theta": 4 * math.pi}))
    assert command.poses == ((0, Pose(-10.0, 10.0, 4 * math.pi)),)
