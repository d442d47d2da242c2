"""The vision receiver on SSL-Vision: its packets in from a multicast group (one per camera
per capture), merged into one frame per capture, out as mi20 vision frames."""

from __future__ import annotations

import dataclasses
import logging
import time

import zmq.asyncio

from mi20.protocol import ssl_vision
from mi20.protocol.messages import ProtocolError
from mi20.services.latency import StageLatency
from mi20.services.links import QUEUED, Publisher, worth_logging
from mi20.services.multicast import Group, Receiver
from mi20.services.nodes.base import Counters, Node, activity

log = logging.getLogger(__name__)


class SslVisionService(Node):
    """Joins SSL-Vision's group, checks and converts every packet (millimetres to metres),
    merges the cameras, and publishes each capture as a vision frame. A packet that is not
    one is counted and logged, and the receiver goes on."""

    name = "vision"

    def __init__(self, context: zmq.asyncio.Context, group: Group, vision_url: str,
                 merge: ssl_vision.MergeSettings) -> None:
        super().__init__()
        self.group = group
        self.out = Publisher(context, vision_url, options=QUEUED)
        self.links = [self.out]
        self.binds = {"vision": self.out}
        self.merger = ssl_vision.CameraMerger(merge)
        self.receiver: Receiver | None = None
        self.packets = 0
        self.rejected = 0
        self.last_error: str | None = None
        self.field_size: ssl_vision.FieldSize | None = None  # from the latest geometry
        self.counters = Counters()
        self.latency = StageLatency()

    async def start(self) -> None:
        """Join the group: cameras may send from now on."""
        self.receiver = await Receiver.open(self.group)

    def bound(self) -> dict[str, str]:
        """The vision link, and the group with the port it listens on (``ssl_vision``)."""
        return {**super().bound(),
                "ssl_vision": f"udp://{self.group.address}:{self.receiver.port}"}

    async def serve(self) -> None:
        while True:
            data = await self.receiver.receive()
            self.packets += 1
            try:
                frame, size = ssl_vision.decode(data)
            except ProtocolError as exc:
                self.rejected += 1
                self.last_error = str(exc)
                if worth_logging(self.rejected):
                    log.warning("dropped a bad SSL-Vision packet (%d so far): %s",
                                self.rejected, exc)
                continue
            if size is not None:
                self.field_size = size
            if frame is None:
                continue
            for merged in self.merger.add(frame):
                merged = dataclasses.replace(merged, t_received=time.time())
                await self.out.send(merged)
                self.latency.mark(merged.t_received)
                self.counters.frames += 1

    async def close(self) -> None:
        await super().close()
        if self.receiver is not None:
            self.receiver.close()

    def report(self) -> str:
        """Packets in, merged frames out, bad packets; the cameras heard and the frames
        that came too late for their capture."""
        cameras = len(self.merger.cameras(self.merger.latest))
        return activity(self.packets, self.counters.frames, self.rejected, self.latency,
                        f"SSL-Vision udp://{self.group.address}:{self.receiver.port}: "
                        f"{cameras} cameras, "
                        f"{self.merger.late} late, {self.merger.without_orientation} "
                        "without orientation")
