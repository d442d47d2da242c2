"""The machine's floor for ``mi20 bench --pipeline``: the pipeline's shape (four ZeroMQ
hops, then a radio frame over TCP) with no work at any stage, at the same rate: in one
process over ``inproc://`` like the all-in-one mode, or through four relay processes over
``tcp://`` like the networked one. What it measures is what the host, the event loop and
the links cost; the pipeline's own figures mean most as ratios to it, measured in the same
run. ``python -m mi20.services.pipeline_floor IN OUT`` is one relay process."""

from __future__ import annotations

import asyncio
import contextlib
import sys
import time

import zmq.asyncio

from mi20.protocol.messages import Heartbeat
from mi20.services.links import Publisher, Subscriber

RELAYS = 4  # vision, estimator, decision, rf: each passes the message on
RADIO_FRAME = b"\xa5" * 40  # about a 5-robot radio frame


async def measure_floor(seconds: float, networked: bool = False,
                        rate: float = 60.0) -> list[float]:
    """Latencies (s) of messages passed through the empty chain for ``seconds``."""
    context = zmq.asyncio.Context()
    heard: asyncio.Queue[float] = asyncio.Queue()
    readers: list[asyncio.Task] = []

    async def dongle(reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        readers.append(asyncio.current_task())
        while await reader.read(64):
            heard.put_nowait(time.perf_counter())
        writer.close()

    server = await asyncio.start_server(dongle, "127.0.0.1", 0)
    radio = "radio:{}:{}".format(*server.sockets[0].getsockname()[:2])
    camera = Publisher(context, "tcp://127.0.0.1:*" if networked else "inproc://floor-0")
    relays = await (_start_processes(camera.endpoint, radio) if networked
                    else _start_tasks(context, radio))
    latencies: list[float] = []
    try:
        await _until_connected(camera, heard)
        loop = asyncio.get_running_loop()
        next_send = loop.time()
        end = next_send + seconds
        while loop.time() < end:
            sent = time.perf_counter()
            await camera.send(Heartbeat(sent))
            with contextlib.suppress(TimeoutError):
                latencies.append(await asyncio.wait_for(heard.get(), 0.5) - sent)
            next_send += 1.0 / rate
            await asyncio.sleep(max(0.0, next_send - loop.time()))  # the camera's pace
    finally:
        await _stop(relays)
        await asyncio.wait(readers, timeout=1.0) if readers else None
        server.close()
        await server.wait_closed()
        camera.close()
        context.destroy(linger=0)
    return latencies


async def relay(context: zmq.asyncio.Context, source: str, target: str,
                ready: asyncio.Future | None = None) -> None:
    """Receive (and check), send on: to the next link, or as a radio frame to a dongle."""
    inbound = Subscriber(context, source)
    if target.startswith("radio:"):
        _, host, port = target.split(":")
        _, writer = await asyncio.open_connection(host, int(port))
        outbound = None
        endpoint = ""
    else:
        outbound = Publisher(context, target)
        endpoint = outbound.endpoint
    if ready is not None:
        ready.set_result(endpoint)
    try:
        while True:
            message = await inbound.receive()
            if outbound is not None:
                await outbound.send(message)
            else:
                writer.write(RADIO_FRAME)
    finally:
        inbound.close()
        if outbound is not None:
            outbound.close()
        else:
            writer.close()


async def _start_tasks(context, radio: str) -> list[asyncio.Task]:
    loop = asyncio.get_running_loop()
    tasks = []
    for k in range(RELAYS):
        target = radio if k == RELAYS - 1 else f"inproc://floor-{k + 1}"
        ready = loop.create_future()
        tasks.append(asyncio.create_task(relay(context, f"inproc://floor-{k}", target, ready)))
        await ready
    return tasks


async def _start_processes(camera: str, radio: str) -> list:
    processes, source = [], camera
    for k in range(RELAYS):
        target = radio if k == RELAYS - 1 else "tcp://127.0.0.1:*"
        process = await asyncio.create_subprocess_exec(
            sys.executable, "-m", "mi20.services.pipeline_floor", source, target,
            stdout=asyncio.subprocess.PIPE)
        processes.append(process)
        source = (await asyncio.wait_for(process.stdout.readline(), 30.0)).decode().strip()
    return processes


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


async def _until_connected(first: Publisher, heard: asyncio.Queue) -> None:
    """Send until a message makes it all the way (PUB/SUB drops what it sends before the
    subscriptions arrive), then drain what else arrived."""
    while True:
        await first.send(Heartbeat(0.0))
        try:
            await asyncio.wait_for(heard.get(), 0.1)
            break
        except TimeoutError:
            continue
    while not heard.empty():
        heard.get_nowait()


async def _relay_process(source: str, target: str) -> None:
    context = zmq.asyncio.Context()
    ready = asyncio.get_running_loop().create_future()
    task = asyncio.create_task(relay(context, source, target, ready))
    print(await ready, flush=True)  # where the next relay subscribes
    await task


if __name__ == "__main__":
    asyncio.run(_relay_process(sys.argv[1], sys.argv[2]))
