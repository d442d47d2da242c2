"""The machine's floor for ``mi20 bench --pipeline``: the all-in-one pipeline's shape (four
in-process ZeroMQ hops, then a radio frame over TCP) with no work at any stage, at the same
rate. What it measures is what the host and the event loop cost; the pipeline's own figures
mean most as ratios to it, measured in the same run."""

from __future__ import annotations

import asyncio
import contextlib
import time

import zmq.asyncio

from mi20.protocol.messages import Heartbeat
from mi20.services.links import Publisher, Subscriber

HOPS = ("camera", "vision", "world", "wheels")  # the all-in-one's links, in order


async def measure_floor(seconds: float, rate: float = 60.0) -> list[float]:
    """Latencies (s) of messages passed through the empty chain for ``seconds``."""
    context = zmq.asyncio.Context()
    publishers = [Publisher(context, f"inproc://floor-{name}") for name in HOPS]
    subscribers = [Subscriber(context, f"inproc://floor-{name}") for name in HOPS]
    heard: asyncio.Queue[float] = asyncio.Queue()
    readers: list[asyncio.Task] = []

    async def dongle(reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        readers.append(asyncio.current_task())
        while await reader.read(64):
            heard.put_nowait(time.perf_counter())
        writer.close()

    server = await asyncio.start_server(dongle, "127.0.0.1", 0)
    _, radio = await asyncio.open_connection(*server.sockets[0].getsockname()[:2])

    async def relay(k: int) -> None:  # receive, decode, encode and send on: nothing else
        while True:
            message = await subscribers[k].receive()
            if k + 1 < len(HOPS):
                await publishers[k + 1].send(message)
            else:
                radio.write(b"\xa5" * 40)  # about a 5-robot radio frame

    relays = [asyncio.create_task(relay(k)) for k in range(len(HOPS))]
    latencies: list[float] = []
    try:
        await _until_connected(publishers[0], heard)
        loop = asyncio.get_running_loop()
        next_send = loop.time()
        end = next_send + seconds
        while loop.time() < end:
            sent = time.perf_counter()
            await publishers[0].send(Heartbeat(sent))
            with contextlib.suppress(TimeoutError):
                latencies.append(await asyncio.wait_for(heard.get(), 0.5) - sent)
            next_send += 1.0 / rate
            await asyncio.sleep(max(0.0, next_send - loop.time()))  # the camera's pace
    finally:
        for task in relays:
            task.cancel()
        await asyncio.gather(*relays, return_exceptions=True)
        radio.close()  # the dongle's reader sees the end and returns
        await asyncio.wait(readers, timeout=1.0)
        server.close()
        await server.wait_closed()
        context.destroy(linger=0)
    return latencies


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
