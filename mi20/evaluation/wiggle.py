"""Identification by wiggle, closed loop on the simulated field: the decision module (policy
``hold``, robots standing still) asks robots in doubt for a turn in place (``mi20.team.wiggle``)
and the swap detector (``mi20.runtime.autoreid``) puts crossed ids right. Each run draws its robots'
physics and camera from the mismatched world's wide ranges, not the estimator's model.

Cases: ``crossed-at-start`` (robots 1 and 2 put on each other's start spots);
``swapped-while-lost`` (robots 1 and 2 lifted off the field for a second and put back on
each other's spots, as after a referee's call: the estimator loses them and finds them
crossed); ``no-swap`` (nothing wrong: any re-identification is a false one)."""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, replace

import numpy as np

from mi20.estimator.settings import EstimatorConfig
from mi20.evaluation.swaps import swapped_ids
from mi20.field import Field
from mi20.runtime.autoreid import AutoReidSettings
from mi20.runtime.session import Session
from mi20.sim.camera import Camera, CameraFrame
from mi20.sim.game import kick_off
from mi20.sim.physics import SimField, Team
from mi20.sim.worlds import MISMATCHED
from mi20.team.decision import Decision, DecisionConfig
from mi20.team.wiggle import WiggleSettings
from mi20.world import VisionFrame

CASES = ("crossed-at-start", "swapped-while-lost", "no-swap")
ROBOTS = 4
SECONDS = 8.0
#: The lifted robots: unseen from ``LIFTED[0]`` s to ``LIFTED[1]`` s, put back halfway.
LIFTED = (4.5, 5.5)  # after the start's wiggles (4 robots, 1 s each)
CROSSED = (1, 2)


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


def _unseen(shot: CameraFrame, hidden: tuple[int, ...]) -> VisionFrame:
    """The frame without the detections of the robots off the field."""
    kept = [k for k, i in enumerate(shot.own_ids) if i not in hidden]
    return replace(shot.frame, own=tuple(shot.frame.own[k] for k in kept))


def run(case: str, seed: int, wiggle: bool = True, base: EstimatorConfig | None = None,
        settings: WiggleSettings | None = None) -> WiggleRun:
    """One closed-loop run of ``case`` (with or without the wiggle)."""
    if case not in CASES:
        raise ValueError(f"unknown case {case!r}: one of {', '.join(CASES)}")
    config = base or EstimatorConfig()
    field_ = Field.named("5x5")
    spots = kick_off(ROBOTS, field_, -1.0)  # where the estimator believes each robot starts
    placed = dict(spots)
    if case == "crossed-at-start":
        placed[CROSSED[0]], placed[CROSSED[1]] = spots[CROSSED[1]], spots[CROSSED[0]]
    world = MISMATCHED.draw(np.random.default_rng([seed, 29]), [(Team.OWN, i) for i in spots])
    sim = SimField(field_, placed, robots=world.robots)
    camera = Camera(world.camera, np.random.default_rng([seed, 31]))
    session = Session(config, dict(spots), autoreid=AutoReidSettings())
    decision = Decision(DecisionConfig("hold", wiggle=wiggle), config.robot.wheel_base,
                        wiggle=settings)
    pending: deque[CameraFrame] = deque()
    doubt_at = 0.0 if case == "crossed-at-start" else None
    crossed = repaired_at = None
    false, lifted, wrong = 0, False, set()
    while sim.time < SECONDS:
        if case == "swapped-while-lost" and not lifted and sim.time >= sum(LIFTED) / 2:
            lifted = True  # put back on each other's spots
            truth = {r.id: r.pose for r in sim.robots() if r.team is Team.OWN}
            sim.place(Team.OWN, CROSSED[0], truth[CROSSED[1]])
            sim.place(Team.OWN, CROSSED[1], truth[CROSSED[0]])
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
            wheels = decision.wheels(state)
            session.command(state.timestamp, tuple((i, w.left, w.right)
                                                   for i, w in sorted(wheels.items())),
                            shot.delivered_at)
            for robot_id, w in wheels.items():
                sim.command(Team.OWN, robot_id, w.left, w.right)
        sim.advance(camera.period)
    motion_at = next((t for i, t in (decision.wiggle.began if decision.wiggle else ())
                      if i in CROSSED and doubt_at is not None and t >= doubt_at), None)
    return WiggleRun(case, seed, wiggle, bool(crossed),
                     None if repaired_at is None else repaired_at - doubt_at,
                     None if repaired_at is None or motion_at is None
                     else repaired_at - motion_at, bool(wrong), false)
