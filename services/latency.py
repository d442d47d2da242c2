"""Per-stage pipeline latency: how long after the vision receiver took a frame in each
stage had its answer out, from the ``t_received`` stamp the frame's messages carry."""

from __future__ import annotations

import time
from collections import deque

import numpy as np

#: The stages in pipeline order, as the status shows them.
STAGES = ("vision", "estimator", "decision", "rf")


class StageLatency:
    """A rolling window of one stage's latencies (s) since the frame was received."""

    def __init__(self, window: int = 600) -> None:
        self.samples: deque[float] = deque(maxlen=window)

    def mark(self, t_received: float | None) -> None:
        """The stage's output for the frame stamped ``t_received`` has just gone out."""
        if t_received is not None:
            self.samples.append(time.time() - t_received)

    def percentiles(self) -> tuple[float, float] | None:
        """p50 and p99 (s) over the window, or None before the first sample."""
        if not self.samples:
            return None
        p50, p99 = np.percentile(np.fromiter(self.samples, float), (50, 99))
        return float(p50), float(p99)


def in_ms(figures: tuple[float, float] | None) -> str:
    """p50/p99 (s) in milliseconds, '-' when there are none."""
    return "-" if figures is None else f"{1000 * figures[0]:.2f}/{1000 * figures[1]:.2f}"


def describe(stages: dict[str, StageLatency]) -> str:
    """One line for the status: each stage's p50/p99 in milliseconds."""
    parts = [f"{name} {in_ms(stages[name].percentiles()) if name in stages else '-'}"
             for name in STAGES]
    return "ms since vision receipt, p50/p99: " + ", ".join(parts)
