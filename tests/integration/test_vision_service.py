"""The vision receiver as a real process: a client sending garbage gets its messages dropped,
logged and counted, while another camera's frames all go through."""

import asyncio
import math
import sys

import msgpack
import pytest
import zmq.asyncio

from mi20.geometry import Pose
from mi20.protocol.messages import MAX_MESSAGE, encode
from mi20.services.links import LinkOptions, Publisher, Subscriber
from mi20.services.system.handshake import parse_bound
from mi20.world import VisionFrame

GOOD = VisionFrame(1.0, own=(Pose(0.1, 0.2, 0.3),), frame_number=0)
BAD = [  # in the order sent; the oversized one last, as it costs the rogue its connection
    b"\xc1\xc1 garbage",
    msgpack.packb({**msgpack.unpackb(encode(GOOD)), "timestamp": "noon"}),
    msgpack.packb({**msgpack.unpackb(encode(GOOD)), "timestamp": math.nan}),
    msgpack.packb({**msgpack.unpackb(encode(GOOD)), "version": 9}),
    b"\x00" * (MAX_MESSAGE + 1),
]


@pytest.mark.timeout(120)
def test_garbage_from_one_client_costs_the_others_nothing(system_file):
    async def scenario():
        process = await asyncio.create_subprocess_exec(
            sys.executable, "-m", "mi20.services.cli", "vision", "--config", str(system_file),
            stdout=asyncio.subprocess.PIPE, stderr=asyncio.subprocess.PIPE)
        # bound to port 0, started by hand: its first line says which ports it got
        line = await asyncio.wait_for(process.stdout.readline(), 60.0)
        links = parse_bound("vision", line.decode().strip())
        assert links is not None, line
        context = zmq.asyncio.Context()
        queued = LinkOptions(conflate=False)
        camera = Publisher(context, links["camera"], bind=False, options=queued)
        rogue = Publisher(context, links["camera"], bind=False, options=queued)
        out = Subscriber(context, links["vision"], options=queued)
        try:
            async def seen(number):
                while True:
                    frame = await out.receive()
                    if frame.frame_number == number:
                        return

            async def first():  # until the links are up
                while True:
                    await camera.send(GOOD)
                    try:
                        return await asyncio.wait_for(seen(0), 0.1)
                    except TimeoutError:
                        continue
            await asyncio.wait_for(first(), 60.0)
            for k in range(1, 41):
                await rogue.send_raw(BAD[min(k - 1, len(BAD) - 1)])
                await camera.send(VisionFrame(1.0 + k / 30, own=GOOD.own, frame_number=k))
                await asyncio.wait_for(seen(k), 5.0)  # every good frame comes through
        finally:
            for link in (camera, rogue, out):
                link.close()
            context.destroy(linger=0)
            process.terminate()
            _, err = await process.communicate()
        return process.returncode, err.decode()

    code, err = asyncio.run(scenario())
    assert code == 0  # it was still serving, and stopped cleanly on SIGTERM
    assert "dropped a bad message" in err
    assert "timestamp: expected a number, got str" in err
    assert "timestamp: not a finite number" in err
    assert "version 9 is not spoken here" in err
