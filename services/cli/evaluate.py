"""``mi20 eval``: one of the evaluations (the paper's, on all cores, or latency, autoreid,
wiggle) run under a progress bar, its tables, plots and files."""

from __future__ import annotations

import argparse
import contextlib
import json
import logging
import math
import multiprocessing
import os
import signal
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeElapsedColumn
from rich.table import Table

from mi20.collision.correction import CollisionMode
from mi20.estimator.gating import GatingMethod
from mi20.estimator.settings import EstimatorConfig
from mi20.evaluation import published as paper
from mi20.evaluation.autoreid import QUICK_MOTION, AutoReidEvaluation, AutoReidSummary
from mi20.evaluation.ball import BallEvaluation, BallRow, BallSummary
from mi20.evaluation.base import Evaluation, Job, Result, Together, Verdict
from mi20.evaluation.latency import (
    DEFAULT_LATENCIES,
    SECONDS,
    SPEEDS,
    LatencyEvaluation,
    LatencySummary,
)
from mi20.evaluation.mot import THRESHOLD, MotScores
from mi20.evaluation.paper import PaperEvaluation, PaperSummary, Row, RunResult, Spread
from mi20.evaluation.peer import (
    DEFAULT_NOISE,
    INSTALL,
    PEERS,
    PeerMissing,
    PeerOptions,
    PeerRow,
    require,
)
from mi20.evaluation.wiggle import QUICK_REPAIR, ROBOTS, WiggleEvaluation, WiggleSummary
from mi20.services.cli import argtypes, output
from mi20.services.system import signals
from mi20.sim.scenarios import PAPER_SCENARIOS, SCENARIOS, SUITES

ERRORS = (("typical_mp", "typical MP"), ("peak_mp", "peak MP"), ("peak_mc", "peak MC"),
          ("avg_mp", "average MP"), ("avg_mc", "average MC"))


def add_parser(commands: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    p = commands.add_parser(
        "eval", parents=[common],
        help="count ID swaps and positional errors on the simulated field, beside the paper's",
        description=(
            "Runs the scenarios on the simulated field (pymunk), each run randomised from its "
            "seed, and feeds the same recorded frames to the estimator in every collision mode "
            "(full, no-physics, off) and gating (nearest, global). Prints the paper's Table I (ID"
            " swaps) and Tables II-IV (positional errors, cm) beside ours, and CLEAR-MOT (MOTA, "
            "MOTP, ID switches, fragmentations) and IDF1 of every cell for the own robots and the"
            " opponents (py-motmetrics; a match within half a robot, 3.75 cm), and writes "
            "DIR/results.json and two plots. The ball's scenarios (--suite ball) go to the "
            "estimator as configured and with [ball] robots = false, side by side: the ball's "
            "table (errors after contacts, one frame ahead and while occluded, kicks, possession)"
            " and its criterion, in results.json under \"ball\"."
        ),
    )
    p.add_argument("--suite", choices=sorted(SUITES), default=None,
                   help="a set of scenarios: paper (the paper's three, the default), hard "
                        "(ours: pile-ups, pushes against the wheels, pins, spins, goals), "
                        "mismatch (every -mm variant: robots and camera unlike the model), "
                        "ball (the ball against robots, each matched and -mm: its errors and "
                        "kicks beside the same estimator with [ball] robots = false, "
                        "docs/evaluation.md), all")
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
                   help="instead: measure latency compensation "
                        f"({DEFAULT_LATENCIES.camera * 1000:g} ms camera latency, "
                        f"{DEFAULT_LATENCIES.command * 1000:g} ms command delay): the error of "
                        "the state the decision acts on against the truth when its command "
                        "acts, with and without compensation, at "
                        + ", ".join(f"{v:g}" for v in SPEEDS[:-1])
                        + f" and {SPEEDS[-1]:g} m/s; writes DIR/latency.json")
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
    p.add_argument("--peer", choices=PEERS, default=None,
                   help="also run a standard tracker on the same detections (stonesoup: Stone "
                        "Soup's Kalman tracker with global nearest neighbour) and add its row "
                        "to every robot table, with its time per frame beside mi20's; needs "
                        f"the extra: {INSTALL}")
    p.add_argument("--peer-noise", type=argtypes.positive_float, default=DEFAULT_NOISE,
                   help="with --peer: its constant-velocity process noise, the noise "
                        f"diffusion coefficient per axis in m^2/s^3 ({DEFAULT_NOISE:g}, tuned "
                        "on the hard suite: docs/evaluation.md)")
    p.add_argument("--seconds", type=argtypes.positive_float, default=SECONDS,
                   help=f"with --latency: seconds of driving per run ({SECONDS:g})")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace, config: EstimatorConfig) -> int:
    """Run the evaluation the arguments ask for, print its tables and verdict, write its files."""
    console = output.console()
    if getattr(args, "peer", None):
        try:
            require(args.peer)
        except PeerMissing as exc:
            console.print(f"mi20 eval: {exc}", markup=False)
            return 2
    chosen = _chosen(args, config)
    evaluation = chosen.evaluation
    try:
        with _session_log_quiet(isinstance(evaluation, WiggleEvaluation)
                                and not getattr(args, "verbose", False)):
            results = run_with_progress(evaluation, console, chosen.label, chosen.workers,
                                        chosen.keep_bar)
    except Interrupted as exc:
        console.print(f"mi20 eval: {exc}; nothing written")
        return signals.interrupted_exit_code()  # 130 for Ctrl-C, 143 for SIGTERM
    summary = evaluation.summarise(results)
    verdict = evaluation.judge(summary)
    chosen.report(evaluation, summary, verdict, args.out, console)
    return 1 if args.strict and not verdict.met else 0


