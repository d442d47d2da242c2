"""Identification by wiggle, closed loop on the simulated field: robots in doubt turn in place
and the swap detector puts crossed ids right (docs/notes/evaluation.md, "Identification by
wiggle")."""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence
from dataclasses import asdict, dataclass, replace

import numpy as np

from mi20.estimator.settings import EstimatorConfig
from mi20.evaluation.base import Verdict, median
from mi20.evaluation.swaps import swapped_ids
from mi20.field import Field
from mi20.geometry import Pose
from mi20.runtime.autoreid import AutoReidConfig
from mi20.runtime.session import Session
from mi20.sim.camera import Camera, CameraFrame
from mi20.sim.game import kick_off
from mi20.sim.physics import SimField, Team
from mi20.sim.worlds import MISMATCHED
from mi20.team.decision import Decision, DecisionConfig
from mi20.team.wiggle import WiggleConfig
from mi20.world import VisionFrame, WorldState

#: Robots 1 and 2 on each other's spots from the start; lifted and put back crossed; nothing
#: wrong (docs/notes/evaluation.md, "Identification by wiggle").
CASES = ("crossed-at-start", "swapped-while-lost", "no-swap")
ROBOTS = 4
SECONDS = 8.0
#: The lifted robots: unseen from ``LIFTED[0]`` s to ``LIFTED[1]`` s, put back halfway.
LIFTED = (4.5, 5.5)  # after the start's wiggles (4 robots, 1 s each)
CROSSED = (1, 2)
#: The goal: with the wiggle, crossed ids put right within this long (s) of the first crossed
#: robot's wiggle in every run, and no false re-identification in any.
QUICK_REPAIR = 1.0


@dataclass(frozen=True, slots=True)
class WiggleRun:
    """One run. ``crossed``: the ids were crossed when the doubt arose (the start, or the
    lifted robots seen again); ``repaired_after`` (s from then) the first frame every id was
    on its robot again, None if never; ``after_motion`` (s) the same from when the first
    of the two crossed robots began its wiggle (None without one); ``crossed_at_end``: ids
    still crossed at the end; ``false``: re-identifications that crossed ids that were
    right."""

    case: str
    seed: int
    wiggle: bool
    crossed: bool
    repaired_after: float | None
    after_motion: float | None
    crossed_at_end: bool
    false: int


def _first_wiggle(decision: Decision, doubt_at: float | None) -> float | None:
    """When the first of the crossed robots began a wiggle after the doubt arose, if one did."""
    return next((t for i, t in (decision.wiggle.began if decision.wiggle else ())
                 if i in CROSSED and doubt_at is not None and t >= doubt_at), None)


def _unseen(shot: CameraFrame, hidden: tuple[int, ...]) -> VisionFrame:
    """The frame without the detections of the robots off the field."""
    kept = [k for k, i in enumerate(shot.own_ids) if i not in hidden]
    return replace(shot.frame, own=tuple(shot.frame.own[k] for k in kept))


def _field(case: str, seed: int) -> tuple[dict[int, Pose], SimField, Camera]:
    """Where the estimator believes each robot starts, the field with the robots placed as
    ``case`` has them (crossed or not), and its camera; physics and camera drawn from ``seed``."""
    field_ = Field.named("5x5")
    spots = kick_off(ROBOTS, field_, -1.0)
    placed = dict(spots)
    if case == "crossed-at-start":
        placed[CROSSED[0]], placed[CROSSED[1]] = spots[CROSSED[1]], spots[CROSSED[0]]
    world = MISMATCHED.draw(np.random.default_rng([seed, 29]), [(Team.OWN, i) for i in spots])
    sim = SimField(field_, placed, robots=world.robots)
    return spots, sim, Camera(world.camera, np.random.default_rng([seed, 31]))


def _put_back_crossed(sim: SimField) -> None:
    """The lifted robots put back on each other's spots."""
    truth = {r.id: r.pose for r in sim.robots() if r.team is Team.OWN}
    sim.place(Team.OWN, CROSSED[0], truth[CROSSED[1]])
    sim.place(Team.OWN, CROSSED[1], truth[CROSSED[0]])


def _drive(decision: Decision, session: Session, sim: SimField, state: WorldState,
           delivered_at: float) -> None:
    """The decision's wheels for ``state``, told to the session and sent to the field."""
    wheels = decision.wheels(state)
    session.command(state.timestamp, tuple((i, w.left, w.right)
                                           for i, w in sorted(wheels.items())), delivered_at)
    for robot_id, w in wheels.items():
        sim.command(Team.OWN, robot_id, w.left, w.right)


