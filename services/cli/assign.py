"""``mi20 assign``: fix the ids of a running estimator, as the MI20 team's operator did
after a swap: swap two ids, or set ids to the poses where those robots stand."""

from __future__ import annotations

import argparse
import asyncio
import math
import sys
from pathlib import Path
from typing import TYPE_CHECKING

import zmq
import zmq.asyncio

from mi20.geometry import Pose
from mi20.protocol.messages import Error, ProtocolError, Reidentified, Reidentify
from mi20.services.cli import argtypes
from mi20.services.links import request, secure
from mi20.services.security import OBSERVER, Keyring
from mi20.services.system.handshake import any_port

if TYPE_CHECKING:
    from mi20.estimator.settings import EstimatorConfig


TIMEOUT = 5.0  # s to wait for the estimator's answer


def add_parser(commands: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    p = commands.add_parser(
        "assign", parents=[common],
        help="swap two robots' ids, or set ids to poses, in a running estimator",
        description=(
            "Sends a re-identification request to the running estimator's control link "
            "(the system file's links.control) and prints its answer; the next world state "
            "shows the change. --swap 2 3 exchanges two ids (the robots were swapped); "
            "--set 2 X Y THETA (metres, radians; repeatable) starts robot 2 afresh where it "
            "stands; --by-rule gives every id again by the start rule. Exits 1 if the "
            "estimator refuses or does not answer within 5 s."
        ),
    )
    what = p.add_mutually_exclusive_group(required=True)
    what.add_argument("--swap", nargs=2, type=robot_id, metavar=("A", "B"),
                      help="exchange the ids of robots A and B (0 to 255)")
    what.add_argument("--set", nargs=4, action="append", metavar=("ID", "X", "Y", "THETA"),
                      help="robot ID stands at X, Y (m) facing THETA (rad); repeatable")
    what.add_argument("--by-rule", action="store_true",
                      help="every robot afresh from the latest frame by the start rule "
                           "(left to right, vision's labels, or the robots put back on the "
                           "layout's spots)")
    p.add_argument("--config", type=Path, default=Path("configs/system.toml"),
                   help="system TOML file of the running system (configs/system.toml)")
    p.set_defaults(handler=run, config_kind="system")


def robot_id(text: str) -> int:
    """A radio id, 0 to 255 (argparse type)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a robot id") from None
    if not 0 <= value <= 255:
        raise argparse.ArgumentTypeError(f"{value} is not a robot id (0 to 255)")
    return value


def _poses(entries: list[list[str]]) -> tuple[tuple[int, Pose], ...]:
    """The --set entries as (id, pose); ValueError naming the one that is wrong."""
    poses = []
    for entry in entries:
        try:
            robot_id, x, y, theta = int(entry[0]), *map(float, entry[1:])
        except ValueError:
            raise ValueError(f"--set {' '.join(entry)}: expected an id and three "
                             "numbers") from None
        if not all(math.isfinite(v) for v in (x, y, theta)):
            raise ValueError(f"--set {' '.join(entry)}: the pose must be finite numbers")
        poses.append((robot_id, Pose(x, y, theta)))
    return tuple(poses)


def _off_field(poses: tuple[tuple[int, Pose], ...], estimator: EstimatorConfig) -> str | None:
    """Why the first of these poses lies off the estimator's field, as the start rules
    judge it; None if all stand on it."""
    from mi20.runtime.start import first_off_field

    off = first_off_field(poses, estimator.field.build(), estimator.robot.box)
    return None if off is None else f"--set {off[0]}: {off[1]}"


def run(args: argparse.Namespace, _config: EstimatorConfig) -> int:
    from mi20.services.cli import output  # rich, only once it prints

    console = output.console(stderr=True)
    loaded = argtypes.system_file("assign", args.config, console)
    if loaded is None:
        return 2
    system, estimator = loaded
    url = system.links.control
    if not url or any_port(url):
        print(f"mi20 assign: {args.config}: links.control: {url or 'empty'} does not say "
              "where the estimator answers (give the port the running system bound)",
              file=sys.stderr)
        return 2
    try:
        message = (Reidentify(swap=tuple(args.swap)) if args.swap
                   else Reidentify(by_rule=True) if args.by_rule
                   else Reidentify(poses=_poses(args.set)))
    except ValueError as exc:
        print(f"mi20 assign: {exc}", file=sys.stderr)
        return 2
    problem = _off_field(message.poses, estimator)
    if problem is not None:
        print(f"mi20 assign: {problem}", file=sys.stderr)
        return 2
    try:
        answer = asyncio.run(_ask(system, url, message))
    except TimeoutError:
        print(f"mi20 assign: no answer from the estimator at {url} within {TIMEOUT:g} s: "
              "is it running?", file=sys.stderr)
        return 1
    except (ProtocolError, zmq.ZMQError) as exc:
        print(f"mi20 assign: {url}: {exc}", file=sys.stderr)
        return 1
    if isinstance(answer, Reidentified):
        print(f"mi20 assign: {answer.detail} (as of frame {answer.frame_number})")
        return 0
    if isinstance(answer, Error):
        print(f"mi20 assign: the estimator refused: {answer.detail}", file=sys.stderr)
        return 1
    print(f"mi20 assign: the estimator answered {type(answer).__name__}, not a "
          "re-identification", file=sys.stderr)
    return 1


async def _ask(system, url: str, message: Reidentify):
    context = zmq.asyncio.Context()
    try:
        if system.security.keys:
            secure(context, Keyring.load(Path(system.security.keys), OBSERVER,
                                         system.links.by_key()))
        return await request(context, url, message, TIMEOUT)
    finally:
        context.destroy(linger=0)
