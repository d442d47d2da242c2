"""ZeroMQ links: real sockets over inproc and loopback TCP; bad messages counted, not fatal."""

import asyncio

import msgpack
import pytest
import zmq
import zmq.asyncio

from mi20.geometry import Pose
from mi20.protocol.messages import MAX_MESSAGE, Heartbeat
from mi20.services.links import LinkOptions, Publisher, Subscriber
from mi20.world import VisionFrame

pytestmark = pytest.mark.asyncio


@pytest.fixture
def context():
    ctx = zmq.asyncio.Context()
    yield ctx
    ctx.destroy(linger=0)


async def _deliver(pub, sub, message, timeout=5.0):
    """Send until the subscriber has this message (PUB/SUB drops what it sends before the
    subscription arrives; copies of earlier sends may still come first); waits on the
    socket, never a fixed sleep."""
    async def attempt():
        while True:
            await pub.send(message)
            try:
                got = await asyncio.wait_for(sub.receive(), 0.05)
            except TimeoutError:
                continue
            if got == message:
                return got
    return await asyncio.wait_for(attempt(), timeout)


async def test_inproc_round_trip(context):
    pub = Publisher(context, "inproc://vision")
    sub = Subscriber(context, "inproc://vision")
    frame = VisionFrame(1.5, own=(Pose(0.1, 0.2, 0.3),), frame_number=7)
    assert await _deliver(pub, sub, frame) == frame


async def test_tcp_on_a_free_port(context):
    pub = Publisher(context, "tcp://127.0.0.1:*")
    assert pub.endpoint.startswith("tcp://127.0.0.1:")
    sub = Subscriber(context, pub.endpoint)
    assert await _deliver(pub, sub, Heartbeat(3.0)) == Heartbeat(3.0)


async def test_a_bad_message_is_counted_and_the_link_goes_on(context):
    # without conflation, so that the bad messages are not simply replaced by newer ones
    queued = LinkOptions(conflate=False)
    pub = Publisher(context, "tcp://127.0.0.1:*", options=queued)
    sub = Subscriber(context, pub.endpoint, options=queued)
    await _deliver(pub, sub, Heartbeat(1.0))
    bad = msgpack.packb({"type": "heartbeat", "version": 1, "timestamp": float("nan")})
    await pub.send_raw(bad)
    await pub.send_raw(b"\xc1 not msgpack")
    assert await _deliver(pub, sub, Heartbeat(2.0)) == Heartbeat(2.0)
    assert sub.rejected == 2
    assert sub.last_error == "not a msgpack message (FormatError)" or "msgpack" in sub.last_error


async def test_an_oversized_message_drops_only_its_sender(context):
    # the receiver binds (as the vision receiver does); two cameras connect, one misbehaves
    queued = LinkOptions(conflate=False)
    sub = Subscriber(context, "tcp://127.0.0.1:*", bind=True, options=queued)
    endpoint = sub.socket.getsockopt_string(zmq.LAST_ENDPOINT)
    good = Publisher(context, endpoint, bind=False, options=queued)
    bad = Publisher(context, endpoint, bind=False, options=queued)
    await _deliver(good, sub, Heartbeat(1.0))
    await _deliver(bad, sub, Heartbeat(2.0))
    await bad.send_raw(b"\x00" * (MAX_MESSAGE + 1))  # libzmq closes that connection
    assert await _deliver(good, sub, Heartbeat(3.0)) == Heartbeat(3.0)
    assert sub.rejected == 0  # it never got as far as the checks


async def test_a_slow_subscriber_gets_the_latest_not_a_queue(context):
    pub = Publisher(context, "inproc://beats")
    sub = Subscriber(context, "inproc://beats")
    await _deliver(pub, sub, Heartbeat(0.0))
    for k in range(1, 200):
        await pub.send(Heartbeat(float(k)))
    seen = []
    while not seen or seen[-1] < 199.0:
        seen.append((await asyncio.wait_for(sub.receive(), 5.0)).timestamp)
    assert seen[-1] == 199.0
    assert len(seen) <= 2  # at most one stale message waited, never the 199 sent


PUBLISHER = """
import asyncio, sys, zmq.asyncio
from mi20.protocol.messages import Heartbeat
from mi20.services.links import Publisher

async def main():
    publisher = Publisher(zmq.asyncio.Context(), "tcp://127.0.0.1:*")
    print(publisher.endpoint, flush=True)
    while True:
        await publisher.send(Heartbeat(1.0))
        await asyncio.sleep(0.01)  # a publisher's own pace, not a test's wait

asyncio.run(main())
"""


async def _event(monitor, wanted, timeout):
    """Wait for the monitor event ``wanted``; return the loop time it came."""
    loop = asyncio.get_running_loop()

    async def wait():
        while True:
            event = zmq.utils.monitor.parse_monitor_message(await monitor.recv_multipart())
            if event["event"] == wanted:
                return loop.time()
    return await asyncio.wait_for(wait(), timeout)


@pytest.mark.timeout(60)
async def test_heartbeats_drop_a_frozen_peer_within_half_a_second_and_it_comes_back(context):
    """A process that stops (SIGSTOP: its TCP connection stays open, it just never answers)
    is noticed by the heartbeats alone; when it runs again the subscriber reconnects."""
    import signal
    import sys

    import zmq.utils.monitor

    process = await asyncio.create_subprocess_exec(sys.executable, "-c", PUBLISHER,
                                                   stdout=asyncio.subprocess.PIPE)
    sub = monitor = None
    try:
        endpoint = (await asyncio.wait_for(process.stdout.readline(), 30.0)).decode().strip()
        sub = Subscriber(context, endpoint)
        monitor = sub.socket.get_monitor_socket()
        # a heartbeat message arriving shows the link is up (the handshake event itself may
        # have come before the monitor was attached)
        assert isinstance(await asyncio.wait_for(sub.receive(), 10.0), Heartbeat)
        loop = asyncio.get_running_loop()
        process.send_signal(signal.SIGSTOP)
        frozen = loop.time()
        dropped = await _event(monitor, zmq.EVENT_DISCONNECTED, 5.0)
        assert dropped - frozen < 0.5
        process.send_signal(signal.SIGCONT)
        await _event(monitor, zmq.EVENT_HANDSHAKE_SUCCEEDED, 5.0)  # reconnected
        assert isinstance(await asyncio.wait_for(sub.receive(), 5.0), Heartbeat)
    finally:
        if sub is not None:
            sub.socket.disable_monitor()
            monitor.close(linger=0)
            sub.close()
        process.send_signal(signal.SIGCONT)
        process.kill()
        await process.wait()

