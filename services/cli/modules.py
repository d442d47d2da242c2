"""One mi20 module as its own process: ``mi20 sim|vision|estimator|decision|rf --config FILE``.

It serves until SIGINT or SIGTERM, then shuts down cleanly (the RF broadcaster sends stop
to every robot on its way out).
"""

from __future__ import annotations

import argparse
import asyncio
import sys
from pathlib import Path

import zmq

from mi20.estimator.settings import ConfigError, EstimatorConfig
from mi20.services.cli import argtypes, output
from mi20.services.cli.prepare import prepared
from mi20.services.nodes.radio_port import PortUrlError
from mi20.services.system.config import MODULES, load_system
from mi20.services.system.handshake import HandshakeError
from mi20.services.system.single import serve

HELP = {
    "sim": ("the simulated field as hardware: camera frames out, radio frames in (with "
            "[sim] ball, a game: the opponents play the ball at our goal)"),
    "vision": "the vision receiver: camera frames in, checked vision frames out",
    "estimator": "the state estimator: vision frames and wheel commands in, world state out",
    "decision": "the decision stub: world state in, wheel commands out",
    "rf": "the RF broadcaster: wheel commands in, radio frames out on a serial port",
}


def add_parsers(commands: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    for name in MODULES:
        p = commands.add_parser(name, parents=[common], help=HELP[name],
                                description=f"Runs {HELP[name]}, until SIGINT or SIGTERM.")
        p.add_argument("--config", type=Path, default=Path("configs/system.toml"),
                       help="system TOML file (configs/system.toml)")
        p.add_argument("--report-every", type=argtypes.positive_float, metavar="SECONDS",
                       help="print a line of what it did this often: messages in and out, "
                            "errors, latency (-v: every second)")
        p.add_argument("--handshake", action="store_true",
                       help="print the addresses it bound as one line (mi20 NAME bound: "
                            "{...}), then read its peers' addresses as one JSON line on "
                            "standard input before connecting: how mi20 launch links "
                            "modules bound to port 0 (any free port)")
        if name == "estimator":
            p.add_argument("--record", type=Path, metavar="FILE",
                           help="record the run as an SSL log file (.gz: compressed) for "
                                "'mi20 replay'")
        p.set_defaults(handler=run, module=name, config_kind="system")


def run(args: argparse.Namespace, _config: EstimatorConfig) -> int:
    try:
        system, estimator = load_system(args.config)
    except ConfigError as exc:
        print(f"mi20 {args.module}: {exc}", file=sys.stderr)
        return 2
    if args.module == "estimator" and not prepared(  # before its first frame needs it
            "estimator", estimator, output.console(stderr=True)):
        return 130
    try:
        every = args.report_every or (1.0 if getattr(args, "verbose", False) else None)
        failure = asyncio.run(serve(args.module, system, estimator, report_every=every,
                                    handshake=args.handshake,
                                    record=getattr(args, "record", None)))
    except (zmq.ZMQError, OSError) as exc:  # a link or the dongle's port is taken
        print(f"mi20 {args.module}: cannot open its links or port: {exc} (is another mi20 "
              f"{args.module} running, or another program on that port?)", file=sys.stderr)
        return 2
    except HandshakeError as exc:  # a peer it cannot find
        print(f"mi20 {args.module}: {args.config}: {exc}", file=sys.stderr)
        return 2
    except PortUrlError as exc:  # a radio port it cannot drive
        print(f"mi20 {args.module}: {exc}", file=sys.stderr)
        return 2
    if failure:
        print(f"mi20 {args.module}: {failure}", file=sys.stderr)
        return 1
    return 0
