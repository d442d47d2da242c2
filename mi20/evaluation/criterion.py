"""The criteria the evaluations are held to: the paper's, the correction never hurts
(docs/notes/evaluation.md, "The criterion"), and the ball's (issue 21 section 5,
docs/evaluation.md, "The ball suite").
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING

from mi20.collision.correction import CollisionMode
from mi20.estimator.gating import GatingMethod
from mi20.evaluation import published as paper
from mi20.sim.scenarios import SCENARIOS

if TYPE_CHECKING:  # paper.py and ball.py judge by this module: their rows are only types
    from mi20.evaluation.ball import BallRow
    from mi20.evaluation.paper import Row
    from mi20.evaluation.peer import PeerRow

FULL, OFF = CollisionMode.FULL, CollisionMode.OFF
NEAREST, GLOBAL = GatingMethod.NEAREST, GatingMethod.GLOBAL


@dataclass(frozen=True, slots=True)
class Breach:
    """A scenario that breaks a rule, and how."""

    scenario: str
    rule: str
    detail: str

    def __str__(self) -> str:
        return f"{self.scenario}: {self.rule}: {self.detail}"


def judge(rows: Iterable[Row]) -> list[Breach]:
    """Every breach of the criterion in these results (nothing if it holds).

    Parameters
    ----------
    rows : iterable of Row
        The paper evaluation's rows: per scenario and variant, over all its runs.

    Returns
    -------
    list of Breach
        In scenario order, then rule by rule.
    """
    by = {(r.scenario, r.mode, r.gating): r for r in rows}
    breaches = []
    for scenario in dict.fromkeys(s for s, _, _ in by):
        def row(mode, gating, scenario=scenario) -> Row | None:
            return by.get((scenario, mode, gating))

        best = row(FULL, GLOBAL)
        if best is not None and best.runs_with_swap:
            breaches.append(Breach(scenario, "full correction with global gating swaps",
                                   f"in {best.runs_with_swap} of {best.runs} runs"))
        for gating in GatingMethod:
            full, off = row(FULL, gating), row(OFF, gating)
            if full is not None and off is not None and full.runs_with_swap > off.runs_with_swap:
                breaches.append(Breach(
                    scenario, f"the correction hurts ({gating} gating)",
                    f"full swaps in {full.runs_with_swap} runs, off in {off.runs_with_swap}"))
        if scenario in paper.SWAPS_IN_50_RUNS:
            breaches += _paper_results(scenario, row)
        elif scenario in SCENARIOS and SCENARIOS[scenario].hard:
            off = row(OFF, NEAREST)
            if off is not None and not off.runs_with_swap:
                breaches.append(Breach(scenario, "not hard",
                                       f"off with nearest gating swaps in none of {off.runs}"))
    return breaches


def _paper_results(scenario: str,
                   row: Callable[[CollisionMode, GatingMethod], Row | None]) -> list[Breach]:
    """The paper's scenarios keep the paper's results: Table I's shape and its MC errors."""
    out = []
    full, off = row(FULL, NEAREST), row(OFF, NEAREST)
    for gating in GatingMethod:
        r = row(FULL, gating)
        if r is not None and r.swaps:
            out.append(Breach(scenario, f"full correction swaps ({gating} gating)",
                              f"{r.swaps} swaps in {r.runs} runs; the paper had none"))
    if off is not None and not off.runs_with_swap:
        out.append(Breach(scenario, "Table I's shape",
                          "without correction no run swaps: the scenario is not the paper's"))
    if full is not None:
        reference = paper.POSITIONAL_ERRORS_CM[scenario]
        for key, spread in (("avg_mc", full.avg_mc_cm), ("peak_mc", full.peak_mc_cm)):
            limit = reference[key][0]
            if not spread.mean < limit:
                out.append(Breach(scenario, f"{key.replace('_', ' ')} above the paper's",
                                  f"{spread.mean:.3f} cm against {limit:.3f} cm"))
    return out


#: Over all scenarios together, mi20's ID switches (full correction, global gating) at most
#: this share of the peer's (issue 22 section 5).
PEER_SHARE = 1 / 10


