"""``mi20 eval``: the paper's evaluation on the simulated field, on all cores."""

from __future__ import annotations

import argparse
import json
import logging
import math
import multiprocessing
import os
import signal
import statistics
import time
from pathlib import Path

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeElapsedColumn
from rich.table import Table

from mi20.collision.correction import CollisionMode
from mi20.estimator.gating import GatingMethod
from mi20.estimator.settings import EstimatorConfig
from mi20.evaluation import autoreid as autoreid_eval
from mi20.evaluation import latency as latency_eval
from mi20.evaluation import published as paper
from mi20.evaluation import wiggle as wiggle_eval
from mi20.evaluation.criterion import judge
from mi20.evaluation.paper import ALL_VARIANTS, Row, RunResult, Spread, run_job, summarise
from mi20.services.cli import argtypes
from mi20.sim.scenarios import PAPER_SCENARIOS, SCENARIOS, SUITES

ERRORS = (("typical_mp", "typical MP"), ("peak_mp", "peak MP"), ("peak_mc", "peak MC"),
          ("avg_mp", "average MP"), ("avg_mc", "average MC"))


def add_parser(commands: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    p = commands.add_parser(
        "eval", parents=[common],
        help="count ID swaps and positional errors on the simulated field, beside the paper's",
        description=(
            "Runs the scenarios on the simulated field (pymunk), each run randomised from its "
            "seed, and feeds the same recorded frames to the estimator in every collision "
            "mode (full, no-physics, off) and gating (nearest, global). Prints the paper's "
            "Table I (ID swaps) and Tables II-IV (positional errors, cm) beside ours, and "
            "writes DIR/results.json and two plots."
        ),
    )
    p.add_argument("--suite", choices=sorted(SUITES), default=None,
                   help="a set of scenarios: paper (the paper's three, the default), hard "
                        "(ours: pile-ups, pushes against the wheels, pins, spins, goals), "
                        "mismatch (every -mm variant: robots and camera unlike the model), "
                        "all")
    p.add_argument("--scenario", action="append", choices=sorted(SCENARIOS), metavar="NAME",
                   help="a scenario (repeatable, beside --suite): " + ", ".join(SCENARIOS))
    p.add_argument("--strict", action="store_true",
                   help="exit 1 when the criterion (the correction never hurts) is broken")
    p.add_argument("--runs", type=argtypes.positive_int, default=50, help="runs per scenario (50)")
    p.add_argument("--seed", type=argtypes.seed, default=0, help="seed of the first run (0)")
    p.add_argument("--out", type=Path, default=Path("eval-results"),
                   help="folder for results.json and the plots (eval-results)")
    p.add_argument("--workers", type=argtypes.positive_int, default=os.cpu_count() or 1,
                   help="processes to run in parallel (all cores)")
    p.add_argument("--config", type=Path, help="estimator TOML file (default: built-in)")
    p.add_argument("--latency", action="store_true",
                   help="instead: measure latency compensation (40 ms camera latency, 20 ms "
                        "command delay): the error of the state the decision acts on against "
                        "the truth when its command acts, with and without compensation, at "
                        "0.5, 1 and 1.5 m/s; writes DIR/latency.json")
    p.add_argument("--autoreid", action="store_true",
                   help="instead: measure automatic re-identification by commanded motion: "
                        "each run gets a swap injected (robots 1 and 2, a second in), the "
                        "detector replaces the re-identification from the truth; prints per "
                        "scenario the repairs, the time to them and the false ones, and "
                        "writes DIR/autoreid.json")
    p.add_argument("--wiggle", action="store_true",
                   help="instead: measure identification by wiggle, closed loop on the "
                        "simulated field (mismatched robots standing still): robots 1 and 2 "
                        "crossed at the start, or lifted and put back crossed, or nothing "
                        "wrong; with the wiggle and without, --runs seeds each; prints the "
                        "repairs, the time to them and the false ones, and writes "
                        "DIR/wiggle.json")
    p.add_argument("--seconds", type=argtypes.positive_float, default=20.0,
                   help="with --latency: seconds of driving per run (20)")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace, config: EstimatorConfig) -> int:
    console = Console()
    if args.latency:
        return run_latency(args, config, console)
    if args.autoreid:
        return run_autoreid(args, config, console)
    if args.wiggle:
        return run_wiggle(args, config, console)
    scenarios = list(dict.fromkeys(
        [*SUITES.get(args.suite or ("" if args.scenario else "paper"), ()),
         *(args.scenario or ())]))
    jobs = [(name, args.seed + k) for name in scenarios for k in range(args.runs)]
    try:
        results = _run_all(jobs, config, args.workers, console)
    except Interrupted as exc:
        console.print(f"mi20 eval: {exc}; nothing written")
        return 130
    rows = summarise(results)
    console.print(swaps_table(rows, scenarios))
    for name in scenarios:
        if name in PAPER_SCENARIOS:
            console.print(errors_table(rows, name))
    breaches = judge(rows)
    console.print(verdict(breaches))
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / "results.json"
    path.write_text(json.dumps({
        "seed": args.seed, "rows": [r.as_dict() for r in rows],
        "criterion": [str(b) for b in breaches],
        "runs": _runs(results),
    }, indent=1))
    traced = [r for r in results if r.trace is not None]
    plots = write_plots(traced[0], args.out) if traced else []
    console.print(f"Wrote {path}" + "".join(f", {p}" for p in plots))
    return 1 if breaches and args.strict else 0


