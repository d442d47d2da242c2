"""The decision stub's node: world state in, wheel commands out."""

from __future__ import annotations

import zmq.asyncio

from mi20.field import Field
from mi20.protocol.messages import WheelsMessage
from mi20.services.latency import StageLatency
from mi20.services.links import Publisher, Subscriber
from mi20.services.nodes.base import Counters, Node, activity
from mi20.team.decision import Decision, DecisionConfig
from mi20.world import WorldState


class DecisionService(Node):
    """Answers every world state with the policy's wheel commands."""

    name = "decision"

    def __init__(self, context: zmq.asyncio.Context, world_url: str, wheels_url: str,
                 config: DecisionConfig, wheel_base: float,
                 field_: Field | None = None) -> None:
        """``wheel_base`` (m): the robots', and ``field_`` the one ``play`` plays on (5 v 5
        if None), from the estimator's configuration."""
        super().__init__()
        self.world = Subscriber(context, None)
        self.out = Publisher(context, wheels_url)
        self.links = [self.world, self.out]
        self.binds = {"wheels": self.out}
        self.peers = {"world": (self.world, world_url)}
        self.decision = Decision(config, wheel_base, field_=field_)
        self.counters = Counters()
        self.latency = StageLatency()

    async def serve(self) -> None:
        while True:
            world = await self.world.receive()
            if not isinstance(world, WorldState):
                continue
            wheels = self.decision.wheels(world)
            await self.out.send(WheelsMessage(world.timestamp, tuple(
                (i, w.left, w.right) for i, w in sorted(wheels.items())), world.t_received))
            self.latency.mark(world.t_received)
            self.counters.frames += 1

    def report(self) -> str:
        return activity(self.world.received, self.counters.frames, self.world.rejected,
                        self.latency)
