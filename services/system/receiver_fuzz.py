"""Fuzzing a running vision receiver: mutated and random messages over loopback TCP into a
``VisionService`` in this process, behind ``mi20 fuzz``."""

from __future__ import annotations

import asyncio
import random
from dataclasses import dataclass

import zmq
import zmq.asyncio

from mi20.protocol import fuzzing, messages
from mi20.services.links import LinkOptions
from mi20.services.nodes import VisionService
from mi20.world import VisionFrame

#: Inputs sent at a time, and how many may still be on their way when the next go: together
#: fewer than the receiving link's high-water mark, beyond which a subscriber drops
#: messages (ZeroMQ's rule for SUB sockets).
BATCH = LinkOptions().high_water_mark // 2


@dataclass
class ReceiverReport(fuzzing.FuzzReport):
    """A running receiver's view: ``problem`` says if it died, lost inputs or stopped
    passing good frames on."""

    problem: str | None = None
    inputs_reported: int = 0  # to the progress bar


def fuzz_vision_receiver(inputs: int, seed: int = 0, progress=None) -> ReceiverReport:
    """``inputs`` mutated and random messages over loopback TCP into a vision receiver
    running in this process; every one must be counted (received or rejected), the
    receiver must live on, and a good frame must still come out at the end."""
    return asyncio.run(_fuzz_vision_receiver(inputs, seed, progress))


async def _fuzz_vision_receiver(inputs: int, seed: int, progress) -> ReceiverReport:
    report = ReceiverReport("vision receiver")
    context = zmq.asyncio.Context()
    service = VisionService(context, "tcp://127.0.0.1:*", "tcp://127.0.0.1:*")
    await service.start()
    camera = context.socket(zmq.PUB)
    camera.setsockopt(zmq.LINGER, 0)
    camera.setsockopt(zmq.SNDHWM, 10 * BATCH)  # never the limit: the sender waits first
    camera.connect(service.source.socket.getsockopt_string(zmq.LAST_ENDPOINT))
    stop = asyncio.Event()
    task = asyncio.create_task(service.run(stop))
    source, loop = service.source, asyncio.get_running_loop()

    def counted() -> int:
        return source.received + source.rejected

    try:
        # the subscription first: good frames until one is counted, then no more in flight
        probe = messages.encode(VisionFrame(0.0, frame_number=0))
        deadline = loop.time() + 10.0
        while counted() == 0 and not task.done():
            if loop.time() > deadline:
                report.problem = "it took no frame in 10 s: the link never came up"
                return report
            await camera.send(probe)
            await asyncio.sleep(0.05)
        base, settled = counted(), loop.time()
        while loop.time() - settled < 0.25:
            await asyncio.sleep(0.05)
            if counted() != base:
                base, settled = counted(), loop.time()
        received_before = source.received
        stream = fuzzing.mutations(fuzzing.seed_messages(), random.Random(seed))
        sent = 0
        while sent < inputs and not task.done():
            batch = min(BATCH, inputs - sent)
            for _ in range(batch):
                await camera.send(next(stream))
            sent += batch
            report.inputs = sent
            if progress and sent % 10_000 < batch:
                progress(sent - report.inputs_reported)
                report.inputs_reported = sent
            wanted = sent - BATCH
            if not await _until(lambda wanted=wanted: counted() - base >= wanted or task.done(),
                                10.0):
                break  # inputs were lost: said below
        await _until(lambda: counted() - base >= sent or task.done(), 10.0)
        report.accepted = source.received - received_before
        report.rejected = counted() - base - report.accepted
        if task.done():
            report.problem = f"it died: {task.exception()!r}"
        elif counted() - base != sent:
            report.problem = f"{sent - (counted() - base)} of {sent} inputs never counted"
        else:  # it still passes good frames on
            before = service.counters.frames
            await camera.send(messages.encode(VisionFrame(1.0, frame_number=1)))
            await _until(lambda: service.counters.frames > before, 5.0)
            if service.counters.frames != before + 1:
                report.problem = "a good frame after the fuzzing did not come out"
    finally:
        stop.set()
        await asyncio.gather(task, return_exceptions=True)
        await service.close()
        context.destroy(linger=0)
    return report


async def _until(condition, timeout: float) -> bool:
    """Wait (yielding to the receiver) until ``condition()`` holds; False on timeout."""
    loop = asyncio.get_running_loop()
    deadline = loop.time() + timeout
    while not condition():
        if loop.time() > deadline:
            return False
        await asyncio.sleep(0)
    return True
