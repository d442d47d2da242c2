"""``mi20 fuzz``: mutated and random inputs into every decoder and a running vision receiver,
to show that bad input is counted and survived, never a traceback or a dead service."""

from __future__ import annotations

import argparse
import asyncio
import json
import random
import time
from dataclasses import dataclass
from pathlib import Path

import zmq
import zmq.asyncio
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeElapsedColumn
from rich.table import Table

from mi20.config import EstimatorConfig
from mi20.protocol import fuzzing, messages
from mi20.services import argtypes
from mi20.services.links import LinkOptions
from mi20.services.modules import VisionService
from mi20.world import VisionFrame

#: Inputs sent at a time, and how many may still be on their way when the next go: together
#: fewer than the receiving link's high-water mark, beyond which a subscriber drops
#: messages (ZeroMQ's rule for SUB sockets).
BATCH = LinkOptions().high_water_mark // 2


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
    console = Console()
    rows = []
    columns = ("[progress.description]{task.description}", BarColumn(), MofNCompleteColumn(),
               TimeElapsedColumn())
    with Progress(*columns, console=console, transient=True) as progress:
        for name, target in (("wire messages", fuzzing.fuzz_messages),
                             ("radio frames", fuzzing.fuzz_radio),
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


@dataclass
class ReceiverReport(fuzzing.FuzzReport):
    """A running receiver's view: ``problem`` says if it died, lost inputs or stopped
    passing good frames on."""

    problem: str | None = None
    inputs_reported: int = 0  # to the progress bar


def fuzz_vision_receiver(inputs: int, seed: int = 0, progress=None) -> ReceiverReport:
    """``inputs`` mutated and random messages over loopback TCP into a vision receiver
    running in this process; every one must be counted (received or rejected), the
    receiver must live on, and a good frame must still come out at the end."""
    return asyncio.run(_fuzz_vision_receiver(inputs, seed, progress))


async def _fuzz_vision_receiver(inputs: int, seed: int, progress) -> ReceiverReport:
    report = ReceiverReport("vision receiver")
    context = zmq.asyncio.Context()
    service = VisionService(context, "tcp://127.0.0.1:*", "tcp://127.0.0.1:*")
    camera = context.socket(zmq.PUB)
    camera.setsockopt(zmq.LINGER, 0)
    camera.setsockopt(zmq.SNDHWM, 10 * BATCH)  # never the limit: the sender waits first
    camera.connect(service.source.socket.getsockopt_string(zmq.LAST_ENDPOINT))
    stop = asyncio.Event()
    task = asyncio.create_task(service.run(stop))
    source, loop = service.source, asyncio.get_running_loop()

    def counted() -> int:
        return source.received + source.rejected

    try:
        # the subscription first: good frames until one is counted, then no more in flight
        probe = messages.encode(VisionFrame(0.0, frame_number=0))
        deadline = loop.time() + 10.0
        while counted() == 0 and not task.done():
            if loop.time() > deadline:
                report.problem = "it took no frame in 10 s: the link never came up"
                return report
            await camera.send(probe)
            await asyncio.sleep(0.05)
        base, settled = counted(), loop.time()
        while loop.time() - settled < 0.25:
            await asyncio.sleep(0.05)
            if counted() != base:
                base, settled = counted(), loop.time()
        received_before = source.received
        stream = fuzzing.mutations(fuzzing.seed_messages(), random.Random(seed))
        sent = 0
        while sent < inputs and not task.done():
            batch = min(BATCH, inputs - sent)
            for _ in range(batch):
                await camera.send(next(stream))
            sent += batch
            report.inputs = sent
            if progress and sent % 10_000 < batch:
                progress(sent - report.inputs_reported)
                report.inputs_reported = sent
            wanted = sent - BATCH
            if not await _until(lambda wanted=wanted: counted() - base >= wanted or task.done(),
                                10.0):
                break  # inputs were lost: said below
        await _until(lambda: counted() - base >= sent or task.done(), 10.0)
        report.accepted = source.received - received_before
        report.rejected = counted() - base - report.accepted
        if task.done():
            report.problem = f"it died: {task.exception()!r}"
        elif counted() - base != sent:
            report.problem = f"{sent - (counted() - base)} of {sent} inputs never counted"
        else:  # it still passes good frames on
            before = service.counters.frames
            await camera.send(messages.encode(VisionFrame(1.0, frame_number=1)))
            await _until(lambda: service.counters.frames > before, 5.0)
            if service.counters.frames != before + 1:
                report.problem = "a good frame after the fuzzing did not come out"
    finally:
        stop.set()
        task.cancel()
        await asyncio.gather(task, return_exceptions=True)
        context.destroy(linger=0)
    return report


async def _until(condition, timeout: float) -> bool:
    """Wait (yielding to the receiver) until ``condition()`` holds; False on timeout."""
    loop = asyncio.get_running_loop()
    deadline = loop.time() + timeout
    while not condition():
        if loop.time() > deadline:
            return False
        await asyncio.sleep(0)
    return True