#: How an evaluation's summary and verdict are shown and written: (evaluation, summary,
#: verdict, the folder to write in, the console).
Report = Callable[[Any, Any, Verdict, Path, Console], None]


@dataclass(frozen=True, slots=True)
class _Chosen:
    """The evaluation asked for, and how the shell runs and reports it."""

    evaluation: Evaluation
    label: str  # the progress bar's
    report: Report
    workers: int = 1
    keep_bar: bool = False  # the paper's long runs keep it: it says how long they took


def _chosen(args: argparse.Namespace, config: EstimatorConfig) -> _Chosen:
    """The evaluation the arguments ask for: latency, autoreid, wiggle (the first of them
    asked for) or the paper's."""
    scenarios = tuple(dict.fromkeys(
        [*SUITES.get(args.suite or ("" if args.scenario else "paper"), ()),
         *(args.scenario or ())]))
    robots = tuple(s for s in scenarios if not SCENARIOS[s].has_ball)
    balls = tuple(s for s in scenarios if SCENARIOS[s].has_ball)
    if args.latency:
        return _Chosen(LatencyEvaluation(config, args.seconds, args.seed), "latency runs",
                       report_latency)
    if args.autoreid:
        return _Chosen(AutoReidEvaluation(config, robots, args.runs, args.seed),
                       "autoreid runs", report_autoreid)
    if args.wiggle:
        return _Chosen(WiggleEvaluation(config, args.runs, args.seed), "wiggle runs",
                       report_wiggle)
    peer = (PeerOptions(args.peer, args.peer_noise) if getattr(args, "peer", None)
            else None)
    paper_eval = PaperEvaluation(config, robots, args.runs, args.seed, time.perf_counter_ns,
                                 peer)
    ball_eval = BallEvaluation(config, balls, args.runs, args.seed)
    if not balls:
        return _Chosen(paper_eval, "runs", report_paper, args.workers, keep_bar=True)
    if not robots:
        return _Chosen(ball_eval, "ball runs", report_ball, args.workers, keep_bar=True)
    return _Chosen(Together(paper_eval, ball_eval), "runs", report_together, args.workers,
                   keep_bar=True)


