"""The ``mi20`` command: one entry point, a subcommand per job. This package parses
arguments and prints; the work is in ``mi20.services.system`` and the core."""

from __future__ import annotations

import argparse
import importlib
import logging
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from mi20 import __version__
from mi20.services.cli import argtypes

if TYPE_CHECKING:
    from mi20.estimator.settings import EstimatorConfig

log = logging.getLogger(__name__)

#: Every subcommand, in the help's order: the module that defines it (imported only when it
#: is the one run, so that ``mi20 --help`` or ``mi20 status`` never load numba or scipy) and
#: its one-line help (``tests/services/test_cli_imports.py`` holds it to the module's own).
COMMANDS: dict[str, tuple[str, str]] = {
    "demo": ("demo", "show the estimator keeping IDs through a head-on collision"),
    "eval": ("evaluate",
             "count ID swaps and positional errors on the simulated field, beside the paper's"),
    "bench": ("bench", "time the estimator per frame and stage (5v5 and 11v11 with the ball)"),
    "bounce": ("bounce", "measure the ball's contact model against balls that bounce harder "
                         "or softer"),
    "cameras": ("cameras", "inject camera faults into the simulated field's SSL-Vision "
                           "cameras: when each is flagged, and the fusion with and without"),
    "fuzz": ("fuzz",
             "feed mutated and random inputs to every decoder and a running vision receiver"),
    "run": ("run", "run every module in one process on the simulated field, with a live status"),
    "launch": ("launch", "run every module as its own process over TCP, with a live status"),
    "soak": ("soak", "run the all-in-one system 11v11 at 100 frames/s for minutes: memory, "
                     "latency, frames lost"),
    "status": ("status", "watch a running system's world state (and truth) from outside, live"),
    "ui": ("ui", "watch and steer a running system's field in a browser"),
    "assign": ("assign",
               "swap two robots' ids, or set ids to poses, in a running estimator"),
    "replay": ("replay",
               "run a recorded game's estimator again, bit for bit or with other settings"),
    "record": ("record", "log a running system's links to an SSL log file, for mi20 replay"),
    "keys": ("keys", "make the CURVE key pairs that links across a LAN need"),
    "sim": ("modules", "the simulated field as hardware: camera frames out, radio frames in "
                       "(with [sim] ball, a game: the opponents play the ball at our goal)"),
    "vision": ("modules", "the vision receiver: camera frames in, checked vision frames out"),
    "estimator": ("modules",
                  "the state estimator: vision frames and wheel commands in, world state out"),
    "decision": ("modules", "the decision stub: world state in, wheel commands out"),
    "rf": ("modules", "the RF broadcaster: wheel commands in, radio frames out on a serial port"),
}


#: The commands that measure or replay: on a first start they compile the kernels before
#: they begin (``mi20.services.kernels.compile_first``) rather than run them interpreted.
COMPILE_FIRST = ("demo", "eval", "bench", "bounce", "soak", "replay")


def chosen_command(argv: Sequence[str]) -> str | None:
    """The subcommand ``argv`` names: its first word that is not an option (the top level's
    options take no value)."""
    return next((word for word in argv if not word.startswith("-")), None)


def _demo(args: argparse.Namespace, config: EstimatorConfig) -> int:
    from mi20.services.cli import demo

    return demo.run(args, config)


def _add_demo(commands: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    demo_parser = commands.add_parser(
        "demo",
        parents=[common],
        help=COMMANDS["demo"][1],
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
    demo_parser.set_defaults(handler=_demo)


def _add_command(name: str, commands: argparse._SubParsersAction,
                 common: argparse.ArgumentParser, added: set[str]) -> None:
    """The subcommand ``name`` with its options, from its module (imported here)."""
    module_name = COMMANDS[name][0]
    if module_name in added:
        return
    added.add(module_name)
    if module_name == "demo":
        _add_demo(commands, common)
        return
    module = importlib.import_module(f"mi20.services.cli.{module_name}")
    if module_name == "modules":
        module.add_parsers(commands, common)
    else:
        module.add_parser(commands, common)


def build_parser(command: str | None = "") -> argparse.ArgumentParser:
    """The ``mi20`` parser. ``command``: the one subcommand whose module is imported and whose
    options are parsed (the others are listed by name and help only); None: none of them;
    "" (the default): every one (the tests', the manual's)."""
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
    chosen = COMMANDS[command][0] if command else command  # the module, "" or None
    added: set[str] = set()
    for name, (module_name, help_line) in COMMANDS.items():
        if chosen == "" or module_name == chosen:
            _add_command(name, commands, common, added)
        else:
            commands.add_parser(name, help=help_line, add_help=False)
    return parser


def load_estimator_config(path: Path | None) -> EstimatorConfig:
    """The configuration from a file, or the built-in defaults."""
    from mi20.estimator.settings import EstimatorConfig, load_config

    return EstimatorConfig() if path is None else load_config(path)


def main(argv: Sequence[str] | None = None) -> int:
    words = sys.argv[1:] if argv is None else list(argv)
    command = chosen_command(words)
    args = build_parser(command if command in COMMANDS else None).parse_args(words)
    logging.basicConfig(level=logging.DEBUG if args.verbose else logging.WARNING,
                        format="%(levelname)s %(name)s: %(message)s")
    if command in COMPILE_FIRST:
        from mi20.services.kernels import compile_first

        try:
            compile_first(command)
        except KeyboardInterrupt:
            print(f"mi20 {command}: interrupted while compiling the kernels", file=sys.stderr)
            return 130
    if getattr(args, "config_kind", "estimator") == "system":
        return args.handler(args, None)  # it reads its system file itself (or none)
    from mi20.estimator.settings import ConfigError

    try:
        config = load_estimator_config(args.config)
    except ConfigError as exc:
        print(f"mi20: {exc}", file=sys.stderr)
        return 2
    return args.handler(args, config)
