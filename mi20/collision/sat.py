"""The Separating Axis Theorem for two robots' boxes: whether they overlap, and by how much.

The arithmetic is ``mi20.collision._kernels.penetration`` (compiled); this is its readable API.
"""

from __future__ import annotations

from dataclasses import dataclass

from mi20.geometry import Box, Pose, Vector


@dataclass(frozen=True, slots=True)
class Penetration:
    """How two boxes overlap: the minimum translation vector.

    Moving B by ``depth * normal`` (or A by the opposite) separates them; ``normal`` is a unit
    vector from A towards B along the SAT axis of least overlap, which belongs to box
    ``owner`` (0 = A, 1 = B).
    """

    depth: float
    normal: Vector
    owner: int


def penetration(box_a: Box, pose_a: Pose, box_b: Box, pose_b: Pose) -> Penetration | None:
    """SAT overlap test: None when the boxes are separated or just touch, else the MTV."""
    from mi20.collision import _kernels  # compiled on first use: light processes never load numba

    hit, depth, nx, ny, owner = _kernels.penetration(
        box_a.half_length, box_a.half_width, pose_a.x, pose_a.y, pose_a.theta,
        box_b.half_length, box_b.half_width, pose_b.x, pose_b.y, pose_b.theta)
    return Penetration(depth, (nx, ny), owner) if hit else None