@contextlib.contextmanager
def _session_log_quiet(quiet: bool) -> Iterator[None]:
    """With ``quiet``, the session's log holds back its line per repair (the wiggle's table
    counts them) until the block ends."""
    logger = logging.getLogger("mi20.runtime.session")
    level = logger.level
    if quiet:
        logger.setLevel(logging.ERROR)
    try:
        yield
    finally:
        logger.setLevel(level)


class Interrupted(Exception):
    """Ctrl-C during the runs: how many had finished."""

    def __init__(self, done: int, total: int) -> None:
        super().__init__(f"interrupted after {done} of {total} runs")
        self.done, self.total = done, total


def run_with_progress(evaluation: Evaluation[Job, Result, Any], console: Console, label: str,
                      workers: int = 1, keep_bar: bool = False) -> list[Result]:
    """Every job of ``evaluation``, on ``workers`` processes, under one progress bar (left on
    the console with ``keep_bar``).

    The results are in the order of the jobs, however the workers finish. Ctrl-C (or
    SIGTERM) stops the workers at once and raises ``Interrupted``: the terminal sends SIGINT
    to the whole process group, so the workers ignore it and are terminated.
    """
    jobs = evaluation.jobs()
    done: dict[int, Result] = {}
    pool = None
    stops = {signal.SIGINT, signal.SIGTERM}
    previous_term = signal.getsignal(signal.SIGTERM)
    # both held back while the workers are forked: they start with them blocked and ignore
    # Ctrl-C (the terminal sends it to the whole group; the parent terminates them), and a
    # Ctrl-C meanwhile reaches the parent as soon as it can take it, inside the try
    signal.pthread_sigmask(signal.SIG_BLOCK, stops)
    try:
        if workers > 1:  # each worker is handed the evaluation once, then job after job
            pool = multiprocessing.Pool(workers, initializer=_worker_start,
                                        initargs=(evaluation.run,))
        signals.forget()
        signal.signal(signal.SIGTERM, signals.raise_keyboard_interrupt)
        signal.pthread_sigmask(signal.SIG_UNBLOCK, stops)
        with Progress("[progress.description]{task.description}", BarColumn(),
                      MofNCompleteColumn(), TimeElapsedColumn(), console=console,
                      transient=not keep_bar) as progress:
            task = progress.add_task(label, total=len(jobs))
            numbered = list(enumerate(jobs))
            for k, result in (pool.imap_unordered(_numbered_run, numbered) if pool
                              else ((k, evaluation.run(job)) for k, job in numbered)):
                done[k] = result
                progress.advance(task)
    except KeyboardInterrupt:
        raise Interrupted(len(done), len(jobs)) from None
    finally:
        signal.pthread_sigmask(signal.SIG_UNBLOCK, stops)
        signal.signal(signal.SIGTERM, previous_term)
        if pool is not None:
            pool.terminate()  # at once: queued runs are dropped, running ones killed
            pool.join()
    return [done[k] for k in range(len(jobs))]


#: A pool worker's evaluation's ``run`` (``_worker_start``): its jobs come without it, not
#: each with the evaluation and its configuration pickled again.
_RUN: Callable[[Any], Any] | None = None


def _numbered_run(numbered: tuple[int, Job]) -> tuple[int, Result]:
    """One job's result in a worker, with its place among the jobs (a pool's results come as
    they finish)."""
    k, job = numbered
    return k, _RUN(job)


def _worker_start(run: Callable[[Job], Result]) -> None:
    """A worker keeps the evaluation's ``run``, ignores Ctrl-C (the parent stops it) and
    dies of SIGTERM, as it was forked with both blocked."""
    global _RUN
    _RUN = run
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT, signal.SIGTERM})


def report_paper(evaluation: PaperEvaluation, summary: PaperSummary, verdict: Verdict,
                 out: Path, console: Console) -> None:
    """Tables I-IV, the criterion's verdict, results.json and the two plots."""
    _print_robot_tables(summary, list(evaluation.scenarios), console)
    console.print(criterion_line(verdict))
    _write_results(out, {
        "seed": evaluation.seed, "rows": [r.as_dict() for r in summary.rows],
        "criterion": list(verdict.breaches), "runs": summary.runs, **_peer_results(summary),
    }, summary, console)


