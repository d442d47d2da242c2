"""The state estimator's node: vision frames and wheel commands in, world state out."""

from __future__ import annotations

import asyncio
import dataclasses
import logging

import zmq.asyncio

from mi20.config import EstimatorConfig
from mi20.estimator import Estimator
from mi20.geometry import Pose
from mi20.motion import Control
from mi20.protocol.messages import WheelsMessage
from mi20.services.latency import StageLatency
from mi20.services.links import Publisher, Subscriber
from mi20.services.nodes.base import Counters, Node, activity
from mi20.world import VisionFrame, WorldState

log = logging.getLogger(__name__)


class EstimatorService(Node):
    """Steps the estimator on each vision frame with the latest wheel commands."""

    name = "estimator"

    def __init__(self, context: zmq.asyncio.Context, vision_url: str, wheels_url: str,
                 world_url: str, config: EstimatorConfig, own: dict[int, Pose]) -> None:
        super().__init__()
        self.vision = Subscriber(context, vision_url)
        self.wheels = Subscriber(context, wheels_url)
        self.out = Publisher(context, world_url)
        self.links = [self.vision, self.wheels, self.out]
        self.estimator = Estimator(config, own)
        self.controls: dict[int, Control] = {}
        self.commands_applied = asyncio.Event()  # set whenever new commands take effect
        self.wheel_base = config.robot.wheel_base
        self.counters = Counters()
        self.latency = StageLatency()
        self.last: WorldState | None = None

    async def _follow_wheels(self) -> None:
        while True:
            message = await self.wheels.receive()
            if isinstance(message, WheelsMessage):
                self.controls = {i: Control.from_wheels(left, right, self.wheel_base)
                                 for i, left, right in message.commands}
                self.commands_applied.set()

    async def _estimate(self) -> None:
        while True:
            frame = await self.vision.receive()
            if not isinstance(frame, VisionFrame):
                continue
            try:
                world = self.estimator.step(frame, self.controls)
            except ValueError as exc:  # a frame out of order: counted, not fatal
                self.counters.errors += 1
                log.warning("frame %d dropped: %s", frame.frame_number, exc)
                continue
            self.last = dataclasses.replace(world, t_received=frame.t_received)
            await self.out.send(self.last)
            self.latency.mark(frame.t_received)
            self.counters.frames += 1

    async def serve(self) -> None:
        await asyncio.gather(self._follow_wheels(), self._estimate())

    def report(self) -> str:
        """Vision frames and wheel commands in, world states out."""
        return activity(self.vision.received + self.wheels.received, self.counters.frames,
                        self.counters.errors + self.vision.rejected + self.wheels.rejected,
                        self.latency)
