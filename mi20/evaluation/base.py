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
