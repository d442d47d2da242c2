"""The estimator's control link: a re-identification asked, carried out between two frames,
and answered; refusals that say why."""

import asyncio

import msgpack
import pytest
import zmq.asyncio

from mi20.estimator.settings import EstimatorConfig
from mi20.geometry import Pose
from mi20.protocol.messages import Error, Reidentified, Reidentify, WheelsMessage
from mi20.services.links import Responder, request
from mi20.services.nodes.estimator import EstimatorService
from mi20.world import VisionFrame

START = {1: Pose(-0.5, 0.0, 0.0), 2: Pose(0.0, 0.0, 0.0), 3: Pose(0.5, 0.0, 0.0)}


@pytest.mark.asyncio
async def test_a_request_is_answered_and_a_bad_one_is_refused_naming_the_field():
    context = zmq.asyncio.Context()
    responder = Responder(context, "inproc://control-test")
    asked = []

    def answer(message):
        asked.append(message)
        return Reidentified(5, "done")

    serving = asyncio.create_task(responder.serve(answer))
    try:
        reply = await request(context, "inproc://control-test", Reidentify(swap=(1, 2)), 5.0)
        assert reply == Reidentified(5, "done") and asked == [Reidentify(swap=(1, 2))]
        # a malformed request still gets an answer, and the link goes on
        sock = context.socket(zmq.REQ)
        sock.connect("inproc://control-test")
        await sock.send(msgpack.packb({"type": "reidentify", "version": 1, "swap": [3, 3]}))
        bad = await asyncio.wait_for(sock.recv(), 5.0)
        sock.close(linger=0)
        assert msgpack.unpackb(bad)["detail"] == "swap: robot 3 cannot swap with itself"
        assert responder.rejected == 1 and responder.answered == 2
    finally:
        serving.cancel()
        await asyncio.gather(serving, return_exceptions=True)
        responder.close()
        context.destroy(linger=0)


@pytest.mark.asyncio
async def test_nobody_answering_is_a_timeout():
    context = zmq.asyncio.Context()
    try:
        with pytest.raises(TimeoutError, match="no answer from inproc://nobody"):
            await request(context, "inproc://nobody", Reidentify(swap=(1, 2)), 0.2)
    finally:
        context.destroy(linger=0)


def _service(own=START, line_up=0):
    context = zmq.asyncio.Context()
    service = EstimatorService(context, "inproc://v", "inproc://w", "inproc://world",
                               EstimatorConfig(), own, line_up=line_up)
    return context, service


def test_the_estimator_swaps_sets_and_refuses_unknown_robots():
    context, service = _service()
    try:
        assert service.answer(Reidentify(swap=(2, 3))).detail == "swapped robots 2 and 3"
        assert service.estimator.own.ids == [1, 2, 3]
        done = service.answer(Reidentify(poses=((1, Pose(0.25, 0.5, 1.0)),)))
        assert done.detail == "set robot 1 to (0.250, 0.500, 1.000)"
        assert service.estimator.own_bank.get([0])[0][0][:3].tolist() == [0.25, 0.5, 1.0]
        refused = service.answer(Reidentify(swap=(2, 9)))
        assert refused == Error("unknown-robot", "robot 9 is not tracked (tracked: 1, 2, 3)")
        assert isinstance(service.answer(WheelsMessage(0.0, ())), Error)
    finally:
        context.destroy(linger=0)


def test_before_the_line_up_the_estimator_says_what_it_waits_for():
    context, service = _service(own=None, line_up=3)
    try:
        refused = service.answer(Reidentify(swap=(1, 2)))
        assert refused.code == "not-started" and "3 own robots in a row" in refused.detail
        assert service.session.track(VisionFrame(0.0, own=(Pose(0.1, 0, 0),)), 0.0) is None
        assert "waiting for 3 own robots in a row (1 frames so far)" in service.report()
    finally:
        context.destroy(linger=0)


@pytest.mark.asyncio
async def test_a_request_of_several_frames_or_one_that_fails_is_answered_and_counted():
    context = zmq.asyncio.Context()
    responder = Responder(context, "inproc://control-frames")

    def answer(message):
        raise RuntimeError("a bug")

    serving = asyncio.create_task(responder.serve(answer))
    try:
        sock = context.socket(zmq.REQ)
        sock.connect("inproc://control-frames")
        await sock.send_multipart([b"one", b"two"])
        first = msgpack.unpackb(await asyncio.wait_for(sock.recv(), 5.0))
        assert first["detail"] == "a request is one message, not 2 frames"
        failed = await request(context, "inproc://control-frames", Reidentify(swap=(1, 2)),
                               5.0)
        assert failed == Error("failed", "RuntimeError: a bug")
        assert not serving.done() and responder.rejected == 2
        sock.close(linger=0)
    finally:
        serving.cancel()
        await asyncio.gather(serving, return_exceptions=True)
        responder.close()
        context.destroy(linger=0)
