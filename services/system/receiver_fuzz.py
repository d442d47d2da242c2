"""Fuzzing a running vision receiver: mutated and random messages over loopback TCP into a
``VisionService`` in this process, behind ``mi20 fuzz``."""

from __future__ import annotations

import asyncio
import contextlib
import logging
import random
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import zmq
import zmq.asyncio

from mi20.protocol import fuzzing, messages
from mi20.services.links import REJECTION
from mi20.services.links import log as links_log
from mi20.services.nodes import VisionService
from mi20.world import VisionFrame

#: Inputs sent at a time: the next batch goes once all but the last are counted, so at most
#: ``2 * BATCH`` are in flight, far fewer than the receiving link's queue (``QUEUED``) holds.
BATCH = 5


@dataclass
class ReceiverReport(fuzzing.FuzzReport):
    """A running receiver's view: ``problem`` says if it died, lost inputs or stopped
    passing good frames on."""

    problem: str | None = None
    inputs_reported: int = 0  # to the progress bar


def fuzz_vision_receiver(inputs: int, seed: int = 0,
                         progress: Callable[[int], None] | None = None) -> ReceiverReport:
    """Mutated and random messages over loopback TCP into a vision receiver running here.

    Every input must be counted (received or rejected), the receiver must live on, and a
    good frame must still come out at the end.

    Parameters
    ----------
    inputs : int
        How many inputs to send.
    seed : int
        Seed of the inputs (the stream of ``fuzzing.fuzz_messages`` for the same seed).
    progress : callable, optional
        Called with the number of inputs sent since its last call.

    Returns
    -------
    ReceiverReport
        What the receiver counted, and ``problem`` if it died, lost inputs or stopped.
    """
    with _rejections_unlogged():
        return asyncio.run(_fuzz_vision_receiver(inputs, seed, progress))


class _Rejection(logging.Filter):
    """Drops a link's warning that it dropped a bad message: while fuzzing, every bad
    message is one sent on purpose, and the report counts them."""

    def filter(self, record: logging.LogRecord) -> bool:
        return not record.getMessage().startswith(REJECTION)


@contextlib.contextmanager
def _rejections_unlogged() -> Iterator[None]:
    """The links' rejection warnings held back while the block runs (other warnings pass)."""
    quiet = _Rejection()
    links_log.addFilter(quiet)
    try:
        yield
    finally:
        links_log.removeFilter(quiet)


async def _fuzz_vision_receiver(inputs: int, seed: int,
                                progress: Callable[[int], None] | None) -> ReceiverReport:
    report = ReceiverReport("vision receiver")
    context = zmq.asyncio.Context()
    service = VisionService(context, "tcp://127.0.0.1:*", "tcp://127.0.0.1:*")
    await service.start()
    camera = context.socket(zmq.XPUB)  # a publisher that hears the receiver subscribe
    camera.setsockopt(zmq.LINGER, 0)
    # No high-water mark: BATCH bounds what is in flight. libzmq checks the mark against the
    # peer's reads as last reported (every half mark, taken in at most once a millisecond
    # while sending), so a mark of 50 silently dropped an input with 9 in flight.
    camera.setsockopt(zmq.SNDHWM, 0)
    camera.connect(service.source.socket.getsockopt_string(zmq.LAST_ENDPOINT))
    stop = asyncio.Event()
    task = asyncio.create_task(service.run(stop))
    source = service.source

    def counted() -> int:
        return source.received + source.rejected

    try:
        if not await _subscribed(camera, task, 10.0):
            report.problem = "it did not subscribe in 10 s: the link never came up"
            return report
        base = counted()  # 0: nothing was sent before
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


async def _subscribed(camera: zmq.asyncio.Socket, task: asyncio.Task, timeout: float) -> bool:
    """Wait until the receiver's subscription reaches ``camera``, from when on every input
    sent reaches it (no slow joiner); False if the receiver died or ``timeout`` s passed."""
    subscription = asyncio.ensure_future(camera.recv())
    done, _ = await asyncio.wait({subscription, task}, timeout=timeout,
                                 return_when=asyncio.FIRST_COMPLETED)
    if subscription not in done:
        subscription.cancel()
        return False
    return True


async def _until(condition: Callable[[], bool], timeout: float) -> bool:
    """Wait (yielding to the receiver) until ``condition()`` holds; False on timeout."""
    loop = asyncio.get_running_loop()
    deadline = loop.time() + timeout
    while not condition():
        if loop.time() > deadline:
            return False
        await asyncio.sleep(0)
    return True