def _runs(results: list[RunResult]) -> list[dict]:
    """Per run: its world as drawn, and the swaps in each variant."""
    runs: dict[tuple[str, int], dict] = {}
    for r in sorted(results, key=lambda r: (r.scenario, r.seed)):
        entry = runs.setdefault((r.scenario, r.seed), {
            "scenario": r.scenario, "seed": r.seed, "world": r.world, "swaps": {}})
        entry["swaps"][f"{r.variant.mode}/{r.variant.gating}"] = r.swaps
    return list(runs.values())


#: Latency compensation's goal: at 1.5 m/s, the error at least this many times smaller.
LATENCY_GOAL = 3.0


def run_latency(args: argparse.Namespace, config: EstimatorConfig, console: Console) -> int:
    """``--latency``: the table, the JSON, and whether the goal is met at 1.5 m/s."""
    speeds = (0.5, 1.0, 1.5)
    latencies = latency_eval.DEFAULT_LATENCIES
    pairs = []
    columns = _progress_columns()
    try:
        with Progress(*columns, console=console, transient=True) as progress:
            task = progress.add_task("latency runs", total=2 * len(speeds))
            for speed in speeds:
                pair = []
                for compensated in (False, True):
                    pair.append(latency_eval.run(speed, compensated, latencies, args.seconds,
                                                 args.seed, config))
                    progress.advance(task)
                pairs.append(tuple(pair))
    except KeyboardInterrupt:
        console.print("mi20 eval: interrupted; nothing written")
        return 130
    table = Table(title=f"Latency compensation: camera {latencies.camera * 1000:g} ms, "
                        f"command {latencies.command * 1000:g} ms; error of the acted-on "
                        "state against the truth when the command acts (mm)")
    for column in ("speed (m/s)", "without: mean", "p95", "with: mean", "p95",
                   "smaller by (mean)"):
        table.add_column(column, justify="right")
    rows = []
    for plain, compensated in pairs:
        ratio = plain.mean / compensated.mean if compensated.mean > 0 else math.inf
        table.add_row(f"{plain.speed:g}", f"{plain.mean * 1000:.1f}",
                      f"{plain.p95 * 1000:.1f}", f"{compensated.mean * 1000:.1f}",
                      f"{compensated.p95 * 1000:.1f}", f"{ratio:.1f}x")
        rows.append({"speed": plain.speed, "samples": len(plain.errors),
                     "without_mean_m": plain.mean, "without_p95_m": plain.p95,
                     "with_mean_m": compensated.mean, "with_p95_m": compensated.p95,
                     "ratio": ratio})
    console.print(table)
    _write(args.out / "latency.json", {"camera_latency_s": latencies.camera,
                                       "command_delay_s": latencies.command,
                                       "seconds": args.seconds, "rows": rows}, console)
    fastest = rows[-1]
    met = fastest["ratio"] >= LATENCY_GOAL
    console.print(f"{'Goal met' if met else 'Goal missed'}: at {fastest['speed']:g} m/s the "
                  f"error is {fastest['ratio']:.1f}x smaller with compensation (goal: "
                  f"{LATENCY_GOAL:g}x)")
    return 0 if met or not args.strict else 1


