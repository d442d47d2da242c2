"""The machine's floor for ``mi20 bench --pipeline``: the pipeline's shape (four ZeroMQ
hops, then a radio frame over TCP) with no work at any stage, at the same rate: in one
process over ``inproc://`` like the all-in-one mode, or through four relay processes over
``tcp://`` like the networked one. What it measures is what the host, the event loop and
the links cost; the pipeline's own figures mean most as ratios to it, measured in the same
run. ``python -m mi20.services.system.pipeline_floor IN OUT`` is one relay process."""

from __future__ import annotations

import asyncio
import contextlib
import sys
import time

import zmq.asyncio

from mi20.geometry import Pose
from mi20.services.links import Publisher, Subscriber
from mi20.world import BallDetection, VisionFrame

RELAYS = 4  # vision, estimator, decision, rf: each passes the message on
RADIO_FRAME = 40  # bytes: about a 5-robot radio frame; it starts with the frame number


def _frame(number: int) -> VisionFrame:
    """A 5v5 camera frame, so each hop checks and copies what the real ones carry."""
    robots = tuple(Pose(0.2 * k - 0.5, 0.1 * k, 0.0) for k in range(5))
    return VisionFrame(number / 60.0, robots, robots, (BallDetection(0.0, 0.0),), number)


async def measure_floor(seconds: float, networked: bool = False,
                        rate: float = 60.0) -> list[float]:
    """Latencies (s) of camera frames passed through the empty chain for ``seconds``."""
    context = zmq.asyncio.Context()
    heard: dict[int, float] = {}  # frame number -> when its radio frame arrived
    arrived = asyncio.Event()
    readers: list[asyncio.Task] = []

    async def dongle(reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        readers.append(asyncio.current_task())
        with contextlib.suppress(asyncio.IncompleteReadError, ConnectionError):
            while True:
                frame = await reader.readexactly(RADIO_FRAME)
                heard[int.from_bytes(frame[:8], "little")] = time.perf_counter()
                arrived.set()
        writer.close()

    server = await asyncio.start_server(dongle, "127.0.0.1", 0)
    radio = "radio:{}:{}".format(*server.sockets[0].getsockname()[:2])
    camera = Publisher(context, "tcp://127.0.0.1:*" if networked else "inproc://floor-0")
    relays: list = []
    sent: dict[int, float] = {}
    try:
        relays = await (_start_processes(camera.endpoint, radio, relays) if networked
                        else _start_tasks(context, radio, relays))
        number = await _until_connected(camera, heard, arrived)
        loop = asyncio.get_running_loop()
        next_send = loop.time()
        end = next_send + seconds
        while loop.time() < end:
            number += 1
            sent[number] = time.perf_counter()
            await camera.send(_frame(number))
            next_send += 1.0 / rate
            await asyncio.sleep(max(0.0, next_send - loop.time()))  # the camera's pace
        with contextlib.suppress(TimeoutError):  # the last frames' answers
            await asyncio.wait_for(_until(lambda: number in heard, arrived), 1.0)
    finally:
        await _stop(relays)
        if readers:
            await asyncio.wait(readers, timeout=1.0)
        server.close()
        await server.wait_closed()
        camera.close()
        context.destroy(linger=0)
    return [heard[n] - t for n, t in sent.items() if n in heard]


async def _until(condition, event: asyncio.Event) -> None:
    while not condition():
        event.clear()
        await event.wait()


async def relay(context: zmq.asyncio.Context, source: str, target: str,
                ready: asyncio.Future | None = None) -> None:
    """Receive (and check), send on: to the next link, or as a radio frame carrying the
    frame number to a dongle. ``ready`` gets the address the next relay subscribes to."""
    try:
        inbound = Subscriber(context, source)
        if target.startswith("radio:"):
            _, host, port = target.split(":")
            _, writer = await asyncio.open_connection(host, int(port))
            outbound, endpoint = None, ""
        else:
            outbound = Publisher(context, target)
            endpoint = outbound.endpoint
    except Exception as exc:
        if ready is not None:
            ready.set_exception(exc)
        raise
    if ready is not None:
        ready.set_result(endpoint)
    try:
        while True:
            message = await inbound.receive()
            if outbound is not None:
                await outbound.send(message)
            elif isinstance(message, VisionFrame):
                writer.write(message.frame_number.to_bytes(8, "little").ljust(RADIO_FRAME,
                                                                               b"\xa5"))
    finally:
        inbound.close()
        if outbound is not None:
            outbound.close()
        else:
            writer.close()


async def _start_tasks(context: zmq.asyncio.Context, radio: str,
                       started: list) -> list[asyncio.Task]:
    """The relays as tasks of this process, linked in-process; each added to ``started``
    as it starts, so a failure part way leaves nothing running."""
    loop = asyncio.get_running_loop()
    for k in range(RELAYS):
        target = radio if k == RELAYS - 1 else f"inproc://floor-{k + 1}"
        ready = loop.create_future()
        started.append(asyncio.create_task(
            relay(context, f"inproc://floor-{k}", target, ready)))
        await ready
    return started


async def _start_processes(camera: str, radio: str, started: list) -> list:
    """The relays as processes linked over TCP, each subscribing to the one before."""
    source = camera
    for k in range(RELAYS):
        target = radio if k == RELAYS - 1 else "tcp://127.0.0.1:*"
        process = await asyncio.create_subprocess_exec(
            sys.executable, "-m", "mi20.services.system.pipeline_floor", source, target,
            stdout=asyncio.subprocess.PIPE)
        started.append(process)
        source = (await asyncio.wait_for(process.stdout.readline(), 30.0)).decode().strip()
        if not source and k < RELAYS - 1:
            raise RuntimeError(f"relay process {k + 1} did not start")
    return started


async def _stop(relays: list) -> None:
    for item in relays:
        if isinstance(item, asyncio.Task):
            item.cancel()
        elif item.returncode is None:
            item.kill()
    for item in relays:
        if isinstance(item, asyncio.Task):
            await asyncio.gather(item, return_exceptions=True)
        else:
            await item.wait()


async def _until_connected(camera: Publisher, heard: dict[int, float],
                           arrived: asyncio.Event) -> int:
    """Send until a frame makes it all the way (PUB/SUB drops what it sends before the
    subscriptions arrive); the last frame number used."""
    number = 0
    while not heard:
        number += 1
        await camera.send(_frame(number))
        with contextlib.suppress(TimeoutError):
            await asyncio.wait_for(_until(lambda: bool(heard), arrived), 0.1)
    return number


async def _relay_process(source: str, target: str) -> None:
    context = zmq.asyncio.Context()
    ready = asyncio.get_running_loop().create_future()
    task = asyncio.create_task(relay(context, source, target, ready))
    print(await ready, flush=True)  # where the next relay subscribes
    await task


if __name__ == "__main__":
    asyncio.run(_relay_process(sys.argv[1], sys.argv[2]))
