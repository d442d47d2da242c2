"""``mi20 status``: watch a running networked system from outside, by its world-state (and
truth) links: the same live table as ``mi20 launch``, starting nothing."""

from __future__ import annotations

import argparse
import asyncio
import time
from pathlib import Path
from typing import TYPE_CHECKING

from rich.live import Live

from mi20.services.cli import argtypes, output
from mi20.services.cli.launch import latency_caption, status_table
from mi20.services.cli.run import score_text
from mi20.services.system.observer import Watch, observe
from mi20.services.system.single import stop_on_signals

if TYPE_CHECKING:
    from mi20.estimator.settings import EstimatorConfig


def add_parser(commands: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    p = commands.add_parser(
        "status", parents=[common],
        help="watch a running system's world state (and truth) from outside, live",
        description=(
            "Subscribes to the world-state link (and the simulator's truth link, if the "
            "system file has one) of a system already running (mi20 launch, mi20 run, or "
            "modules started by hand), on this PC or across the LAN, and shows each own "
            "robot's estimate, visibility, collisions and ID swaps "
            "against the truth, the ball (how it is seen, who holds it, the kicks so far), "
            "with the frame rate and the latency; from SSL-Vision's cameras (by the vision "
            "link), a line per camera of its health, red when flagged. Starts nothing. Ends "
            "after --duration seconds or on Ctrl-C; exits 1 if no world state came within "
            "--wait seconds."
        ),
    )
    p.add_argument("--config", type=Path, default=Path("configs/system.toml"),
                   help="system TOML file of the running system (configs/system.toml)")
    p.add_argument("--duration", type=argtypes.positive_float, default=float("inf"),
                   help="seconds to watch, from the first world state (default: until "
                        "Ctrl-C)")
    p.add_argument("--wait", type=argtypes.positive_float, default=10.0,
                   help="seconds to wait for the first world state (10)")
    p.set_defaults(handler=run, config_kind="system")


def run(args: argparse.Namespace, _config: EstimatorConfig) -> int:
    console = output.console()
    loaded = argtypes.system_file("status", args.config, console)
    if loaded is None:
        return 2
    system, estimator = loaded
    if not argtypes.links_known("status", args.config, system, ("world", "truth"), console):
        return 2
    watch = Watch().plays_on(estimator.field.build(), estimator.ball.radius)
    live = Live(console=console, refresh_per_second=4)

    def show(watched: Watch) -> None:  # the live table starts with the first world state
        if not live.is_started:
            live.start()
        live.update(status_table(watched, "status"))

    began = time.monotonic()
    try:
        seconds, stopped = asyncio.run(_watch(system, watch, args.duration, args.wait, show))
    finally:
        live.stop()
    if watch.world is None and stopped:  # Ctrl-C or SIGTERM before any came: as launch, 0
        console.print(f"mi20 status: stopped after {time.monotonic() - began:.1f} s, before "
                      f"any world state came on {system.links.world}", soft_wrap=True,
                      markup=False)
        return 0
    if watch.world is None:  # no table was shown: the line stands alone
        console.print(f"[red]mi20 status: no world state on {system.links.world} in "
                      f"{args.wait:g} s: is the system running?[/]", soft_wrap=True)
        return 1
    console.print()  # the live table's last frame stays above
    console.print(f"mi20 status: {watch.frames} world states in {seconds:.1f} s, "
                  f"{watch.corrected} with a corrected collision, "
                  + (f"{watch.swaps.swaps} ID swaps against the truth"
                     if system.links.truth else "no truth link") + "; "
                  + (f"goals seen {watch.score} (own:opponents); " if score_text(watch) else "")
                  + latency_caption(watch.latency.percentiles()), soft_wrap=True)
    return 0


async def _watch(system, watch: Watch, duration: float, wait: float,
                 show) -> tuple[float, bool]:
    """The seconds watched, and whether SIGINT or SIGTERM stopped the watch."""
    stop = asyncio.Event()
    stop_on_signals(stop)
    # At once, on stderr (stdout's first line is the table or the no-data line): what it waits on
    output.console(stderr=True).print(
        f"mi20 status: watching {system.links.world} (world states) for up to {wait:g} s "
        "for the first", markup=False, highlight=False)
    seconds, _ = await observe(system, watch, stop, duration, wait, show)
    return seconds, stop.is_set()
