"""``mi20 record``'s node: a module on the links that logs what it hears (vision frames,
wheel commands, world states, the truth) as an SSL log file, beside the settings the
system file gives, so that ``mi20 replay`` can run the estimator on it again (in the
order this node heard things, which may differ from the estimator's)."""

from __future__ import annotations

import asyncio

import zmq.asyncio

from mi20.protocol import ssl_log
from mi20.protocol.messages import encode
from mi20.services.links import QUEUED, Subscriber
from mi20.services.nodes.base import Node, activity
from mi20.services.recorder import Recorder
from mi20.world import VisionFrame, WorldState

#: What each link is logged as.
KINDS = {"vision": ssl_log.MI20_VISION, "wheels": ssl_log.MI20_WHEELS,
         "world": ssl_log.MI20_WORLD, "truth": ssl_log.MI20_TRUTH}


class RecordService(Node):
    """Subscribes to the system's links (every message queued, none conflated) and logs
    each message as it comes, after ``meta``, the settings for a replay."""

    name = "record"

    def __init__(self, context: zmq.asyncio.Context, links: dict[str, str],
                 recorder: Recorder, meta: bytes) -> None:
        super().__init__()
        self.recorder = recorder
        self.subscribers = {key: Subscriber(context, None, options=QUEUED)
                            for key in KINDS if links.get(key)}
        self.links = list(self.subscribers.values())
        self.peers = {key: (link, links[key]) for key, link in self.subscribers.items()}
        recorder.write(ssl_log.MI20_META, meta)
        self.counts = dict.fromkeys(self.subscribers, 0)

    async def _follow(self, key: str, link: Subscriber) -> None:
        while True:
            message = await link.receive()
            if key in ("world", "truth") and not isinstance(message, WorldState):
                continue
            if key == "vision" and not isinstance(message, VisionFrame):
                continue
            self.recorder.write(KINDS[key], encode(message))
            self.counts[key] += 1

    async def serve(self) -> None:
        await asyncio.gather(*(self._follow(k, s) for k, s in self.subscribers.items()))

    async def close(self) -> None:
        await super().close()
        self.recorder.close()

    def report(self) -> str:
        """Messages heard and logged, by link."""
        heard = sum(self.counts.values())
        rejected = sum(s.rejected for s in self.subscribers.values())
        return activity(heard + rejected, self.recorder.written, rejected, None,
                        ", ".join(f"{k} {n}" for k, n in self.counts.items()))
