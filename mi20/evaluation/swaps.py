"""ID swaps against the truth: the one test the evaluation, the demo and the status share."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

from mi20.geometry import Pose


def swapped_ids(truth: Mapping[int, Pose], estimate: Mapping[int, Pose]) -> set[int]:
    """IDs whose estimate lies nearer another robot's true position than its own.

    Parameters
    ----------
    truth : mapping of int to Pose
        The true poses by robot id.
    estimate : mapping of int to Pose
        The estimated poses by robot id.

    Returns
    -------
    set of int
        The swapped ids. An id with no true robot counts as swapped (the nearest true robot
        is always another's); with no truth at all nothing is judged.
    """
    if not truth:
        return set()
    points = truth_points(truth)
    return {robot_id for robot_id, est in estimate.items()
            if nearest(points, est.x, est.y) != robot_id}


def truth_points(truth: Mapping[int, Pose]) -> list[tuple[int, float, float]]:
    """Each true robot's (id, x, y), in the order of ``truth``: what ``nearest`` searches
    (made once per frame where several estimates are judged against the same truth)."""
    return [(i, p.x, p.y) for i, p in truth.items()]


def nearest(points: list[tuple[int, float, float]], x: float, y: float) -> int:
    """The id of the true robot nearest (x, y), the first of ``points`` on a tie (as
    ``min(points, key=distance)``, without a call per pair: it runs on every world state of
    a live system, ``mi20.services.system.observer``). ``points`` must not be empty."""
    hypot = math.hypot
    best_id, tx, ty = points[0]
    best = hypot(tx - x, ty - y)
    for i, tx, ty in points[1:]:
        distance = hypot(tx - x, ty - y)
        if distance < best:
            best_id, best = i, distance
    return best_id


@dataclass(slots=True)
class SwapCounter:
    """Counts ID swaps frame by frame as they begin: an id judged swapped counts once, and
    again only after it has held its robot in between."""

    swaps: int = 0
    swapped: set[int] = field(default_factory=set)  # the ids swapped in the latest frame

    def update(self, truth: Mapping[int, Pose], estimate: Mapping[int, Pose]) -> set[int]:
        """Judge one frame; the ids swapped in it."""
        swapped = swapped_ids(truth, estimate)
        self.swaps += len(swapped - self.swapped)
        self.swapped = swapped
        return swapped
