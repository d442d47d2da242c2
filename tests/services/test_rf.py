"""The RF broadcaster: its watchdog by the clock, and real frames over socket:// to a dongle."""

import asyncio

import pytest

from mi20.protocol.messages import WheelsMessage
from mi20.protocol.radio import RadioFrame, RadioReceiver, WheelCommand
from mi20.services.nodes.radio_port import Broadcaster, RfService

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
    # the stale limit, a tick, and what a loaded 2-core machine adds to a wake-up
    assert first_stop - last_command < 0.1 + 0.01 + 0.15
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


def test_a_frame_is_written_at_once_as_far_as_the_port_takes_it():
    import socket

    import serial

    from mi20.services.nodes.radio_port import _write_now

    loop = serial.serial_for_url("loop://")  # in memory: never blocks
    assert _write_now(loop, b"\xa5\x01") == 2 and loop.read(2) == b"\xa5\x01"
    with socket.create_server(("127.0.0.1", 0)) as server:  # a dongle that never reads
        port = serial.serial_for_url(f"socket://127.0.0.1:{server.getsockname()[1]}")
        peer, _ = server.accept()
        try:
            assert _write_now(port, b"\xa5" * 40) == 40
            while _write_now(port, b"\xa5" * 65536) > 0:  # fill the kernel's buffers
                pass
            assert _write_now(port, b"\xa5" * 40) == 0  # the rest would go to a thread
        finally:
            peer.close()
            port.close()


@pytest.mark.asyncio
async def test_a_cancelled_write_finishes_before_the_next_one_starts():
    """The final stop frame must not interleave with a frame still being written."""
    import threading

    from mi20.services.nodes.radio_port import _finish_in_thread

    inside = threading.Event()
    release = threading.Event()
    log = []

    def slow_write():
        inside.set()
        release.wait(5.0)
        log.append("first done")

    task = asyncio.create_task(_finish_in_thread(slow_write))
    await asyncio.to_thread(inside.wait, 5.0)
    task.cancel()
    await asyncio.sleep(0)  # let the cancellation arrive while the thread still writes
    assert not task.done()  # it waits for the thread instead of leaving it behind
    release.set()
    with pytest.raises(asyncio.CancelledError):
        await task
    assert log == ["first done"]


def test_more_robots_than_a_radio_frame_carries_are_refused_whole():
    from mi20.protocol.radio import MAX_ROBOTS, RadioError

    broadcaster = Broadcaster()
    broadcaster.command(0.0, GO)
    too_many = WheelsMessage(0.0, tuple((i, 0.5, 0.5) for i in range(10, 10 + MAX_ROBOTS)))
    with pytest.raises(RadioError, match=f"{MAX_ROBOTS + 2} robots commanded"):
        broadcaster.command(0.01, too_many)
    sent = _decode(broadcaster.tick(0.02))  # what it had before goes on, unchanged
    assert [(c.id, c.left, c.right) for c in sent.commands] == [(1, 1.0, 1.2), (2, -0.5, 0.5)]


@pytest.mark.asyncio
async def test_the_socket_port_sends_without_nagle_delay():
    import socket

    with socket.create_server(("127.0.0.1", 0)) as server:
        rf = RfService(f"socket://127.0.0.1:{server.getsockname()[1]}")
        await asyncio.to_thread(rf._open)
        try:
            assert rf.port._socket.getsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY) == 1
        finally:
            rf.port.close()


@pytest.mark.asyncio
async def test_the_rf_service_counts_commands_it_cannot_broadcast_and_goes_on():
    import os
    import pty

    import zmq.asyncio

    from mi20.protocol.radio import MAX_ROBOTS
    from mi20.services.links import Publisher
    from mi20.services.nodes import RadioService

    dongle, device = pty.openpty()  # a serial line nobody needs to read for this test
    context = zmq.asyncio.Context()
    link = Publisher(context, "inproc://wheels-rf-test")
    service = RadioService(context, "inproc://wheels-rf-test", os.ttyname(device))
    service.connect()  # (no server to start: start() does nothing)
    stop = asyncio.Event()
    task = asyncio.create_task(service.run(stop))
    too_many = WheelsMessage(0.0, tuple((i, 0.5, 0.5) for i in range(1, MAX_ROBOTS + 2)))

    async def until(condition, message):
        while not condition():  # PUB/SUB drops what it sends before the subscription
            await link.send(message)
            await asyncio.sleep(0.01)

    try:
        await asyncio.wait_for(until(lambda: service.rejected > 0, too_many), 5.0)
        assert not task.done()  # the service lives on
        await asyncio.wait_for(until(lambda: service.rf.frames_written > 0, GO), 5.0)
    finally:
        stop.set()
        await asyncio.wait_for(task, 5.0)
        await service.close()
        link.close()
        context.destroy(linger=0)
        os.close(dongle)
        os.close(device)
    assert service.rf.broadcaster.stops_sent == 1  # and it stopped the robots at the end


