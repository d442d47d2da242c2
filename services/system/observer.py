"""Watching a running system from outside: the world-state and truth links followed
message by message, for ``mi20 launch``'s status and ``mi20 status``."""

from __future__ import annotations

import asyncio
import contextlib
import dataclasses
import math
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import zmq.asyncio

from mi20.evaluation.swaps import SwapCounter
from mi20.field import Field
from mi20.protocol.messages import CameraReport
from mi20.services.latency import StageLatency
from mi20.services.links import QUEUED, Subscriber
from mi20.services.security import OBSERVER, secure_links
from mi20.services.system.config import SystemConfig
from mi20.team.play import Score
from mi20.world import Kick, WorldState

#: How many of the latest world states the ball's error is kept for.
BALL_WINDOW = 30_000


@dataclass
class Watch:
    """The counts of a running system, world state by world state: each is counted, and
    compared with the truth of its own frame. The one counter behind a summary and the
    field view beside it (``mi20 run``, ``mi20 launch``), and behind ``mi20 status``; fed
    from the links (``observe``) or, in one process, by the nodes themselves."""

    frames: int = 0  # world states received
    corrected: int = 0  # of them, with a collision corrected
    kicks: int = 0  # kicks reported in them
    kick: Kick | None = None  # the latest kick reported
    checked: int = 0  # of them, compared with their frame's truth (the swaps' frames)
    swaps: SwapCounter = dataclasses.field(default_factory=SwapCounter)
    world: WorldState | None = None
    truths: dict[int, WorldState] = dataclasses.field(default_factory=dict)  # by frame
    latency: StageLatency = dataclasses.field(default_factory=StageLatency)
    reports: dict[str, str] = dataclasses.field(default_factory=dict)  # module's last line
    elapsed: float = 0.0  # seconds since the first world state
    rate: float = 0.0  # world states a second since then
    changed: asyncio.Event = dataclasses.field(default_factory=asyncio.Event)  # a new one
    queued: deque[WorldState] = dataclasses.field(default_factory=deque)  # to take later
    # the game, where the truth has a ball and the field is known (``plays_on``): the
    # score from the true ball, and the estimate's distance from it (m) in world states
    field: Field | None = None
    ball_radius: float = 0.0
    score: Score = dataclasses.field(default_factory=Score)
    ball_seen: int = 0  # world states whose ball a detection updated
    ball_errors: deque[float] = dataclasses.field(
        default_factory=lambda: deque(maxlen=BALL_WINDOW))
    cameras: CameraReport | None = None  # the SSL-Vision cameras' latest health report

    def take_cameras(self, report: CameraReport) -> None:
        """The vision receiver's latest report of its cameras' health."""
        self.cameras = report
        self.changed.set()

    def plays_on(self, field_: Field, ball_radius: float) -> Watch:
        """Count goals on this field, for a ball of this radius (m); itself."""
        self.field, self.ball_radius = field_, ball_radius
        return self

    def take_truth(self, truth: WorldState) -> None:
        self.truths[truth.frame_number] = truth
        while len(self.truths) > 64:  # the few frames a world state may lag behind
            del self.truths[next(iter(self.truths))]
        if truth.ball is not None and self.field is not None:
            self.score.take(self.field, truth.ball.x, truth.ball.y, self.ball_radius)

    def take_world(self, world: WorldState) -> None:
        self.world = world
        self.frames += 1
        self.corrected += any(r.collided for r in world.own)
        if world.kicks:
            self.kicks += len(world.kicks)
            self.kick = world.kicks[-1]
        self.latency.mark(world.t_received)
        truth = self.truths.get(world.frame_number)
        if truth is not None:
            self.swaps.update(self.true_poses(truth), {r.id: r.pose for r in world.own})
            self.checked += 1
        if world.ball is not None:
            self.ball_seen += world.ball.seen
            if truth is not None and truth.ball is not None:
                self.ball_errors.append(math.hypot(world.ball.x - truth.ball.x,
                                                   world.ball.y - truth.ball.y))
        self.changed.set()

    def ball_error(self) -> tuple[float, float] | None:
        """p50 and p95 (m) of the ball estimate's distance from the truth, recently."""
        if not self.ball_errors:
            return None
        p50, p95 = np.percentile(np.fromiter(self.ball_errors, float), (50, 95))
        return float(p50), float(p95)

    def queue_world(self, world: WorldState) -> None:
        """Keep a world state to count at the next ``take_queued``: in one process, counting
        it as the estimator publishes it (the swap check, and the field view woken) held up
        its frame on the way to the decision stub and the radio, which share the thread."""
        self.queued.append(world)

    def take_queued(self) -> None:
        """Count the world states queued, in order."""
        while self.queued:
            self.take_world(self.queued.popleft())

    def truth_now(self) -> dict:
        """The true poses of the latest world state's frame, if the truth link gave them."""
        truth = self.truths.get(self.world.frame_number) if self.world else None
        return {r.id: r.pose for r in truth.own} if truth else {}

    @staticmethod
    def true_poses(truth: WorldState | None) -> dict:
        return {r.id: r.pose for r in truth.own} if truth else {}


async def observe(system: SystemConfig, watch: Watch, stop: asyncio.Event, duration: float,
                  startup_timeout: float, show: Callable[[Watch], None] | None = None,
                  died: Callable[[], list[str]] = list) -> tuple[float, list[str]]:
    """Follow the system's links into ``watch`` for ``duration`` seconds from the first
    world state (waiting at most ``startup_timeout`` for it), until ``stop`` is set or
    ``died()`` names a module; ``show`` after every look. The seconds watched (0 if no
    world state came) and the modules that died."""
    context = zmq.asyncio.Context()
    authenticator = secure_links(context, system.security.keys, OBSERVER,
                                 system.links.by_key())
    # every message counts, so neither link conflates (a deep queue, still bounded)
    every = QUEUED
    links = {"world": Subscriber(context, system.links.world, options=every)}
    if system.links.truth:  # without it there is nothing to count swaps against
        links["truth"] = Subscriber(context, system.links.truth, options=every)
    if system.vision.source == "ssl-vision":  # the cameras' health, beside the frames
        links["vision"] = Subscriber(context, system.links.vision, options=every)

    async def follow(name: str, link: Subscriber) -> None:
        take = watch.take_world if name == "world" else watch.take_truth
        while True:
            message = await link.receive()
            if isinstance(message, CameraReport):
                watch.take_cameras(message)
            elif isinstance(message, WorldState):
                take(message)

    followers = [asyncio.create_task(follow(name, link)) for name, link in links.items()]
    loop = asyncio.get_running_loop()
    began = loop.time()
    start: float | None = None  # the duration counts from the first world state
    failed: list[str] = []
    try:
        while not stop.is_set():
            now = loop.time()
            if start is None and now - began > startup_timeout:
                break  # the modules never came up: the summary says so
            if start is not None and now - start >= duration:
                break
            failed = died()
            if failed:
                break  # a module died (its own message says why)
            with contextlib.suppress(TimeoutError):
                await asyncio.wait_for(stop.wait(), 0.1)
            if watch.world is None:
                continue
            if start is None:
                start, first = loop.time(), watch.frames
            watch.elapsed = loop.time() - start
            watch.rate = (watch.frames - first) / watch.elapsed if watch.elapsed > 0 else 0.0
            if show is not None:
                show(watch)
    finally:
        for task in followers:
            task.cancel()
        await asyncio.gather(*followers, return_exceptions=True)
        for link in links.values():
            link.close()
        if authenticator is not None:
            authenticator.stop()
        context.destroy(linger=0)
    return (0.0 if start is None else loop.time() - start), failed
