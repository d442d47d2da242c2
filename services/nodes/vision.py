"""The vision receiver: camera frames in (from the simulator or any camera client), checked,
stamped with the receiver's clock, out as vision frames."""

from __future__ import annotations

import dataclasses
import time

import zmq.asyncio

from mi20.services.latency import StageLatency
from mi20.services.links import QUEUED, Publisher, Subscriber
from mi20.services.nodes.base import Counters, Node, activity
from mi20.world import VisionFrame


class VisionService(Node):
    """Cameras connect to its camera link; every frame is checked, counted and passed on,
    none conflated away (``QUEUED``: a deep queue, still bounded)."""

    name = "vision"

    def __init__(self, context: zmq.asyncio.Context, camera_url: str, vision_url: str):
        super().__init__()
        self.source = Subscriber(context, camera_url, bind=True,
                                 options=QUEUED)
        self.out = Publisher(context, vision_url, options=QUEUED)
        self.links = [self.source, self.out]
        self.binds = {"camera": self.source, "vision": self.out}
        self.counters = Counters()
        self.latency = StageLatency()

    async def serve(self) -> None:
        while True:
            message = await self.source.receive()
            if isinstance(message, VisionFrame):
                frame = dataclasses.replace(message, t_received=time.time())
                await self.out.send(frame)
                self.latency.mark(frame.t_received)
                self.counters.frames += 1
            self.counters.errors = self.source.rejected

    def report(self) -> str:
        return activity(self.source.received + self.source.rejected, self.counters.frames,
                        self.source.rejected, self.latency)
