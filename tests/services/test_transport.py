"""The transport changes nothing: the same recorded frames and wheel commands through the
estimator service over inproc and over TCP give the world states the estimator gives when
called directly."""

import asyncio

import pytest
import zmq.asyncio

from mi20.estimator.loop import Estimator
from mi20.estimator.motion import Control
from mi20.estimator.settings import EstimatorConfig
from mi20.protocol.messages import WheelsMessage, decode, encode
from mi20.services.links import LinkOptions, Publisher, Subscriber
from mi20.services.nodes import EstimatorService
from mi20.sim.recording import record
from mi20.sim.scenarios import SCENARIOS

pytestmark = pytest.mark.asyncio

WHEEL_BASE = EstimatorConfig().robot.wheel_base


def _recording():
    return record(SCENARIOS["center-5x5"], 0)


def _wheels(wheels: dict, timestamp: float) -> WheelsMessage:
    """The recorded wheel commands as the decision module would send them."""
    return WheelsMessage(timestamp, tuple((i, w.left, w.right) for i, w in sorted(wheels.items())))


async def _through_service(urls, steps, own):
    """Each step's commands, then its frame, each waited for before the next is sent: the
    two links are independent, so this fixes which commands a frame is predicted with."""
    context = zmq.asyncio.Context()
    queued = LinkOptions(conflate=False)
    feed = Publisher(context, urls["vision"], options=queued)
    wheels = Publisher(context, urls["wheels"])
    service = EstimatorService(context, feed.endpoint, wheels.endpoint, urls["world"],
                               EstimatorConfig(), own)
    service.connect()  # (no server to start: start() does nothing)
    world = Subscriber(context, service.out.endpoint, options=queued)
    stop = asyncio.Event()
    task = asyncio.create_task(service.run(stop))
    states = []
    try:
        # the links are up once a first world state and a first command have come through
        while not states:
            await feed.send(steps[0][1])
            try:
                states.append(await asyncio.wait_for(world.receive(), 0.2))
            except TimeoutError:
                continue
        while not service.commands_applied.is_set():
            await wheels.send(steps[0][0])
            try:
                await asyncio.wait_for(service.commands_applied.wait(), 0.2)
            except TimeoutError:
                continue
        service.session.estimator = Estimator(EstimatorConfig(), own)  # start afresh
        states = []
        for commands, frame in steps:
            service.commands_applied.clear()
            await wheels.send(commands)
            await asyncio.wait_for(service.commands_applied.wait(), 5.0)
            await feed.send(frame)
            states.append(await asyncio.wait_for(world.receive(), 5.0))
    finally:
        stop.set()
        await asyncio.wait_for(task, 5.0)
        await service.close()
        for link in (feed, wheels, world):
            link.close()
        context.destroy(linger=0)
    return states


async def test_inproc_and_tcp_give_the_states_the_estimator_gives():
    recording = _recording()
    steps = [(_wheels(f.wheels, f.camera.frame.timestamp), f.camera.frame)
             for f in recording.frames]
    assert any(w.left != 0.0 for f in recording.frames for w in f.wheels.values())
    direct = Estimator(EstimatorConfig(), recording.own_start)
    # what a world message carries of each state (it is what crosses any link), the
    # controls decoded from the wheels exactly as the service decodes them
    expected = []
    for commands, frame in steps:
        controls = {i: Control.from_wheels(left, right, WHEEL_BASE)
                    for i, left, right in commands.commands}
        expected.append(decode(encode(direct.step(frame, controls))))
    without_commands = Estimator(EstimatorConfig(), recording.own_start)
    assert expected != [decode(encode(without_commands.step(f))) for _, f in steps]
    inproc = await _through_service(
        {"vision": "inproc://v", "wheels": "inproc://w", "world": "inproc://o"},
        steps, recording.own_start)
    tcp = await _through_service(
        {"vision": "tcp://127.0.0.1:*", "wheels": "tcp://127.0.0.1:*",
         "world": "tcp://127.0.0.1:*"}, steps, recording.own_start)
    assert inproc == expected
    assert tcp == expected