def run_autoreid(args: argparse.Namespace, config: EstimatorConfig, console: Console) -> int:
    """``--autoreid``: the repairs of an injected swap per scenario, and the false ones."""
    scenarios = list(dict.fromkeys(
        [*SUITES.get(args.suite or ("" if args.scenario else "paper"), ()),
         *(args.scenario or ())]))
    results: dict[str, list] = {name: [] for name in scenarios}
    columns = _progress_columns()
    try:
        with Progress(*columns, console=console, transient=True) as progress:
            task = progress.add_task("autoreid runs", total=len(scenarios) * args.runs)
            for name in scenarios:
                for k in range(args.runs):
                    results[name].append(autoreid_eval.run(name, args.seed + k, config))
                    progress.advance(task)
    except KeyboardInterrupt:
        console.print("mi20 eval: interrupted; nothing written")
        return 130
    table = Table(title="Automatic re-identification: a swap injected a second in (robots 1 "
                        "and 2), repaired by commanded motion alone")
    for column in ("scenario", "runs", "repaired", "within 1 s of motion",
                   "repair (s, median)", "free distinctive motion (s, median)",
                   "runs with 1 s of it", "of them repaired in it", "false"):
        table.add_column(column, justify="left" if column == "scenario" else "right")
    rows = []
    for name, runs in results.items():
        repairs = [r for r in runs if r.repaired_after is not None]
        quick = [r for r in repairs if r.motion_before_repair <= 1.0]
        false = sum(r.false_reidentifications for r in runs)
        moving = [r for r in runs if r.distinctive >= 1.0]  # a second to be repaired in
        row = {"scenario": name, "runs": len(runs), "repaired": len(repairs),
               "within_1s_of_motion": len(quick),
               "repair_median_s": _median([r.repaired_after for r in repairs]),
               "distinctive_median_s": _median([r.distinctive for r in runs]),
               "with_1s_of_motion": len(moving),
               "of_them_repaired_within_1s": sum(
                   1 for r in moving if r.motion_before_repair is not None
                   and r.motion_before_repair <= 1.0),
               "false": false}
        rows.append(row)
        table.add_row(name, str(len(runs)), str(len(repairs)), str(len(quick)),
                      f"{row['repair_median_s']:.2f}", f"{row['distinctive_median_s']:.2f}",
                      str(row["with_1s_of_motion"]), str(row["of_them_repaired_within_1s"]),
                      str(false))
    console.print(table)
    _write(args.out / "autoreid.json", {"rows": rows}, console)
    total = sum(r["runs"] for r in rows)
    quick = sum(r["within_1s_of_motion"] for r in rows)
    false = sum(r["false"] for r in rows)
    moving = sum(r["with_1s_of_motion"] for r in rows)
    moving_quick = sum(r["of_them_repaired_within_1s"] for r in rows)
    met = quick == total and false == 0
    console.print(f"{'Goal met' if met else 'Goal missed'}: repaired within 1 s of motion in "
                  f"{quick} of {total} runs; {false} false re-identifications. Of the "
                  f"{moving} runs with at least 1 s of free distinctive motion, "
                  f"{moving_quick} were repaired within it")
    return 0 if met or not args.strict else 1


