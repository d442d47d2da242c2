"""``mi20 replay``: a recorded run's estimator again, on its recorded inputs: bit for bit
with the recorded configuration, or with another one, and how the two differ."""

from __future__ import annotations

import argparse
import asyncio
import gzip
import signal
import statistics
import time
from pathlib import Path

from rich.console import Console
from rich.table import Table

from mi20.estimator.settings import ConfigError, EstimatorConfig, load_config
from mi20.services.cli import argtypes, output
from mi20.services.system import signals
from mi20.services.system.replay import REPRODUCED_WITHIN, ReplayResult, read_log, replay
from mi20.services.system.single import stop_on_signals
from mi20.services.system.supervisor import in_use
from mi20.services.web.address import ViewAddressError


def add_parser(commands: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    p = commands.add_parser(
        "replay", parents=[common],
        help="run a recorded game's estimator again, bit for bit or with other settings",
        description=(
            "Reads an SSL log file written with --record (mi20 run, mi20 launch, mi20 "
            "estimator), starts the estimator as it was started, and feeds it the recorded "
            "frames, commands and control requests with their receive times. With the "
            "recorded configuration every world state must equal the recorded one byte for "
            "byte (exit 1 if not); with --config another estimator file, it prints how the "
            "two differ: positions, ids, and swaps against the truth where the log has it. "
            "A bad or truncated log is read up to the fault, named by its byte offset."
        ),
    )
    p.add_argument("log", type=Path, metavar="FILE", help="the log (.log, or .log.gz)")
    p.add_argument("--config", dest="replay_config", type=Path, metavar="TOML",
                   help="an estimator file to replay with instead of the recorded settings")
    p.add_argument("--speed", choices=("1", "max"), default="max",
                   help="1: at the recorded pace; max: as fast as it goes (max)")
    p.add_argument("--ui", nargs="?", const=("127.0.0.1", 8020), type=argtypes.listen_address,
                   metavar="[HOST:]PORT",
                   help="then show the replayed game in a browser at http://HOST:PORT/, "
                        "with play, pause and a time slider, until Ctrl-C (127.0.0.1:8020; "
                        "port 0: any free one, printed; beyond loopback only a page with "
                        "the token printed in its address, or MI20_UI_TOKEN's, plays and "
                        "seeks)")
    p.set_defaults(handler=run, config_kind="system")


def run(args: argparse.Namespace, _config: EstimatorConfig) -> int:
    console = output.console()
    try:
        other = load_config(args.replay_config) if args.replay_config else None
    except ConfigError as exc:
        console.print(f"mi20 replay: {exc}", markup=False)
        return 2
    try:
        data = read_log(args.log)
    except (OSError, gzip.BadGzipFile) as exc:
        console.print(f"mi20 replay: {args.log}: cannot read: {exc}", markup=False)
        return 2
    if args.ui is not None and args.ui[1] and in_use(args.ui[0] or "127.0.0.1", args.ui[1]):
        console.print(f"mi20 replay: {args.ui[0] or '127.0.0.1'}:{args.ui[1]} (the field "
                      "view) is in use: is another mi20 running on this PC?", markup=False,
                      soft_wrap=True)
        return 2
    if args.ui is not None and not argtypes.ui_token_ok("replay", console):
        return 2
    pace = _pacer() if args.speed == "1" else None
    signals.forget()  # before the handler: a SIGTERM from here on is noted
    previous_term = signal.signal(signal.SIGTERM, signals.raise_keyboard_interrupt)
    try:  # kill (SIGTERM) stops the replay as Ctrl-C does: said, and 128 + its number
        result = replay(data, other, pace, keep=args.ui is not None)
    except KeyboardInterrupt:
        console.print("mi20 replay: interrupted")
        return signals.interrupted_exit_code()  # 130 for Ctrl-C, 143 for SIGTERM
    finally:
        signal.signal(signal.SIGTERM, previous_term)
    code = _report(result, args, other, console)
    if args.ui is None or not result.replayed:
        if args.ui is not None:
            console.print("mi20 replay: no world state to show in the field view",
                          markup=False)
        return code
    host, port = args.ui
    try:
        asyncio.run(_show(result, other or result.recorded_config, host or "127.0.0.1", port,
                          console))
    except ViewAddressError as exc:
        console.print(f"mi20 replay: {exc}", markup=False, soft_wrap=True)
        return 2
    return code


async def _show(result: ReplayResult, config: EstimatorConfig, host: str, port: int,
                console: Console) -> None:
    """Serve the replayed world states (with the truth of their frames) until Ctrl-C."""
    from mi20.services.web.access import Access
    from mi20.services.web.feeds import LogFeed
    from mi20.services.web.server import FieldViewServer

    stop = asyncio.Event()
    stop_on_signals(stop)
    frames = [(world, result.truth.get(world.frame_number)) for world in result.replayed]
    server = FieldViewServer(LogFeed(frames, config=config), config, host, port,
                             access=Access.configured(host))
    await server.start()
    try:
        console.print(f"mi20 replay: the field view is at {server.announced}: {len(frames)} "
                      "frames to play, pause and seek (Ctrl-C to stop)", markup=False,
                      soft_wrap=True)
        await stop.wait()
    finally:
        await server.close()


def _report(result: ReplayResult, args: argparse.Namespace, other, console: Console) -> int:
    """The replay's summary; its exit code (1: not bit for bit, or a bad log)."""
    if result.recorded_config is None:  # nothing of mi20's was read: say only why
        why = result.error or "no mi20 meta message: this log holds no run mi20 can replay"
        console.print(f"mi20 replay: {args.log}: {why}", markup=False, soft_wrap=True)
        return 1
    links = result.recorded_by == "links"
    console.print(summary_table(result, args.log, other is not None or links))
    if result.error:
        console.print(f"mi20 replay: {args.log}: {result.error}; everything before it was "
                      "replayed", markup=False, soft_wrap=True)
    if result.states == 0:
        console.print(f"mi20 replay: {args.log}: no world states to compare with "
                      f"({result.frames} frames replayed)", markup=False)
        return 1 if result.error or other is None else 0
    if links and other is None:  # heard on the links: compared by position and id
        reproduces = _links_verdict(result, console)
        return 1 if result.error or not reproduces else 0
    if other is None:
        if result.all_identical:
            console.print(f"mi20 replay: all {result.states} world states identical to the "
                          "recorded ones, bit for bit")
        else:
            console.print(f"[red]mi20 replay: {result.states - result.identical} of "
                          f"{result.states} world states differ from the recorded ones "
                          f"(the first in frame {result.first_difference})[/]")
    return 0 if not result.error and (other is not None or result.all_identical) else 1


def _links_verdict(result: ReplayResult, console: Console) -> bool:
    """Whether a log heard on the links (``mi20 record``) is reproduced, said in a line:
    not bit for bit (the links' order is not the estimator's), but every id on the same
    robot and every position within ``REPRODUCED_WITHIN``."""
    worst = max(result.position_differences, default=0.0) * 1000
    heard = ("recorded from the links (mi20 record), so compared by position and id, not "
             "bit for bit")
    if result.reproduces:
        console.print(f"mi20 replay: reproduces the recorded run: every id on the same robot "
                      f"in all {result.states} world states, positions within {worst:.1f} mm "
                      f"(at most {REPRODUCED_WITHIN * 1000:g} mm); {heard}", soft_wrap=True)
        return True
    problems = []
    if result.compared < result.states:
        problems.append(f"{result.states - result.compared} recorded world states have "
                        "none replayed for their frame")
    if result.id_differences:
        problems.append(f"an id is on another robot in {result.id_differences} of "
                        f"{result.states} world states (the first in frame "
                        f"{result.first_id_difference})")
    if worst > REPRODUCED_WITHIN * 1000:
        problems.append(f"positions differ by up to {worst:.1f} mm (at most "
                        f"{REPRODUCED_WITHIN * 1000:g} mm)")
    console.print(f"[red]mi20 replay: does not reproduce the recorded run: "
                  f"{'; '.join(problems)}[/]; {heard}", soft_wrap=True)
    return False


def _pacer():
    """A pace function: sleeps until the recorded time since the first message is due."""
    start = time.monotonic()

    def pace(since_first: float) -> None:
        wait = start + since_first - time.monotonic()
        if wait > 0:
            time.sleep(wait)
    return pace


def summary_table(result: ReplayResult, path: Path, other: bool) -> Table:
    """The replay's counts, and with ``other`` (another configuration, or a log heard on
    the links) how the replayed world states differ from the recorded ones."""
    table = Table(title=f"Replay of {path} (recorded by mi20 {result.version or '?'}, "
                        f"{result.duration:.1f} s)")
    table.add_column("what")
    table.add_column("recorded" if other else "count", justify="right")
    if other:
        table.add_column("replayed", justify="right")
    rows = [("vision frames", result.frames), ("wheel commands", result.commands),
            ("control requests", result.controls), ("world states", result.states),
            ("identical, bit for bit", result.identical)]
    for name, value in rows:
        table.add_row(name, str(value), *([""] if other else []))
    if other:
        diffs = result.position_differences
        table.add_row("position difference, mean / max (mm)", "",
                      f"{statistics.mean(diffs) * 1000:.1f} / {max(diffs) * 1000:.1f}"
                      if diffs else "-")
        table.add_row("world states with every id on the same robot", "",
                      f"{result.compared - result.id_differences} of {result.states}")
        if result.truths:
            table.add_row("ID swaps against the truth", str(result.swaps_recorded.swaps),
                          str(result.swaps_replayed.swaps))
    return table
