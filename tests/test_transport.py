"""The transport changes nothing: the same recorded frames through the estimator service over
inproc and over TCP give the world states the estimator gives when called directly."""

import asyncio

import pytest
import zmq.asyncio

from mi20.config import EstimatorConfig
from mi20.estimator import Estimator
from mi20.protocol.messages import decode, encode
from mi20.services.links import LinkOptions, Publisher, Subscriber
from mi20.services.modules import EstimatorService
from mi20.sim.recording import record
from mi20.sim.scenarios import SCENARIOS

pytestmark = pytest.mark.asyncio


def _recording():
    return record(SCENARIOS["center-5x5"], 0)


async def _through_service(urls, frames, own):
    context = zmq.asyncio.Context()
    queued = LinkOptions(conflate=False)
    feed = Publisher(context, urls["vision"], options=queued)
    wheels = Publisher(context, urls["wheels"])  # no commands: the frames alone decide
    service = EstimatorService(context, feed.endpoint, wheels.endpoint, urls["world"],
                               EstimatorConfig(), own)
    world = Subscriber(context, service.out.endpoint, options=queued)
    stop = asyncio.Event()
    task = asyncio.create_task(service.run(stop))
    states = []
    try:
        # the links are up once a first world state comes back: send frame 0 until it does
        while not states:
            await feed.send(frames[0])
            try:
                states.append(await asyncio.wait_for(world.receive(), 0.2))
            except TimeoutError:
                continue
        service.estimator = Estimator(EstimatorConfig(), own)  # start the estimator afresh
        states = []
        for frame in frames:
            await feed.send(frame)
            states.append(await asyncio.wait_for(world.receive(), 5.0))
    finally:
        task.cancel()
        await asyncio.gather(task, return_exceptions=True)
        for link in (feed, wheels, world):
            link.close()
        context.destroy(linger=0)
    return states


async def test_inproc_and_tcp_give_the_states_the_estimator_gives():
    recording = _recording()
    frames = [f.camera.frame for f in recording.frames]
    direct = Estimator(EstimatorConfig(), recording.own_start)
    # what a world message carries of each state (it is what crosses any link)
    expected = [decode(encode(direct.step(f))) for f in frames]
    inproc = await _through_service(
        {"vision": "inproc://v", "wheels": "inproc://w", "world": "inproc://o"},
        frames, recording.own_start)
    tcp = await _through_service(
        {"vision": "tcp://127.0.0.1:*", "wheels": "tcp://127.0.0.1:*",
         "world": "tcp://127.0.0.1:*"}, frames, recording.own_start)
    assert inproc == expected
    assert tcp == expected
