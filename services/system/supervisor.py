"""The multi-process supervisor behind ``mi20 launch``: every module as its own process on
this PC, linked over TCP; it watches the world-state and truth links and stops the modules
in order at the end."""

from __future__ import annotations

import asyncio
import contextlib
import dataclasses
import errno
import os
import signal
import socket
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import zmq.asyncio

from mi20.services.latency import StageLatency
from mi20.services.links import LinkOptions, Subscriber
from mi20.services.system.config import MODULES, SystemConfig
from mi20.services.system.single import SUPERVISOR_ENV, stop_on_signals
from mi20.swaps import SwapCounter
from mi20.world import WorldState

#: Stop order: the decision module first, so the broadcaster's watchdog and its own
#: shutdown stop the robots, then the rest.
STOP_ORDER = ("decision", "rf", "estimator", "vision", "sim")


def busy_addresses(system) -> list[tuple[str, str]]:
    """The TCP addresses this PC's modules would bind that something already holds, each
    with the module that binds it: found before starting anything, since a second system's
    status would otherwise read the first one's links."""
    links, radio = system.links, system.radio
    bound = [(links.camera, "the vision receiver's camera link"),
             (links.vision, "the vision receiver's vision link"),
             (links.world, "the estimator's world link"),
             (links.wheels, "the decision module's wheels link"),
             (links.truth, "the simulator's truth link"),
             (f"tcp://{radio.dongle_host}:{radio.dongle_port}", "the simulator's mock dongle")]
    busy = []
    for url, owner in bound:
        if not url.startswith("tcp://"):
            continue
        host, _, port = url.removeprefix("tcp://").rpartition(":")
        if port.isdigit() and _in_use(host.strip("[]"), int(port)):  # not "*": any port
            busy.append((url, owner))
    return busy


def _in_use(host: str, port: int) -> bool:
    """Whether a listening socket holds host:port (as ZeroMQ binds: SO_REUSEADDR, so a
    port left in TIME_WAIT is free). Other errors (a host not on this PC) are left to the
    module, which names them."""
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as probe:
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            probe.bind(("" if host == "*" else host, port))
        except OSError as exc:
            return exc.errno == errno.EADDRINUSE
    return False


@dataclass
class Watch:
    """What the supervisor learns from the world-state and truth links, message by
    message: each world state is compared with the truth of its own frame."""

    frames: int = 0  # world states received
    corrected: int = 0  # of them, with a collision corrected
    swaps: SwapCounter = dataclasses.field(default_factory=SwapCounter)
    world: WorldState | None = None
    truths: dict[int, WorldState] = dataclasses.field(default_factory=dict)  # by frame
    latency: StageLatency = dataclasses.field(default_factory=StageLatency)
    elapsed: float = 0.0  # seconds since the first world state
    rate: float = 0.0  # world states a second since then

    def take_truth(self, truth: WorldState) -> None:
        self.truths[truth.frame_number] = truth
        while len(self.truths) > 64:  # the few frames a world state may lag behind
            del self.truths[next(iter(self.truths))]

    def take_world(self, world: WorldState) -> None:
        self.world = world
        self.frames += 1
        self.corrected += any(r.collided for r in world.own)
        self.latency.mark(world.t_received)
        truth = self.truths.get(world.frame_number)
        if truth is not None:
            self.swaps.update(self.true_poses(truth), {r.id: r.pose for r in world.own})

    def truth_now(self) -> dict:
        """The true poses of the latest world state's frame, if the truth link gave them."""
        truth = self.truths.get(self.world.frame_number) if self.world else None
        return {r.id: r.pose for r in truth.own} if truth else {}

    @staticmethod
    def true_poses(truth: WorldState | None) -> dict:
        return {r.id: r.pose for r in truth.own} if truth else {}


async def launch(config_path: Path, system: SystemConfig, duration: float,
                 show: Callable[[Watch], None] | None = None,
                 startup_timeout: float = 30.0) -> dict:
    """Start the five processes, watch them for ``duration`` seconds from the first world
    state (waiting at most ``startup_timeout`` for it), stop them."""
    # each module in its own session: the terminal's Ctrl-C reaches the launcher alone,
    # which stops the modules in STOP_ORDER (the robots first); a module whose launcher
    # is gone stops by itself (SUPERVISOR_ENV)
    environment = {**os.environ, SUPERVISOR_ENV: str(os.getpid())}
    processes = {
        name: await asyncio.create_subprocess_exec(
            sys.executable, "-m", "mi20.services.cli", name, "--config", str(config_path),
            start_new_session=True, env=environment)
        for name in MODULES
    }
    context = zmq.asyncio.Context()
    # every message counts, so neither link conflates (the high-water mark still bounds it)
    every = LinkOptions(conflate=False)
    links = {"world": Subscriber(context, system.links.world, options=every)}
    if system.links.truth:  # without it there is nothing to count swaps against
        links["truth"] = Subscriber(context, system.links.truth, options=every)
    watch = Watch()
    stop = asyncio.Event()
    stop_on_signals(stop)
    loop = asyncio.get_running_loop()

    async def follow(name: str, link: Subscriber) -> None:
        take = watch.take_world if name == "world" else watch.take_truth
        while True:
            message = await link.receive()
            if isinstance(message, WorldState):
                take(message)

    followers = [asyncio.create_task(follow(name, link)) for name, link in links.items()]
    launched = loop.time()
    start: float | None = None  # the duration counts from the first world state
    failed: list[str] = []
    while not stop.is_set():
        now = loop.time()
        if start is None and now - launched > startup_timeout:
            break  # the modules never came up: the summary says so
        if start is not None and now - start >= duration:
            break
        failed = [name for name, p in processes.items() if p.returncode is not None]
        if failed:
            break  # a module died (its own message says why): stop the rest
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
    interrupted = stop.is_set()
    seconds = 0.0 if start is None else loop.time() - start
    for task in followers:
        task.cancel()
    await asyncio.gather(*followers, return_exceptions=True)
    for link in links.values():
        link.close()
    context.destroy(linger=0)
    clean, unclean = 0, []
    for name in STOP_ORDER:
        process = processes[name]
        if process.returncode is None:
            process.send_signal(signal.SIGTERM)
        try:
            code = await asyncio.wait_for(process.wait(), 5.0)
        except TimeoutError:
            process.kill()
            await process.wait()
            unclean.append(f"{name} (killed: no stop within 5 s)")
            continue
        # 0: it shut down as asked; -SIGTERM: asked while still starting (importing), before
        # it had a link or a port to close
        if code == 0 or (code == -signal.SIGTERM and name not in failed):
            clean += 1
        elif name not in failed:
            unclean.append(f"{name} (exit code {code})")
    return {"seconds": seconds,
            "frames": watch.frames, "corrected": watch.corrected, "swaps": watch.swaps.swaps,
            "clean": clean, "failed": failed, "unclean": unclean, "interrupted": interrupted,
            "world_latency": watch.latency.percentiles()}
