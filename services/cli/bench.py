"""``mi20 bench``: per-frame estimator latency by stage, for 5v5 and 11v11 plus the ball."""

from __future__ import annotations

import argparse
import asyncio
import json
import math
import sys
import time
from pathlib import Path

import numpy as np
from rich.console import Console
from rich.progress import Progress
from rich.table import Table

from mi20.estimator.settings import EstimatorConfig
from mi20.evaluation.bench import (
    FLOOR_GOAL,
    FLOOR_GOAL_P99,
    Judged,
    judge_estimator,
    judge_pipeline,
    reference,
    time_estimator,
)
from mi20.field import Field
from mi20.services.cli import argtypes, output
from mi20.services.system import signals
from mi20.services.system.pipeline import PipelineError, measure_all_in_one, measure_networked
from mi20.services.system.pipeline_floor import measure_floor
from mi20.sim.game import record_game

RATES = (30.0, 60.0, 100.0)
#: Frames of each pipeline round left out, the pipeline's and the floor's alike: a start
#: (the first tracks, the links' first messages) is not the run (0.5 s at 60 frames/s).
WARM_UP = 30
MIN_ROUND = 1.0  # s: a round's shortest, twice its warm-up
#: Fields of the benchmark cases: the MiroSoT 5v5 (middle league) and 11v11 (large league).
CASES = {"5v5": (5, Field.named("5x5")), "11v11": (11, Field(4.00, 2.80))}


def add_parser(commands: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    p = commands.add_parser(
        "bench", parents=[common],
        help="time the estimator per frame and stage (5v5 and 11v11 with the ball)",
        description=(
            "Records a game-like run on the simulated field (robots driving to random points, "
            "every 8 s all of them rushing the ball), then times the estimator "
            "on it frame by frame: p50, p99 and max per stage, in frames with and without a "
            "corrected collision, the contacts resolved, and the share of the frame period "
            "at 30, 60 and 100 frames/s. The same recording also goes through the reference "
            "(filterpy's EKF and the event-ordered solver): compare figures as ratios within "
            "one run. Then the verdict, PASS or FAIL with the figure, against each target "
            "(mi20.evaluation.bench): estimator 11v11 with collisions p99 <= 1.0 ms, 5v5 "
            "<= 0.3 ms without and <= 0.5 ms with; with --pipeline each mode's p50 <= "
            f"{FLOOR_GOAL:g}x and p99 <= {FLOOR_GOAL_P99:g}x its no-work floor. Exit code 0 "
            "if every target passed, 1 if one failed (or a mode gave no figures)."
        ),
    )
    p.add_argument("--frames", type=argtypes.positive_int, default=3000,
                   help="frames per case, at least 100 (3000)")
    p.add_argument("--json", type=Path, metavar="FILE", help="also write the figures here")
    p.add_argument("--pipeline", action="store_true",
                   help="instead: end-to-end latency from a camera frame leaving the simulated "
                        "field to its radio frame reaching the mock dongle, 5v5 at 60 "
                        "frames/s, all-in-one and networked, each beside the no-work floor")
    p.add_argument("--seconds", type=argtypes.positive_float, default=10.0,
                   help="with --pipeline: seconds measured per mode and per floor (10; the "
                        "whole run takes about 7 times this, start-ups included)")
    p.add_argument("--rounds", type=argtypes.positive_int, default=4,
                   help="with --pipeline: the seconds are split into this many rounds, the "
                        "mode's and its floor's alternating, each round's first "
                        f"{WARM_UP} frames left out (4)")
    p.add_argument("--config", type=Path, help="estimator TOML file (default: built-in)")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace, config: EstimatorConfig) -> int:
    """The bench, or 130 with a line saying so if Ctrl-C stops it (nothing is reported
    from a bench cut short)."""
    try:
        return _bench(args, config, output.console())
    except KeyboardInterrupt:
        print("mi20 bench: interrupted; no figures reported", file=sys.stderr)
        return signals.interrupted_exit_code()  # 130 for Ctrl-C, 143 for SIGTERM


