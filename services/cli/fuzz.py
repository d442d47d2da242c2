"""``mi20 fuzz``: mutated and random inputs into every decoder and a running vision receiver,
to show that bad input is counted and survived, never a traceback or a dead service."""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeElapsedColumn
from rich.table import Table

from mi20.estimator.settings import EstimatorConfig
from mi20.protocol import fuzzing
from mi20.services.cli import argtypes, output
from mi20.services.system.receiver_fuzz import ReceiverReport, fuzz_vision_receiver


def add_parser(commands: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    p = commands.add_parser(
        "fuzz", parents=[common],
        help="feed mutated and random inputs to every decoder and a running vision receiver",
        description=(
            "Mutates valid wire messages and radio frames (bit flips, boundary bytes, "
            "insertions, deletions, repeats, cuts, splices) and adds random bytes and random "
            "msgpack, then feeds them to the wire-message decoder, to a radio receiver as "
            "one stream, and over loopback TCP to a running vision receiver. Every input "
            "must be accepted or rejected with the decoder's own error; anything else is a "
            "crash, printed with its input. Exits 1 on any crash or lost input."
        ),
    )
    p.add_argument("--inputs", type=argtypes.positive_int, default=1_000_000,
                   help="inputs per target (1000000)")
    p.add_argument("--seed", type=argtypes.seed, default=0, help="seed of the inputs (0)")
    p.add_argument("--json", type=Path, metavar="FILE", help="also write the figures here")
    p.set_defaults(handler=run, config_kind="system")  # it reads no configuration


def run(args: argparse.Namespace, _config: EstimatorConfig) -> int:
    console = output.console()
    rows = []
    columns = ("[progress.description]{task.description}", BarColumn(), MofNCompleteColumn(),
               TimeElapsedColumn())
    # a bar that vanishes at the end is nothing but a blank line in a pipe or a log
    with Progress(*columns, console=console, transient=True,
                  disable=not console.is_terminal) as progress:
        for name, target in (("wire messages", fuzzing.fuzz_messages),
                             ("radio frames", fuzzing.fuzz_radio),
                             ("SSL-Vision packets", fuzzing.fuzz_ssl_vision),
                             ("vision receiver", fuzz_vision_receiver)):
            task = progress.add_task(name, total=args.inputs)
            started = time.perf_counter()
            report = target(args.inputs, args.seed,
                            progress=lambda n, task=task: progress.advance(task, n))
            rows.append((report, time.perf_counter() - started))
    console.print(fuzz_table(rows))
    for report, _ in rows:
        for data, trace in report.examples[:1]:
            console.print(f"[red]{report.target}: crashed on {data.hex()}[/]\n{trace}")
        if isinstance(report, ReceiverReport) and report.problem:
            console.print(f"[red]vision receiver: {report.problem}[/]")
    if args.json:
        args.json.write_text(json.dumps({"rows": [
            {"target": r.target, "inputs": r.inputs, "accepted": r.accepted,
             "rejected": r.rejected, "crashes": r.crashes, "seconds": round(s, 3)}
            for r, s in rows]}, indent=1))
        console.print(f"Wrote {args.json}")
    failed = any(r.crashes or getattr(r, "problem", None) for r, _ in rows)
    return 1 if failed else 0


def fuzz_table(rows) -> Table:
    table = Table(title="Fuzzing: every input accepted or rejected, none crashing",
                  caption="radio frames: accepted/rejected count the frames the receiver "
                          "found and dropped in the stream")
    for column in ("target", "inputs", "accepted", "rejected", "crashes", "seconds",
                   "inputs/s"):
        table.add_column(column, justify="left" if column == "target" else "right")
    for report, seconds in rows:
        table.add_row(report.target, f"{report.inputs:,}", f"{report.accepted:,}",
                      f"{report.rejected:,}",
                      f"[red]{report.crashes}[/]" if report.crashes else "0",
                      f"{seconds:.1f}", f"{report.inputs / seconds:,.0f}" if seconds else "-")
    return table
