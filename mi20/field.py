"""The playing field: its size and its four walls, each a half-plane of infinite mass."""

from __future__ import annotations

from dataclasses import dataclass

from mi20.geometry import Box, Pose, Vector, interpolate

#: MiroSoT field sizes (length along x, width along y), in metres.
FIELD_SIZES: dict[str, tuple[float, float]] = {
    "3x3": (1.50, 1.30),
    "5x5": (2.20, 1.80),
    "7x7": (2.80, 2.20),
}


@dataclass(frozen=True, slots=True)
class Wall:
    """A wall: points p in the field satisfy ``inward . p >= offset``."""

    inward: Vector
    offset: float

    def clearance(self, x: float, y: float) -> float:
        """Signed distance of a point from the wall, positive inside the field."""
        return self.inward[0] * x + self.inward[1] * y - self.offset


@dataclass(frozen=True, slots=True)
class Field:
    """A rectangular field centred on the origin, x along its length."""

    length: float
    width: float

    def __post_init__(self) -> None:
        if not (self.length > 0 and self.width > 0):
            raise ValueError("a field needs positive length and width")

    @classmethod
    def named(cls, size: str) -> Field:
        """One of the MiroSoT sizes: '3x3', '5x5' or '7x7'."""
        try:
            return cls(*FIELD_SIZES[size])
        except KeyError:
            known = ", ".join(FIELD_SIZES)
            raise ValueError(f"unknown field size {size!r} (known: {known})") from None

    @property
    def walls(self) -> tuple[Wall, Wall, Wall, Wall]:
        """Right, left, top and bottom walls."""
        hx, hy = self.length / 2, self.width / 2
        return (
            Wall((-1.0, 0.0), -hx),
            Wall((1.0, 0.0), -hx),
            Wall((0.0, -1.0), -hy),
            Wall((0.0, 1.0), -hy),
        )


@dataclass(frozen=True, slots=True)
class WallContact:
    """First contact of a box with a wall: fraction t of the motion, the touching pose, and
    whether the box was already through the wall at the start (then t = 0)."""

    t: float
    pose: Pose
    wall: Wall
    through: bool = False


#: A box touching a wall must close faster than this (m per frame) to make a new contact.
_CLOSING = 1e-4


def wall_penetration(box: Box, pose: Pose, wall: Wall) -> float:
    """How far the box reaches past the wall (m); 0 or less when it is inside."""
    reach = box.projection_radius(pose.theta, *wall.inward)
    return reach - wall.clearance(pose.x, pose.y)


def first_wall_contact(
    box: Box, start: Pose, end: Pose, wall: Wall, refinements: int = 2, skin: float = 0.0
) -> WallContact | None:
    """First contact of a box moving start -> end with the wall, stopping ``skin`` short."""
    theta = start.theta
    found = _entry(box, start, end, wall, theta, skin)
    if found is None:
        theta = end.theta
        found = _entry(box, start, end, wall, theta, skin)
        if found is None:
            return None
    for _ in range(refinements):
        at = interpolate(start, end, found[0]).theta
        refined = _entry(box, start, end, wall, at, skin)
        if refined is None:
            break
        found, theta = refined, at
    p = interpolate(start, end, found[0])
    return WallContact(found[0], Pose(p.x, p.y, theta), wall, found[1])


def _entry(
    box: Box, start: Pose, end: Pose, wall: Wall, theta: float, skin: float
) -> tuple[float, bool] | None:
    """(t, through): when in [0, 1] the box, held at theta, comes within ``skin`` of the wall
    and whether it was through it at the start; None if it stays clear or moves away."""
    reach = box.projection_radius(theta, *wall.inward)
    c0 = wall.clearance(start.x, start.y)
    c1 = wall.clearance(end.x, end.y)
    if c0 < reach - skin:  # through by more than the skin (one that was just pushed back is not)
        return 0.0, True
    if c0 < reach + skin:
        return (0.0, False) if c0 - c1 > _CLOSING else None
    if c1 >= reach + skin:
        return None
    return (c0 - reach - skin) / (c0 - c1), False