def run_wiggle(args: argparse.Namespace, config: EstimatorConfig, console: Console) -> int:
    """``--wiggle``: crossed ids repaired by a turn in place, closed loop, and false ones."""
    runs = [(case, wiggle, args.seed + k) for case in wiggle_eval.CASES
            for wiggle in (True, False) for k in range(args.runs)]
    results: dict[tuple[str, bool], list] = {}
    columns = _progress_columns()
    # each repair logs a line: the table counts them instead (unless -v asked for them)
    quiet = logging.getLogger("mi20.runtime.session")
    level = quiet.level
    if not getattr(args, "verbose", False):
        quiet.setLevel(logging.ERROR)
    try:
        with Progress(*columns, console=console, transient=True) as progress:
            task = progress.add_task("wiggle runs", total=len(runs))
            for case, wiggle, seed in runs:
                results.setdefault((case, wiggle), []).append(
                    wiggle_eval.run(case, seed, wiggle, config))
                progress.advance(task)
    except KeyboardInterrupt:
        console.print("mi20 eval: interrupted; nothing written")
        return 130
    finally:
        quiet.setLevel(level)
    table = Table(title=f"Identification by wiggle: {wiggle_eval.ROBOTS} mismatched robots "
                        "standing still on the 5x5 field, closed loop")
    for column in ("case", "wiggle", "runs", "ids crossed", "repaired",
                   "from the doubt (s, median / max)", "from the wiggle (s, median / max)",
                   "within 1 s of the wiggle", "crossed at the end", "false"):
        table.add_column(column, justify="left" if column == "case" else "right")
    rows = []
    for (case, wiggle), found in results.items():
        crossed = [r for r in found if r.crossed]
        repairs = [r.repaired_after for r in crossed if r.repaired_after is not None]
        moved = [r.after_motion for r in crossed if r.after_motion is not None]
        row = {"case": case, "wiggle": wiggle, "runs": len(found), "crossed": len(crossed),
               "repaired": len(repairs),
               "repair_median_s": _median(repairs),
               "repair_max_s": max(repairs) if repairs else math.nan,
               "after_wiggle_median_s": _median(moved),
               "after_wiggle_max_s": max(moved) if moved else math.nan,
               "within_1s": sum(1 for t in moved if t <= 1.0),
               "crossed_at_end": sum(r.crossed_at_end for r in found),
               "false": sum(r.false for r in found)}
        rows.append(row)
        table.add_row(case, "yes" if wiggle else "no", str(row["runs"]), str(row["crossed"]),
                      str(row["repaired"]),
                      f"{row['repair_median_s']:.2f} / {row['repair_max_s']:.2f}",
                      f"{row['after_wiggle_median_s']:.2f} / {row['after_wiggle_max_s']:.2f}",
                      str(row["within_1s"]), str(row["crossed_at_end"]), str(row["false"]))
    console.print(table)
    _write(args.out / "wiggle.json", {"rows": rows}, console)
    wiggled = [r for r in rows if r["wiggle"]]
    crossed = sum(r["crossed"] for r in wiggled)
    quick = sum(r["within_1s"] for r in wiggled)
    false = sum(r["false"] for r in rows)
    met = quick == crossed and false == 0
    console.print(f"{'Goal met' if met else 'Goal missed'}: with the wiggle, crossed ids "
                  f"repaired within 1 s of the first crossed robot's wiggle in {quick} of "
                  f"{crossed} runs; {false} false re-identifications in all runs")
    return 0 if met or not args.strict else 1


def _progress_columns() -> tuple:
    """A progress bar's columns: what, the bar, done of all, time so far."""
    return ("[progress.description]{task.description}", BarColumn(), MofNCompleteColumn(),
            TimeElapsedColumn())


