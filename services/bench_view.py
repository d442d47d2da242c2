"""``mi20 bench``: per-frame estimator latency by stage, for 5v5 and 11v11 plus the ball."""

from __future__ import annotations

import argparse
import asyncio
import dataclasses
import gc
import json
import math
import socket
import tempfile
import time
from pathlib import Path

import numpy as np
from rich.console import Console
from rich.progress import Progress
from rich.table import Table

from mi20.config import EstimatorConfig
from mi20.control import DriveController
from mi20.estimator import Estimator
from mi20.field import Field
from mi20.geometry import Pose
from mi20.motion import Control
from mi20.services import argtypes
from mi20.services.launch_view import launch
from mi20.services.pipeline_floor import measure_floor
from mi20.services.run_view import run_all_in_one
from mi20.services.system_config import DecisionSettings, SimSettings, SystemConfig, load_system
from mi20.sim.camera import Camera, CameraConfig
from mi20.sim.physics import SimField, Team
from mi20.world import VisionFrame

STAGES = ("predict", "correct", "associate", "update")
RATES = (30.0, 60.0, 100.0)
#: Fields of the benchmark cases: the MiroSoT 5v5 (middle league) and 11v11 (large league).
CASES = {"5v5": (5, Field(2.20, 1.80)), "11v11": (11, Field(4.00, 2.80))}


def add_parser(commands: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    p = commands.add_parser(
        "bench", parents=[common],
        help="time the estimator per frame and stage (5v5 and 11v11 with the ball)",
        description=(
            "Records a game-like run on the simulated field (robots driving to random points, "
            "every 8 s all of them rushing the ball), then times the estimator "
            "on it frame by frame: p50, p99 and max per stage, in frames with and without a "
            "corrected collision, and the share of the frame period at 30, 60 and 100 "
            "frames/s. The same run, the same machine: compare figures as ratios."
        ),
    )
    p.add_argument("--frames", type=argtypes.positive_int, default=3000,
                   help="frames per case, at least 100 (3000)")
    p.add_argument("--json", type=Path, metavar="FILE", help="also write the figures here")
    p.add_argument("--pipeline", action="store_true",
                   help="instead: end-to-end latency from a camera frame leaving the simulated "
                        "field to its radio frame reaching the mock dongle, 5v5 at 60 "
                        "frames/s, all-in-one and networked")
    p.add_argument("--config", type=Path, help="estimator TOML file (default: built-in)")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace, config: EstimatorConfig) -> int:
    console = Console()
    if args.frames < 100:
        console.print("mi20 bench: --frames must be at least 100")
        return 2
    if args.pipeline:
        return run_pipeline(args, config, console)
    rows = []
    with Progress(console=console, transient=True) as progress:
        for case, (per_team, field_) in CASES.items():
            task = progress.add_task(f"{case}: recording", total=args.frames)
            own, frames = record_game(per_team, field_, args.frames,
                                      lambda task=task: progress.advance(task))
            progress.update(task, description=f"{case}: timing")
            rows += time_estimator(case, own, frames, field_, config)
    console.print(bench_table(rows))
    if args.json:
        args.json.write_text(json.dumps({"rows": rows}, indent=1))
        console.print(f"Wrote {args.json}")
    return 0


@dataclasses.dataclass(frozen=True, slots=True)
class GameFrame:
    frame: VisionFrame
    controls: dict[int, Control]