def _print_robot_tables(summary: PaperSummary, scenarios: list[str], console: Console) -> None:
    """Table I, CLEAR-MOT of each team, the paper's errors tables, the time per frame
    with a peer."""
    peers = summary.peer_rows
    console.print(swaps_table(summary.rows, scenarios, peers))
    for team in ("own", "opponents"):
        table = mot_table(summary.rows, scenarios, team, peers)
        if table.row_count:
            console.print(table)
    for name in scenarios:
        if name in PAPER_SCENARIOS:
            console.print(errors_table(summary.rows, name, peers))
    if peers:
        console.print(time_table(summary.rows, peers))


def _peer_results(summary: PaperSummary) -> dict:
    """The peer's part of results.json: nothing without one."""
    if not summary.peer_rows:
        return {}
    return {"peer_rows": [r.as_dict() for r in summary.peer_rows]}


def _write_results(out: Path, results: dict, paper_summary: PaperSummary | None,
                   console: Console) -> None:
    """results.json in ``out``, and the paper's two plots where it has a traced run."""
    out.mkdir(parents=True, exist_ok=True)
    path = out / "results.json"
    path.write_text(json.dumps(results, indent=1))
    traced = paper_summary.traced if paper_summary is not None else None
    plots = write_plots(traced, out) if traced is not None else []
    console.print(f"Wrote {path}" + "".join(f", {p}" for p in plots))


def _ball_results(summary: BallSummary, verdict: Verdict) -> dict:
    """The ball evaluation's part of results.json."""
    return {"rows": [r.as_dict() for r in summary.rows], "criterion": list(verdict.breaches),
            "runs": summary.runs}


def report_ball(evaluation: BallEvaluation, summary: BallSummary, verdict: Verdict,
                out: Path, console: Console) -> None:
    """The ball table, the ball criterion's verdict and results.json."""
    console.print(ball_table(summary.rows))
    console.print(criterion_line(verdict))
    _write_results(out, {"seed": evaluation.seed, "ball": _ball_results(summary, verdict)},
                   None, console)


def report_together(evaluation: Together, summary: tuple[PaperSummary, BallSummary],
                    verdict: Verdict, out: Path, console: Console) -> None:
    """The paper's tables and the ball's, both criteria's verdicts, one results.json."""
    paper_eval, ball_eval = evaluation.first, evaluation.second
    paper_summary, ball_summary = summary
    paper_verdict, ball_verdict = paper_eval.judge(paper_summary), ball_eval.judge(ball_summary)
    _print_robot_tables(paper_summary, list(paper_eval.scenarios), console)
    console.print(criterion_line(paper_verdict))
    console.print(ball_table(ball_summary.rows))
    console.print(criterion_line(ball_verdict))
    _write_results(out, {
        "seed": paper_eval.seed, "rows": [r.as_dict() for r in paper_summary.rows],
        "criterion": list(paper_verdict.breaches), "runs": paper_summary.runs,
        **_peer_results(paper_summary), "ball": _ball_results(ball_summary, ball_verdict),
    }, paper_summary, console)


def _mm(value: float, digits: int = 1) -> str:
    """A figure as a table cell, or - for none."""
    return "-" if math.isnan(value) else f"{value:.{digits}f}"