def _write(path: Path, figures: dict, console: Console) -> None:
    """The figures as JSON at ``path`` (its folder made), and a line saying so."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(figures, indent=1))
    console.print(f"Wrote {path}")


def _median(values: list[float]) -> float:
    """The median, or nan for none."""
    return float(statistics.median(values)) if values else math.nan


def verdict(breaches) -> str:
    """One line if the criterion holds; otherwise every scenario that breaks it, and how."""
    if not breaches:
        return ("[green]Criterion holds[/]: full correction with global gating swaps in no "
                "run, and full swaps in no more runs than off, in every scenario.")
    lines = [f"[red]Criterion broken[/] in {len({b.scenario for b in breaches})} scenario(s):"]
    return "\n".join(lines + [f"  {b}" for b in breaches])


class Interrupted(Exception):
    """Ctrl-C during the runs: how many had finished."""

    def __init__(self, done: int, total: int) -> None:
        super().__init__(f"interrupted after {done} of {total} runs")
        self.done, self.total = done, total


def _run_all(jobs, config, workers, console) -> list[RunResult]:
    """Every (scenario, seed) job on its own core; the first one keeps a trace for plots.
    Ctrl-C (or SIGTERM) stops the workers at once and raises ``Interrupted``: the terminal
    sends SIGINT to the whole process group, so the workers ignore it and are terminated."""
    results: list[RunResult] = []
    columns = _progress_columns()
    tasks = [(*job, config, k == 0) for k, job in enumerate(jobs)]
    pool = None
    stops = {signal.SIGINT, signal.SIGTERM}
    previous_term = signal.getsignal(signal.SIGTERM)
    # both held back while the workers are forked: they start with them blocked and ignore
    # Ctrl-C (the terminal sends it to the whole group; the parent terminates them), and a
    # Ctrl-C meanwhile reaches the parent as soon as it can take it, inside the try
    signal.pthread_sigmask(signal.SIG_BLOCK, stops)
    try:
        if workers > 1:
            pool = multiprocessing.Pool(workers, initializer=_worker_signals)
        signal.signal(signal.SIGTERM, signal.default_int_handler)
        signal.pthread_sigmask(signal.SIG_UNBLOCK, stops)
        with Progress(*columns, console=console, transient=False) as progress:
            task = progress.add_task("runs", total=len(jobs))
            for k_results in (pool.imap_unordered(_job, tasks) if pool else map(_job, tasks)):
                results += k_results
                progress.advance(task)
    except KeyboardInterrupt:
        raise Interrupted(len({(r.scenario, r.seed) for r in results}), len(jobs)) from None
    finally:
        signal.pthread_sigmask(signal.SIG_UNBLOCK, stops)
        signal.signal(signal.SIGTERM, previous_term)
        if pool is not None:
            pool.terminate()  # at once: queued runs are dropped, running ones killed
            pool.join()
    return results


def _worker_signals() -> None:
    """A worker ignores Ctrl-C (the parent stops it) and dies of SIGTERM, as it was forked
    with both blocked."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT, signal.SIGTERM})


def _job(job) -> list[RunResult]:
    name, seed, config, keep_trace = job
    return run_job(name, seed, ALL_VARIANTS, config, keep_trace, time.perf_counter_ns)



def _cell(spread: Spread) -> str:
    if math.isnan(spread.mean):
        return "-"
    return f"{spread.mean:.3f} ± {spread.std:.3f}"