def _bench(args: argparse.Namespace, config: EstimatorConfig, console: Console) -> int:
    if args.frames < 100:
        console.print("mi20 bench: --frames must be at least 100")
        return 2
    if args.pipeline:
        if args.seconds / args.rounds < MIN_ROUND:
            console.print(f"mi20 bench: --seconds {args.seconds:g} in --rounds {args.rounds} "
                          f"gives rounds of {args.seconds / args.rounds:.2g} s; each needs at "
                          f"least {MIN_ROUND:g} s (its first {WARM_UP} frames are left out)")
            return 2
        return run_pipeline(args, config, console)
    rows = []
    with Progress(console=console, transient=True) as progress:
        for case, (per_team, field_) in CASES.items():
            task = progress.add_task(f"{case}: recording", total=args.frames)
            game = record_game(per_team, field_, args.frames,
                               lambda task=task: progress.advance(task))
            for name, variant, runs in ((case, config, 2),
                                        (f"{case}-reference", reference(config), 1)):
                progress.update(task, description=f"{name}: timing")
                rows += time_estimator(name, game, variant, time.perf_counter_ns, runs)
    console.print(bench_table(rows))
    judged = judge_estimator(rows)
    if args.json:
        args.json.write_text(json.dumps({"rows": rows, "targets": _as_dicts(judged)},
                                        indent=1))
        console.print(f"Wrote {args.json}")
    return say_verdict(judged, console)


def say_verdict(judged: list[Judged], console: Console) -> int:
    """Each target's PASS or FAIL with its figure, one a line; the exit code (0: all passed)."""
    for target in judged:
        console.print(target.line(), markup=False, soft_wrap=True)
    return 0 if all(target.passed for target in judged) else 1


def _as_dicts(judged: list[Judged]) -> list[dict]:
    return [{"target": j.target, "limit": j.limit, "unit": j.unit,
             "measured": None if math.isnan(j.measured) else j.measured, "passed": j.passed}
            for j in judged]


def bench_table(rows: list[dict]) -> Table:
    table = Table(title="Estimator latency per frame (ms) and share of the frame period",
                  caption="p50, p99, worst: of the same frames' times, each frame's faster of "
                          "two runs (reference: one run), so that a stall of the machine, "
                          "which hits one run, is left out and a frame slow in itself is "
                          "not; reference: filterpy's EKF and the event-ordered solver on "
                          "the same frames")
    for column in ("case", "collisions", "stage", "frames", "p50", "p99", "worst",
                   "contacts p99", "ball contact frames"):
        table.add_column(column, justify="right" if column not in ("case", "stage") else "left")
    for rate in RATES:
        table.add_column(f"p99 of {rate:g}/s", justify="right")
    for row in rows:
        shares = [f"{100 * row['p99_ms'] / (1000 / rate):.0f} %" for rate in RATES]
        table.add_row(row["case"], "yes" if row["collisions"] else "no", row["stage"],
                      str(row["frames"]), f"{row['p50_ms']:.3f}", f"{row['p99_ms']:.3f}",
                      f"{row['max_ms']:.3f}", f"{row['contacts_p99']:g}",
                      str(row["ball_contact_frames"]), *shares,
                      end_section=row["stage"] == "total")
    return table


