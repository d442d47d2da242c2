"""``mi20 launch``: every module as its own process on this PC, linked over TCP, with the
same live status and summary as ``mi20 run``; stops them all at the end."""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import dataclasses
import errno
import os
import signal
import socket
import sys
from dataclasses import dataclass
from pathlib import Path

import zmq.asyncio
from rich.console import Console
from rich.live import Live
from rich.table import Table

from mi20.config import ConfigError, EstimatorConfig
from mi20.services import argtypes
from mi20.services.latency import StageLatency, in_ms
from mi20.services.links import LinkOptions, Subscriber
from mi20.services.node import SUPERVISOR_ENV
from mi20.services.run_view import world_table
from mi20.services.system_config import MODULES, load_system
from mi20.swaps import swapped_ids
from mi20.world import WorldState

#: Stop order: the decision module first, so the broadcaster's watchdog and its own
#: shutdown stop the robots, then the rest.
STOP_ORDER = ("decision", "rf", "estimator", "vision", "sim")


def add_parser(commands: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    p = commands.add_parser(
        "launch", parents=[common],
        help="run every module as its own process over TCP, with a live status",
        description=(
            "Starts sim, vision, estimator, decision and rf as separate processes, linked "
            "over TCP as the system file says, shows the same status as 'mi20 run' (from the "
            "world state and the simulator's truth links), and stops them all after "
            "--duration seconds or on Ctrl-C."
        ),
    )
    p.add_argument("--config", type=Path, default=Path("configs/system.toml"),
                   help="system TOML file (configs/system.toml)")
    p.add_argument("--duration", type=argtypes.positive_float, default=10.0,
                   help="seconds to run, from the first world state (10)")
    p.set_defaults(handler=run, config_kind="system")


def run(args: argparse.Namespace, _config: EstimatorConfig) -> int:
    console = Console()
    try:
        system, _ = load_system(args.config)
    except ConfigError as exc:
        console.print(f"mi20 launch: {exc}")
        return 2
    busy = busy_addresses(system)
    if busy:
        for address, owner in busy:
            console.print(f"mi20 launch: {address} ({owner}) is in use: is another mi20 "
                          "running on this PC?")
        return 2
    result = asyncio.run(launch(args.config, system, args.duration, console))
    table = Table(title="Summary")
    for column in ("seconds", "world states", "frames with a corrected collision",
                   "ID swaps against the truth", "modules that exited cleanly"):
        table.add_column(column, justify="right")
    table.add_row(f"{result['seconds']:.1f}", str(result["frames"]), str(result["corrected"]),
                  str(result["swaps"]) if system.links.truth else "-",
                  f"{result['clean']}/{len(MODULES)}")
    console.print()
    console.print(table)
    console.print(_latency_caption(result["world_latency"]))
    if result["failed"]:
        console.print(f"[red]mi20 launch: {', '.join(result['failed'])} stopped before the "
                      "end (its message is above)[/]")
    early = result["frames"] == 0 and result["interrupted"]  # stopped while starting up
    if result["unclean"]:
        console.print(f"[{'yellow' if early else 'red'}]mi20 launch: "
                      f"{', '.join(result['unclean'])} ended badly (its message is above)"
                      f"{': stopped before the system ran' if early else ''}[/]")
    if early:
        console.print("mi20 launch: stopped before the first world state")
    elif result["frames"] == 0:
        console.print("[red]mi20 launch: no world state came; the modules never linked up[/]")
    # stopped by the user before the first world state, a module may still have been
    # waiting for its peers (rf for the simulator's dongle): only a module that died counts
    ok = not result["failed"] and (early or (result["clean"] == len(MODULES)
                                             and result["frames"] > 0))
    return 0 if ok else 1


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
class _Watch:
    """What the status tools learn from the world-state and truth links, message by
    message: each world state is compared with the truth of its own frame."""

    frames: int = 0  # world states received
    corrected: int = 0  # of them, with a collision corrected
    swaps: int = 0
    swapped: set[int] = dataclasses.field(default_factory=set)
    world: WorldState | None = None
    truths: dict[int, WorldState] = dataclasses.field(default_factory=dict)  # by frame
    latency: StageLatency = dataclasses.field(default_factory=StageLatency)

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
            swapped = swapped_ids(self.true_poses(truth), {r.id: r.pose for r in world.own})
            self.swaps += len(swapped - self.swapped)
            self.swapped = swapped

    @staticmethod
    def true_poses(truth: WorldState | None) -> dict:
        return {r.id: r.pose for r in truth.own} if truth else {}


async def launch(config_path: Path, system, duration: float, console: Console | None,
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
    watch = _Watch()
    stop = asyncio.Event()
    loop = asyncio.get_running_loop()
    for sig in (signal.SIGINT, signal.SIGTERM):
        with contextlib.suppress(NotImplementedError, RuntimeError):
            loop.add_signal_handler(sig, stop.set)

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
    live = Live(console=console, refresh_per_second=4) if console else None
    with live if live else contextlib.nullcontext():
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
            if live:
                elapsed = loop.time() - start
                rate = (watch.frames - first) / elapsed if elapsed > 0 else 0.0
                truth = watch.truths.get(watch.world.frame_number)
                table = world_table(watch.world, watch.true_poses(truth), watch.swapped,
                                    f"mi20 launch: {elapsed:5.1f} s, {rate:4.1f} frames/s, "
                                    f"{watch.corrected} frames with a corrected collision, "
                                    f"{watch.swaps} ID swaps")
                table.caption = _latency_caption(watch.latency.percentiles())
                live.update(table)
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
            "frames": watch.frames, "corrected": watch.corrected, "swaps": watch.swaps,
            "clean": clean, "failed": failed, "unclean": unclean, "interrupted": interrupted,
            "world_latency": watch.latency.percentiles()}


def _latency_caption(figures: tuple[float, float] | None) -> str:
    return f"world state here {in_ms(figures)} ms (p50/p99) after vision receipt"
