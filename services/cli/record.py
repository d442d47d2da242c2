"""``mi20 record FILE``: log a running system's links as an SSL log file, starting
nothing, until Ctrl-C or --duration."""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import sys
from pathlib import Path

import zmq
import zmq.asyncio

from mi20.estimator.settings import EstimatorConfig
from mi20.services.cli import argtypes, output
from mi20.services.nodes.record import RecordService
from mi20.services.recorder import Recorder, meta_of
from mi20.services.security import OBSERVER, secure_links
from mi20.services.system.handshake import any_port
from mi20.services.system.single import stop_on_signals


def add_parser(commands: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    p = commands.add_parser(
        "record", parents=[common],
        help="log a running system's links to an SSL log file, for mi20 replay",
        description=(
            "Subscribes to a running system's vision, wheels, world-state and truth links "
            "(the system file's), starting nothing, and writes every message with the time "
            "it came to FILE (.gz: compressed), after the settings from the system file, "
            "until Ctrl-C or --duration. 'mi20 replay FILE' runs the estimator on it again; "
            "for a replay bit for bit, record from the estimator itself (--record on mi20 "
            "run, mi20 launch or mi20 estimator)."
        ),
    )
    p.add_argument("log", type=Path, metavar="FILE", help="the log to write")
    p.add_argument("--config", type=Path, default=Path("configs/system.toml"),
                   help="system TOML file of the running system (configs/system.toml)")
    p.add_argument("--duration", type=argtypes.positive_float, default=float("inf"),
                   help="seconds to record (default: until Ctrl-C)")
    p.set_defaults(handler=run, config_kind="system")


def run(args: argparse.Namespace, _config: EstimatorConfig) -> int:
    console = output.console(stderr=True)
    loaded = argtypes.system_file("record", args.config, console)
    if loaded is None:
        return 2
    system, estimator = loaded
    links = system.links.by_key()
    unknown = [key for key in ("vision", "world") if any_port(links.get(key, ""))]
    if unknown:
        print(f"mi20 record: {args.config}: links.{unknown[0]}: any free port: give the port "
              "the running system bound (mi20 launch prints it on its 'linked' line)",
              file=sys.stderr)
        return 2
    try:
        recorder = Recorder(args.log)
    except OSError as exc:
        print(f"mi20 record: {args.log}: cannot write: {exc}", file=sys.stderr)
        return 2
    meta = meta_of(estimator, system.start_poses(), system.start_robots,
                   system.start.rule == "vision", recorded_by="links")
    counts = asyncio.run(_record(system, links, recorder, meta, args.duration))
    print(f"mi20 record: wrote {args.log}: " + ", ".join(f"{n} {key}" for key, n in
                                                        counts.items()))
    return 0


async def _record(system, links: dict[str, str], recorder: Recorder, meta: bytes,
                  duration: float) -> dict[str, int]:
    context = zmq.asyncio.Context()
    stop = asyncio.Event()
    stop_on_signals(stop)
    authenticator = secure_links(context, system.security.keys, OBSERVER, links)
    node = RecordService(context, {k: v for k, v in links.items() if k != "control"},
                         recorder, meta)
    try:
        async with node:
            running = asyncio.create_task(node.run(stop))
            with contextlib.suppress(TimeoutError):
                await asyncio.wait_for(stop.wait(), None if duration == float("inf")
                                       else duration)
            stop.set()
            await running
    finally:
        if authenticator is not None:
            authenticator.stop()
        context.destroy(linger=0)
    return node.counts
