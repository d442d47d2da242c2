"""What every node of the system shares: one lifecycle, counters and a one-line report.

A node binds what its peers reach when it is made, and is opened with ``async with
node:`` (``start()``: the servers and ports its peers need; ``connect()``: its links to the
peers; ``close()``: its links), and ``await node.run(stop)`` serves until ``stop`` is set,
then winds down and returns. ``mi20 run``, ``mi20 launch``'s modules, the single-module
commands and the tests all drive nodes this way, whatever the node.

Between ``start()`` and ``connect()``, ``bound()`` tells the addresses it got: a node bound
to port 0 (any free port) reports its real port, and ``connect(addresses)`` is given its
peers' (``mi20 launch`` collects them from every module first).
"""

from __future__ import annotations

import asyncio
from collections.abc import Mapping
from dataclasses import dataclass

from mi20.services.latency import StageLatency, in_ms
from mi20.world import WorldState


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


def ball_line(world: WorldState | None, kicks: int) -> str:
    """The ball in a status line: how it was seen, who holds it, and the kicks so far
    ("ball seen, held by own 2, 3 kicks")."""
    ball = world.ball if world is not None else None
    if ball is None:
        return f"ball never seen, {kicks} kicks"
    held = world.possession
    holder = f"held by {held.team} {held.id}" if held is not None else "held by none"
    return f"ball {ball.visibility.value}, {holder}, {kicks} kicks"


class Node:
    """One module of the system. Subclasses write ``serve()`` (their work, forever) and
    ``report()``; those that hold a server or a port also ``start()``. ``links`` lists what
    ``close()`` closes, ``binds`` the links it binds and ``peers`` those it connects, by
    their ``[links]`` key."""

    #: the module's name in the system file and on the command line
    name = "node"

    def __init__(self) -> None:
        self.links: list = []  # Publishers and Subscribers, closed by close()
        self.binds: dict[str, object] = {}  # [links] key -> a bound link
        self.peers: dict[str, tuple[object, str]] = {}  # [links] key -> (link, its URL)
        self.connected = False

    async def start(self) -> None:
        """Open what peers need before the system runs (a server, a port). Nothing here."""

    def bound(self) -> dict[str, str]:
        """What this node bound, by ``[links]`` key, with the real port of one bound to
        port 0."""
        return {key: link.endpoint for key, link in self.binds.items()}

    def connect(self, addresses: Mapping[str, str] | None = None) -> None:
        """Connect to the peers: at ``addresses`` (``[links]`` key -> URL) where given, else
        at the URLs the node was made with."""
        addresses = addresses or {}
        for key, (link, url) in self.peers.items():
            link.connect(addresses.get(key, url))
        self.connected = True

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
        """Start, and connect at the URLs it was made with unless already connected."""
        await self.start()
        if not self.connected:
            self.connect()
        return self

    async def __aexit__(self, *_exc) -> None:
        await self.close()
