"""Who is who at the start: the rules that give own robots their ids before tracking
begins (the MI20 team's operator did it in the user interface)."""

from __future__ import annotations

from collections.abc import Sequence

from mi20.geometry import Pose

#: The start rules a system file may name (``[start] rule``).
RULES = ("layout", "poses", "left-to-right", "vision")


def line_up(own: Sequence[Pose], count: int) -> dict[int, Pose] | None:
    """A kick-off line-up's ids: 1 to ``count`` to the own robots from left to right (by
    x, then y); None unless exactly ``count`` are seen, since a robot missing from the
    row would shift every id after it."""
    if len(own) != count:
        return None
    ordered = sorted(own, key=lambda pose: (pose.x, pose.y))
    return {k + 1: pose for k, pose in enumerate(ordered)}


def labelled(own: Sequence[Pose], ids: Sequence[int | None], count: int) -> dict[int, Pose] | None:
    """The ids a vision system gave: each labelled robot at its pose; None unless exactly
    ``count`` robots carry distinct ids (one unlabelled would start untracked)."""
    poses = {i: pose for pose, i in zip(own, ids, strict=True) if i is not None}
    if len(poses) != count or len(own) != count:
        return None
    return poses
