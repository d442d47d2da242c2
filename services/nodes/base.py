"""What every node of the system shares: one lifecycle, counters and a one-line report.

A node is opened with ``async with node:`` (``start()``: the servers and ports its peers
need; ``close()``: its links), and ``await node.run(stop)`` serves until ``stop`` is set,
then winds down and returns. ``mi20 run``, ``mi20 launch``'s modules, the single-module
commands and the tests all drive nodes this way, whatever the node.
"""

from __future__ import annotations

import asyncio
from dataclasses import dataclass

from mi20.services.latency import StageLatency, in_ms


@dataclass(slots=True)
class Counters:
    """What a node has done, for the status line."""

    frames: int = 0
    errors: int = 0


def activity(inputs: int, outputs: int, errors: int, latency: StageLatency | None = None,
             extra: str = "") -> str:
    """A node's one-line report: messages in and out, errors, its latency since vision
    receipt (p50/p99, ms)."""
    line = f"{inputs} in, {outputs} out, {errors} errors"
    if latency is not None:
        line += f", latency {in_ms(latency.percentiles())} ms"
    return line + (f"; {extra}" if extra else "")


class Node:
    """One module of the system. Subclasses write ``serve()`` (their work, forever) and
    ``report()``; those that hold a server or a port also ``start()``, and ``links`` lists
    what ``close()`` closes."""

    #: the module's name in the system file and on the command line
    name = "node"

    def __init__(self) -> None:
        self.links: list = []  # Publishers and Subscribers, closed by close()

    async def start(self) -> None:
        """Open what peers need before the system runs (a server, a port). Nothing here."""

    async def serve(self) -> None:
        """The node's work, until cancelled."""
        raise NotImplementedError

    async def run(self, stop: asyncio.Event) -> None:
        """Serve until ``stop`` is set (or the work ends by itself: then ``stop`` is set,
        so that a system whose node died stops too), and re-raise what killed the work."""
        serving = asyncio.create_task(self.serve())
        stopped = asyncio.create_task(stop.wait())
        try:
            await asyncio.wait({serving, stopped}, return_when=asyncio.FIRST_COMPLETED)
        finally:
            stop.set()
            for task in (serving, stopped):
                task.cancel()
            await asyncio.gather(serving, stopped, return_exceptions=True)
        if not serving.cancelled() and serving.exception() is not None:
            raise serving.exception()

    async def close(self) -> None:
        """Close the node's links."""
        for link in self.links:
            link.close()

    def report(self) -> str:
        """A line of what the node did, for ``-v`` and the status."""
        raise NotImplementedError

    def failure(self) -> str | None:
        """Why this run of the node did not work although it stopped cleanly, or None."""
        return None

    async def __aenter__(self) -> Node:
        await self.start()
        return self

    async def __aexit__(self, *_exc) -> None:
        await self.close()
