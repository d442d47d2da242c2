"""The shape every evaluation has: its jobs, one job's run, the summary of all, the verdict.

An evaluation is an object holding its options (configuration, seeds, runs), so that
``run(job)`` has one signature for all of them and a shell can drive any evaluation the
same way: one job at a time, in order or on a pool of processes, with a progress bar.
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol, TypeVar, runtime_checkable

Job = TypeVar("Job")
Result = TypeVar("Result")
Summary = TypeVar("Summary")


@dataclass(frozen=True, slots=True)
class Verdict:
    """Whether an evaluation met its goal, the finding that says so, and each breach.

    Attributes
    ----------
    met : bool
        The goal was met (the paper's evaluation: its criterion holds).
    finding : str
        A plain sentence on the figures the goal was judged on.
    breaches : tuple of str
        Each way the goal was broken, where there can be several (the paper's criterion).
    """

    met: bool
    finding: str
    breaches: tuple[str, ...] = ()


@runtime_checkable
class Evaluation(Protocol[Job, Result, Summary]):
    """Running, summarising and judging one evaluation, each pure and testable alone."""

    def jobs(self) -> Sequence[Job]:
        """The runs to make, in the order their results are summarised."""
        ...

    def run(self, job: Job) -> Result:
        """One job's run, independent of every other (it may run in another process)."""
        ...

    def summarise(self, results: Sequence[Result]) -> Summary:
        """The figures of all the runs: ``results`` one per job, in the order of ``jobs()``
        (a shell running the jobs on a pool puts them back in that order)."""
        ...

    def judge(self, summary: Summary) -> Verdict:
        """Whether the figures meet the evaluation's goal."""
        ...


def run_all(evaluation: Evaluation[Job, Result, Summary]) -> tuple[Summary, Verdict]:
    """Every job of ``evaluation`` in order, summarised and judged (no progress, one process).

    Parameters
    ----------
    evaluation : Evaluation
        What to run.

    Returns
    -------
    summary
        ``evaluation.summarise`` of all its runs.
    verdict : Verdict
        ``evaluation.judge`` of that summary.
    """
    summary = evaluation.summarise([evaluation.run(job) for job in evaluation.jobs()])
    return summary, evaluation.judge(summary)


def median(values: Sequence[float]) -> float:
    """The median, or nan for none."""
    return float(statistics.median(values)) if values else math.nan


@dataclass(frozen=True, slots=True)
class Together:
    """Two evaluations run as one (``mi20 eval --suite all``: the paper's and the ball's):
    the first's jobs then the second's, each result summarised and judged by its own."""

    first: Evaluation
    second: Evaluation

    def jobs(self) -> list[tuple[int, object]]:
        """Each evaluation's jobs, tagged 0 or 1."""
        return ([(0, job) for job in self.first.jobs()]
                + [(1, job) for job in self.second.jobs()])

    def run(self, job: tuple[int, object]) -> object:
        """The job's run by the evaluation it came from."""
        which, inner = job
        return (self.first, self.second)[which].run(inner)

    def summarise(self, results: Sequence[object]) -> tuple[object, object]:
        """Each evaluation's summary of its own results."""
        n = len(self.first.jobs())
        return self.first.summarise(results[:n]), self.second.summarise(results[n:])

    def judge(self, summary: tuple[object, object]) -> Verdict:
        """Met if both are; their breaches one after the other."""
        one, two = self.first.judge(summary[0]), self.second.judge(summary[1])
        if one.met and two.met:
            return Verdict(True, f"{one.finding} {two.finding}")
        findings = " ".join(v.finding for v in (one, two) if not v.met)
        return Verdict(False, findings, one.breaches + two.breaches)
