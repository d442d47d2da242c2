"""The playing field: a polygon with goals and cut corners, its walls boxes of infinite mass
that the correction treats as robots that never move (``docs/notes/simulation.md``, "The
field's walls")."""

from __future__ import annotations

import math
from dataclasses import dataclass

from mi20.geometry import Box, Pose, Vector


@dataclass(frozen=True, slots=True)
class FieldSize:
    """One league field (m): playing area, goal mouth and depth, corner triangles' legs."""

    length: float
    width: float
    goal_width: float
    goal_depth: float
    corner: float


#: The MiroSoT fields (FIRA): small (3 vs 3), middle (5 vs 5) and large (7 vs 7) leagues.
#: Sizes and goals as FIRASim's division A (3x3) and B (5x5) and the IEEE VSS fields; each
#: corner is cut by an isosceles triangle with 7 cm legs.
FIELD_SIZES: dict[str, FieldSize] = {
    "3x3": FieldSize(1.50, 1.30, 0.40, 0.10, 0.07),
    "5x5": FieldSize(2.20, 1.80, 0.40, 0.15, 0.07),
    "7x7": FieldSize(2.80, 2.20, 0.40, 0.15, 0.07),
}

#: How far a wall's box reaches behind its face (m): far more than any prediction strays.
WALL_THICKNESS = 0.2


@dataclass(frozen=True, slots=True)
class Wall:
    """One edge of the field's boundary, from ``start`` to ``end`` (counter-clockwise), with
    its unit ``inward`` normal; ``box`` at ``pose`` is the static body behind it."""

    start: Vector
    end: Vector
    inward: Vector
    box: Box
    pose: Pose

    @property
    def length(self) -> float:
        """The wall's length (m)."""
        return math.dist(self.start, self.end)

    def clearance(self, x: float, y: float) -> float:
        """Signed distance of a point from the wall's line, positive on the field's side."""
        return self.inward[0] * (x - self.start[0]) + self.inward[1] * (y - self.start[1])

    def along(self, x: float, y: float) -> float:
        """Where a point lies along the wall, 0 at ``start`` and ``length`` at ``end``."""
        dx, dy = self.end[0] - self.start[0], self.end[1] - self.start[1]
        return (dx * (x - self.start[0]) + dy * (y - self.start[1])) / self.length


@dataclass(frozen=True, slots=True)
class Field:
    """A field centred on the origin, x along its length, goals at both ends of x.

    ``goal_width`` x ``goal_depth`` is each goal's mouth and depth (a depth of 0: no goals,
    the end walls are closed); ``corner`` is the leg of each corner's triangle (0: square).
    """

    length: float
    width: float
    goal_width: float = 0.40
    goal_depth: float = 0.15
    corner: float = 0.07

    def __post_init__(self) -> None:
        if not (self.length > 0 and self.width > 0):
            raise ValueError("a field needs positive length and width")
        if self.goal_width < 0 or self.goal_depth < 0 or self.corner < 0:
            raise ValueError("goal width, goal depth and corner cannot be negative")
        if self.corner >= min(self.length, self.width) / 2:
            raise ValueError("the corner triangles must be smaller than half the field")
        if self.has_goals and self.goal_width >= self.width - 2 * self.corner:
            raise ValueError("the goal must be narrower than the end wall between the corners")

    @classmethod
    def named(cls, size: str) -> Field:
        """One of the MiroSoT sizes: '3x3', '5x5' or '7x7'."""
        try:
            s = FIELD_SIZES[size]
        except KeyError:
            known = ", ".join(FIELD_SIZES)
            raise ValueError(f"unknown field size {size!r} (known: {known})") from None
        return cls(s.length, s.width, s.goal_width, s.goal_depth, s.corner)

    @property
    def has_goals(self) -> bool:
        """Whether the ends have goals (a mouth and a depth above zero)."""
        return self.goal_depth > 0 and self.goal_width > 0

    @property
    def boundary(self) -> tuple[Vector, ...]:
        """The boundary polygon's vertices, counter-clockwise, from the bottom-left corner."""
        hx, hy, c = self.length / 2, self.width / 2, self.corner
        goal = self.has_goals
        g, d = self.goal_width / 2, self.goal_depth
        points: list[Vector] = [(-hx + c, -hy), (hx - c, -hy), (hx, -hy + c)]
        if goal:
            points += [(hx, -g), (hx + d, -g), (hx + d, g), (hx, g)]
        points += [(hx, hy - c), (hx - c, hy), (-hx + c, hy), (-hx, hy - c)]
        if goal:
            points += [(-hx, g), (-hx - d, g), (-hx - d, -g), (-hx, -g)]
        points.append((-hx, -hy + c))
        unique: list[Vector] = []
        for p in points:  # a corner of 0 makes two vertices one
            if not unique or math.dist(unique[-1], p) > 1e-12:
                unique.append(p)
        if math.dist(unique[0], unique[-1]) <= 1e-12:
            unique.pop()
        return tuple(unique)

    @property
    def walls(self) -> tuple[Wall, ...]:
        """Every edge of the boundary as a wall, its box (``WALL_THICKNESS`` deep) behind it,
        in the order of ``boundary``."""
        points = self.boundary
        out = []
        for k, start in enumerate(points):
            end = points[(k + 1) % len(points)]
            dx, dy = end[0] - start[0], end[1] - start[1]
            length = math.hypot(dx, dy)
            inward = (-dy / length, dx / length)
            half = WALL_THICKNESS / 2
            centre = ((start[0] + end[0]) / 2 - inward[0] * half,
                      (start[1] + end[1]) / 2 - inward[1] * half)
            box = Box(length / 2, half)
            out.append(Wall(start, end, inward, box, Pose(*centre, math.atan2(dy, dx))))
        return tuple(out)

    def goal_at(self, x: float, y: float, radius: float = 0.0) -> int:
        """Which goal a ball of ``radius`` centred here lies fully inside (past the goal
        line by its radius, within the mouth by its radius): +1 the goal at +x, -1 the one
        at -x, 0 neither (nor on a field without goals)."""
        if not self.has_goals or abs(y) > self.goal_width / 2 - radius:
            return 0
        if abs(x) < self.length / 2 + radius:
            return 0
        return 1 if x > 0 else -1

    def contains(self, x: float, y: float) -> bool:
        """True if the point lies inside the boundary (on it counts as inside)."""
        points = self.boundary
        inside = False
        for k, (ax, ay) in enumerate(points):
            bx, by = points[k - 1]
            if _on_segment(x, y, ax, ay, bx, by):
                return True
            if (ay > y) != (by > y) and x < ax + (y - ay) * (bx - ax) / (by - ay):
                inside = not inside
        return inside

    def clearance(self, x: float, y: float) -> float:
        """Distance from a point inside the field to the nearest wall (m); negative outside."""
        points = self.boundary
        nearest = min(_distance_to_segment(x, y, points[k - 1], points[k])
                      for k in range(len(points)))
        return nearest if self.contains(x, y) else -nearest


def _on_segment(x: float, y: float, ax: float, ay: float, bx: float, by: float) -> bool:
    return _distance_to_segment(x, y, (ax, ay), (bx, by)) <= 1e-12


def _distance_to_segment(x: float, y: float, a: Vector, b: Vector) -> float:
    abx, aby = b[0] - a[0], b[1] - a[1]
    u = ((x - a[0]) * abx + (y - a[1]) * aby) / (abx * abx + aby * aby)
    u = max(0.0, min(1.0, u))
    return math.hypot(x - a[0] - u * abx, y - a[1] - u * aby)