def swaps_table(rows: list[Row], scenarios: list[str]) -> Table:
    """Table I: per scenario and variant, runs with an ID swap, runs with a lost robot and
    the slowest frame's correction; the paper's Table I beside ours for its scenarios."""
    table = Table(title="Table I: runs with an ID swap, of the runs [paper: swaps in 50]",
                  caption="cell: runs with a swap/runs (swaps; runs in which a robot the camera "
                          "saw was reported lost; the slowest frame's correction, ms)")
    table.add_column("scenario", no_wrap=True)
    variants = [(m, g) for m in CollisionMode for g in GatingMethod]
    for mode, gating in variants:
        table.add_column(f"{mode}\n{gating}", justify="right", no_wrap=True)
    by_key = {(r.scenario, r.mode, r.gating): r for r in rows}
    for name in scenarios:
        cells = []
        for mode, gating in variants:
            row = by_key.get((name, mode, gating))
            if row is None:
                cells.append("-")
                continue
            worst = "-" if math.isnan(row.worst_correct_ms) else f"{row.worst_correct_ms:.1f}"
            text = (f"{row.runs_with_swap}/{row.runs} ({row.swaps}; "
                    f"{row.runs_with_lost_track}; {worst})")
            if row.runs_with_swap:
                text = f"[bold]{text}[/]"
            reference = paper.SWAPS_IN_50_RUNS.get(name, {}).get(str(mode))
            if reference is not None and gating is GatingMethod.NEAREST:
                text += f" [{reference}]"
            cells.append(text)
        table.add_row(name, *cells)
    return table


def errors_table(rows: list[Row], scenario: str) -> Table:
    """Tables II-IV: positional errors (cm) with correction on, ours beside the paper's."""
    table = Table(title=f"Positional errors (cm), {scenario}, correction 'full'")
    table.add_column("")
    for gating in GatingMethod:
        table.add_column(f"ours, {gating}", justify="right")
    reference = paper.POSITIONAL_ERRORS_CM.get(scenario)
    if reference:
        table.add_column("paper", justify="right")
    by_gating = {r.gating: r for r in rows if r.scenario == scenario
                 and r.mode is CollisionMode.FULL}
    for key, label in ERRORS:
        cells = [_cell(getattr(by_gating[g], f"{key}_cm")) if g in by_gating else "-"
                 for g in GatingMethod]
        if reference:
            mean, std = reference[key]
            cells.append(f"{mean:.3f} ± {std:.3f}")
        table.add_row(label, *cells)
    counts = [str(by_gating[g].collisions) if g in by_gating else "-" for g in GatingMethod]
    if reference:
        counts.append(str(paper.COLLISIONS[scenario]))
    table.add_row("collisions", *counts)
    return table


def write_plots(result: RunResult, out: Path) -> list[Path]:
    """The paper's figures 13 and 14 from one traced run: positional error against frame
    for a robot away from collisions and for the robot that collided most."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    trace = result.trace or {}
    if not trace:
        return []
    busiest = max(trace, key=lambda rid: sum(1 for s in trace[rid] if s[3]))
    quietest = min(trace, key=lambda rid: sum(1 for s in trace[rid] if s[3]))
    paths = []
    for name, rid, title in (
        ("fig13-non-colliding.png", quietest, "robot away from collisions"),
        ("fig14-colliding.png", busiest, "colliding robot"),
    ):
        samples = trace[rid]
        first_contact = next((s[0] for s in samples if s[3]), None)
        if name.startswith("fig13") and first_contact is not None:
            samples = tuple(s for s in samples if s[0] < first_contact) or samples
        frames = [s[0] for s in samples]
        fig, ax = plt.subplots(figsize=(7, 3.5))
        ax.plot(frames, [100 * s[1] for s in samples], label="MP (prediction)")
        ax.plot(frames, [100 * s[2] for s in samples], label="MC (corrected prediction)",
                linestyle="--")
        for s in samples:
            if s[3]:
                ax.axvspan(s[0] - 0.5, s[0] + 0.5, color="orange", alpha=0.2, lw=0)
        ax.set_xlabel("frame")
        ax.set_ylabel("positional error (cm)")
        ax.set_title(f"{result.scenario} seed {result.seed}, {result.variant.mode}/"
                     f"{result.variant.gating}: {title} (id {rid}; shaded: in contact)")
        ax.legend()
        fig.tight_layout()
        path = out / name
        fig.savefig(path, dpi=100)
        plt.close(fig)
        paths.append(path)
    return paths