@pytest.mark.asyncio
async def test_rf_drives_a_device_path_like_the_real_dongle():
    """A pseudo-terminal stands in for the USB dongle's /dev/ttyUSB0: frames written to the
    device path come out whole at the other end, with the stop frame last."""
    import os
    import pty
    import termios
    import tty

    dongle, device = pty.openpty()
    tty.setraw(device)  # a dongle's line passes bytes as they are
    rf = RfService(os.ttyname(device), period=0.01, baudrate=57600)
    stop = asyncio.Event()
    task = asyncio.create_task(rf.run(stop))
    receiver, frames = RadioReceiver(), []
    loop = asyncio.get_running_loop()
    try:
        rf.command(GO)
        while not frames:
            frames += receiver.feed(await loop.run_in_executor(None, os.read, dongle, 256))
        assert termios.tcgetattr(device)[5] == termios.B57600  # the line's output speed
        stop.set()
        await asyncio.wait_for(task, 5.0)
        while not any(all(c.left == c.right == 0.0 for c in f.commands) for f in frames):
            frames += receiver.feed(await loop.run_in_executor(None, os.read, dongle, 256))
    finally:
        stop.set()
        await asyncio.gather(task, return_exceptions=True)
        os.close(dongle)
        os.close(device)
    assert [(c.id, c.left, c.right) for c in frames[0].commands] == [(1, 1.0, 1.2),
                                                                      (2, -0.5, 0.5)]
    assert receiver.errors == 0


@pytest.mark.parametrize("url", ["loop://", "alt:///dev/ttyUSB0?class=PosixPollSerial", ""])
def test_a_port_url_the_broadcaster_cannot_drive_is_refused_at_once(url):
    with pytest.raises(ValueError, match="radio port") as caught:
        RfService(url)
    assert url == "" or "use a device path" in str(caught.value)


@pytest.mark.asyncio
async def test_the_radio_s_state_says_whether_its_port_opened_and_why_not():
    import os
    import pty

    missing = RfService("/dev/ttyDOESNOTEXIST", period=0.01, retry_every=0.01)
    stop = asyncio.Event()
    task = asyncio.create_task(missing.run(stop))

    async def until(condition):
        while not condition():
            await asyncio.sleep(0.01)
    await asyncio.wait_for(until(lambda: missing.write_errors >= 3), 5.0)  # tried, again
    stop.set()
    await asyncio.wait_for(task, 5.0)
    state = missing.state()
    assert not state.port_open and not state.ever_opened and state.frames_written == 0
    assert "No such file or directory" in state.last_error
    assert "port closed" in state.describe() and "last: " in state.describe()

    dongle, device = pty.openpty()
    present, stop = RfService(os.ttyname(device), period=0.01), asyncio.Event()
    task = asyncio.create_task(present.run(stop))
    try:  # opened at start, before any command
        await asyncio.wait_for(until(lambda: present.state().port_open), 5.0)
        assert present.state().ever_opened and present.state().last_error is None
    finally:
        stop.set()
        await asyncio.wait_for(task, 5.0)
        os.close(dongle)
        os.close(device)


def test_a_port_not_open_yet_is_warned_about_only_once_it_stays_closed(caplog):
    """At start-up the simulator's dongle may still be starting: the first failed opens are
    not worth a warning; a port still closed after a second of tries is."""
    import logging

    from mi20.services.nodes.radio_port import STILL_CLOSED

    missing = RfService("/dev/ttyDOESNOTEXIST")
    with caplog.at_level(logging.WARNING):
        for _ in range(STILL_CLOSED - 1):
            missing._failed(OSError("No such file or directory"))
        assert not caplog.records
        missing._failed(OSError("No such file or directory"))
    [record] = caplog.records
    assert "/dev/ttyDOESNOTEXIST" in record.getMessage() and "(4 failures)" in record.getMessage()


@pytest.mark.asyncio
async def test_commands_every_period_are_each_one_frame_with_no_tick_between():
    """A decision module answering a camera of the radio's rate: each command is sent at once
    and the tick waits a period after it, so no tick frame lands between two commands (a
    tick on its own clock did, in the middle of every frame's way to the radio)."""
    loop = asyncio.get_running_loop()
    heard = 0
    got_frame = asyncio.Event()

    async def dongle(reader, writer):
        nonlocal heard
        receiver = RadioReceiver()
        while data := await reader.read(256):
            heard += len(receiver.feed(data))
            got_frame.set()
        writer.close()

    async def until_heard(count):
        while heard < count:
            got_frame.clear()
            await got_frame.wait()

    server = await asyncio.start_server(dongle, "127.0.0.1", 0)
    port = server.sockets[0].getsockname()[1]
    period, commands = 0.1, 8
    rf = RfService(f"socket://127.0.0.1:{port}", period=period, stale_after=1.0)
    rf.command(GO)
    stop = asyncio.Event()
    task = asyncio.create_task(rf.run(stop))
    await asyncio.wait_for(until_heard(1), 3.0)  # the first tick, at start
    start = loop.time()
    for k in range(commands):  # half a period out of phase with a tick on its own clock
        await asyncio.sleep(max(0.0, start + (k + 0.5) * period - loop.time()))  # the pace
        rf.command(GO)
        assert await rf.send_now()
    ticks = rf.frames_written - 1 - commands
    stop.set()
    await asyncio.wait_for(task, 3.0)
    server.close()
    await server.wait_closed()
    # a fixed tick would add one a period (8); a late wake-up on a loaded machine, a few
    assert ticks <= 2, f"{ticks} tick frames between {commands} commands a period apart"
