"""The pipeline bench's floor: the same hops carrying the same messages, doing no work."""

import asyncio

from mi20.protocol.messages import WheelsMessage, decode, encode
from mi20.services.system import pipeline_floor
from mi20.services.system.pipeline_floor import KINDS, _frame, _passed_on, _radio_frame
from mi20.world import VisionFrame, WorldState


def test_each_relay_sends_on_what_its_stage_sends_and_the_radio_frame_keeps_the_number():
    message = _frame(1234)
    sent = []
    for kind in KINDS[:-1]:
        message = _passed_on(kind, message)
        assert decode(encode(message)) == message  # each passes the links' checks
        sent.append(type(message))
    assert sent == [VisionFrame, WorldState, WheelsMessage]
    assert len(message.commands) == 6 and message.t_received is not None  # stamped by vision
    world = _passed_on("world", _passed_on("vision", _frame(7)))
    assert (len(world.own), len(world.opponents), world.ball is not None) == (5, 5, True)
    assert int.from_bytes(_radio_frame(message)[:8], "little") == 1234
    assert _passed_on("world", world) is None and _radio_frame(world) is None


def test_the_floor_in_one_process_has_the_estimators_second_wheels_subscriber(monkeypatch):
    kinds = []
    relay = pipeline_floor.relay

    async def noted(context, source, target, kind, ready=None):
        kinds.append((source, kind))
        await relay(context, source, target, kind, ready)

    monkeypatch.setattr(pipeline_floor, "relay", noted)
    latencies = asyncio.run(pipeline_floor.measure_floor(1.0))
    assert len(latencies) > 40  # of about 60 frames
    assert [kind for _, kind in kinds] == ["vision", "world", "wheels", "radio", "follow"]
    assert kinds[-1][0] == kinds[-2][0]  # the follower listens where the broadcaster does
