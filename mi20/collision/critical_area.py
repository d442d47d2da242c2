"""The paper's mutual collision area in configuration space, built from its vertex formulas.

Two robots driving along straight, crossing paths are placed by (s_i, s_j), their signed
positions along the paths from the intersection point. The configurations where they overlap
form an octagon (``docs/design/estimator.md``, section 4); the joint trajectory from (last) to
(pred) enters it at the pre-collision point. The estimator uses the equivalent,
singularity-free slab form in ``first_contact``; this module is the paper's own construction,
kept to check that form against and to draw configuration diagrams.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from mi20.geometry import Box, Vector

Configuration = tuple[float, float]


def octagon(box_i: Box, box_j: Box, gamma: float) -> list[Configuration]:
    """Vertices (s_i, s_j) of the collision octagon for paths crossing at angle gamma in
    (0, pi); for obtuse gamma the mirror image of the acute one (s_j -> -s_j)."""
    if not 0.0 < gamma < math.pi:
        raise ValueError("gamma must lie strictly between 0 and pi (parallel paths never cross)")
    if gamma > math.pi / 2:
        return [(a, -b) for a, b in octagon(box_i, box_j, math.pi - gamma)]
    li, wi, lj, wj = box_i.half_length, box_i.half_width, box_j.half_length, box_j.half_width
    c, s = math.cos(gamma), math.sin(gamma)
    ri, qi = (wj + wi * c) / s, (wj - wi * c) / s
    rj, qj = (wi + wj * c) / s, (wi - wj * c) / s
    return [
        (-ri - li, -rj - lj),
        (-ri + li, -rj - lj),
        (qi + li, -qj - lj),
        (ri + li, rj - lj),
        (ri + li, rj + lj),
        (ri - li, rj + lj),
        (-qi - li, qj + lj),
        (-ri - li, -rj + lj),
    ]


@dataclass(frozen=True, slots=True)
class CrossingPaths:
    """Two straight paths, each robot heading along its own: the intersection point and the
    angle gamma between the directions of travel."""

    intersection: Vector
    direction_i: Vector
    direction_j: Vector
    gamma: float

    @classmethod
    def through(cls, point_i: Vector, theta_i: float, point_j: Vector, theta_j: float):
        """Paths through the given points along headings theta_i and theta_j."""
        di = (math.cos(theta_i), math.sin(theta_i))
        dj = (math.cos(theta_j), math.sin(theta_j))
        cross = di[0] * dj[1] - di[1] * dj[0]
        if abs(cross) < 1e-12:
            raise ValueError("parallel paths do not cross")
        # point_i + a di = point_j + b dj, solved for a
        px, py = point_j[0] - point_i[0], point_j[1] - point_i[1]
        a = (px * dj[1] - py * dj[0]) / cross
        meet = (point_i[0] + a * di[0], point_i[1] + a * di[1])
        gamma = math.acos(max(-1.0, min(1.0, di[0] * dj[0] + di[1] * dj[1])))
        return cls(meet, di, dj, gamma)

    def configuration(self, centre_i: Vector, centre_j: Vector) -> Configuration:
        """(s_i, s_j) of two robot centres on their paths."""
        mx, my = self.intersection
        s_i = (centre_i[0] - mx) * self.direction_i[0] + (centre_i[1] - my) * self.direction_i[1]
        s_j = (centre_j[0] - mx) * self.direction_j[0] + (centre_j[1] - my) * self.direction_j[1]
        return s_i, s_j


def segment_entry(polygon: list[Configuration], start: Configuration, end: Configuration):
    """Fraction t in [0, 1] where the segment start -> end first enters the convex polygon
    (Cyrus-Beck clipping), or None if it never does; 0 if it starts inside."""
    area = sum(
        polygon[k][0] * polygon[k - 1][1] - polygon[k - 1][0] * polygon[k][1]
        for k in range(len(polygon))
    )
    orientation = -1.0 if area > 0 else 1.0  # makes the edge normals point outwards
    t_in, t_out = 0.0, 1.0
    dx, dy = end[0] - start[0], end[1] - start[1]
    for k in range(len(polygon)):
        (ax, ay), (bx, by) = polygon[k - 1], polygon[k]
        nx, ny = orientation * (by - ay), orientation * (ax - bx)
        inside = nx * (start[0] - ax) + ny * (start[1] - ay)  # > 0 outside this edge
        rate = nx * dx + ny * dy
        if rate == 0.0:
            if inside > 0.0:
                return None
            continue
        t = -inside / rate
        if rate < 0.0:
            t_in = max(t_in, t)
        else:
            t_out = min(t_out, t)
        if t_in > t_out:
            return None
    return t_in


def on_boundary(polygon: list[Configuration], point: Configuration, tolerance: float) -> bool:
    """True if the point lies within ``tolerance`` of one of the polygon's edges."""
    return min(_distance_to_segment(point, polygon[k - 1], polygon[k])
               for k in range(len(polygon))) <= tolerance


def _distance_to_segment(p: Configuration, a: Configuration, b: Configuration) -> float:
    abx, aby = b[0] - a[0], b[1] - a[1]
    length2 = abx * abx + aby * aby
    u = 0.0 if length2 == 0 else ((p[0] - a[0]) * abx + (p[1] - a[1]) * aby) / length2
    u = max(0.0, min(1.0, u))
    return math.hypot(p[0] - a[0] - u * abx, p[1] - a[1] - u * aby)
