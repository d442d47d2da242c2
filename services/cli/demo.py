"""``mi20 demo``: the head-on demonstration rendered as tables."""

from __future__ import annotations

import argparse

from rich import box
from rich.table import Table

from mi20.collision.correction import CollisionMode
from mi20.estimator.settings import EstimatorConfig
from mi20.evaluation.demo import DemoRun, run_head_on
from mi20.services.cli import output

#: Frames shown before the first contact and after it.
_BEFORE, _AFTER = 2, 5


def run(args: argparse.Namespace, config: EstimatorConfig) -> int:
    console = output.console()
    runs = [run_head_on(config, mode, args.seed, args.speed) for mode in CollisionMode]
    console.print(
        f"[bold]Head-on collision[/]: robots 1 and 2 at {args.speed:g} m/s each, "
        f"{config.field.size} field, gating '{config.gating.method}', seed {args.seed}.\n"
        "x positions in cm; 'pred' is the filter's prediction, 'corr' after collision "
        "correction, 'est' the estimate after the measurement update."
    )
    for demo in runs:
        if demo.mode is not CollisionMode.NO_PHYSICS:
            console.print(_frames_table(demo))
    summary = Table(title="Summary")
    for column in ("collision correction", "frames with a contact", "first ID swap"):
        summary.add_column(column)
    for demo in runs:
        swap = demo.first_swap
        summary.add_row(
            str(demo.mode), str(len(demo.contact_frames)),
            "[green]none: IDs kept[/]" if swap is None else f"[red]frame {swap}[/]",
        )
    console.print(summary)
    return 0


def _frames_table(demo: DemoRun) -> Table:
    first_touch = next(
        (i for i, f in enumerate(demo.frames)
         if f.scripted.truth[1].x == demo.frames[-1].scripted.truth[1].x),
        len(demo.frames) // 2,
    )
    shown = demo.frames[max(0, first_touch - _BEFORE): first_touch + _AFTER + 1]
    table = Table(title=f"collision correction '{demo.mode}'", box=box.SIMPLE_HEAD,
                  padding=(0, 1), caption=_caption(demo, shown))
    table.add_column("frame", justify="right")
    for robot_id in (1, 2):
        for column in ("true", "pred", "corr", "est"):
            table.add_column(f"{column} {robot_id}", justify="right")
    table.add_column("IDs")
    for f in shown:
        cells = [str(f.state.frame_number)]
        for robot_id in (1, 2):
            r = f.state.robot(robot_id)
            corrected = _cm(r.corrected.x) + ("*" if r.collided else " ")
            cells += [_cm(f.scripted.truth[robot_id].x), _cm(r.predicted.x), corrected,
                      _cm(r.pose.x)]
        cells.append("[red]SWAP[/]" if f.swapped else "[green]ok[/]")
        table.add_row(*cells)
    return table


def _cm(metres: float) -> str:
    return f"{metres * 100:.1f}"


def _caption(demo: DemoRun, shown: list) -> str | None:
    """The footnote of the rows shown: the star's meaning only where a star is printed."""
    if any(f.state.robot(i).collided for f in shown for i in (1, 2)):
        return "* a collision was corrected this frame"
    if demo.mode is CollisionMode.OFF:
        return "'off' corrects no collision: 'corr' is the prediction"
    return None
