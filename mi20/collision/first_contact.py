"""First contact time t* of two moving boxes: the four-slab form of the mutual collision area.

Both robots move uniformly during a frame, so the centre offset is linear in t in [0, 1] and
each SAT axis gives an interval of t where the projections overlap
(``docs/design/estimator.md``, section 4).
The robots overlap on the intersection of the four intervals; its start is t*. There is no
division by sin(gamma), so parallel paths and a robot standing still need no special case.
The arithmetic is ``_kernels.overlap_interval`` and ``first_contact``; this module gives
it poses and boxes.
"""

from __future__ import annotations

from dataclasses import dataclass

from mi20.collision import _kernels as kernels
from mi20.geometry import Box, Pose, Vector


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
    found, t_enter, t_exit, has_axis, ax, ay, owner = kernels.overlap_interval(
        box_a.half_length, box_a.half_width, start_a.x, start_a.y, end_a.x, end_a.y, theta_a,
        box_b.half_length, box_b.half_width, start_b.x, start_b.y, end_b.x, end_b.y, theta_b,
        skin)
    if not found:
        return None
    return t_enter, t_exit, (ax, ay) if has_axis else None, owner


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
    do not overlap.

    Parameters
    ----------
    box_a, box_b : Box
        The two boxes.
    start_a, end_a, start_b, end_b : Pose
        Each box's uniform motion over the frame, t from 0 to 1.
    refinements : int
        Times t* is computed again with the orientations at the last estimate.
    skin : float
        How far (m) short of touching they stop.

    Returns
    -------
    Contact or None
        Where they first touch; None if they never do.
    """
    found, t, pose_a, pose_b, has_axis, ax, ay, owner = kernels.first_contact(
        box_a.half_length, box_a.half_width, start_a.x, start_a.y, start_a.theta,
        end_a.x, end_a.y, end_a.theta,
        box_b.half_length, box_b.half_width, start_b.x, start_b.y, start_b.theta,
        end_b.x, end_b.y, end_b.theta, refinements, skin)
    if not found:
        return None
    return Contact(t, Pose(*pose_a), Pose(*pose_b), (ax, ay) if has_axis else None, owner)
