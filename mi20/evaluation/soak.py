"""The soak's goals and how a run is judged against them: memory growth, frames lost, and a
steady latency. The run itself is a live system (``mi20.services.system.soak``)."""

from __future__ import annotations

import math
from collections.abc import Sequence

#: The goals of a 30-minute soak: memory growth below this (MB/h), no frame lost, and the
#: p99 steady: no window's above this multiple of the first window's.
GROWTH_GOAL = 10.0
STEADY_GOAL = 2.0
#: Memory growth is fitted after this share of the run (allocators and caches warm up).
WARM_UP = 0.2


def steadiness(p99_ms: Sequence[float]) -> float:
    """The worst window's p99 over the first window's (1: steady; inf: nothing to compare).

    Parameters
    ----------
    p99_ms : sequence of float
        Each window's p99 latency (ms), in order; windows without one (NaN) are skipped.
    """
    p99 = [value for value in p99_ms if math.isfinite(value)]
    return max(p99) / p99[0] if p99 and p99[0] > 0 else math.inf


def misses(growth_mb_per_h: float, lost: int, camera_frames: int,
           steady: float) -> list[str]:
    """The goals a soak missed, each said in a few words (empty: all met).

    Parameters
    ----------
    growth_mb_per_h : float
        Resident memory growth fitted after the warm-up (MB/h).
    lost, camera_frames : int
        Camera frames the estimator never answered, of all sent.
    steady : float
        ``steadiness`` of the run's windows.
    """
    out = []
    if not growth_mb_per_h < GROWTH_GOAL:
        out.append(f"memory grew {growth_mb_per_h:.1f} MB/h (goal < {GROWTH_GOAL:g})")
    if lost:
        out.append(f"{lost} of {camera_frames} frames lost (goal 0)")
    if not steady <= STEADY_GOAL:
        out.append(f"p99 rose to {steady:.1f}x the first window's (goal <= {STEADY_GOAL:g}x)")
    return out
