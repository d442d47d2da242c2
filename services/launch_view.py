"""``mi20 launch``: every module as its own process on this PC, linked over TCP, with the
same live status and summary as ``mi20 run``; stops them all at the end."""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import signal
import sys
from pathlib import Path

import zmq.asyncio
from rich.console import Console
from rich.live import Live

from mi20.config import ConfigError, EstimatorConfig
from mi20.services import argtypes
from mi20.services.latency import StageLatency, in_ms
from mi20.services.links import Subscriber
from mi20.services.run_view import swapped_ids, world_table
from mi20.services.system_config import MODULES, load_system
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
    result = asyncio.run(launch(args.config, system, args.duration, console))
    console.print(f"\nworld states received {result['received']}, ID swaps {result['swaps']}, "
                  f"modules that exited cleanly {result['clean']}/{len(MODULES)}")
    if result["failed"]:
        console.print(f"[red]mi20 launch: {', '.join(result['failed'])} stopped before the "
                      "end (its message is above)[/]")
    if result["frames"] == 0:
        console.print("[red]mi20 launch: no world state came; the modules never linked up[/]")
    ok = result["clean"] == len(MODULES) and result["frames"] > 0 and not result["failed"]
    return 0 if ok else 1


async def launch(config_path: Path, system, duration: float, console: Console | None,
                 startup_timeout: float = 30.0) -> dict:
    """Start the five processes, watch them for ``duration`` seconds from the first world
    state (waiting at most ``startup_timeout`` for it), stop them."""
    processes = {
        name: await asyncio.create_subprocess_exec(
            sys.executable, "-m", "mi20.services.cli", name, "--config", str(config_path))
        for name in MODULES
    }
    context = zmq.asyncio.Context()
    links = {"world": Subscriber(context, system.links.world)}
    if system.links.truth:  # without it there is nothing to count swaps against
        links["truth"] = Subscriber(context, system.links.truth)
    latest: dict[str, WorldState] = {}
    stop = asyncio.Event()
    loop = asyncio.get_running_loop()
    for sig in (signal.SIGINT, signal.SIGTERM):
        with contextlib.suppress(NotImplementedError, RuntimeError):
            loop.add_signal_handler(sig, stop.set)

    world_latency = StageLatency()  # vision receipt -> world state here, over TCP
    received = 0  # world states that reached this status
    failed: list[str] = []

    async def follow(name: str, link: Subscriber) -> None:
        nonlocal received
        while True:
            message = await link.receive()
            if isinstance(message, WorldState):
                latest[name] = message
                if name == "world":
                    received += 1
                    world_latency.mark(message.t_received)

    followers = [asyncio.create_task(follow(name, link)) for name, link in links.items()]
    launched = loop.time()
    start: float | None = None  # the duration counts from the first world state
    frames, swaps, seen, before = 0, 0, -1, set()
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
            world, truth = latest.get("world"), latest.get("truth")
            if world is None or world.frame_number == seen or (truth is None
                                                               and "truth" in links):
                continue
            true_poses = {r.id: r.pose for r in truth.own} if truth else {}
            if start is None:
                start = loop.time()
            seen, frames = world.frame_number, frames + 1
            swapped = swapped_ids(world, true_poses)
            swaps += len(swapped - before)
            before = swapped
            if live:
                table = world_table(world, true_poses, swapped,
                                    f"mi20 launch: {loop.time() - start:5.1f} s, "
                                    f"{swaps} ID swaps")
                table.caption = _latency_caption(world_latency)
                live.update(table)
    for task in followers:
        task.cancel()
    await asyncio.gather(*followers, return_exceptions=True)
    for link in links.values():
        link.close()
    context.destroy(linger=0)
    clean = 0
    for name in STOP_ORDER:
        process = processes[name]
        if process.returncode is None:
            process.send_signal(signal.SIGTERM)
        try:
            clean += await asyncio.wait_for(process.wait(), 5.0) == 0
        except TimeoutError:
            process.kill()
            await process.wait()
    return {"frames": frames, "received": received, "swaps": swaps, "clean": clean,
            "failed": failed,
            "world_latency": world_latency.percentiles()}


def _latency_caption(latency: StageLatency) -> str:
    return f"world state here {in_ms(latency)} ms (p50/p99) after vision receipt"
