"""Who is who at the start: the rules that give own robots their ids before tracking
begins (the MI20 team's operator did it in the user interface)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from mi20.collision.sat import penetration
from mi20.field import Field
from mi20.geometry import Box, Pose

#: The start rules a system file may name (``[start] rule``).
RULES = ("layout", "poses", "left-to-right", "vision")
#: How far (m) a robot may stand from its start spot and count as put back on it (the
#: ``layout`` and ``poses`` rules): a robot placed by hand is off by a few centimetres, one
#: in play by far more.
SPOT_REACH = 0.10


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


def on_spots(own: Sequence[Pose], spots: Mapping[int, Pose],
             reach: float = SPOT_REACH) -> dict[int, Pose] | None:
    """Robots put back on their start spots, each id to a detection.

    Parameters
    ----------
    own : sequence of Pose
        The own robots seen.
    spots : mapping of int to Pose
        Each id's start spot.
    reach : float
        How far (m) a robot may stand from its spot.

    Returns
    -------
    dict of int to Pose, or None
        The assignment that makes the total distance to the spots least; None unless
        exactly one robot is seen per spot and each stands within ``reach`` of it
        (``off_spots`` says why not).
    """
    if off_spots(own, spots, reach) is not None:
        return None
    return {robot_id: pose for robot_id, pose, _ in _to_spots(own, spots)}


def off_spots(own: Sequence[Pose], spots: Mapping[int, Pose],
              reach: float = SPOT_REACH) -> str | None:
    """Why these detections are not the robots put back on their spots (which spot, how
    far its robot stands), or None if they are."""
    if not spots:
        return "there are no start spots"
    if len(own) != len(spots):
        return f"{len(own)} own robots are seen for {len(spots)} start spots"
    worst = max(_to_spots(own, spots), key=lambda match: match[2])
    robot_id, _, distance = worst
    if distance <= reach:
        return None
    spot = spots[robot_id]
    return (f"no robot stands on robot {robot_id}'s spot ({spot.x:.3f}, {spot.y:.3f}): "
            f"the one it would take is {distance:.3f} m away (at most {reach:.2f} m)")


def _to_spots(own: Sequence[Pose], spots: Mapping[int, Pose]) -> list[tuple[int, Pose, float]]:
    """Each spot's id, the detection given to it and how far apart they are (m), by the
    assignment of least total distance (as many detections as spots)."""
    ids = list(spots)
    cost = np.array([[np.hypot(p.x - spots[i].x, p.y - spots[i].y) for p in own]
                     for i in ids])
    from scipy.optimize import linear_sum_assignment  # here: reading settings needs no scipy

    rows, cols = linear_sum_assignment(cost)
    return [(ids[r], own[c], float(cost[r, c]))
            for r, c in zip(rows.tolist(), cols.tolist(), strict=True)]


#: How far apart (m) across the row, in y, the robots of a line-up may stand when it is
#: taken again after every robot was lost: a row, not a team scattered over the field.
ROW_BAND = 0.10


def not_a_row(own: Sequence[Pose], band: float = ROW_BAND) -> str | None:
    """Why these robots do not stand in a row along x (their y spread beyond ``band``), or
    None if they do."""
    spread = max(p.y for p in own) - min(p.y for p in own) if own else 0.0
    if spread > band:
        return (f"not in a row: the robots' y spread over {spread:.2f} m "
                f"(at most {band:.2f} m)")
    return None


def field_limits(field: Field, box: Box, theta: float = 0.0) -> tuple[float, float]:
    """How far (m) from the centre, along x and along y, the centre of a robot heading
    ``theta`` may stand with its whole box on the field: half the field's length and width
    less the box's half extent along each (a robot flush against a wall stands on it)."""
    return (field.length / 2 - box.projection_radius(theta, 1.0, 0.0),
            field.width / 2 - box.projection_radius(theta, 0.0, 1.0))


def _in_a_goal(pose: Pose, field: Field, box: Box) -> bool:
    """Whether the box stands in a goal: within the mouth across y, and no deeper than the
    goal along x (a goalkeeper, a robot pushed in)."""
    reach_x = box.projection_radius(pose.theta, 1.0, 0.0)
    reach_y = box.projection_radius(pose.theta, 0.0, 1.0)
    return (field.goal_depth > 0 and abs(pose.y) <= field.goal_width / 2 - reach_y
            and abs(pose.x) <= field.length / 2 + field.goal_depth - reach_x)


def off_field(pose: Pose, field: Field, box: Box) -> str | None:
    """Why a robot at this pose would stand off the field (its box beyond a wall, goals
    included), or None if it stands on it."""
    limits = field_limits(field, box, pose.theta)
    for axis, limit in zip(("x", "y"), limits, strict=True):
        value = getattr(pose, axis)
        if not abs(value) <= limit + 1e-9 and not (axis == "x" and _in_a_goal(pose, field, box)):
            return (f"{axis} = {value:g} m is off the {field.length:g} x {field.width:g} m "
                    f"field (a robot's centre heading {pose.theta:g} rad stays within "
                    f"±{limit:.4f} m, its goals aside)")
    return None


def first_off_field(poses: Sequence[tuple[int, Pose]], field: Field,
                    box: Box) -> tuple[int, str] | None:
    """The first robot whose pose lies off the field and why (``off_field``), or None if
    all stand on it: one check for the start rules, a re-identification and ``mi20 assign``."""
    for robot_id, pose in poses:
        problem = off_field(pose, field, box)
        if problem is not None:
            return robot_id, problem
    return None


def overlapping(poses: Sequence[tuple[int, Pose]], box: Box) -> tuple[int, int] | None:
    """The first two robots whose boxes at these poses overlap, by the estimator's own SAT
    test (boxes that only touch are apart); None if no two do.

    Parameters
    ----------
    poses : sequence of (int, Pose)
        Each robot's id and pose.
    box : Box
        The robots' box.
    """
    reach = 2 * box.bounding_radius  # beyond this the boxes cannot meet: no SAT needed
    for k, (first, a) in enumerate(poses):
        for second, b in poses[k + 1:]:
            if np.hypot(a.x - b.x, a.y - b.y) < reach and \
                    penetration(box, a, box, b) is not None:
                return first, second
    return None