def record_game(per_team: int, field_: Field, n_frames: int, tick=lambda: None,
                rate: float = 60.0, seed: int = 7) -> tuple[dict[int, Pose], list[GameFrame]]:
    """A game-like run: robots drive to random points, meeting now and then; for half a
    second every 8 s they all rush the ball."""
    rng = np.random.default_rng(seed)
    hx, hy = field_.length / 2 - 0.15, field_.width / 2 - 0.15

    def spot() -> tuple[float, float]:
        return rng.uniform(-hx, hx), rng.uniform(-hy, hy)

    def spread(side: float) -> dict[int, Pose]:
        rows = math.ceil(per_team / 2)
        return {k + 1: Pose(side * (0.25 + 0.3 * (k // rows)),
                            -hy + (k % rows + 0.5) * 2 * hy / rows, 0.0 if side < 0 else math.pi)
                for k in range(per_team)}

    own = spread(-1.0)
    sim = SimField(field_, own, spread(1.0), ball=(0.0, 0.0))
    camera = Camera(CameraConfig(rate=rate), rng)
    controller = DriveController()
    targets = {(team, rid): spot() for team in Team for rid in range(1, per_team + 1)}
    controls = {rid: Control(0.0, 0.0) for rid in range(1, per_team + 1)}
    frames = []
    while len(frames) < n_frames:
        captured = camera.capture(sim)
        if captured is not None:
            frames.append(GameFrame(captured.frame, dict(controls)))
            tick()
        rushing = (sim.time % 8.0) > 7.5
        ball = sim.ball()
        for truth in sim.robots():
            key = (truth.team, truth.id)
            if math.dist((truth.pose.x, truth.pose.y), targets[key]) < 0.05:
                targets[key] = spot()
            goal = (ball.x, ball.y) if rushing else targets[key]
            wheels = controller.towards(truth.pose, *goal, 1.5)
            sim.command(truth.team, truth.id, wheels.left, wheels.right)
            if truth.team is Team.OWN:
                controls[truth.id] = Control.from_wheels(wheels.left, wheels.right, 0.065)
        sim.advance(camera.period)
    return own, frames


def time_estimator(case: str, own: dict[int, Pose], frames: list[GameFrame], field_: Field,
                   config: EstimatorConfig) -> list[dict]:
    """Stage timings (ms) of every frame, split by whether a collision was corrected."""
    config = dataclasses.replace(config, field=dataclasses.replace(
        config.field, length=field_.length, width=field_.width))
    estimator = Estimator(config, own)
    samples: dict[bool, list[list[float]]] = {False: [], True: []}
    clock = time.perf_counter_ns
    gc.collect()
    for game in frames:
        t0 = clock()
        estimator.predict(game.frame.timestamp, game.controls)
        t1 = clock()
        estimator.correct()
        t2 = clock()
        association = estimator.associate(game.frame)
        t3 = clock()
        estimator.update(game.frame, association)
        estimator.world_state(game.frame, association)
        t4 = clock()
        stages = [t1 - t0, t2 - t1, t3 - t2, t4 - t3, t4 - t0]
        samples[estimator.corrected > 0].append([s / 1e6 for s in stages])
    rows = []
    for collisions, values in samples.items():
        if not values:
            continue
        table = np.array(values)
        for k, stage in enumerate((*STAGES, "total")):
            column = table[:, k]
            rows.append({
                "case": case, "collisions": collisions, "stage": stage, "frames": len(column),
                "p50_ms": round(float(np.percentile(column, 50)), 4),
                "p99_ms": round(float(np.percentile(column, 99)), 4),
                "max_ms": round(float(column.max()), 4),
            })
    return rows


def bench_table(rows: list[dict]) -> Table:
    table = Table(title="Estimator latency per frame (ms) and share of the frame period")
    for column in ("case", "collisions", "stage", "frames", "p50", "p99", "max"):
        table.add_column(column, justify="right" if column not in ("case", "stage") else "left")
    for rate in RATES:
        table.add_column(f"p99 of {rate:g}/s", justify="right")
    for row in rows:
        shares = [f"{100 * row['p99_ms'] / (1000 / rate):.1f} %" for rate in RATES]
        table.add_row(row["case"], "yes" if row["collisions"] else "no", row["stage"],
                      str(row["frames"]), f"{row['p50_ms']:.3f}", f"{row['p99_ms']:.3f}",
                      f"{row['max_ms']:.3f}", *shares,
                      end_section=row["stage"] == "total")
    return table


def run_pipeline(args: argparse.Namespace, config: EstimatorConfig, console: Console) -> int:
    """Camera frame out of the simulator -> radio frame into the mock dongle, both stamped
    in the simulator's process: all-in-one (inproc links) and networked (five processes);
    and the same shape with no work at all, the floor this machine sets."""
    seconds = args.frames / 60.0
    rows = []
    for mode, measure in (("all-in-one", _pipeline_all_in_one),
                          ("networked", _pipeline_networked)):
        with console.status(f"{mode}: {seconds:.0f} s of 5v5 at 60 frames/s"):
            latencies = np.array(asyncio.run(measure(config, seconds))) * 1000.0
        if latencies.size == 0:
            console.print(f"[red]{mode}: no radio frame answered a camera frame[/]")
            return 1
        rows.append(_percentiles(latencies, mode=mode))
    floors = {}
    for mode, networked in (("all-in-one", False), ("networked", True)):
        with console.status(f"floor, {mode}: {seconds:.0f} s of the same hops doing nothing"):
            floors[mode] = _percentiles(
                np.array(asyncio.run(measure_floor(seconds, networked))) * 1000.0, mode=mode)
    table = Table(title="Camera frame to radio frame, 5v5 at 60 frames/s (ms)",
                  caption="floor: the same four ZeroMQ hops and TCP write doing no work "
                          "(in one process, or four over TCP): what this machine's "
                          "scheduling and the links alone cost. x floor: p50 / p99 as "
                          "multiples of the floor's")
    table.add_column("mode", no_wrap=True)
    for column in ("frames", "p50", "p99", "floor p50", "floor p99", "x floor"):
        table.add_column(column, justify="right", no_wrap=True)
    for row in rows:
        floor = floors[row["mode"]]
        table.add_row(row["mode"], str(row["frames"]), f"{row['p50_ms']:.2f}",
                      f"{row['p99_ms']:.2f}", f"{floor['p50_ms']:.2f}", f"{floor['p99_ms']:.2f}",
                      f"{row['p50_ms'] / floor['p50_ms']:.1f} / "
                      f"{row['p99_ms'] / floor['p99_ms']:.1f}")
    console.print(table)
    if args.json:
        args.json.write_text(json.dumps({"rows": rows, "floor": list(floors.values())},
                                        indent=1))
        console.print(f"Wrote {args.json}")
    return 0


def _percentiles(latencies_ms: np.ndarray, **extra) -> dict:
    return {**extra, "frames": int(latencies_ms.size),
            "p50_ms": round(float(np.percentile(latencies_ms, 50)), 4),
            "p99_ms": round(float(np.percentile(latencies_ms, 99)), 4)}


async def _pipeline_all_in_one(config: EstimatorConfig, seconds: float) -> list[float]:
    system = SystemConfig(decision=DecisionSettings("hold", probe=True),
                          sim=SimSettings(camera_rate=60.0, own=5, opponents=5))
    summary = await run_all_in_one(config, seconds, None, system)
    return summary.latencies


async def _pipeline_networked(config: EstimatorConfig, seconds: float) -> list[float]:
    with tempfile.TemporaryDirectory() as folder:
        ports = []
        for _ in range(6):
            with socket.socket() as probe:
                probe.bind(("127.0.0.1", 0))
                ports.append(probe.getsockname()[1])
        log = Path(folder) / "latencies.json"
        estimator_file = Path(folder) / "estimator.toml"
        estimator_file.write_text(f'[field]\nsize = "{config.field.size}"\n')
        path = Path(folder) / "system.toml"
        path.write_text(f"""estimator = "estimator.toml"
[links]
camera = "tcp://127.0.0.1:{ports[0]}"
vision = "tcp://127.0.0.1:{ports[1]}"
world = "tcp://127.0.0.1:{ports[2]}"
wheels = "tcp://127.0.0.1:{ports[3]}"
truth = "tcp://127.0.0.1:{ports[4]}"
[radio]
port = "socket://127.0.0.1:{ports[5]}"
dongle_port = {ports[5]}
[decision]
policy = "hold"
probe = true
[sim]
camera_rate = 60.0
own = 5
opponents = 5
latency_log = "{log}"
""")
        system, _ = load_system(path)
        await launch(path, system, seconds, None)  # counted from the first world state
        return json.loads(log.read_text()) if log.exists() else []
