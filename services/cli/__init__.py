"""The ``mi20`` command: one entry point, a subcommand per job. This package parses
arguments and prints; the work is in ``mi20.services.system`` and the core."""

from __future__ import annotations

import argparse
import logging
import sys
from collections.abc import Sequence
from pathlib import Path

from mi20 import __version__
from mi20.estimator.settings import ConfigError, EstimatorConfig, load_config
from mi20.services.cli import (
    argtypes,
    assign,
    bench,
    demo,
    evaluate,
    fuzz,
    keys,
    launch,
    modules,
    record,
    replay,
    run,
    soak,
    status,
    ui,
)

log = logging.getLogger(__name__)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="mi20",
        description=(
            "mi20 runs a MiroSoT robot-soccer team: a collision-aware state estimator keeps "
            "the ID of every identical-looking robot, even when they collide."
        ),
    )
    common = argparse.ArgumentParser(add_help=False)
    # SUPPRESS: a subcommand's own default must not undo 'mi20 -v demo'
    common.add_argument("-v", "--verbose", action="store_true", default=argparse.SUPPRESS,
                        help="log debug messages")
    parser.add_argument("-v", "--verbose", action="store_true", help="log debug messages")
    parser.add_argument("--version", action="version", version=f"mi20 {__version__}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    demo_parser = commands.add_parser(
        "demo",
        parents=[common],
        help="show the estimator keeping IDs through a head-on collision",
        description=(
            "Two own robots drive at each other at 2 m/s, meet and keep pushing, seen by a "
            "noisy 30 frames/s camera. The estimator runs with collision correction 'full', "
            "'no-physics' and 'off' on the same frames; the tables show each frame around the "
            "contact (truth, prediction, corrected prediction, estimate) and whether IDs "
            "swapped."
        ),
    )
    demo_parser.add_argument("--config", type=Path, help="estimator TOML file (default: built-in)")
    demo_parser.add_argument("--seed", type=argtypes.seed, default=0,
                      help="seed of the vision noise (default 0)")
    demo_parser.add_argument("--speed", type=argtypes.speed, default=2.0,
                      help="speed of each robot before contact, 0 to 3 m/s (default 2)")
    demo_parser.set_defaults(handler=demo.run)
    evaluate.add_parser(commands, common)
    bench.add_parser(commands, common)
    fuzz.add_parser(commands, common)
    run.add_parser(commands, common)
    launch.add_parser(commands, common)
    soak.add_parser(commands, common)
    status.add_parser(commands, common)
    ui.add_parser(commands, common)
    assign.add_parser(commands, common)
    replay.add_parser(commands, common)
    record.add_parser(commands, common)
    keys.add_parser(commands, common)
    modules.add_parsers(commands, common)
    return parser


def load_estimator_config(path: Path | None) -> EstimatorConfig:
    """The configuration from a file, or the built-in defaults."""
    return EstimatorConfig() if path is None else load_config(path)


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    logging.basicConfig(level=logging.DEBUG if args.verbose else logging.WARNING,
                        format="%(levelname)s %(name)s: %(message)s")
    if getattr(args, "config_kind", "estimator") == "system":
        return args.handler(args, EstimatorConfig())  # it reads its system file itself
    try:
        config = load_estimator_config(args.config)
    except ConfigError as exc:
        print(f"mi20: {exc}", file=sys.stderr)
        return 2
    return args.handler(args, config)

