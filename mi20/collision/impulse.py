"""Collision response after Hecker: contact point, contact normal and the impulse j.

Formulas as ``docs/design/estimator.md``, section 5. A wall is a body of infinite mass: its
inverse mass and inverse moment of inertia are zero, which the same formula takes without a
special case.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from mi20.collision import _kernels as kernels
from mi20.geometry import Box, Pose, Vector, Velocity, moment_of_inertia


@dataclass(frozen=True, slots=True)
class RigidBody:
    """What the impulse needs of a body: centre, velocity, inverse mass and inertia."""

    centre: Vector
    velocity: Velocity
    inverse_mass: float
    inverse_inertia: float

    @classmethod
    def robot(cls, box: Box, pose: Pose, velocity: Velocity, mass: float) -> RigidBody:
        """A robot of finite (or infinite, ``math.inf``) mass."""
        if math.isinf(mass):
            return cls((pose.x, pose.y), velocity, 0.0, 0.0)
        return cls((pose.x, pose.y), velocity, 1.0 / mass, 1.0 / moment_of_inertia(mass, box))


def fixed_body(centre: Vector) -> RigidBody:
    """An immovable body (a wall): zero velocity, infinite mass."""
    return RigidBody(centre, Velocity(0.0, 0.0, 0.0), 0.0, 0.0)


def _perp(v: Vector) -> Vector:
    return (-v[1], v[0])


def _dot(a: Vector, b: Vector) -> float:
    return a[0] * b[0] + a[1] * b[1]


def face_contact_point(
    box: Box, pose: Pose, face_point: Vector, normal: Vector, face_half_extent: float
) -> Vector:
    """Contact point of a box resting on a face.

    The face passes through ``face_point``, spans ``face_half_extent`` either side of it
    along the tangent, and ``normal`` points from the face towards the box. A single deepest
    corner is the contact point (vertex on edge); for an edge lying on the face it is the middle
    of the segment the two share.
    """
    return kernels.face_contact_point(box.half_length, box.half_width, pose.x, pose.y,
                                      pose.theta, *face_point, *normal, face_half_extent)


def box_face(box: Box, pose: Pose, outward: Vector) -> tuple[Vector, float]:
    """Centre of the box's face whose outward normal is ``outward`` (one of its SAT axes),
    and that face's half extent along its tangent."""
    fx, fy, extent = kernels.box_face(box.half_length, box.half_width, pose.x, pose.y,
                                      pose.theta, *outward)
    return (fx, fy), extent


def robot_contact(
    box_a: Box, pose_a: Pose, box_b: Box, pose_b: Pose, axis: Vector, owner: int
) -> tuple[Vector, Vector]:
    """Contact point P and normal n (unit, from B towards A) of two touching boxes.

    ``axis`` is the unit SAT axis that closed last, pointing from A to B, owned by box
    ``owner``: the face on that axis holds P and the other box's corner (or edge) touches it.
    """
    px, py, nx, ny = kernels.contact(
        box_a.half_length, box_a.half_width, pose_a.x, pose_a.y, pose_a.theta,
        box_b.half_length, box_b.half_width, pose_b.x, pose_b.y, pose_b.theta, *axis, owner)
    return (px, py), (nx, ny)


def impulse(
    body_a: RigidBody, body_b: RigidBody, point: Vector, normal: Vector, restitution: float
) -> float:
    """Impulse magnitude j along the normal (from B to A); 0 when the bodies already separate."""
    ra = (point[0] - body_a.centre[0], point[1] - body_a.centre[1])
    rb = (point[0] - body_b.centre[0], point[1] - body_b.centre[1])
    va, vb = body_a.velocity, body_b.velocity
    return kernels.impulse(va.vx, va.vy, va.omega, *ra, body_a.inverse_mass,
                           body_a.inverse_inertia, vb.vx, vb.vy, vb.omega, *rb,
                           body_b.inverse_mass, body_b.inverse_inertia, *normal, restitution)


def apply_impulse(
    body_a: RigidBody, body_b: RigidBody, point: Vector, normal: Vector, j: float
) -> tuple[Velocity, Velocity]:
    """New velocities: A gets +j n at P, B gets -j n (Newton's third law)."""
    r_ap = _perp((point[0] - body_a.centre[0], point[1] - body_a.centre[1]))
    r_bp = _perp((point[0] - body_b.centre[0], point[1] - body_b.centre[1]))
    jx, jy = j * normal[0], j * normal[1]
    va, vb = body_a.velocity, body_b.velocity
    new_a = Velocity(
        va.vx + jx * body_a.inverse_mass,
        va.vy + jy * body_a.inverse_mass,
        va.omega + _dot(r_ap, (jx, jy)) * body_a.inverse_inertia,
    )
    new_b = Velocity(
        vb.vx - jx * body_b.inverse_mass,
        vb.vy - jy * body_b.inverse_mass,
        vb.omega - _dot(r_bp, (jx, jy)) * body_b.inverse_inertia,
    )
    return new_a, new_b


def collide(
    body_a: RigidBody, body_b: RigidBody, point: Vector, normal: Vector, restitution: float
) -> tuple[Velocity, Velocity]:
    """Velocities after an impulsive, frictionless contact at P with normal n (B to A)."""
    j = impulse(body_a, body_b, point, normal, restitution)
    if j == 0.0:
        return body_a.velocity, body_b.velocity
    return apply_impulse(body_a, body_b, point, normal, j)
