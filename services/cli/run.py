"""``mi20 run``: every module in one process on in-process links, the simulated field as
hardware, with a live status and a summary at the end."""

from __future__ import annotations

import argparse
import asyncio
from pathlib import Path
from typing import TYPE_CHECKING

import zmq
from rich.live import Live
from rich.table import Table

from mi20.estimator.settings import EstimatorConfig
from mi20.geometry import Pose
from mi20.runtime.camera_health import status_line
from mi20.services.cli import argtypes, output
from mi20.services.latency import describe
from mi20.services.nodes.base import ball_line
from mi20.services.nodes.radio_port import PortUrlError
from mi20.services.security import is_loopback
from mi20.services.system.config import SystemConfig
from mi20.services.system.handshake import any_port
from mi20.services.system.supervisor import busy_addresses, in_use
from mi20.services.web.address import ViewAddressError

if TYPE_CHECKING:
    from mi20.services.system.all_in_one import AllInOne


def add_parser(commands: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    p = commands.add_parser(
        "run", parents=[common],
        help="run every module in one process on the simulated field, with a live status",
        description=(
            "Starts the simulated field (the mock hardware: pymunk robots, camera, mock radio "
            "dongle), the vision receiver, the state estimator, the decision stub and the RF "
            "broadcaster in one process, linked in-process; the broadcaster writes real radio "
            "frames to the mock dongle through pyserial's socket://. By default a game: four "
            "own robots play the ball (policy 'play') against four opponents the simulator "
            "drives, and a goal puts the ball back on the centre spot; the status shows each "
            "robot's ID against the simulator's truth, the score and each stage's latency, "
            "and the summary the ball's figures. Ends after --duration seconds or on Ctrl-C."
        ),
    )
    p.add_argument("--duration", type=argtypes.positive_float, default=10.0,
                   help="seconds to run (10)")
    p.add_argument("--config", type=Path,
                   help="system TOML file, as for 'mi20 launch': its [decision], [sim], "
                        "estimator file and [radio] period and stale_after apply; the links "
                        "are in-process, but for links.control, where 'mi20 assign' reaches "
                        "the estimator, and links.world and links.truth (and links.vision, "
                        "from SSL-Vision's cameras, for their health), where 'mi20 status' "
                        "watches it; the radio port is the mock dongle's (default: built-in "
                        "settings)")
    p.add_argument("--record", type=Path, metavar="FILE",
                   help="record the run as an SSL log file (.gz: compressed) for 'mi20 "
                        "replay': every frame and command the estimator took in, every world "
                        "state, the truth, the estimator's settings")
    argtypes.add_ui_option(p, "the running system")
    p.set_defaults(handler=run, config_kind="system")


def run(args: argparse.Namespace, _config: EstimatorConfig) -> int:
    console = output.console()
    loaded = (argtypes.system_file("run", args.config, console) if args.config
              else (SystemConfig(), EstimatorConfig()))
    if loaded is None:
        return 2
    system, estimator = loaded
    ui = argtypes.ui_address(args.ui, system)
    if ui is not None and not argtypes.ui_token_ok("run", console):
        return 2
    if ui is not None and ui[1] and in_use(*ui):  # before anything else is said or started
        console.print(f"mi20 run: {ui[0]}:{ui[1]} (the field view) is in use: is another "
                      "mi20 running on this PC? Give --ui another port (0: any free one)",
                      markup=False)
        return 2
    from mi20.services.cli.prepare import prepared  # here: they load the estimator
    from mi20.services.system.all_in_one import run_all_in_one

    control, status = _outer_links(system, args.config, console)
    if not prepared("run", estimator, console):
        return 130
    live = Live(console=console, refresh_per_second=4, transient=False)
    try:
        with live:
            summary = asyncio.run(run_all_in_one(
                estimator, args.duration, lambda state: live.update(_status(state)), system,
                control, args.record, ui,
                lambda url: live.console.print(f"mi20 run: the field view is at {url}",
                                               markup=False, soft_wrap=True), status,
                lambda bound, refused: _say_status_links(live.console, status, bound,
                                                         refused)))
    except ViewAddressError as exc:
        console.print(f"mi20 run: {exc}", markup=False, style="red")
        return 2
    except (zmq.ZMQError, OSError, PortUrlError) as exc:  # a node could not open or died
        console.print(f"mi20 run: {exc}", markup=False, style="red")
        return 1
    table = Table(title="Summary")
    for column in ("seconds", "vision frames", "frames with a corrected collision",
                   "ID swaps against the truth", "world states checked", "radio frames sent"):
        table.add_column(column, justify="right")
    table.add_row(f"{summary.seconds:.1f}", str(summary.frames), str(summary.corrected_frames),
                  str(summary.swaps), str(summary.checked_frames), str(summary.rf_frames))
    console.print()
    console.print(table)
    if summary.score is not None:
        console.print(game_line(summary), markup=False, soft_wrap=True)
    console.print(describe(summary.stages))
    console.print(summary.radio)
    if summary.radio_failure:
        console.print(f"[red]mi20 run: {summary.radio_failure}[/]")
        return 1
    if not summary.robots_stopped:
        console.print("[red]the robots were not stopped at the end[/]")
        return 1
    return 0


def game_line(summary) -> str:
    """The game in one line: the score, the ball's touches and way, and the estimate's
    distance from the true ball."""
    error = summary.ball_error
    seen = summary.ball_seen / summary.checked_frames if summary.checked_frames else 0.0
    return (f"ball: score {summary.score} (own:opponents), touched by a robot in "
            f"{summary.ball_touched} frames, rolled {summary.ball_moved:.1f} m; seen in "
            f"{100 * seen:.0f} % of the world states, estimate "
            + ("-" if error is None else f"{1000 * error[0]:.1f}/{1000 * error[1]:.1f} mm")
            + " (p50/p95) from the truth")


def _outer_links(system: SystemConfig, path: Path | None,
                 console) -> tuple[str | None, dict[str, str]]:
    """What this process serves outside itself: the control link (None if another mi20
    holds it) and the status links; a line for each it leaves, and for an unused radio
    port (``unused_radio_port``)."""
    radio = unused_radio_port(system, path)
    if radio:
        console.print(radio, markup=False)
    control = system.links.control or None
    if control and busy_addresses(system, only=("control",)):
        console.print(f"mi20 run: {control} (the estimator's control link) is in use, by "
                      "another mi20?: running without it, so mi20 assign cannot reach this "
                      "one", markup=False)
        control = None
    status, without = status_links(system)
    if without:
        console.print(f"mi20 run: {without}", markup=False)
    return control, status


def unused_radio_port(system: SystemConfig, path: Path | None) -> str | None:
    """The line saying that the file's ``[radio] port`` is not this command's, or None when
    it names the simulator's own dongle: the broadcaster here always drives the simulated
    field's mock dongle (or its FIRASim port), as the field it plays on is simulated."""
    radio = system.radio
    if path is None or radio.port.partition("://")[2] == f"{radio.dongle_host}:{radio.dongle_port}":
        return None
    return (f"mi20 run: {path}: radio.port = {radio.port!r} is not used here: mi20 run drives "
            "the simulated field's mock dongle; mi20 launch and mi20 rf open that port")


def status_links(system: SystemConfig) -> tuple[dict[str, str], str | None]:
    """The system file's world-state and truth links (and, from SSL-Vision's cameras, the
    vision link, for their health), by key, that this process serves too, so that ``mi20
    status`` watches it as it watches ``mi20 launch``; and a line naming those it cannot
    serve (held by another mi20, in-process, or off this host), or None."""
    watched = ("world", "truth") + (("vision",) if system.vision.source == "ssl-vision"
                                    else ())
    links = {key: url for key, url in system.links.by_key().items() if key in watched}
    busy = {url for url, _ in busy_addresses(system, only=tuple(links))}
    served, left = {}, []
    for key, url in links.items():
        if url in busy:
            left.append(f"links.{key} {url} is in use, by another mi20?")
        elif url.startswith("inproc://"):
            left.append(f"links.{key} {url} is in-process")
        elif not is_loopback(url):  # this process secures no link with CURVE keys
            left.append(f"links.{key} {url} is off this host, and mi20 run has no keys")
        else:
            served[key] = url
    if not left:
        return served, None
    unwatched = ("the world state" if "world" not in served else "the truth"
                 if "truth" in links and "truth" not in served else "the cameras' health")
    return served, "; ".join(left) + f": mi20 status cannot watch {unwatched} here"


def _say_status_links(console, asked: dict[str, str], bound: dict[str, str],
                      refused: dict[str, str]) -> None:
    """Where ``mi20 status`` finds this process's world-state and truth links, once they are
    bound, if the system file left a port to the system (port 0): like launch's 'linked';
    and any it could not bind."""
    if bound and any(any_port(url) for url in asked.values()):
        console.print("mi20 run: status links " + " ".join(
            f"{key}={url}" for key, url in bound.items()), markup=False, soft_wrap=True)
    for key, why in refused.items():
        console.print(f"mi20 run: links.{key} {why}: running without it, so mi20 status "
                      "cannot watch it here", markup=False, soft_wrap=True)


def world_table(world, truth: dict[int, Pose], swapped: set[int], title: str) -> Table:
    """Every own robot: estimate against truth, visibility, collision, whether its ID holds."""
    table = Table(title=title)
    for column in ("id", "estimate (cm)", "truth (cm)", "visibility", "collided", "ID"):
        table.add_column(column, justify="right")
    for robot in world.own:
        true = truth.get(robot.id)
        table.add_row(str(robot.id), f"{100 * robot.pose.x:6.1f} {100 * robot.pose.y:6.1f}",
                      f"{100 * true.x:6.1f} {100 * true.y:6.1f}" if true else "-",
                      str(robot.visibility), "yes" if robot.collided else "",
                      "[red]SWAP[/]" if robot.id in swapped
                      else "[yellow]in doubt[/]" if robot.id in world.in_doubt else "[green]ok[/]")
    return table


def camera_lines(watch) -> list[str]:
    """One line per SSL-Vision camera, as its latest health report has it (markup: red when
    flagged)."""
    if watch.cameras is None:
        return []
    return [f"[red]{status_line(c)}[/]" if c.flagged else status_line(c)
            for c in watch.cameras.cameras]


def score_text(watch) -> str:
    """The score as the status's title ends with it, where the truth has a ball."""
    truth = watch.truths.get(watch.world.frame_number) if watch.world else None
    if watch.field is None or truth is None or truth.ball is None:
        return ""
    return f", score {watch.score} (own:opponents)"


def _status(state: AllInOne) -> Table:
    """The live status: every own robot against the truth, the radio, errors and latency."""
    rate = state.estimator.counters.frames / state.elapsed if state.elapsed > 0 else 0.0
    watch = state.watch
    table = world_table(watch.world, watch.truth_now(), watch.swaps.swapped,
                        f"mi20 all-in-one: {state.elapsed:5.1f} s, {rate:4.1f} frames/s, "
                        f"{watch.corrected} frames with a corrected collision, "
                        f"{watch.swaps.swaps} ID swaps" + score_text(watch))
    table.caption = (f"{state.radio.rf.state().describe()}; vision errors "
                     f"{state.vision.counters.errors}, estimator errors "
                     f"{state.estimator.counters.errors}\n"
                     + ball_line(watch.world, watch.kicks) + "\n" + describe(state.stages)
                     + "".join("\n" + line for line in camera_lines(watch)))
    return output.whole_lines(table)
