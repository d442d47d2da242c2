"""The RF broadcaster's node: wheel commands from the link into the serial port's writer."""

from __future__ import annotations

import asyncio
import logging
from collections.abc import Mapping

import zmq.asyncio

from mi20.protocol import firasim
from mi20.protocol.messages import WheelsMessage
from mi20.protocol.radio import RadioError
from mi20.services.latency import StageLatency
from mi20.services.links import Subscriber
from mi20.services.nodes.base import Node, activity
from mi20.services.nodes.firasim_radio import SCHEME, FiraSimRadio
from mi20.services.nodes.radio_port import RfService

log = logging.getLogger(__name__)


class RadioService(Node):
    """Follows the wheel commands and has ``RfService`` broadcast them; when stopped, the
    broadcaster sends stop to every robot before ``run`` returns."""

    name = "rf"

    def __init__(self, context: zmq.asyncio.Context, wheels_url: str, port_url: str,
                 period: float = 1 / 60, stale_after: float = 0.1, baudrate: int = 115200,
                 yellow: bool = False, wheel_radius: float = firasim.WHEEL_RADIUS):
        """``port_url``: a serial port (device path or pyserial URL), or
        ``firasim://HOST:PORT`` to drive FIRASim's team (``yellow`` or blue)."""
        super().__init__()
        self.rf = (FiraSimRadio(port_url, yellow, period, stale_after, wheel_radius)
                   if port_url.startswith(SCHEME)
                   else RfService(port_url, period=period, stale_after=stale_after,
                                  baudrate=baudrate))
        self.wheels = Subscriber(context, None)
        self.links = [self.wheels]
        self.peers = {"wheels": (self.wheels, wheels_url)}
        self.latency = StageLatency()  # until the radio frame is written to the port
        self.rejected = 0  # wheels messages that could not be broadcast

    def connect(self, addresses: Mapping[str, str] | None = None) -> None:
        """Connect the wheels link; ``addresses["radio"]``, where given, is the port to open
        instead (the simulator's dongle, listening on a port it chose)."""
        super().connect(addresses)
        if addresses and "radio" in addresses:
            self.rf.port_url = addresses["radio"]

    def report(self) -> str:
        """Wheel commands in, radio frames out, and the port's state."""
        return activity(self.wheels.received, self.rf.frames_written,
                        self.wheels.rejected + self.rejected + self.rf.write_errors,
                        self.latency, self.rf.state().describe())

    def failure(self) -> str | None:
        """Why this run's radio never worked (its port never opened), or None."""
        state = self.rf.state()
        if state.ever_opened:
            return None
        return (f"the radio port {state.port} never opened: "
                f"{state.last_error or 'stopped before the first try'}")

    async def serve(self) -> None:
        # one long-lived receiving task (not new tasks per message: they cost ~0.1 ms)
        while True:
            message = await self.wheels.receive()
            if not isinstance(message, WheelsMessage):
                continue
            try:
                self.rf.command(message)
            except RadioError as exc:  # well-formed but not broadcastable: counted
                self.rejected += 1
                log.warning("wheel commands dropped (%d so far): %s", self.rejected, exc)
                continue
            if await self.rf.send_now():
                self.latency.mark(message.t_received)

    async def close(self) -> None:
        """Close the links, and a FIRASim backend's socket (a serial port closes itself
        at the end of ``run``)."""
        await super().close()
        closing = getattr(self.rf, "close", None)
        if closing is not None:
            closing()

    async def run(self, stop: asyncio.Event) -> None:
        """Follow the commands and broadcast on the tick until stopped; then the
        broadcaster's last frame stops every robot."""
        writer = asyncio.create_task(self.rf.run(stop))
        writer.add_done_callback(lambda _: stop.set())  # a broadcaster that died stops it all
        try:
            await super().run(stop)
        finally:
            stop.set()  # also when following died: the robots must stop
            await writer
