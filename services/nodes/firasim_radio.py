"""The RF broadcaster's FIRASim backend: the broadcaster's commands (the latest fresh ones,
or stop) sent each tick as FIRASim command packets over UDP, instead of radio frames on a
serial port, so that mi20's loop drives a team in FIRASim."""

from __future__ import annotations

import asyncio
import contextlib
import logging
import socket

from mi20.protocol import firasim
from mi20.protocol.messages import WheelsMessage
from mi20.services.nodes.radio_port import Broadcaster, RadioState

log = logging.getLogger(__name__)

SCHEME = "firasim://"


def firasim_address(url: str) -> tuple[str, int]:
    """``firasim://HOST:PORT`` as (host, port); ValueError naming what is wrong."""
    host, _, port = url.removeprefix(SCHEME).rpartition(":")
    if not url.startswith(SCHEME) or not host or not port.isdigit() or \
            not 0 <= int(port) < 65536:
        raise ValueError(f"{url!r} is not firasim://HOST:PORT")
    return host, int(port)


class FiraSimRadio:
    """What ``RfService`` is for a serial port, for FIRASim: same commands, same watchdog
    (stale commands become a stop), same tick, and stop for every robot at the end."""

    def __init__(self, port_url: str, yellow: bool, period: float = 1 / 60,
                 stale_after: float = 0.1, wheel_radius: float = firasim.WHEEL_RADIUS) -> None:
        firasim_address(port_url)  # refused at once if it is not one
        self.port_url = port_url
        self.yellow = yellow
        self.wheel_radius = wheel_radius
        self.period = period
        self.broadcaster = Broadcaster(stale_after)
        self.socket = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.socket.setblocking(False)
        self.frames_written = 0
        self.write_errors = 0
        self.last_error: str | None = None
        self._due = -float("inf")  # loop time of the next tick: a period after the last packet

    def state(self) -> RadioState:
        return RadioState(self.port_url, self.frames_written, True, True, self.write_errors,
                          self.last_error)

    def command(self, message: WheelsMessage) -> None:
        self.broadcaster.command(asyncio.get_running_loop().time(), message)

    async def send_now(self) -> bool:
        """Send the latest commands at once, not at the next tick."""
        return self._send(self.broadcaster.tick_commands(asyncio.get_running_loop().time()))

    async def run(self, stop: asyncio.Event) -> None:
        """Send a tick whenever ``period`` went by without a packet, until ``stop`` is set,
        then stop every robot (the tick as ``RfService.run``'s)."""
        loop = asyncio.get_running_loop()
        self._due = loop.time()
        try:
            while not stop.is_set():
                if loop.time() >= self._due:
                    self._due = max(self._due + self.period, loop.time())
                    self._send(self.broadcaster.tick_commands(loop.time()))
                with contextlib.suppress(TimeoutError):
                    await asyncio.wait_for(stop.wait(), max(0.0, self._due - loop.time()))
        finally:
            self._send(self.broadcaster.stop_commands())
            self.socket.close()

    def close(self) -> None:
        """Close the socket (also when ``run`` never ran)."""
        self.socket.close()

    def _send(self, commands: dict[int, tuple[float, float]] | None) -> bool:
        if commands is None:
            return False
        try:
            data = firasim.encode_commands(commands, self.yellow, self.wheel_radius)
            self.socket.sendto(data, firasim_address(self.port_url))
        except (OSError, ValueError) as exc:  # no route, a name unknown, robot 0: counted
            self.write_errors += 1
            self.last_error = str(exc)
            if self.write_errors in (1, 10) or self.write_errors % 100 == 0:
                log.warning("FIRASim %s: %s (%d failures)", self.port_url, exc,
                            self.write_errors)
            return False
        self.frames_written += 1
        with contextlib.suppress(RuntimeError):  # (no loop: a stop sent after it closed)
            self._due = asyncio.get_running_loop().time() + self.period
        return True
