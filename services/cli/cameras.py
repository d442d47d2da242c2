"""``mi20 cameras``: faults injected into the simulated field's SSL-Vision cameras, how soon
the cameras' health flags each and what heeding it does to the merged detections
(``mi20.evaluation.cameras``)."""

from __future__ import annotations

import argparse
import datetime

from mi20.estimator.settings import EstimatorConfig
from mi20.services.cli import argtypes, output


def add_parser(commands: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    p = commands.add_parser(
        "cameras", parents=[common],
        help="inject camera faults into the simulated field's SSL-Vision cameras: when "
             "each is flagged, and the fusion with and without",
        description=(
            "Records a game-like run of 5 robots a side on the simulated field (pymunk), "
            "seen by four SSL-Vision cameras side by side with 0.2 m overlaps, and merges "
            "their frames as the vision receiver does, once healthy and once with each "
            "fault in camera 1: shifted by 3 cm, 20 ms late, at half its rate, its clock "
            "drifting 5 ms/s. Prints, per fault, when the cameras' health first flagged it "
            "(s of simulated time), the camera's problems at the end, and the merged "
            "detections' distance from the truth (p50/p95, mm) with the health ignored "
            "(blind fusion) and heeded (clock offsets taken off, the miscalibrated camera "
            "weighted down), as a Markdown table. No sockets, no sleeps."
        ),
    )
    p.add_argument("--seconds", type=argtypes.positive_float, default=10.0,
                   help="simulated seconds per run (10)")
    p.add_argument("--seed", type=argtypes.seed, default=3,
                   help="seed of the robots' targets and the cameras' noise (3)")
    p.set_defaults(handler=run, config_kind="system")  # it reads no configuration


def run(args: argparse.Namespace, _config: EstimatorConfig) -> int:
    from mi20.evaluation.cameras import markdown, measure  # loads pymunk

    table = markdown(measure(args.seconds, args.seed), args.seconds, args.seed)
    output.console().print(f"{table}\n\n(mi20 cameras --seconds {args.seconds:g} --seed "
                           f"{args.seed}, {datetime.date.today().isoformat()})", markup=False,
                           soft_wrap=True)
    return 0