def run(case: str, seed: int, wiggle: bool = True, base: EstimatorConfig | None = None,
        settings: WiggleConfig | None = None) -> WiggleRun:
    """One closed-loop run of ``case``, with or without the wiggle.

    Parameters
    ----------
    case : str
        One of ``CASES``.
    seed : int
        Seeds the robots' physics and the camera.
    wiggle : bool
        Whether the decision asks robots in doubt for a turn in place.
    base : EstimatorConfig, optional
        The estimator's configuration (default: built-in).
    settings : WiggleConfig, optional
        The wiggle's settings (default: built-in).

    Returns
    -------
    WiggleRun
    """
    if case not in CASES:
        raise ValueError(f"unknown case {case!r}: one of {', '.join(CASES)}")
    config = base or EstimatorConfig()
    spots, sim, camera = _field(case, seed)
    session = Session(config, dict(spots), autoreid=AutoReidConfig(enabled=True))
    decision = Decision(DecisionConfig("hold", wiggle=wiggle), config.robot.wheel_base,
                        wiggle=settings)
    pending: deque[CameraFrame] = deque()
    doubt_at = 0.0 if case == "crossed-at-start" else None
    crossed = repaired_at = None
    false, lifted, wrong = 0, False, set()
    while sim.time < SECONDS:
        if case == "swapped-while-lost" and not lifted and sim.time >= sum(LIFTED) / 2:
            lifted = True
            _put_back_crossed(sim)
        shot = camera.capture(sim)
        if shot is not None:
            pending.append(shot)
        while pending and pending[0].delivered_at <= sim.time + 1e-9:
            shot = pending.popleft()
            hidden = (CROSSED if case == "swapped-while-lost"
                      and LIFTED[0] <= shot.frame.timestamp < LIFTED[1] else ())
            swaps_before = session.auto_swaps
            state = session.track(_unseen(shot, hidden), shot.delivered_at)
            if state is None:
                continue
            true = {r.id: r.pose for r in shot.robots if r.team is Team.OWN}
            wrong = swapped_ids(true, {r.id: r.pose for r in state.own}) if not hidden \
                else set()
            if doubt_at is None and case == "swapped-while-lost" and \
                    shot.frame.timestamp >= LIFTED[1]:
                doubt_at = shot.frame.timestamp
            if doubt_at is not None and crossed is None:
                crossed = bool(wrong)
            if crossed and repaired_at is None and not wrong:
                repaired_at = shot.frame.timestamp
            if session.auto_swaps > swaps_before and \
                    not set(session.last_auto_swap) <= wrong:  # it crossed right ids
                false += 1
            _drive(decision, session, sim, state, shot.delivered_at)
        sim.advance(camera.period)
    motion_at = _first_wiggle(decision, doubt_at)
    return WiggleRun(case, seed, wiggle, bool(crossed),
                     None if repaired_at is None else repaired_at - doubt_at,
                     None if repaired_at is None or motion_at is None
                     else repaired_at - motion_at, bool(wrong), false)


@dataclass(frozen=True, slots=True)
class WiggleRow:
    """One case, with or without the wiggle, over its runs (times in s)."""

    case: str
    wiggle: bool
    runs: int
    crossed: int  # runs with the ids crossed when the doubt arose
    repaired: int
    repair_median_s: float  # from the doubt
    repair_max_s: float
    after_wiggle_median_s: float  # from the first crossed robot's wiggle
    after_wiggle_max_s: float
    within_1s: int  # repaired within ``QUICK_REPAIR`` of that wiggle
    crossed_at_end: int
    false: int


@dataclass(frozen=True, slots=True)
class WiggleSummary:
    """A row per case and wiggle, in the order of the runs."""

    rows: tuple[WiggleRow, ...]

    def as_dict(self) -> dict:
        """The summary as wiggle.json has it."""
        return {"rows": [asdict(r) for r in self.rows]}


@dataclass(frozen=True, slots=True)
class WiggleEvaluation:
    """``runs`` seeds, from ``seed`` on, of every case with the wiggle and without.

    Attributes
    ----------
    config : EstimatorConfig
        The estimator's configuration.
    runs : int
        Runs per case and wiggle.
    seed : int
        The first run's seed; the others follow it.
    """

    config: EstimatorConfig
    runs: int
    seed: int = 0

    def jobs(self) -> list[tuple[str, bool, int]]:
        """(case, wiggle, seed) for every run: case by case, with the wiggle first."""
        return [(case, wiggle, self.seed + k) for case in CASES
                for wiggle in (True, False) for k in range(self.runs)]

    def run(self, job: tuple[str, bool, int]) -> WiggleRun:
        """One closed-loop run (module-level ``run``)."""
        case, wiggle, seed = job
        return run(case, seed, wiggle, self.config)

    def summarise(self, results: Sequence[WiggleRun]) -> WiggleSummary:
        """A row per (case, wiggle), in the order the results come in."""
        groups: dict[tuple[str, bool], list[WiggleRun]] = {}
        for r in results:
            groups.setdefault((r.case, r.wiggle), []).append(r)
        return WiggleSummary(tuple(_row(case, wiggle, found)
                                   for (case, wiggle), found in groups.items()))

    def judge(self, summary: WiggleSummary) -> Verdict:
        """Met if, with the wiggle, every crossed run was repaired within ``QUICK_REPAIR`` of
        the wiggle, and no run re-identified falsely."""
        wiggled = [r for r in summary.rows if r.wiggle]
        crossed = sum(r.crossed for r in wiggled)
        quick = sum(r.within_1s for r in wiggled)
        false = sum(r.false for r in summary.rows)
        return Verdict(quick == crossed and false == 0,
                       f"with the wiggle, crossed ids repaired within {QUICK_REPAIR:g} s of the "
                       f"first crossed robot's wiggle in {quick} of {crossed} runs; {false} "
                       "false re-identifications in all runs")


def _row(case: str, wiggle: bool, found: list[WiggleRun]) -> WiggleRow:
    """One (case, wiggle)'s row from its runs."""
    crossed = [r for r in found if r.crossed]
    repairs = [r.repaired_after for r in crossed if r.repaired_after is not None]
    moved = [r.after_motion for r in crossed if r.after_motion is not None]
    return WiggleRow(case, wiggle, len(found), len(crossed), len(repairs),
                     median(repairs), max(repairs) if repairs else math.nan,
                     median(moved), max(moved) if moved else math.nan,
                     sum(1 for t in moved if t <= QUICK_REPAIR),
                     sum(r.crossed_at_end for r in found), sum(r.false for r in found))
