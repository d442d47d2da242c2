"""``mi20 run``: every module in one process on in-process links, the simulated field as
hardware, with a live status and a summary at the end."""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import dataclasses
import signal
from dataclasses import dataclass
from pathlib import Path

import zmq.asyncio
from rich.console import Console
from rich.live import Live
from rich.table import Table

from mi20.config import ConfigError, EstimatorConfig
from mi20.geometry import Pose
from mi20.services import argtypes
from mi20.services.latency import StageLatency, describe
from mi20.services.node import build
from mi20.services.system_config import Links, SystemConfig, load_system
from mi20.swaps import swapped_ids


def add_parser(commands: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    p = commands.add_parser(
        "run", parents=[common],
        help="run every module in one process on the simulated field, with a live status",
        description=(
            "Starts the simulated field (the mock hardware: pymunk robots, camera, mock radio "
            "dongle), the vision receiver, the state estimator, the decision stub and the RF "
            "broadcaster in one process, linked in-process; the broadcaster writes real radio "
            "frames to the mock dongle through pyserial's socket://. By default four robots "
            "are driven at each other in pairs and keep pushing; the status shows each "
            "robot's ID against the simulator's truth and each stage's latency. Ends after "
            "--duration seconds or on Ctrl-C."
        ),
    )
    p.add_argument("--duration", type=argtypes.positive_float, default=10.0,
                   help="seconds to run (10)")
    p.add_argument("--config", type=Path,
                   help="system TOML file, as for 'mi20 launch': its [decision], [sim], "
                        "estimator file and [radio] period and stale_after apply; the links "
                        "are in-process and the radio port is the mock dongle's (default: "
                        "built-in settings)")
    p.set_defaults(handler=run, config_kind="system")


@dataclass(slots=True)
class Summary:
    seconds: float
    frames: int
    corrected_frames: int
    swaps: int
    rf_frames: int
    radio: str  # the radio's state at the end (RadioState.describe)
    radio_failure: str | None  # why the radio never worked, if it did not
    robots_stopped: bool  # the last radio frame the dongle heard stopped every robot
    latencies: list[float]  # camera frame sent -> first radio frame answering it (s)
    stages: dict[str, StageLatency]  # per stage, since the vision receiver took a frame in
    truth: dict[int, Pose]  # where the simulator's own robots ended


def run(args: argparse.Namespace, _config: EstimatorConfig) -> int:
    console = Console()
    try:
        system, estimator = (load_system(args.config) if args.config
                             else (SystemConfig(), EstimatorConfig()))
    except ConfigError as exc:
        console.print(f"mi20 run: {exc}")
        return 2
    summary = asyncio.run(run_all_in_one(estimator, args.duration, console, system))
    table = Table(title="Summary")
    for column in ("seconds", "vision frames", "frames with a corrected collision",
                   "ID swaps against the truth", "radio frames sent"):
        table.add_column(column, justify="right")
    table.add_row(f"{summary.seconds:.1f}", str(summary.frames), str(summary.corrected_frames),
                  str(summary.swaps), str(summary.rf_frames))
    console.print()
    console.print(table)
    console.print(describe(summary.stages))
    console.print(summary.radio)
    if summary.radio_failure:
        console.print(f"[red]mi20 run: {summary.radio_failure}[/]")
        return 1
    if not summary.robots_stopped:
        console.print("[red]the robots were not stopped at the end[/]")
        return 1
    return 0


#: The all-in-one process's links: the same services as the networked mode, in-process.
#: No truth link: the status reads the simulator's truth directly.
INPROC = Links(camera="inproc://camera", vision="inproc://vision", world="inproc://world",
               wheels="inproc://wheels", truth="")


async def run_all_in_one(config: EstimatorConfig, duration: float,
                         console: Console | None = None,
                         system: SystemConfig | None = None) -> Summary:
    """Run the whole system for ``duration`` seconds; the status goes to ``console``.

    ``system`` places the robots and sets the decision policy, camera and radio as in the
    networked mode; its links are replaced by in-process ones."""
    system = dataclasses.replace(system or SystemConfig(), links=INPROC)
    system.check_layout(config)
    own = system.sim.own_start()
    context = zmq.asyncio.Context()
    sim = build("sim", context, system, config)
    port = await sim.dongle.start()  # any free port: nothing outside this process needs it
    system = dataclasses.replace(
        system, radio=dataclasses.replace(system.radio, port=f"socket://127.0.0.1:{port}"))
    vision, estimator, decision, radio = (build(name, context, system, config)
                                          for name in ("vision", "estimator", "decision", "rf"))
    stages = {"vision": vision.latency, "estimator": estimator.latency,
              "decision": decision.latency, "rf": radio.latency}
    stop = asyncio.Event()
    loop = asyncio.get_running_loop()
    for sig in (signal.SIGINT, signal.SIGTERM):
        with contextlib.suppress(NotImplementedError, RuntimeError):
            loop.add_signal_handler(sig, stop.set)
    workers = [asyncio.create_task(s.run(stop)) for s in (sim, vision, estimator, decision)]
    radio_task = asyncio.create_task(radio.run(stop))
    start = loop.time()
    swaps = corrected = 0
    swapped_before: set[int] = set()
    seen_frames = -1
    live = Live(console=console, refresh_per_second=4, transient=False) if console else None
    with live if live else contextlib.nullcontext():
        while not stop.is_set() and loop.time() - start < duration:
            with contextlib.suppress(TimeoutError):
                await asyncio.wait_for(stop.wait(), 0.1)
            world = estimator.last
            if world is None or world.frame_number == seen_frames:
                continue
            seen_frames = world.frame_number
            corrected += any(r.collided for r in world.own)
            swapped = swapped_ids(sim.truth, {r.id: r.pose for r in world.own})
            swaps += len(swapped - swapped_before)
            swapped_before = swapped
            if live:
                live.update(_status(loop.time() - start, sim, vision, estimator, radio,
                                    swaps, corrected, swapped, stages))
    stop.set()
    await radio_task  # it sends stop to every robot on the way out
    for task in workers:
        task.cancel()
    await asyncio.gather(*workers, return_exceptions=True)
    await _until_heard(sim.dongle, radio.rf.frames_written)
    await sim.dongle.close()
    context.destroy(linger=0)
    stopped = all(left == 0.0 and right == 0.0 for robot, (left, right)
                  in sim.dongle.commands.items() if robot in own)
    return Summary(loop.time() - start, estimator.counters.frames, corrected, swaps,
                   radio.rf.frames_written, radio.rf.state().describe(), radio.failure(),
                   stopped, sim.dongle.latencies, stages,
                   dict(sim.truth))


async def _until_heard(dongle, frames: int, timeout: float = 2.0) -> None:
    """Give the dongle's connection the time to read the last frames written to it."""
    loop = asyncio.get_running_loop()
    deadline = loop.time() + timeout
    while dongle.frames_heard < frames and loop.time() < deadline:
        await asyncio.sleep(0)  # yield to the dongle's reader; bounded by the deadline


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
                      "[red]SWAP[/]" if robot.id in swapped else "[green]ok[/]")
    return table


def _status(elapsed, sim, vision, estimator, radio, swaps, corrected, swapped,
            stages) -> Table:
    rate = estimator.counters.frames / elapsed if elapsed > 0 else 0.0
    table = world_table(estimator.last, sim.truth, swapped,
                        f"mi20 all-in-one: {elapsed:5.1f} s, {rate:4.1f} frames/s, "
                        f"{corrected} frames with a corrected collision, {swaps} ID swaps")
    table.caption = (f"{radio.rf.state().describe()}; vision errors "
                     f"{vision.counters.errors}, estimator errors {estimator.counters.errors}\n"
                     + describe(stages))
    return table
