"""Who is who at the start: the rules that give own robots their ids before tracking
begins (the MI20 team's operator did it in the user interface)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from mi20.geometry import Pose

#: The start rules a system file may name (``[start] rule``).
RULES = ("layout", "poses", "left-to-right", "vision")


def line_up(own: Sequence[Pose], count: int) -> dict[int, Pose] | None:
    """A kick-off line-up's ids: 1 to ``count`` to the own robots from left to right.

    Parameters
    ----------
    own : sequence of Pose
        The own robots seen.
    count : int
        How many the line-up has.

    Returns
    -------
    dict of int to Pose, or None
        Ids by x, then y; None unless exactly ``count`` are seen, since a robot missing
        from the row would shift every id after it.
    """
    if len(own) != count:
        return None
    ordered = sorted(own, key=lambda pose: (pose.x, pose.y))
    return {k + 1: pose for k, pose in enumerate(ordered)}


def labelled(own: Sequence[Pose], ids: Sequence[int | None], count: int) -> dict[int, Pose] | None:
    """The ids a vision system gave, each labelled robot at its pose.

    Parameters
    ----------
    own : sequence of Pose
        The own robots seen.
    ids : sequence of int or None
        Each one's label (None: unlabelled).
    count : int
        How many robots must be labelled.

    Returns
    -------
    dict of int to Pose, or None
        None unless exactly ``count`` robots carry distinct ids (one unlabelled would
        start untracked).
    """
    poses = {i: pose for pose, i in zip(own, ids, strict=True) if i is not None}
    if len(poses) != count or len(own) != count:
        return None
    return poses


def on_spots(own: Sequence[Pose], spots: Mapping[int, Pose]) -> dict[int, Pose] | None:
    """Robots put back on their start spots, each id to a detection.

    Parameters
    ----------
    own : sequence of Pose
        The own robots seen.
    spots : mapping of int to Pose
        Each id's start spot.

    Returns
    -------
    dict of int to Pose, or None
        The assignment that makes the total distance to the spots least; None unless
        exactly one robot is seen per spot.
    """
    if len(own) != len(spots) or not spots:
        return None
    ids = list(spots)
    cost = np.array([[np.hypot(p.x - spots[i].x, p.y - spots[i].y) for p in own]
                     for i in ids])
    from scipy.optimize import linear_sum_assignment  # here: reading settings needs no scipy

    rows, cols = linear_sum_assignment(cost)
    return {ids[r]: own[c] for r, c in zip(rows.tolist(), cols.tolist(), strict=True)}
