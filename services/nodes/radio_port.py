"""The RF broadcaster: wheel commands in, radio frames out (each new command at once, and a
tick whenever a period went by without a frame), to a serial port opened by pyserial URL (a
device path for the real dongle, ``socket://`` for the mock).

``Broadcaster`` is the sans-I/O part: it keeps the latest commands and, each tick, says what
to send; commands older than ``stale_after`` (100 ms) turn into a stop for every robot it has
commanded, and so does shutting down. ``RfService`` moves its frames to the port.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import math
import os
import socket
from dataclasses import dataclass

import serial
from serial.urlhandler.protocol_socket import Serial as SocketSerial

from mi20.protocol import radio
from mi20.protocol.messages import WheelsMessage

log = logging.getLogger(__name__)

#: The pyserial URLs the broadcaster writes to, beside a plain device path, and
#: ``firasim://HOST:PORT``, FIRASim's command port (not a serial port: UDP packets).
#: ``loop://`` is not one: nothing reads it, so it fills up; ``alt://``, ``cp2110://`` need
#: what is not here.
PORT_SCHEMES = ("socket://", "rfc2217://", "spy://", "hwgrep://", "firasim://")


#: Failed opens of a port never opened before the first warning: a second of retries.
STILL_CLOSED = 4


class PortUrlError(ValueError):
    """A radio port URL the broadcaster cannot drive."""


def port_url_problem(url: str) -> str | None:
    """Why the broadcaster cannot use this port URL, or None if it can."""
    if not url:
        return "is empty"
    if url.startswith("firasim://"):
        host, _, port = url.removeprefix("firasim://").rpartition(":")
        if host and port.isdigit() and int(port) < 65536:
            return None
        return f"{url!r} is not firasim://HOST:PORT (FIRASim's command port, e.g. 20011)"
    if "://" not in url or url.startswith(PORT_SCHEMES):
        return None
    return (f"{url!r} is not supported: use a device path (/dev/ttyUSB0) or "
            + ", ".join(f"{scheme}..." for scheme in PORT_SCHEMES))


#: How long a write may wait for a dongle that is not draining (s). Not shorter: pyserial
#: checks the deadline after each send, so a thread descheduled for longer than this (the
#: VMs here stall for up to 70 ms) reports a timeout for a frame that went out whole.
WRITE_TIMEOUT = 0.5


class Broadcaster:
    """What the radio says each tick: the latest fresh commands, or stop."""

    def __init__(self, stale_after: float = 0.1) -> None:
        self.stale_after = stale_after
        self._commands: dict[int, tuple[float, float]] = {}
        self._received_at: float | None = None
        self._sequence = 0
        self.stops_sent = 0

    def command(self, now: float, message: WheelsMessage) -> None:
        """Take new commands (received at ``now`` on the broadcaster's clock). RadioError,
        and nothing taken, if they would make more robots than one radio frame carries."""
        robots = set(self._commands) | {robot_id for robot_id, _, _ in message.commands}
        if len(robots) > radio.MAX_ROBOTS:
            raise radio.RadioError(f"{len(robots)} robots commanded: a radio frame carries "
                                   f"at most {radio.MAX_ROBOTS}")
        for robot_id, left, right in message.commands:
            self._commands[robot_id] = (left, right)
        self._received_at = now

    def stale(self, now: float) -> bool:
        return self._received_at is None or now - self._received_at > self.stale_after

    def tick(self, now: float) -> bytes | None:
        """The frame to send now, or None before any robot was ever commanded."""
        commands = self.tick_commands(now)
        return None if commands is None else self._frame(commands)

    def stop(self) -> bytes | None:
        """A frame that stops every robot ever commanded."""
        commands = self.stop_commands()
        return None if commands is None else self._frame(commands)

    def tick_commands(self, now: float) -> dict[int, tuple[float, float]] | None:
        """The commands to send now (stop, if stale), or None before any robot was ever
        commanded: for a backend with frames of its own."""
        if not self._commands:
            return None
        if self.stale(now):
            return self.stop_commands()
        return dict(self._commands)

    def stop_commands(self) -> dict[int, tuple[float, float]] | None:
        """Stop for every robot ever commanded (None if none was)."""
        if not self._commands:
            return None
        self.stops_sent += 1
        return {robot_id: (0.0, 0.0) for robot_id in self._commands}

    def _frame(self, commands: dict[int, tuple[float, float]]) -> bytes:
        frame = radio.encode_commands(self._sequence, [
            (i, left, right) for i, (left, right) in sorted(commands.items())])
        self._sequence = (self._sequence + 1) % 256
        return frame


@dataclass(frozen=True, slots=True)
class RadioState:
    """What the status shows of the radio: frames written, whether the port is open and
    ever was, and the last error (opening or writing), with how many there were."""

    port: str
    frames_written: int
    port_open: bool
    ever_opened: bool
    errors: int
    last_error: str | None

    def describe(self) -> str:
        line = (f"radio {self.port}: {self.frames_written} frames, port "
                f"{'open' if self.port_open else 'closed'}")
        if self.last_error:
            line += f", {self.errors} errors, last: {self.last_error}"
        return line


class RfService:
    """Writes the broadcaster's frames to the serial port: each new command at once
    (``send_now``), and the latest (or stop) whenever ``period`` seconds went by without a
    frame. The port is opened at start and, while it cannot be, tried again every
    ``retry_every`` seconds."""

    def __init__(self, port_url: str, period: float = 1 / 60, stale_after: float = 0.1,
                 baudrate: int = 115200, retry_every: float = 0.25) -> None:
        problem = port_url_problem(port_url)
        if problem:
            raise PortUrlError(f"radio port {problem}")
        self.port_url = port_url
        self.baudrate = baudrate
        self.port: serial.SerialBase | None = None
        self.period = period
        self.broadcaster = Broadcaster(stale_after)
        self.frames_written = 0
        self.write_errors = 0  # failed opens and writes
        self.last_error: str | None = None
        self.ever_opened = False
        self.retry_every = retry_every
        self._next_open = -math.inf  # loop time of the next attempt to open the port
        self._writing = asyncio.Lock()  # one frame on the wire at a time
        self._closed = False  # set once the final stop frame has gone out
        self._due = -math.inf  # loop time of the next tick: a period after the last frame

    def state(self) -> RadioState:
        return RadioState(self.port_url, self.frames_written, self.port is not None,
                          self.ever_opened, self.write_errors, self.last_error)

    def command(self, message: WheelsMessage) -> None:
        self.broadcaster.command(asyncio.get_running_loop().time(), message)

    async def send_now(self) -> bool:
        """Broadcast the latest commands at once, not at the next tick: new commands should
        not wait up to a tick on the way to the robots. True if a frame was written."""
        return await self._write(self.broadcaster.tick(asyncio.get_running_loop().time()))

    async def run(self, stop: asyncio.Event) -> None:
        """Broadcast until ``stop`` is set, then send stop to every robot and close. A tick
        comes ``period`` after the last frame written, not on a clock of its own: commands
        arriving every period are each sent at once and no tick falls between them (a
        fixed tick locked in phase with a camera of the same rate and, on most frames, landed
        in the middle of the frame's way to the radio: a third of a millisecond each)."""
        loop = asyncio.get_running_loop()
        self._due = loop.time()
        try:
            while not stop.is_set():
                if self.port is None:  # at start, and after the dongle went away
                    async with self._writing:
                        if not self._closed:
                            await self._open_locked()
                if loop.time() >= self._due:
                    self._due = max(self._due + self.period, loop.time())
                    await self._write(self.broadcaster.tick(loop.time()))
                with contextlib.suppress(TimeoutError):  # the tick's wait, cut short by stop
                    await asyncio.wait_for(stop.wait(), max(0.0, self._due - loop.time()))
        finally:
            self._next_open = -math.inf  # the last frame, stop, may try the port at once
            await self._write(self.broadcaster.stop())
            self._closed = True  # commands still arriving must not reopen the port
            if self.port is not None:
                self.port.close()
                self.port = None

    def _open(self) -> None:
        """Open the port (blocking: run in a thread) and keep it as ``self.port``."""
        port = serial.serial_for_url(self.port_url, baudrate=self.baudrate, timeout=0,
                                     write_timeout=WRITE_TIMEOUT)
        # socket:// (the mock dongle, or a dongle behind a serial-over-TCP server): frames are
        # small and the dongle never answers, so Nagle's algorithm could hold one back
        # waiting for a delayed ACK; pyserial has no option for it, hence its socket
        sock = getattr(port, "_socket", None)
        if isinstance(sock, socket.socket):
            sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self.port = port

    async def _write(self, data: bytes | None) -> bool:
        """Write a frame, opening the port first if needed. A dongle not there yet or
        unplugged costs that frame, is logged and counted, and is tried again next tick.
        True if the frame was written."""
        if data is None:
            return False
        async with self._writing:
            if self._closed:  # checked under the lock: a write queued behind the last one
                return False
            return await self._write_locked(data)

    async def _open_locked(self) -> bool:
        """Open the port unless an attempt failed less than ``retry_every`` ago; True if
        it is open. Kept even if cancelled meanwhile, so that it is closed at the end."""
        loop = asyncio.get_running_loop()
        if self.port is not None:
            return True
        if loop.time() < self._next_open:
            return False
        self._next_open = loop.time() + self.retry_every
        try:
            await _finish_in_thread(self._open)
        except (serial.SerialException, OSError) as exc:
            self._failed(exc)
            return False
        self.ever_opened = True
        log.info("radio port %s open", self.port_url)
        return True

    async def _write_locked(self, data: bytes) -> bool:
        if not await self._open_locked():
            return False  # the frame is lost; the watchdog's stop follows once it opens
        try:
            written = _write_now(self.port, data)  # no worker thread: ~0.3 ms saved a frame
            if written < len(data):  # the dongle is not draining: wait for it elsewhere
                await _finish_in_thread(self.port.write, data[written:])
            self.frames_written += 1
            self._due = asyncio.get_running_loop().time() + self.period  # the next tick
            return True
        except (serial.SerialException, OSError) as exc:
            if self.port is not None:
                self.port.close()
                self.port = None
            self._failed(exc)
            return False

    def _failed(self, exc: Exception) -> None:
        """Count an error of the port, keep it for the status, log the first and every
        100th; a port not open yet is logged once it stays closed for a second (at start-up
        the mock dongle's simulator may still be starting: no warning for that)."""
        self.write_errors += 1
        self.last_error = str(exc) or type(exc).__name__
        first = STILL_CLOSED if not self.ever_opened else 1
        if self.write_errors == first or self.write_errors % 100 == 0:
            log.warning("radio port %s: %s (%d failures)", self.port_url, self.last_error,
                        self.write_errors)


def _write_now(port: serial.SerialBase, data: bytes) -> int:
    """Write what the port takes at once, never blocking; the number of bytes written.
    pyserial's own write waits for the port after every chunk, so a device path's
    non-blocking descriptor and ``socket://``'s socket are written directly. Any other kind
    (``loop://`` in memory, or ``rfc2217://``, which must escape bytes) goes through
    pyserial, blocking at most ``WRITE_TIMEOUT``."""
    try:
        if type(port) is SocketSerial:
            return port._socket.send(data, socket.MSG_DONTWAIT)
        if type(port) is serial.Serial and isinstance(getattr(port, "fd", None), int):
            return os.write(port.fd, data)  # pyserial opens the device O_NONBLOCK
    except BlockingIOError:
        return 0
    port.write(data)
    return len(data)


async def _finish_in_thread(function, *args):
    """Run a blocking port call in a worker thread. If the caller is cancelled meanwhile,
    wait for the call to finish first: a frame half written while the next one (the final
    stop) starts, or a port opened and then forgotten, is worse than the wait."""
    call = asyncio.ensure_future(asyncio.to_thread(function, *args))
    try:
        return await asyncio.shield(call)
    except asyncio.CancelledError:
        with contextlib.suppress(Exception):
            await call
        raise
