"""The machine's floor for ``mi20 bench --pipeline``: the pipeline's shape with no work at
any stage, at the same rate: four ZeroMQ hops carrying what the pipeline's carry (a camera
frame, a vision frame, a 5v5 world state, wheel commands, which a second subscriber follows
as the estimator does), then a radio frame over TCP. In one process over ``inproc://`` like
the all-in-one mode, or through relay processes over ``tcp://`` like the networked one.
What it measures is what the host, the event loop and the links (their messages' checks
and copies included) cost; the pipeline's own figures mean most as ratios to it, measured
in the same run. ``python -m mi20.services.system.pipeline_floor IN OUT KIND`` is one
relay process."""

from __future__ import annotations

import asyncio
import contextlib
import dataclasses
import sys
import time

import zmq.asyncio

from mi20.geometry import Pose, Velocity
from mi20.protocol.messages import WheelsMessage
from mi20.services.links import Publisher, Subscriber
from mi20.team.decision import PROBE_ID
from mi20.world import BallDetection, BallState, RobotState, Visibility, VisionFrame, WorldState

#: What each relay sends on, in the pipeline's order: the vision receiver's frame, the
#: estimator's world state, the decision module's wheel commands, the broadcaster's radio
#: frame. The estimator also follows the wheel commands: a second subscriber of that link.
KINDS = ("vision", "world", "wheels", "radio")
RATE = 60.0  # frames/s: frame numbers travel as timestamps, number / RATE
RADIO_FRAME = 40  # bytes: about a 5-robot radio frame; it starts with the frame number
_POSES = tuple(Pose(0.2 * k - 0.5, 0.1 * k, 0.0) for k in range(5))
_ROBOTS = tuple(RobotState(k + 1, pose, Velocity(0.0, 0.0, 0.0), Visibility.SEEN, False,
                           pose, pose) for k, pose in enumerate(_POSES))


def _frame(number: int) -> VisionFrame:
    """A 5v5 camera frame, so each hop checks and copies what the real ones carry."""
    return VisionFrame(number / RATE, _POSES, _POSES, (BallDetection(0.0, 0.0),), number)


def _world(frame: VisionFrame) -> WorldState:
    """A 5v5 world state with the ball, the size of the estimator's."""
    return WorldState(frame.timestamp, frame.frame_number, _ROBOTS, _ROBOTS,
                      BallState(0.0, 0.0, 0.0, 0.0), 0, t_received=frame.t_received)


def _passed_on(kind: str, message):
    """What a relay of ``kind`` sends for ``message``; None if it sends nothing for it."""
    if kind == "vision" and isinstance(message, VisionFrame):
        return dataclasses.replace(message, t_received=time.time())
    if kind == "world" and isinstance(message, VisionFrame):
        return _world(message)
    if kind == "wheels" and isinstance(message, WorldState):
        commands = tuple((r.id, 0.1, 0.1) for r in message.own)
        return WheelsMessage(message.timestamp, (*commands, (PROBE_ID, message.frame_number / 1000,
                                                             0.0)), message.t_received)
    return None


def _radio_frame(message) -> bytes | None:
    """The broadcaster's stand-in: a radio frame carrying the frame number."""
    if not isinstance(message, WheelsMessage):
        return None
    return round(message.timestamp * RATE).to_bytes(8, "little").ljust(RADIO_FRAME, b"\xa5")


async def measure_floor(seconds: float, networked: bool = False,
                        rate: float = RATE) -> list[float]:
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


async def relay(context: zmq.asyncio.Context, source: str, target: str, kind: str,
                ready: asyncio.Future | None = None) -> None:
    """Receive (and check), send on what a stage of ``kind`` sends (``KINDS``): to the
    next link, or, for ``radio``, as a radio frame to a dongle; ``follow`` sends nothing
    (the estimator following the wheel commands). ``ready`` gets the address the next
    relay subscribes to."""
    try:
        inbound = Subscriber(context, source)
        outbound, endpoint, writer = None, "", None
        if kind == "radio":
            _, host, port = target.split(":")
            _, writer = await asyncio.open_connection(host, int(port))
        elif kind != "follow":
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
            if writer is not None:
                frame = _radio_frame(message)
                if frame is not None:
                    writer.write(frame)
            elif outbound is not None:
                sent = _passed_on(kind, message)
                if sent is not None:
                    await outbound.send(sent)
    finally:
        inbound.close()
        if outbound is not None:
            outbound.close()
        if writer is not None:
            writer.close()


async def _start_tasks(context: zmq.asyncio.Context, radio: str,
                       started: list) -> list[asyncio.Task]:
    """The relays as tasks of this process, linked in-process; each added to ``started``
    as it starts, so a failure part way leaves nothing running."""
    loop = asyncio.get_running_loop()
    chain = [(f"inproc://floor-{k}", f"inproc://floor-{k + 1}", kind)
             for k, kind in enumerate(KINDS)]
    chain[-1] = (chain[-1][0], radio, "radio")
    wheels = chain[KINDS.index("radio")][0]
    for source, target, kind in [*chain, (wheels, "", "follow")]:
        ready = loop.create_future()
        started.append(asyncio.create_task(relay(context, source, target, kind, ready)))
        await ready
    return started


async def _start_processes(camera: str, radio: str, started: list) -> list:
    """The relays as processes linked over TCP, each subscribing to the one before (and
    one more following the wheel commands)."""
    source, wheels = camera, ""
    for kind in KINDS:
        target = radio if kind == "radio" else "tcp://127.0.0.1:*"
        if kind == "radio":
            wheels = source
        started.append(process := await _relay_process_started(source, target, kind))
        source = (await asyncio.wait_for(process.stdout.readline(), 30.0)).decode().strip()
        if not source and kind != "radio":
            raise RuntimeError(f"the {kind} relay process did not start")
    started.append(process := await _relay_process_started(wheels, "-", "follow"))
    await asyncio.wait_for(process.stdout.readline(), 30.0)
    return started


async def _relay_process_started(source: str, target: str, kind: str):
    return await asyncio.create_subprocess_exec(
        sys.executable, "-m", "mi20.services.system.pipeline_floor", source, target, kind,
        stdout=asyncio.subprocess.PIPE)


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


async def _relay_process(source: str, target: str, kind: str) -> None:
    context = zmq.asyncio.Context()
    ready = asyncio.get_running_loop().create_future()
    task = asyncio.create_task(relay(context, source, target, kind, ready))
    print(await ready, flush=True)  # where the next relay subscribes
    await task


if __name__ == "__main__":
    asyncio.run(_relay_process(sys.argv[1], sys.argv[2], sys.argv[3]))
