"""Timing the estimator frame by frame on a recorded game, stage by stage: the work behind
``mi20 bench`` (the clock is passed in, as everywhere in the core)."""

from __future__ import annotations

import dataclasses
import gc
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from mi20.collision.correction import Solver
from mi20.estimator.filters import Backend
from mi20.estimator.loop import STAGES, Estimator
from mi20.estimator.motion import Control
from mi20.estimator.settings import EstimatorConfig
from mi20.sim.game import Game

#: The pipeline's targets (``mi20 bench --pipeline``): its p50 and p99 latency, camera frame
#: to radio frame, within these multiples of the no-work floor's, measured in the same run.
FLOOR_GOAL = 1.3
FLOOR_GOAL_P99 = 3.0
#: The estimator's targets (``mi20 bench``): p99 of a frame's total (ms), by case and by
#: whether a collision was corrected in the frame (issue 20, section 4).
ESTIMATOR_TARGETS: dict[tuple[str, bool], float] = {
    ("11v11", True): 1.0, ("5v5", False): 0.3, ("5v5", True): 0.5}


@dataclass(frozen=True, slots=True)
class Judged:
    """One target against its measured figure: ``passed`` if within ``limit`` (a figure
    not measured, NaN, does not pass)."""

    target: str  # what is measured, in words
    measured: float
    limit: float
    unit: str  # "ms" or "x floor"

    @property
    def passed(self) -> bool:
        return self.measured <= self.limit

    def line(self) -> str:
        """``PASS``/``FAIL``, the target and the figure measured, in one line."""
        measured = "not measured" if math.isnan(self.measured) else \
            f"{self.measured:.3g} {self.unit}"
        return (f"{'PASS' if self.passed else 'FAIL'} {self.target} <= {self.limit:g} "
                f"{self.unit}: {measured}")


def judge_estimator(rows: list[dict]) -> list[Judged]:
    """The estimator's rows (``time_estimator``) against ``ESTIMATOR_TARGETS``: each
    target's total p99."""
    out = []
    for (case, collisions), limit in ESTIMATOR_TARGETS.items():
        found = [r["p99_ms"] for r in rows if r["case"] == case and r["stage"] == "total"
                 and r["collisions"] == collisions]
        out.append(Judged(f"estimator {case} {'with' if collisions else 'without'} "
                          "collisions, p99", found[0] if found else math.nan, limit, "ms"))
    return out


def judge_pipeline(rows: list[dict]) -> list[Judged]:
    """The pipeline's rows (a mode's p50 and p99 over its floor's) against ``FLOOR_GOAL``
    and ``FLOOR_GOAL_P99``."""
    out = []
    for row in rows:
        for figure, limit in (("p50", FLOOR_GOAL), ("p99", FLOOR_GOAL_P99)):
            out.append(Judged(f"pipeline {row['mode']} {figure}", row[f"{figure}_x_floor"],
                              limit, "x floor"))
    return out


def reference(config: EstimatorConfig) -> EstimatorConfig:
    """What the estimator was before bounded islands and batched filters: filterpy's EKF per
    robot and the event-ordered solver with its old budget, the same in everything else."""
    return dataclasses.replace(
        config, filter=dataclasses.replace(config.filter, backend=Backend.FILTERPY),
        collision=dataclasses.replace(config.collision, solver=Solver.EVENTS,
                                      separation_passes=100))


#: Frames of the warm pass at least, and past the first corrected collision.
WARM_FRAMES = 30


def _untimed() -> int:
    """The warm pass's clock: it reads no time."""
    return 0


def _warm(game: Game, config: EstimatorConfig, controls: list[dict]) -> None:
    """Run the game's first frames untimed, past its first corrected collision: compiled code
    loads on a kernel's first call (hundreds of ms), which is start-up, not a frame's time."""
    estimator = Estimator(config, game.own_start)
    collided_at = None
    for k, (g, control) in enumerate(zip(game.frames, controls, strict=True)):
        result = estimator.process(g.frame, control, _untimed)
        if collided_at is None and (result.corrected.own_collided.any()
                                    or result.corrected.opponents_collided.any()):
            collided_at = k
        if k + 1 >= WARM_FRAMES and collided_at is not None and k >= collided_at + 1:
            return


def time_estimator(case: str, game: Game, config: EstimatorConfig, clock_ns: Callable[[], int],
                   runs: int = 1) -> list[dict]:
    """Stage timings (ms) of every frame of the game through ``Estimator.process``, split by
    whether a collision was corrected.

    Parameters
    ----------
    case : str
        The name the rows carry.
    game : Game
        The recorded game; the estimator is told its field.
    config : EstimatorConfig
        The estimator's configuration (its field replaced by the game's).
    clock_ns : callable
        A clock in ns, read around each stage.
    runs : int
        How often the game is timed, after an untimed warm pass over its first frames.

    Returns
    -------
    list of dict
        Per stage (and ``total``), without and with a corrected collision: the frames, and
        p50, p99 and ``max_ms`` of one set of times, each frame's fastest of the runs (a
        stall of the machine hits one run, a frame that is slow by itself all of them), and
        the p99 of the contacts (robots' and the ball's), and how many of the frames had
        a ball-robot contact.
    """
    config = dataclasses.replace(config, field=dataclasses.replace(
        config.field, length=game.field.length, width=game.field.width,
        goal_width=game.field.goal_width, goal_depth=game.field.goal_depth,
        corner=game.field.corner))
    wheel_base = config.robot.wheel_base
    controls = [{rid: Control.from_wheels(w.left, w.right, wheel_base)
                 for rid, w in g.wheels.items()} for g in game.frames]
    timings = []
    n = len(game.frames)
    _warm(game, config, controls)
    for _ in range(runs):
        estimator = Estimator(config, game.own_start)
        # Figures go into arrays made before the run: lists grown frame by frame would set off
        # the garbage collector inside timed frames (docs/notes/estimator.md, "Speed").
        run = np.zeros((n, len(STAGES) + 1), dtype=np.int64)
        collided, contacts = np.zeros(n, dtype=bool), np.zeros(n, dtype=np.int64)
        ball_touched = np.zeros(n, dtype=bool)
        gc.collect()
        for k, (g, control) in enumerate(zip(game.frames, controls, strict=True)):
            result = estimator.process(g.frame, control, clock_ns)
            stages = result.stage_ns
            run[k, :-1] = stages
            run[k, -1] = sum(stages)
            collided[k] = bool(result.corrected.own_collided.any()
                               or result.corrected.opponents_collided.any())
            contacts[k] = result.world.contacts
            ball_touched[k] = bool(estimator.ball_contacts)
        timings.append(run / 1e6)
    fast = np.minimum.reduce(timings)  # every figure of a row from these same times
    rows = []
    for with_collision in (False, True):
        mask = collided == with_collision
        if not mask.any():
            continue
        for k, stage in enumerate((*STAGES, "total")):
            column = fast[mask, k]
            rows.append({
                "case": case, "collisions": with_collision, "stage": stage,
                "frames": int(mask.sum()),
                "p50_ms": round(float(np.percentile(column, 50)), 4),
                "p99_ms": round(float(np.percentile(column, 99)), 4),
                "max_ms": round(float(column.max()), 4),
                "contacts_p99": round(float(np.percentile(contacts[mask], 99)), 1),
                "ball_contact_frames": int((ball_touched & mask).sum()),
            })
    return rows
