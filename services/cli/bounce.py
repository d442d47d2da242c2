"""``mi20 bounce``: the ball's contact model against pymunk balls whose restitution off a
robot is not the model's (``mi20.evaluation.bounce``)."""

from __future__ import annotations

import argparse

from mi20.estimator.settings import EstimatorConfig
from mi20.services.cli import argtypes, output


def add_parser(commands: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    p = commands.add_parser(
        "bounce", parents=[common],
        help="measure the ball's contact model against balls that bounce harder or softer",
        description=(
            "Shoots a ball at a still robot on the simulated field (pymunk) at 1-2 m/s, off "
            "its centre by up to 3 cm, with the robot's restitution 0, 0.35 and 0.7, and "
            "tracks it with the estimator's defaults (the model's restitution 0.35): with "
            "ball-robot contact off, on without doubting the bounce (restitution_spread 0), "
            "and on. Prints the p95 of the position, velocity and one-frame-ahead errors in "
            "the 0.3 s after the first contact, as a Markdown table."
        ),
    )
    p.add_argument("--runs", type=argtypes.positive_int, default=20,
                   help="shots per restitution (20)")
    p.set_defaults(handler=run, config_kind="system")  # it reads no configuration


def run(args: argparse.Namespace, _config: EstimatorConfig) -> int:
    from mi20.evaluation.bounce import markdown, measure  # loads the estimator and pymunk

    output.console().print(markdown(measure(args.runs)), markup=False)
    return 0
