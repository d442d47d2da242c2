"""The estimator's control link: a re-identification asked, carried out between two frames,
and answered; refusals that say why."""

import asyncio
import time

import msgpack
import pytest
import zmq.asyncio

from mi20.config import EstimatorConfig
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


def test_a_line_up_starts_tracking_from_the_first_frame_that_shows_it():
    context, service = _service(own=None, line_up=3)
    try:
        refused = service.answer(Reidentify(swap=(1, 2)))
        assert refused.code == "not-started" and "3 own robots in a row" in refused.detail
        assert not service._start_from(VisionFrame(0.0, own=(Pose(0.1, 0, 0),)))
        assert "waiting for 3 own robots in a row (1 frames so far)" in service.report()
        row = (Pose(0.4, 0.0, 0.0), Pose(-0.4, 0.0, 0.0), Pose(0.0, 0.0, 0.0))
        assert service._start_from(VisionFrame(0.1, own=row))
        world = service.estimator.step(VisionFrame(0.1, own=row))
        assert [(r.id, round(r.pose.x, 3)) for r in world.own] == [(1, -0.4), (2, 0.0),
                                                                    (3, 0.4)]
    finally:
        context.destroy(linger=0)


def test_with_compensation_each_world_state_carries_the_robots_ahead():
    from mi20.motion import Control
    from mi20.services.nodes.estimator import Compensation

    context = zmq.asyncio.Context()
    service = EstimatorService(context, "inproc://v", "inproc://w", "inproc://world",
                               EstimatorConfig(), {1: Pose(0.0, 0.0, 0.0)},
                               compensation=Compensation(camera=0.04, command=0.02))
    try:
        received = time.time()
        frame = VisionFrame(10.0, own=(Pose(0.0, 0.0, 0.0),), t_received=received)
        world = service._ahead(service.estimator.step(frame), frame)
        assert service.clock_offset == pytest.approx(received - 0.04 - 10.0)
        # 'now' is later than the receipt, so the horizon is at least camera + command
        assert 0.06 <= world.ahead.horizon < 1.0 and [r.id for r in world.ahead.own] == [1]
        service.acting.record(10.0, {1: Control(1.0, 0.0)})
        moved = service._ahead(world, frame).ahead.own[0]
        assert moved.pose.x > 0.0  # driven forward by the command in force
        # a frame stamped by a clock far from ours: the prediction is clamped, and said
        stale = VisionFrame(10.1, own=(Pose(0.0, 0.0, 0.0),), t_received=received - 3600)
        far = service._ahead(service.estimator.step(stale), stale)
        assert far.ahead.horizon == 0.0 and service.horizons_clamped == 1
    finally:
        context.destroy(linger=0)


def test_vision_s_ids_start_tracking_when_every_robot_is_labelled():
    context = zmq.asyncio.Context()
    service = EstimatorService(context, "inproc://v", "inproc://w", "inproc://world",
                               EstimatorConfig(), None, line_up=2, from_ids=True)
    try:
        row = (Pose(0.4, 0.0, 0.0), Pose(-0.4, 0.0, 0.0))
        assert not service._start_from(VisionFrame(0.0, own=row))  # anonymous: wait
        assert not service._start_from(VisionFrame(0.0, own=row, own_ids=(5, None)))
        assert "waiting for 2 own robots labelled by vision" in service.report()
        assert service._start_from(VisionFrame(0.1, own=row, own_ids=(5, 3)))
        world = service.estimator.step(VisionFrame(0.1, own=row, own_ids=(5, 3)))
        assert [(r.id, round(r.pose.x, 3)) for r in world.own] == [(3, -0.4), (5, 0.4)]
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


def test_a_source_whose_clock_goes_back_restarts_tracking_from_the_last_poses():
    context, service = _service()
    try:
        frame = (Pose(-0.5, 0, 0), Pose(0, 0, 0), Pose(0.5, 0, 0))
        assert service.track(VisionFrame(100.0, own=frame)) is not None
        assert service.track(VisionFrame(99.99, own=frame)) is None  # a late one: dropped
        assert service.counters.errors == 1
        again = service.track(VisionFrame(5.0, own=frame))  # camera system restarted
        assert again is not None and service.restarts == 1
        assert [round(r.pose.x, 3) for r in again.own] == [-0.5, 0.0, 0.5]
        assert "1 restarts (the source's clock went back)" in service.report()
    finally:
        context.destroy(linger=0)


def test_tracker_packets_are_stamped_in_unix_time_whatever_the_source_s_clock():
    context, service = _service()
    try:
        simulated = VisionFrame(5.0, t_received=1.8e9)  # the simulated field's clock
        assert service._captured(simulated) == 1.8e9
        ssl_vision = VisionFrame(1.8e9 - 0.03, t_received=1.8e9)  # SSL-Vision: Unix time
        assert service._captured(ssl_vision) == 1.8e9 - 0.03
    finally:
        context.destroy(linger=0)