def ball_table(rows: tuple[BallRow, ...]) -> Table:
    """Per ball scenario, mi20's row and the reference's (ball-robot contact off)."""
    table = Table(title="The ball: mi20 beside the reference (\\[ball] robots = false), "
                        "the same runs",
                  caption="errors in mm (velocity mm/s); contact: within 0.3 s after a "
                          "ball-robot contact; ahead: the estimator's prediction of a frame "
                          "from the one before against its truth; occluded: the ball undetected "
                          "within 9 cm of a robot (frames); lost: frames without an estimate "
                          "or lost; kicks: true kicks, recall within 2 frames / precision / "
                          "median delay (frames); false: runs without a kick that reported "
                          "one; possession: share of frames right; swaps: runs with an id "
                          "swapped")
    for column in ("scenario", "row", "runs", "RMSE", "contact p95", "vel. p95", "ahead p95",
                   "contact ahead p95", "occluded p95 (n)", "lost", "kicks", "false",
                   "possession", "swaps"):
        table.add_column(column, justify="left" if column in ("scenario", "row") else "right")
    for r in rows:
        kicks = "-" if not r.kicks else (
            f"{r.kicks}: {_mm(100 * r.kick_recall_2, 0)} / {_mm(100 * r.kick_precision, 0)} % "
            f"/ {_mm(r.kick_delay_median)}")
        table.add_row(r.scenario, r.variant, str(r.runs), _mm(r.position_rmse_mm),
                      _mm(r.contact_position_p95_mm), _mm(r.contact_velocity_p95_mm_s, 0),
                      _mm(r.ahead_p95_mm), _mm(r.contact_ahead_p95_mm),
                      f"{_mm(r.occluded_p95_mm)} ({r.occluded_frames})", str(r.lost_frames),
                      kicks, str(r.runs_with_false_kick),
                      f"{_mm(100 * r.possession_right, 0)} %", str(r.runs_with_swap))
    return table


def report_latency(evaluation: LatencyEvaluation, summary: LatencySummary, verdict: Verdict,
                   out: Path, console: Console) -> None:
    """The latency table, latency.json and whether the goal is met."""
    console.print(latency_table(summary))
    _write(out / "latency.json", summary.as_dict(), console)
    console.print(goal_line(verdict))


def report_autoreid(evaluation: AutoReidEvaluation, summary: AutoReidSummary,
                    verdict: Verdict, out: Path, console: Console) -> None:
    """The repairs per scenario, autoreid.json and whether the goal is met."""
    console.print(autoreid_table(summary))
    _write(out / "autoreid.json", summary.as_dict(), console)
    console.print(goal_line(verdict))


def report_wiggle(evaluation: WiggleEvaluation, summary: WiggleSummary, verdict: Verdict,
                  out: Path, console: Console) -> None:
    """The repairs per case, wiggle.json and whether the goal is met."""
    console.print(wiggle_table(summary))
    _write(out / "wiggle.json", summary.as_dict(), console)
    console.print(goal_line(verdict))


def goal_line(verdict: Verdict) -> str:
    """Whether the goal was met, and the finding."""
    return f"{'Goal met' if verdict.met else 'Goal missed'}: {verdict.finding}"


def criterion_line(verdict: Verdict) -> str:
    """One line if the criterion holds; otherwise every scenario that breaks it, and how."""
    if verdict.met:
        return f"[green]Criterion holds[/]: {verdict.finding}"
    return "\n".join([f"[red]Criterion broken[/] {verdict.finding}",
                      *(f"  {b}" for b in verdict.breaches)])