def run_pipeline(args: argparse.Namespace, config: EstimatorConfig, console: Console) -> int:
    """Camera frame out of the simulator -> radio frame into the mock dongle, both stamped
    in the simulator's process: all-in-one (inproc links) and networked (five processes);
    each beside the same shape with no work at all, the floor this machine sets, in
    alternating rounds so that both meet the machine in the same moods."""
    from mi20.services.cli.prepare import prepared  # here: it loads the estimator

    if not prepared("bench", config, console):  # the kernels loaded before any round
        return 130
    rounds, share = args.rounds, args.seconds / args.rounds
    measures = {"all-in-one": lambda: measure_all_in_one(config, share),
                "networked": lambda: measure_networked(config, share, args.config)}
    rows = []
    for mode, networked in (("all-in-one", False), ("networked", True)):
        latencies, floor = [], []
        for k in range(rounds):
            with console.status(f"{mode}, round {k + 1} of {rounds}: {share:g} s of 5v5 at 60 "
                                "frames/s"):
                try:
                    latencies += asyncio.run(measures[mode]())[WARM_UP:]
                except PipelineError as exc:
                    if signals.asked_to_stop():  # no figures because Ctrl-C ended it early
                        raise KeyboardInterrupt from None
                    console.print(f"[red]mi20 bench: {mode}: {exc}[/]")
                    return 1
            if signals.asked_to_stop():  # the system stopped cleanly on Ctrl-C or SIGTERM
                raise KeyboardInterrupt
            with console.status(f"{mode}, round {k + 1} of {rounds}: {share:g} s of the same "
                                "hops doing nothing (floor)"):
                floor += asyncio.run(measure_floor(share, networked))[WARM_UP:]
        latencies, floor = np.array(latencies) * 1000.0, np.array(floor) * 1000.0
        row = _percentiles(latencies, mode=mode)
        floor_row = _percentiles(floor)
        row |= {"floor_frames": floor_row["frames"], "floor_p50_ms": floor_row["p50_ms"],
                "floor_p99_ms": floor_row["p99_ms"],
                "p50_x_floor": round(row["p50_ms"] / floor_row["p50_ms"], 2),
                "p99_x_floor": round(row["p99_ms"] / floor_row["p99_ms"], 2)}
        rows.append(row)
    console.print(pipeline_table(rows, args.seconds, rounds))
    judged = judge_pipeline(rows)
    if args.json:
        args.json.write_text(json.dumps({"rows": rows, "goal_p50_x_floor": FLOOR_GOAL,
                                         "goal_p99_x_floor": FLOOR_GOAL_P99,
                                         "targets": _as_dicts(judged)}, indent=1))
        console.print(f"Wrote {args.json}")
    return say_verdict(judged, console)


def pipeline_table(rows: list[dict], seconds: float, rounds: int) -> Table:
    table = Table(title=f"Camera frame to radio frame, 5v5 at 60 frames/s, {seconds:g} s a "
                        "mode (ms)",
                  caption=f"floor: the same four ZeroMQ hops carrying the same messages "
                          "(camera frame, vision frame, world state, wheel commands, with "
                          "the estimator's second subscriber), then the TCP write, doing no "
                          "work (in one process, or relay processes over TCP): what this "
                          "machine's scheduling and the links alone cost. The mode and its "
                          f"floor alternate in {rounds} rounds; each round's first "
                          f"{WARM_UP} frames are left out. x floor: p50 / p99 as multiples "
                          f"of the floor's (targets: within {FLOOR_GOAL:g}x / "
                          f"{FLOOR_GOAL_P99:g}x)")
    table.add_column("mode")
    for column in ("frames", "p50", "p99", "floor p50", "floor p99", "x floor"):
        table.add_column(column, justify="right")
    for row in rows:
        table.add_row(row["mode"], str(row["frames"]), f"{row['p50_ms']:.2f}",
                      f"{row['p99_ms']:.2f}", f"{row['floor_p50_ms']:.2f}",
                      f"{row['floor_p99_ms']:.2f}",
                      f"{row['p50_x_floor']:.1f} / {row['p99_x_floor']:.1f}")
    return table


def _percentiles(latencies_ms: np.ndarray, **extra) -> dict:
    return {**extra, "frames": int(latencies_ms.size),
            "p50_ms": round(float(np.percentile(latencies_ms, 50)), 4),
            "p99_ms": round(float(np.percentile(latencies_ms, 99)), 4)}
