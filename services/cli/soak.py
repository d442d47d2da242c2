"""``mi20 soak``: the all-in-one system, 11v11 at 100 frames/s, for minutes; memory growth,
latency per window and frames lost, with the verdict on the last line."""

from __future__ import annotations

import argparse
import asyncio
import math

import zmq
from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from mi20.estimator.settings import EstimatorConfig
from mi20.evaluation.soak import GROWTH_GOAL, STEADY_GOAL
from mi20.services.cli import argtypes
from mi20.services.nodes.radio_port import PortUrlError
from mi20.services.system.soak import SoakReport, Window, soak


def add_parser(commands: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    p = commands.add_parser(
        "soak", parents=[common],
        help="run the all-in-one system 11v11 at 100 frames/s for minutes: memory, latency, "
             "frames lost",
        description=(
            "Runs every module in one process on the simulated field with 11 own robots "
            "pushing in facing pairs and 11 opponents, at 100 camera frames/s, for --minutes. "
            "Reports the memory growth (MB/h, fitted after the first fifth of the run), the "
            "camera-frame-to-radio-frame latency p50/p99 per --window, and the camera frames "
            f"the estimator never answered. Goals: growth < {GROWTH_GOAL:g} MB/h, no frame "
            f"lost, no window's p99 above {STEADY_GOAL:g}x the first's. The verdict is the "
            "last line; the exit code is 0 only if every goal is met (130 if interrupted)."
        ),
    )
    p.add_argument("--minutes", type=argtypes.positive_float, default=30.0,
                   help="how long to run (30)")
    p.add_argument("--window", type=argtypes.positive_float, default=300.0,
                   help="seconds per latency window (300)")
    p.set_defaults(handler=run, config_kind="system")


def run(args: argparse.Namespace, _config: EstimatorConfig) -> int:
    console = Console()
    seconds = args.minutes * 60.0
    with Progress(TextColumn("{task.description}"), BarColumn(), TimeElapsedColumn(),
                  console=console, transient=True) as progress:
        task = progress.add_task("soak: 11v11 at 100 frames/s", total=seconds)

        def on_frame(state) -> None:
            progress.update(task, completed=state.elapsed, description=(
                f"soak: {state.estimator.counters.frames} world states, "
                f"{state.watch.swaps.swaps} ID swaps"))

        def on_window(window: Window) -> None:
            progress.console.print(_window_line(window))

        try:
            report = asyncio.run(soak(args.minutes, args.window, on_window=on_window,
                                      on_frame=on_frame))
        except (zmq.ZMQError, OSError, PortUrlError) as exc:
            console.print(f"mi20 soak: {exc}", markup=False)
            return 1
    console.print(soak_table(report))
    interrupted = report.seconds < seconds - 1.0
    misses = report.misses()
    if interrupted:
        console.print(f"mi20 soak: interrupted after {report.seconds:.0f} of {seconds:.0f} s; "
                      + ("; ".join(misses) if misses else "no goal missed so far"),
                      soft_wrap=True)
        return 130
    if misses:
        console.print(f"mi20 soak: FAIL after {report.seconds / 60:.1f} min: "
                      + "; ".join(misses), soft_wrap=True)
        return 1
    console.print(f"mi20 soak: PASS after {report.seconds / 60:.1f} min: memory "
                  f"{report.growth_mb_per_h:+.1f} MB/h, 0 of {report.camera_frames} frames "
                  f"lost, p99 at most {report.steadiness:.2f}x the first window's",
                  soft_wrap=True)
    return 0


def _window_line(window: Window) -> str:
    """One closed window, printed as it closes."""
    return (f"{window.start / 60:5.1f}-{window.end / 60:5.1f} min: {window.frames} frames, "
            f"{window.lost} lost, latency p50 {window.p50_ms:.2f} ms, p99 "
            f"{window.p99_ms:.2f} ms, CPU {window.cpu_ms:.2f} ms a frame, "
            f"{window.contacts:.1f} contacts, resident {window.resident_mb:.0f} MB")


def soak_table(report: SoakReport) -> Table:
    growth = ("-" if math.isnan(report.growth_mb_per_h)
              else f"{report.growth_mb_per_h:+.1f} MB/h")
    table = Table(title=f"Soak, 11v11 at 100 frames/s: {report.seconds / 60:.1f} min",
                  caption=f"latency: camera frame to radio frame. Memory growth {growth} "
                          f"(goal < {GROWTH_GOAL:g}); frames lost {report.lost} of "
                          f"{report.camera_frames}; p99 steady within {STEADY_GOAL:g}x of "
                          "the first window's")
    for column in ("window (min)", "frames", "lost", "p50 (ms)", "p99 (ms)",
                   "CPU a frame (ms)", "contacts", "resident (MB)"):
        table.add_column(column, justify="right")
    for w in report.windows:
        table.add_row(f"{w.start / 60:.1f}-{w.end / 60:.1f}", str(w.frames), str(w.lost),
                      f"{w.p50_ms:.2f}", f"{w.p99_ms:.2f}", f"{w.cpu_ms:.2f}",
                      f"{w.contacts:.1f}", f"{w.resident_mb:.1f}")
    return table