def judge_peer(rows: Iterable[Row], peer_rows: Iterable[PeerRow]) -> list[Breach]:
    """Every breach of mi20 against a standard tracker on the same runs: the own robots' ID
    switches (CLEAR-MOT) with full correction and global gating no more than the peer's in
    any scenario, and at most ``PEER_SHARE`` of the peer's over all scenarios together.

    Parameters
    ----------
    rows : iterable of Row
        The paper evaluation's rows.
    peer_rows : iterable of PeerRow
        The peer's rows of the same runs.

    Returns
    -------
    list of Breach
        In the peer's scenario order; the total last (scenario "all"). A scenario without
        both figures is not judged.
    """
    ours = {r.scenario: r.mot_own for r in rows if (r.mode, r.gating) == (FULL, GLOBAL)}
    breaches, mine, theirs = [], 0, 0
    for peer in peer_rows:
        own = ours.get(peer.scenario)
        if own is None or peer.mot_own is None:
            continue
        mine, theirs = mine + own.switches, theirs + peer.mot_own.switches
        if own.switches > peer.mot_own.switches:
            breaches.append(Breach(peer.scenario, f"more ID switches than {peer.peer}",
                                   f"{own.switches} against {peer.mot_own.switches}"))
    if mine > theirs * PEER_SHARE:
        breaches.append(Breach("all", "ID switches above a tenth of the peer's",
                               f"{mine} against {theirs}"))
    return breaches


#: While the ball is occluded: its p95 position error at most this (mm) ...
OCCLUDED_P95_MM = 20.0
#: ... and at most this share of the reference's.
OCCLUDED_SHARE = 1 / 3
#: After a ball-robot contact: p95 velocity and one-frame-ahead errors at most this share
#: of the reference's.
CONTACT_SHARE = 1 / 2
#: Kicks: recall (within 2 frames) and precision at least this.
KICK_SHARE = 0.95


def judge_ball(rows: Iterable[BallRow]) -> list[Breach]:
    """Every breach of the ball's criterion in these results (nothing if it holds): on the
    ``-mm`` scenarios, the occluded, after-contact and kick rules, mi20's row against the
    reference's of the same runs; on every ball scenario, no run with a swapped id.

    Parameters
    ----------
    rows : iterable of BallRow
        The ball evaluation's rows: per scenario, mi20's and the reference's.

    Returns
    -------
    list of Breach
        In scenario order, then rule by rule. A measure with no frame (no contact, no
        occlusion, no kick in the scenario's runs) is not judged.
    """
    by = {(r.scenario, r.variant): r for r in rows}
    breaches = []
    for scenario in dict.fromkeys(s for s, _ in by):
        ours, ref = by.get((scenario, "mi20")), by.get((scenario, "reference"))
        if ours is None:
            continue
        if ours.runs_with_swap:
            breaches.append(Breach(scenario, "an id swaps",
                                   f"in {ours.runs_with_swap} of {ours.runs} runs"))
        if not scenario.endswith("-mm") or ref is None:
            continue
        breaches += _ball_rules(scenario, ours, ref)
    return breaches


def _ball_rules(scenario: str, ours: BallRow, ref: BallRow) -> list[Breach]:
    """The rules of section 5 on one -mm scenario's rows."""
    out = []

    def at_most(rule: str, value: float, limit: float, unit: str) -> None:
        if not value <= limit:  # nan breaks it too
            out.append(Breach(scenario, rule, f"{value:.1f} {unit} against {limit:.1f}"))

    if ours.occluded_frames:
        at_most("p95 error while occluded above 20 mm", ours.occluded_p95_mm,
                OCCLUDED_P95_MM, "mm")
        at_most("p95 error while occluded above a third of the reference's",
                ours.occluded_p95_mm, ref.occluded_p95_mm * OCCLUDED_SHARE, "mm")
    if ours.contact_frames:
        at_most("p95 velocity error after contact above half the reference's",
                ours.contact_velocity_p95_mm_s, ref.contact_velocity_p95_mm_s * CONTACT_SHARE,
                "mm/s")
        at_most("p95 one-frame-ahead error after contact above half the reference's",
                ours.contact_ahead_p95_mm, ref.contact_ahead_p95_mm * CONTACT_SHARE, "mm")
    if ours.kicks:
        for rule, share in (("kick recall within 2 frames", ours.kick_recall_2),
                            ("kick precision", ours.kick_precision)):
            if not share >= KICK_SHARE:
                out.append(Breach(scenario, f"{rule} below 95 %",
                                  f"{100 * share:.0f} % of {ours.kicks} kicks"
                                  if not math.isnan(share) else "no kick reported"))
    if ours.runs_with_false_kick:
        out.append(Breach(scenario, "a kick reported in a run without one",
                          f"in {ours.runs_with_false_kick} of {ours.runs} runs"))
    return out