def _write(path: Path, figures: dict, console: Console) -> None:
    """The figures as JSON at ``path`` (its folder made), and a line saying so."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(figures, indent=1))
    console.print(f"Wrote {path}")


def latency_table(summary: LatencySummary) -> Table:
    """The errors per speed (mm), without compensation and with it."""
    latencies = summary.latencies
    table = Table(title=f"Latency compensation: camera {latencies.camera * 1000:g} ms, "
                        f"command {latencies.command * 1000:g} ms; error of the acted-on "
                        "state against the truth when the command acts (mm)")
    for column in ("speed (m/s)", "without: mean", "p95", "with: mean", "p95",
                   "smaller by (mean)"):
        table.add_column(column, justify="right")
    for row in summary.rows:
        table.add_row(f"{row.speed:g}", f"{row.without_mean_m * 1000:.1f}",
                      f"{row.without_p95_m * 1000:.1f}", f"{row.with_mean_m * 1000:.1f}",
                      f"{row.with_p95_m * 1000:.1f}", f"{row.ratio:.1f}x")
    return table


def autoreid_table(summary: AutoReidSummary) -> Table:
    """Per scenario: the injected swaps repaired, how quickly, and the false ones."""
    quick = f"{QUICK_MOTION:g} s"
    table = Table(title="Automatic re-identification: a swap injected a second in (robots 1 "
                        "and 2), repaired by commanded motion alone")
    for column in ("scenario", "runs", "repaired", f"within {quick} of motion",
                   "repair (s, median)", "free distinctive motion (s, median)",
                   f"runs with {quick} of it", "of them repaired in it", "false"):
        table.add_column(column, justify="left" if column == "scenario" else "right")
    for row in summary.rows:
        table.add_row(row.scenario, str(row.runs), str(row.repaired),
                      str(row.within_1s_of_motion), f"{row.repair_median_s:.2f}",
                      f"{row.distinctive_median_s:.2f}", str(row.with_1s_of_motion),
                      str(row.of_them_repaired_within_1s), str(row.false))
    return table


def wiggle_table(summary: WiggleSummary) -> Table:
    """Per case, with the wiggle and without: the crossed ids repaired, how quickly, the
    false ones."""
    table = Table(title=f"Identification by wiggle: {ROBOTS} mismatched robots "
                        "standing still on the 5x5 field, closed loop")
    for column in ("case", "wiggle", "runs", "ids crossed", "repaired",
                   "from the doubt (s, median / max)", "from the wiggle (s, median / max)",
                   f"within {QUICK_REPAIR:g} s of the wiggle", "crossed at the end", "false"):
        table.add_column(column, justify="left" if column == "case" else "right")
    for row in summary.rows:
        table.add_row(row.case, "yes" if row.wiggle else "no", str(row.runs), str(row.crossed),
                      str(row.repaired), f"{row.repair_median_s:.2f} / {row.repair_max_s:.2f}",
                      f"{row.after_wiggle_median_s:.2f} / {row.after_wiggle_max_s:.2f}",
                      str(row.within_1s), str(row.crossed_at_end), str(row.false))
    return table


def _cell(spread: Spread) -> str:
    """A spread as a table cell (cm), or - for none."""
    if math.isnan(spread.mean):
        return "-"
    return f"{spread.mean:.3f} ± {spread.std:.3f}"


def swaps_table(rows: tuple[Row, ...], scenarios: list[str],
                peers: tuple[PeerRow, ...] = ()) -> Table:
    """Table I: per scenario and variant, runs with an ID swap, runs with a lost robot and
    the slowest frame's correction; the paper's Table I beside ours for its scenarios, and
    a peer's column where one ran."""
    table = Table(title="Table I: runs with an ID swap, of the runs [paper: swaps in 50]",
                  caption="cell: runs with a swap/runs (swaps; runs in which a robot the camera "
                          "saw was reported lost; the slowest frame's correction, ms, timed "
                          "after the worker's first run went once untimed, so not the compiled "
                          "code's loading). In brackets: the paper's Table I, its ID swaps in "
                          "50 runs, beside our nearest gating (the paper's). A peer's ids: "
                          "from the start poses, taken again from the truth after a swap or "
                          "a lost id, as mi20's")
    table.add_column("scenario")
    variants = [(m, g) for m in CollisionMode for g in GatingMethod]
    for mode, gating in variants:
        table.add_column(f"{mode}\n{gating}", justify="right")
    by_peer = {r.scenario: r for r in peers}
    if peers:
        table.add_column(peers[0].peer, justify="right")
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
        if peers:
            p = by_peer.get(name)
            cells.append("-" if p is None else
                         f"{p.runs_with_swap}/{p.runs} ({p.swaps}; {p.runs_with_lost_track}; -)")
        table.add_row(name, *cells)
    return table


def _mot_cell(scores: MotScores | None) -> str:
    """CLEAR-MOT and IDF1 as a table cell, or - for none."""
    if scores is None:
        return "-"
    return (f"{_mm(scores.mota, 3)} {_mm(scores.idf1, 3)} {scores.switches} "
            f"{scores.fragmentations} {_mm(scores.motp_mm)}")


