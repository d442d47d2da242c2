"""First contact time t* of two moving boxes: the four-slab form of the mutual collision area.

Both robots move uniformly during a frame, so the centre offset is linear in t in [0, 1] and
each SAT axis gives an interval of t where the projections overlap (estimator.md section 4).
The robots overlap on the intersection of the four intervals; its start is t*. There is no
division by sin(gamma), so parallel paths and a robot standing still need no special case.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from mi20.geometry import Box, Pose, Vector, interpolate, sat_reaches

#: Slopes of the projected offset below this (m per frame) count as no relative motion.
_STILL = 1e-15
#: Touching robots must close faster than this (m per frame, 3 mm/s at 30 frames/s) to
#: make a new contact: slower approaches are resting contact, left to the final separation.
_CLOSING = 1e-4


@dataclass(frozen=True, slots=True)
class Contact:
    """Where two moving boxes first touch.

    ``t`` is the fraction of the motion at first contact; ``pose_a``/``pose_b`` the touching
    poses; ``axis`` the unit SAT axis of the contact, pointing from A to B, owned by box
    ``owner`` (0 = A, 1 = B). ``axis`` is None when the boxes already overlap at t = 0: they
    must be separated along the minimum translation vector instead.
    """

    t: float
    pose_a: Pose
    pose_b: Pose
    axis: Vector | None
    owner: int


def overlap_interval(
    box_a: Box,
    start_a: Pose,
    end_a: Pose,
    box_b: Box,
    start_b: Pose,
    end_b: Pose,
    theta_a: float,
    theta_b: float,
    skin: float = 0.0,
) -> tuple[float, float, Vector | None, int] | None:
    """When the boxes, held at the given orientations, come within ``skin`` of each other.

    Returns (t_enter, t_exit, axis, owner) within [0, 1], where ``axis`` is the SAT axis that
    closed last (pointing from A to B) and ``owner`` the box it belongs to; None if they stay
    apart. At t_enter = 0 the axis is None if they really overlap at the start, and is the
    axis of their contact if they start touching and drive further into each other.
    """
    dx0, dy0 = start_b.x - start_a.x, start_b.y - start_a.y
    dx1, dy1 = end_b.x - end_a.x, end_b.y - end_a.y
    t_enter, t_exit = 0.0, 1.0
    closing: Vector | None = None
    closing_owner = 0
    widest = (-math.inf, (1.0, 0.0), 0, 0.0, 0.0)  # gap at the start, axis, owner, p0, slope
    for ax, ay, owner, reach in sat_reaches(box_a, theta_a, box_b, theta_b):
        p0 = dx0 * ax + dy0 * ay
        slope = (dx1 * ax + dy1 * ay) - p0
        if abs(p0) - reach > widest[0]:
            widest = (abs(p0) - reach, (ax, ay), owner, p0, slope)
        reach += skin
        if abs(slope) < _STILL:
            if abs(p0) >= reach:
                return None
            continue
        lo, hi = (-reach - p0) / slope, (reach - p0) / slope
        if lo > hi:
            lo, hi = hi, lo
        if lo > t_enter:
            t_enter = lo
            sign = 1.0 if p0 + slope * lo >= 0.0 else -1.0
            closing, closing_owner = (sign * ax, sign * ay), owner
        t_exit = min(t_exit, hi)
        if t_enter >= t_exit:
            return None
    if closing is not None:
        return t_enter, t_exit, closing, closing_owner
    gap, (ax, ay), owner, p0, slope = widest
    if gap < -skin:  # overlapping by more than the skin on every axis: a real overlap
        return 0.0, t_exit, None, 0
    sign = 1.0 if p0 >= 0.0 else -1.0
    if -sign * slope <= _CLOSING:  # touching, but not driving further into each other
        return None
    return 0.0, t_exit, (sign * ax, sign * ay), owner


def first_contact(
    box_a: Box,
    start_a: Pose,
    end_a: Pose,
    box_b: Box,
    start_b: Pose,
    end_b: Pose,
    refinements: int = 2,
    skin: float = 0.0,
) -> Contact | None:
    """First contact of A moving start_a -> end_a and B moving start_b -> end_b, or None.

    Orientations are taken at the start, then at the current estimate of t* (``refinements``
    times). The returned poses use the orientations t* was computed with, so they touch and
    do not overlap (they stop up to ``skin`` short of each other).
    """
    theta_a, theta_b = start_a.theta, start_b.theta
    found = overlap_interval(box_a, start_a, end_a, box_b, start_b, end_b, theta_a, theta_b, skin)
    if found is None:
        # Rotation alone may bring them together: try the orientations at the end.
        theta_a, theta_b = end_a.theta, end_b.theta
        found = overlap_interval(
            box_a, start_a, end_a, box_b, start_b, end_b, theta_a, theta_b, skin
        )
        if found is None:
            return None
    for _ in range(refinements):
        t = found[0]
        at_a, at_b = interpolate(start_a, end_a, t).theta, interpolate(start_b, end_b, t).theta
        refined = overlap_interval(
            box_a, start_a, end_a, box_b, start_b, end_b, at_a, at_b, skin
        )
        if refined is None:
            break
        found, theta_a, theta_b = refined, at_a, at_b
    t, _, axis, owner = found
    a, b = interpolate(start_a, end_a, t), interpolate(start_b, end_b, t)
    return Contact(t, Pose(a.x, a.y, theta_a), Pose(b.x, b.y, theta_b), axis, owner)
