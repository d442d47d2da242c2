"""The soak's goals and how a run is judged against them: memory growth, frames lost, and a
steady latency. A goal is judged only where the run can tell: memory after a warm-up and
over long enough a stretch, the latency's steadiness over long enough windows; otherwise it
is "not judged", with the reason. The run itself is a live system
(``mi20.services.system.soak``)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

#: The goals of a 30-minute soak: memory growth below this (MB/h), no frame lost, and the
#: p99 steady: no window's above this multiple of the first window's.
GROWTH_GOAL = 10.0
STEADY_GOAL = 2.0
#: Memory is judged after this warm-up (s): the allocator's arenas, the interpreter's and
#: the libraries' caches and the latency windows fill first.
WARM_UP = 300.0
#: ... and over at least this long after it (s): a resident size that jitters by a megabyte
#: or so reads as at most 6 MB/h over ten minutes, under the goal.
MIN_JUDGED = 600.0
#: The latency's steadiness is judged over windows at least this long (s), two or more: the
#: p99 of a few seconds on a shared machine says more about the machine than the system.
MIN_WINDOW = 60.0


@dataclass(frozen=True, slots=True)
class Judgement:
    """One goal's verdict: ``met`` True or False, or None when the run could not judge it;
    ``said`` puts it in a few words (the figure and the goal, or why it was not judged)."""

    goal: str
    met: bool | None
    said: str


def steadiness(p99_ms: Sequence[float]) -> float:
    """The worst window's p99 over the first window's (1: steady; inf: nothing to compare).

    Parameters
    ----------
    p99_ms : sequence of float
        Each window's p99 latency (ms), in order; windows without one (NaN) are skipped.
    """
    p99 = [value for value in p99_ms if math.isfinite(value)]
    return max(p99) / p99[0] if p99 and p99[0] > 0 else math.inf


def memory_growth(samples: Sequence[tuple[float, float]]) -> tuple[float, float]:
    """The resident memory's growth (MB/h): the least-squares slope of the samples taken
    after ``WARM_UP``, and the seconds they span (NaN and 0 with fewer than two).

    Parameters
    ----------
    samples : sequence of (float, float)
        (seconds since the start, resident MB), in order.
    """
    after = np.array([(t, mb) for t, mb in samples if t >= WARM_UP], dtype=float)
    if len(after) < 2 or np.ptp(after[:, 0]) <= 0:
        return math.nan, 0.0
    slope = np.polyfit(after[:, 0], after[:, 1], 1)[0]
    return float(slope * 3600.0), float(np.ptp(after[:, 0]))


def judge_memory(samples: Sequence[tuple[float, float]]) -> Judgement:
    """Memory growth against ``GROWTH_GOAL``, judged only over ``MIN_JUDGED`` seconds or
    more after the ``WARM_UP``."""
    growth, span = memory_growth(samples)
    if span < MIN_JUDGED:
        ran = samples[-1][0] if samples else 0.0
        return Judgement("memory", None, (
            f"memory not judged: {span:.0f} s of samples after the {WARM_UP:.0f} s warm-up "
            f"({ran:.0f} s run), at least {MIN_JUDGED:.0f} s needed"))
    met = growth < GROWTH_GOAL
    shown = round(growth, 1) + 0.0  # no "-0.0"
    return Judgement("memory", met, f"memory grew {shown:+.1f} MB/h over {span / 60:.0f} min "
                                    f"after the warm-up (goal < {GROWTH_GOAL:g})")


def judge_lost(lost: int, camera_frames: int) -> Judgement:
    """Camera frames the estimator never answered, of all sent: none is the goal."""
    return Judgement("frames lost", lost == 0,
                     f"{lost} of {camera_frames} frames lost (goal 0)")


def judge_steadiness(windows: Sequence[tuple[float, float]]) -> Judgement:
    """The p99 of the windows at least ``MIN_WINDOW`` long against the first's, judged
    when there are two or more.

    Parameters
    ----------
    windows : sequence of (float, float)
        Each window's length (s) and p99 latency (ms), in order.
    """
    p99 = [value for length, value in windows if length >= MIN_WINDOW]
    if len(p99) < 2:
        return Judgement("latency", None, (
            f"p99 steadiness not judged: {len(p99)} window(s) of at least {MIN_WINDOW:g} s, "
            "two needed"))
    steady = steadiness(p99)
    return Judgement("latency", steady <= STEADY_GOAL,
                     f"p99 at most {steady:.2f}x the first window's "
                     f"(goal <= {STEADY_GOAL:g}x)")


def verdict(judgements: Sequence[Judgement]) -> str:
    """FAIL if a goal was missed, else PASS if every goal was judged, else NOT JUDGED."""
    if any(j.met is False for j in judgements):
        return "FAIL"
    return "PASS" if all(j.met for j in judgements) else "NOT JUDGED"
