"""The criterion the paper's evaluation is held to: the correction never hurts
(docs/notes/evaluation.md, "The criterion").
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING

from mi20.collision.correction import CollisionMode
from mi20.estimator.gating import GatingMethod
from mi20.evaluation import published as paper
from mi20.sim.scenarios import SCENARIOS

if TYPE_CHECKING:  # paper.py judges by this module: Row is only a type here
    from mi20.evaluation.paper import Row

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
