"""``mi20 launch``: every module as its own process on this PC, linked over TCP, with the
same live status and summary as ``mi20 run``; stops them all at the end."""

from __future__ import annotations

import argparse
import asyncio
from pathlib import Path
from typing import TYPE_CHECKING

from rich.live import Live
from rich.table import Table

from mi20.services.cli import argtypes, output
from mi20.services.cli.run import camera_lines, score_text, world_table
from mi20.services.latency import in_ms
from mi20.services.nodes.base import ball_line
from mi20.services.system.config import MODULES
from mi20.services.system.supervisor import Watch, busy_addresses, in_use, launch

if TYPE_CHECKING:
    from mi20.estimator.settings import EstimatorConfig


def add_parser(commands: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    p = commands.add_parser(
        "launch", parents=[common],
        help="run every module as its own process over TCP, with a live status",
        description=(
            "Starts sim, vision, estimator, decision and rf as separate processes, linked "
            "over TCP as the system file says (a link or the dongle on port 0 gets any free "
            "port: each module says which it bound, and launch tells the others and prints "
            "them on a 'linked' line), shows the same status as 'mi20 run' (from the "
            "world state and the simulator's truth links), and stops them all after "
            "--duration seconds or on Ctrl-C."
        ),
    )
    p.add_argument("--config", type=Path, default=Path("configs/system.toml"),
                   help="system TOML file (configs/system.toml)")
    p.add_argument("--duration", type=argtypes.positive_float, default=10.0,
                   help="seconds to run, from the first world state (10)")
    p.add_argument("--record", type=Path, metavar="FILE",
                   help="the estimator records the run as an SSL log file (.gz: "
                        "compressed) for 'mi20 replay'")
    argtypes.add_ui_option(p, "the system")
    p.set_defaults(handler=run, config_kind="system")


def run(args: argparse.Namespace, _config: EstimatorConfig) -> int:
    console = output.console()
    loaded = argtypes.system_file("launch", args.config, console)
    if loaded is None:
        return 2
    system, estimator = loaded
    busy = busy_addresses(system)
    ui = argtypes.ui_address(args.ui, system)
    if ui is not None and not argtypes.ui_token_ok("launch", console):
        return 2
    if ui is not None and ui[1] and in_use(*ui):
        busy.append((f"{ui[0]}:{ui[1]}", "the field view"))
    if busy:
        for address, owner in busy:
            console.print(f"mi20 launch: {address} ({owner}) is in use: is another mi20 "
                          "running on this PC?")
        return 2
    from mi20.services.cli.prepare import prepared  # here: it loads the estimator

    if not prepared("launch", estimator, console,
                    runs_kernels=False):  # once here, then the estimator loads it
        return 130
    live = Live(console=console, refresh_per_second=4)
    with live:
        result = asyncio.run(launch(args.config, system, args.duration,
                                    lambda watch: live.update(status_table(watch)),
                                    linked=lambda links: live.console.print(
                                        linked_line(links), markup=False, soft_wrap=True),
                                    record=args.record.resolve() if args.record else None,
                                    ui=ui, estimator=estimator,
                                    announce=lambda url: live.console.print(
                                        f"mi20 launch: the field view is at {url}",
                                        markup=False, soft_wrap=True)))
    table = Table(title="Summary")
    for column in ("seconds", "world states", "frames with a corrected collision",
                   "ID swaps against the truth", "world states checked",
                   "modules that exited cleanly"):
        table.add_column(column, justify="right")
    truth = system.links.truth
    table.add_row(f"{result['seconds']:.1f}", str(result["frames"]), str(result["corrected"]),
                  str(result["swaps"]) if truth else "-", str(result["checked"]) if truth
                  else "-", f"{result['clean']}/{len(MODULES)}")
    console.print()
    console.print(table)
    console.print(latency_caption(result["world_latency"]))
    for line in _report_lines(result["reports"]):
        console.print(line, markup=False, soft_wrap=True)  # one line each, as a module said it
    if result["view_error"]:
        console.print(f"[red]mi20 launch: {result['view_error']}: stopped[/]")
    if result["failed"]:
        stopped = ", ".join(f"{name} ({result['endings'][name]})" for name in result["failed"])
        console.print(f"mi20 launch: {stopped} stopped before the end", style="red",
                      markup=False)
    early = result["frames"] == 0 and result["interrupted"]  # stopped while starting up
    if result["unclean"]:
        console.print(f"mi20 launch: {', '.join(result['unclean'])} ended badly"
                      f"{': stopped before the system ran' if early else ''}",
                      style="yellow" if early else "red", markup=False)
    if early:
        console.print("mi20 launch: stopped before the first world state")
    elif result["frames"] == 0:
        console.print("[red]mi20 launch: no world state came; the modules never linked up[/]")
    # stopped by the user before the first world state, a module may still have been
    # waiting for its peers (rf for the simulator's dongle): only a module that died counts
    ran = early or (result["clean"] == len(MODULES) and result["frames"] > 0)
    ok = not result["failed"] and not result["view_error"] and ran
    return 0 if ok else 1


def linked_line(links: dict[str, str]) -> str:
    """Where the modules bound, once every one has said (a link bound to port 0 gets a real
    port, and this is where a watcher finds it)."""
    return "mi20 launch: linked " + " ".join(f"{key}={url}" for key, url in links.items())


def status_table(watch: Watch, command: str = "launch") -> Table:
    """The live status of ``mi20 COMMAND``: every own robot against the truth (if linked),
    the latency, and the SSL-Vision cameras' health (if the vision receiver reports it)."""
    table = world_table(watch.world, watch.truth_now(), watch.swaps.swapped,
                        f"mi20 {command}: {watch.elapsed:5.1f} s, {watch.rate:4.1f} frames/s, "
                        f"{watch.corrected} frames with a corrected collision, "
                        f"{watch.swaps.swaps} ID swaps" + score_text(watch))
    table.caption = "\n".join([latency_caption(watch.latency.percentiles()),
                               ball_line(watch.world, watch.kicks),
                               *_report_lines(watch.reports), *camera_lines(watch)])
    return output.whole_lines(table)


def _report_lines(reports: dict[str, str]) -> list[str]:
    """Each module's latest line of activity, in the system's order (the radio's state is
    in rf's)."""
    return [f"{name}: {reports[name]}" for name in MODULES if name in reports]


def latency_caption(figures: tuple[float, float] | None) -> str:
    return f"world state here {in_ms(figures)} ms (p50/p99) after vision receipt"
