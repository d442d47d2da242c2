"""``mi20 soak``: the all-in-one system, 11v11 at 100 frames/s, for minutes; memory growth,
latency per window and frames lost, with the verdict on the last line."""

from __future__ import annotations

import argparse
import asyncio
import math

import zmq
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from mi20.estimator.settings import EstimatorConfig
from mi20.evaluation.soak import (
    GROWTH_GOAL,
    MIN_JUDGED,
    MIN_WINDOW,
    STEADY_GOAL,
    WARM_UP,
    verdict,
)
from mi20.services.cli import argtypes, output
from mi20.services.cli.prepare import prepared
from mi20.services.nodes.radio_port import PortUrlError
from mi20.services.system.signals import interrupted_exit_code
from mi20.services.system.soak import SoakReport, Window, soak, soak_system


def add_parser(commands: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    p = commands.add_parser(
        "soak", parents=[common],
        help="run the all-in-one system 11v11 at 100 frames/s for minutes: memory, latency, "
             "frames lost",
        description=(
            "Runs every module in one process on the simulated field with 11 own robots "
            "pushing in facing pairs and 11 opponents, at 100 camera frames/s, for --minutes. "
            "Reports the memory growth (MB/h), the camera-frame-to-radio-frame latency "
            "p50/p99 per --window, and the camera frames the estimator never answered. "
            f"Goals: growth < {GROWTH_GOAL:g} MB/h, fitted after a {WARM_UP:.0f} s warm-up "
            f"and judged only with {MIN_JUDGED:.0f} s or more after it; no frame lost; no "
            f"window's p99 above {STEADY_GOAL:g}x the first's, judged over windows of "
            f"{MIN_WINDOW:.0f} s or more. The verdict is the last line: PASS (exit code 0) "
            "if every goal was judged and met, FAIL (1) if one was missed, NOT JUDGED (3) "
            "if none was missed but the run was too short to judge them all (each says "
            "why); 130 if interrupted by Ctrl-C, 143 by SIGTERM."
        ),
    )
    p.add_argument("--minutes", type=argtypes.positive_float, default=30.0,
                   help="how long to run (30)")
    p.add_argument("--window", type=argtypes.positive_float, default=300.0,
                   help="seconds per latency window (300)")
    p.set_defaults(handler=run, config_kind="system")


def run(args: argparse.Namespace, _config: EstimatorConfig) -> int:
    console = output.console()
    seconds = args.minutes * 60.0
    if not prepared("soak", soak_system()[1], console):  # the kernels, before the clock
        return 130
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
    judgements = report.judgements()
    said = "; ".join(judgement.said for judgement in judgements)
    if report.seconds < seconds - 1.0:
        console.print(f"mi20 soak: interrupted after {report.seconds:.0f} of {seconds:.0f} s; "
                      + said, soft_wrap=True, markup=False)
        return interrupted_exit_code()  # 130 for Ctrl-C, 143 for SIGTERM
    word = verdict(judgements)
    console.print(f"mi20 soak: {word} after {report.seconds / 60:.1f} min: {said}",
                  soft_wrap=True, markup=False)
    return EXIT_CODES[word]


#: The exit code of each verdict.
EXIT_CODES = {"PASS": 0, "FAIL": 1, "NOT JUDGED": 3}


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
                          f"after the {WARM_UP:.0f} s warm-up (goal < {GROWTH_GOAL:g}); "
                          f"frames lost {report.lost} of "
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