def mot_table(rows: tuple[Row, ...], scenarios: list[str], team: str,
              peers: tuple[PeerRow, ...] = ()) -> Table:
    """CLEAR-MOT and IDF1 (py-motmetrics) per scenario and variant for one team ("own" or
    "opponents"), a peer's column where one ran; only scenarios with that team."""
    table = Table(title=f"CLEAR-MOT and IDF1, {'own robots' if team == 'own' else 'opponents'}"
                        " (py-motmetrics)",
                  caption=f"cell: MOTA IDF1 IDswitches fragmentations MOTP(mm); a track "
                          f"matches a robot within {THRESHOLD * 100:g} cm (half a robot). "
                          "mi20's runs as Table I's: re-identified from the truth after a swap")
    table.add_column("scenario")
    variants = [(m, g) for m in CollisionMode for g in GatingMethod]
    for mode, gating in variants:
        table.add_column(f"{mode}\n{gating}", justify="right")
    if peers:
        table.add_column(peers[0].peer, justify="right")
    key = f"mot_{team}"
    by_key = {(r.scenario, r.mode, r.gating): getattr(r, key) for r in rows}
    by_peer = {r.scenario: getattr(r, key) for r in peers}
    for name in scenarios:
        cells = [by_key.get((name, m, g)) for m, g in variants]
        if peers:
            cells.append(by_peer.get(name))
        if any(c is not None for c in cells):
            table.add_row(name, *(_mot_cell(c) for c in cells))
    return table


def time_table(rows: tuple[Row, ...], peers: tuple[PeerRow, ...]) -> Table:
    """Per scenario, a frame's mean time in mi20's estimator (full correction, global
    gating) and in the peer's two trackers, measured in the same runs."""
    name = peers[0].peer
    table = Table(title=f"Time per frame (ms, mean): mi20 (full, global) and {name}, the "
                        "same runs",
                  caption="mi20: its estimator's whole frame (own robots, opponents, ball); "
                          f"{name}: its own robots' and opponents' trackers")
    for column in ("scenario", "mi20", name, f"{name} / mi20"):
        table.add_column(column, justify="left" if column == "scenario" else "right")
    ours = {r.scenario: r.frame_ms for r in rows
            if (r.mode, r.gating) == (CollisionMode.FULL, GatingMethod.GLOBAL)}
    for p in peers:
        mine = ours.get(p.scenario, math.nan)
        ratio = p.frame_ms / mine if mine > 0 else math.nan
        table.add_row(p.scenario, _mm(mine, 3), _mm(p.frame_ms, 3), _mm(ratio, 0))
    return table


def errors_table(rows: tuple[Row, ...], scenario: str, peers: tuple[PeerRow, ...] = ()) -> Table:
    """Tables II-IV: positional errors (cm) with correction on, ours beside the paper's and
    a peer's (its MP: it corrects nothing)."""
    table = Table(title=f"Positional errors (cm), {scenario}, correction 'full'")
    table.add_column("")
    for gating in GatingMethod:
        table.add_column(f"ours, {gating}", justify="right")
    peer = next((p for p in peers if p.scenario == scenario), None)
    if peer is not None:
        table.add_column(peer.peer, justify="right")
    reference = paper.POSITIONAL_ERRORS_CM.get(scenario)
    if reference:
        table.add_column("paper", justify="right")
    by_gating = {r.gating: r for r in rows if r.scenario == scenario
                 and r.mode is CollisionMode.FULL}
    for key, label in ERRORS:
        cells = [_cell(getattr(by_gating[g], f"{key}_cm")) if g in by_gating else "-"
                 for g in GatingMethod]
        if peer is not None:
            spread = getattr(peer, f"{key}_cm", None)
            cells.append("-" if spread is None else _cell(spread))
        if reference:
            mean, std = reference[key]
            cells.append(f"{mean:.3f} ± {std:.3f}")
        table.add_row(label, *cells)
    counts = [str(by_gating[g].collisions) if g in by_gating else "-" for g in GatingMethod]
    if peer is not None:
        counts.append(str(peer.collisions))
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
