"""Robots as oriented rectangles: poses, velocities, boxes and their corners, the words every
layer speaks (the SAT test on them is ``mi20.collision.sat``; ``docs/design/estimator.md``
section 3)."""

from __future__ import annotations

import math
from dataclasses import dataclass

Vector = tuple[float, float]

#: Half side of a MiroSoT robot, a 7.5 cm cube (metres).
MIROSOT_HALF_SIDE = 0.0375
#: Distance between a MiroSoT robot's two wheels (metres): the default of every wheel base.
MIROSOT_WHEEL_BASE = 0.065


def wrap_angle(angle: float) -> float:
    """Angle wrapped to (-pi, pi], so headings and residuals compare the short way round."""
    wrapped = math.remainder(angle, math.tau)
    return math.pi if wrapped == -math.pi else wrapped


@dataclass(frozen=True, slots=True)
class Pose:
    """Position of a robot's centre (m) and its heading (rad) in field coordinates."""

    x: float
    y: float
    theta: float

    def moved(self, dx: float, dy: float, dtheta: float = 0.0) -> Pose:
        """This pose translated by (dx, dy) and turned by dtheta."""
        return Pose(self.x + dx, self.y + dy, self.theta + dtheta)


@dataclass(frozen=True, slots=True)
class Velocity:
    """Linear (m/s) and angular (rad/s) velocity of a rigid body."""

    vx: float
    vy: float
    omega: float


def moment_of_inertia(mass: float, box: Box) -> float:
    """A box's moment of inertia about its centre, ``I = M (L^2 + W^2) / 12`` with the full
    side lengths ``L = 2l`` and ``W = 2w`` (``docs/design/estimator.md`` section 5).

    Parameters
    ----------
    mass : float
        The body's mass (kg).
    box : Box
        Its footprint.

    Returns
    -------
    float
        The moment of inertia (kg m^2).
    """
    return mass * ((2 * box.half_length) ** 2 + (2 * box.half_width) ** 2) / 12.0


def interpolate(start: Pose, end: Pose, t: float) -> Pose:
    """The pose a fraction ``t`` of the way from ``start`` to ``end``, turning the short way
    round (``t`` 0 gives ``start``, 1 gives ``end`` up to a whole turn)."""
    return Pose(
        start.x + t * (end.x - start.x),
        start.y + t * (end.y - start.y),
        start.theta + t * wrap_angle(end.theta - start.theta),
    )


@dataclass(frozen=True, slots=True)
class Box:
    """A robot's footprint: half-length along its heading, half-width across it (m)."""

    half_length: float = MIROSOT_HALF_SIDE
    half_width: float = MIROSOT_HALF_SIDE

    def __post_init__(self) -> None:
        if not (self.half_length > 0 and self.half_width > 0):
            raise ValueError("a box needs positive half-length and half-width")

    @property
    def bounding_radius(self) -> float:
        """Radius of the circle around the box: the broad phase's cheap test."""
        return math.hypot(self.half_length, self.half_width)

    def projection_radius(self, theta: float, ax: float, ay: float) -> float:
        """Half the extent of the box along a unit axis, ``R(a) = l |d.a| + w |n.a|``
        (``docs/design/estimator.md`` section 3).

        Parameters
        ----------
        theta : float
            The box's heading (rad), which gives its unit heading ``d`` and normal ``n``.
        ax, ay : float
            The unit axis ``a``.

        Returns
        -------
        float
            ``R(a)`` (m).
        """
        c, s = math.cos(theta), math.sin(theta)
        return self.half_length * abs(c * ax + s * ay) + self.half_width * abs(c * ay - s * ax)

    def corners(self, pose: Pose) -> list[Vector]:
        """The four corners (m) of the box at ``pose``, counter-clockwise from front-left."""
        c, s = math.cos(pose.theta), math.sin(pose.theta)
        dx, dy = self.half_length * c, self.half_length * s
        nx, ny = -self.half_width * s, self.half_width * c
        return [
            (pose.x + dx + nx, pose.y + dy + ny),
            (pose.x - dx + nx, pose.y - dy + ny),
            (pose.x - dx - nx, pose.y - dy - ny),
            (pose.x + dx - nx, pose.y + dy - ny),
        ]


def circles_may_touch(
    centre_a: Vector, radius_a: float, centre_b: Vector, radius_b: float
) -> bool:
    """Broad phase: True unless the two bounding circles are clearly apart.

    Parameters
    ----------
    centre_a, centre_b : tuple of float
        The circles' centres (m).
    radius_a, radius_b : float
        Their radii (m), usually ``Box.bounding_radius``.

    Returns
    -------
    bool
        Whether the circles overlap (touching counts as apart).
    """
    reach = radius_a + radius_b
    dx, dy = centre_b[0] - centre_a[0], centre_b[1] - centre_a[1]
    return dx * dx + dy * dy < reach * reach
