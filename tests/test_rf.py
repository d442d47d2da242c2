"""The RF broadcaster: its watchdog by the clock, and real frames over socket:// to a dongle."""

import asyncio

import pytest

from mi20.protocol.messages import WheelsMessage
from mi20.protocol.radio import RadioFrame, RadioReceiver, WheelCommand
from mi20.services.rf import Broadcaster, RfService

GO = WheelsMessage(0.0, ((1, 1.0, 1.2), (2, -0.5, 0.5)))


def _decode(data):
    [frame] = RadioReceiver().feed(data)
    return frame


def test_nothing_is_sent_before_any_command():
    assert Broadcaster().tick(0.0) is None
    assert Broadcaster().stop() is None


def test_fresh_commands_go_out_with_a_rising_sequence():
    b = Broadcaster(stale_after=0.1)
    b.command(10.0, GO)
    first, second = _decode(b.tick(10.01)), _decode(b.tick(10.02))
    assert first.commands == (WheelCommand(1, 1.0, 1.2), WheelCommand(2, -0.5, 0.5))
    assert second.sequence == first.sequence + 1


def test_stale_commands_become_stop_for_every_robot():
    b = Broadcaster(stale_after=0.1)
    b.command(10.0, GO)
    assert _decode(b.tick(10.1)).commands[0].left == 1.0  # exactly 100 ms: still fresh
    stopped = _decode(b.tick(10.101))
    assert stopped.commands == (WheelCommand(1, 0.0, 0.0), WheelCommand(2, 0.0, 0.0))
    b.command(10.2, WheelsMessage(0.0, ((1, 0.3, 0.3),)))  # commands again: it resumes
    resumed = _decode(b.tick(10.21))
    assert resumed.commands == (WheelCommand(1, 0.3, 0.3), WheelCommand(2, -0.5, 0.5))


def test_the_sequence_wraps_at_a_byte():
    b = Broadcaster()
    b.command(0.0, GO)
    sequences = [_decode(b.tick(0.0)).sequence for _ in range(258)]
    assert sequences[255:] == [255, 0, 1]


@pytest.mark.asyncio
async def test_rf_writes_frames_to_a_dongle_and_stops_the_robots_when_commands_stop():
    loop = asyncio.get_running_loop()
    heard: list[tuple[float, RadioFrame]] = []
    got_frame = asyncio.Event()

    async def dongle(reader, writer):
        receiver = RadioReceiver()
        while data := await reader.read(256):
            for frame in receiver.feed(data):
                heard.append((loop.time(), frame))
                got_frame.set()
        writer.close()

    server = await asyncio.start_server(dongle, "127.0.0.1", 0)
    port = server.sockets[0].getsockname()[1]
    rf = RfService(f"socket://127.0.0.1:{port}", period=0.01, stale_after=0.1)
    stop = asyncio.Event()
    task = asyncio.create_task(rf.run(stop))
    rf.command(GO)  # the decision module's last command ...
    last_command = loop.time()

    async def until(predicate, timeout=3.0):
        async def wait():
            while not predicate():
                got_frame.clear()
                await got_frame.wait()
        await asyncio.wait_for(wait(), timeout)

    def stopped(entry):
        return all(c.left == 0.0 and c.right == 0.0 for c in entry[1].commands)

    await until(lambda: any(not stopped(e) for e in heard))
    await until(lambda: heard and stopped(heard[-1]))  # ... then it died
    first_stop = next(t for t, f in heard if stopped((t, f)))
    assert first_stop - last_command < 0.1 + 0.01 + 0.05  # stale limit, a tick, slack
    count = len(heard)
    stop.set()  # shutting down sends one more stop
    await asyncio.wait_for(task, 3.0)
    await until(lambda: len(heard) > count)
    assert stopped(heard[-1])
    server.close()
    await server.wait_closed()


@pytest.mark.asyncio
async def test_rf_keeps_trying_until_the_dongle_is_there():
    import socket as sockets

    probe = sockets.socket()
    probe.bind(("127.0.0.1", 0))
    port = probe.getsockname()[1]
    probe.close()  # nothing listens there yet
    rf = RfService(f"socket://127.0.0.1:{port}", period=0.01)
    rf.command(GO)
    stop = asyncio.Event()
    task = asyncio.create_task(rf.run(stop))
    heard = asyncio.Event()

    async def dongle(reader, writer):
        if await reader.read(64):
            heard.set()
        writer.close()

    async def until_errors():
        while rf.write_errors == 0:
            await asyncio.sleep(0.01)
    await asyncio.wait_for(until_errors(), 3.0)  # it failed at least once ...
    server = await asyncio.start_server(dongle, "127.0.0.1", port)
    await asyncio.wait_for(heard.wait(), 3.0)  # ... and then got through
    stop.set()
    await asyncio.wait_for(task, 3.0)
    server.close()
    await server.wait_closed()


def test_a_frame_is_written_directly_only_while_the_port_has_room():
    import socket

    import serial

    from mi20.services.rf import _writable_now

    assert _writable_now(serial.serial_for_url("loop://"))  # in memory: never blocks
    with socket.create_server(("127.0.0.1", 0)) as server:  # a dongle that never reads
        port = serial.serial_for_url(f"socket://127.0.0.1:{server.getsockname()[1]}")
        peer, _ = server.accept()
        try:
            assert _writable_now(port)
            port._socket.setblocking(False)
            with pytest.raises(BlockingIOError):  # fill the kernel's buffers on both ends
                while True:
                    port._socket.send(b"\xa5" * 65536)
            assert not _writable_now(port)  # now a write would block: it goes to a thread
        finally:
            peer.close()
            port.close()


@pytest.mark.asyncio
async def test_the_socket_port_sends_without_nagle_delay():
    import socket

    with socket.create_server(("127.0.0.1", 0)) as server:
        rf = RfService(f"socket://127.0.0.1:{server.getsockname()[1]}")
        port = await asyncio.to_thread(rf._open)
        try:
            assert port._socket.getsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY) == 1
        finally:
            port.close()
