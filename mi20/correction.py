"""Pre-collision correction and collision response for all robots of one frame.

Each robot moves uniformly from its last state to its prediction. Contacts are resolved in
time order, the way an event-driven simulator does: the earliest first contact t* of any pair
(or of a robot with a wall) sets both robots back to the pre-collision point; in ``full`` mode
the impulse gives them new velocities and they finish the frame from t* with those, in
``no-physics`` mode they stay at the pre-collision point. Their new motions may meet others,
so the search repeats until no contact is left. A last static pass separates anything still
overlapping along the minimum translation vector, in inverse proportion to mass.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from enum import StrEnum

import numpy as np

from mi20.checks import require
from mi20.field import Field, Wall, first_wall_contact, wall_penetration
from mi20.geometry import (
    Box,
    Pose,
    Vector,
    circles_may_touch,
    interpolate,
    penetration,
    wrap_angle,
)
from mi20.response import (
    RigidBody,
    Velocity,
    collide,
    face_contact_point,
    fixed_body,
    robot_contact,
)
from mi20.sweep import first_contact

#: Separation looks for neighbours within this much more than touching (m), and looks
#: again once a robot has been pushed half as far.
_NEIGHBOUR_MARGIN = 0.02


class CollisionMode(StrEnum):
    """How the estimator handles physically impossible predictions (the paper's three ways)."""

    FULL = "full"
    NO_PHYSICS = "no-physics"
    OFF = "off"


@dataclass(frozen=True, slots=True)
class CorrectionSettings:
    """Parameters of the correction; robots within ``skin`` (m) of each other touch."""

    mode: CollisionMode = CollisionMode.FULL
    restitution: float = 0.05
    wall_restitution: float = 0.3
    walls: bool = True
    refinements: int = 2
    skin: float = 1e-10
    events_per_robot: int = 16
    impulses_per_pair: int = 12
    separation_passes: int = 100

    def __post_init__(self) -> None:
        object.__setattr__(self, "mode", CollisionMode(self.mode))
        for name in ("restitution", "wall_restitution"):
            require(0.0 <= getattr(self, name) <= 1.0, name, "must lie in [0, 1]")
        require(self.refinements >= 0, "refinements", "cannot be negative")
        for name in ("events_per_robot", "impulses_per_pair", "separation_passes"):
            require(getattr(self, name) >= 1, name, "must be at least 1")
        require(0.0 <= self.skin < 1e-6, "skin", "must lie in [0, 1e-6) m")


@dataclass(frozen=True, slots=True)
class MovingBody:
    """A robot during one frame: from its last state to its (uncorrected) prediction."""

    box: Box
    mass: float
    last: Pose
    pred: Pose
    velocity: Velocity


@dataclass(frozen=True, slots=True)
class ContactEvent:
    """One resolved contact: bodies ``a`` and ``b`` (None for a wall) at fraction t, with the
    contact point and the normal (unit, from b towards a)."""

    a: int
    b: int | None
    t: float
    point: Vector
    normal: Vector


@dataclass(frozen=True, slots=True)
class CorrectedBody:
    """A robot's corrected prediction, and whether a contact changed it this frame."""

    pose: Pose
    velocity: Velocity
    collided: bool


@dataclass(frozen=True, slots=True)
class Correction:
    """Result of one frame's correction, in the order the bodies were given."""

    bodies: tuple[CorrectedBody, ...]
    contacts: tuple[ContactEvent, ...]


@dataclass(slots=True)
class _Motion:
    """A body's current plan for the rest of the frame: from ``start`` at t0 to ``end`` at 1."""

    t0: float
    start: Pose
    end: Pose
    velocity: Velocity
    collided: bool = False

    def at(self, t: float) -> Pose:
        if t <= self.t0 or self.t0 >= 1.0:
            return self.start
        return interpolate(self.start, self.end, (t - self.t0) / (1.0 - self.t0))

    def path_velocity(self, dt: float) -> Velocity:
        """Velocity of the planned uniform motion (what the sweep saw)."""
        span = (1.0 - self.t0) * dt
        if span <= 0.0:
            return self.velocity
        return Velocity(
            (self.end.x - self.start.x) / span,
            (self.end.y - self.start.y) / span,
            wrap_angle(self.end.theta - self.start.theta) / span,
        )


@dataclass(slots=True)
class _Frame:
    """Working state of one correction: bodies in canonical order and their motions."""

    bodies: list[MovingBody]
    dt: float
    settings: CorrectionSettings
    walls: tuple[Wall, ...]
    motions: list[_Motion] = field(default_factory=list)
    contacts: list[ContactEvent] = field(default_factory=list)
    impulses: dict[tuple[int, int | None], int] = field(default_factory=dict)
    resting: set[tuple[int, int | None]] = field(default_factory=set)

    def restitution_for(self, pair: tuple[int, int | None], first: float) -> float | None:
        """Restitution of the next impulse of this pair (robot, robot or wall) in this frame:
        the given one first, then 0 for the resting contact that follows when their turning
        brings them together again; None once the pair has had its budget of impulses."""
        count = self.impulses.get(pair, 0)
        if count >= self.settings.impulses_per_pair:
            return None
        self.impulses[pair] = count + 1
        return first if count == 0 else 0.0


def correct(
    bodies: Sequence[MovingBody],
    dt: float,
    settings: CorrectionSettings,
    field_: Field | None = None,
) -> Correction:
    """Correct every prediction for robots overlapping each other or the walls."""
    if settings.mode is CollisionMode.OFF or not bodies:
        unchanged = tuple(CorrectedBody(b.pred, b.velocity, False) for b in bodies)
        return Correction(unchanged, ())
    order = sorted(range(len(bodies)), key=lambda i: _canonical_key(bodies[i]))
    walls = field_.walls if (field_ is not None and settings.walls) else ()
    frame = _Frame([bodies[i] for i in order], dt, settings, walls)
    frame.motions = [_Motion(0.0, b.last, b.pred, b.velocity) for b in frame.bodies]
    candidates = _initial_candidates(frame)  # swept circles: they hold the start circles too
    _separate_statically(frame, at_start=True, neighbours=candidates)
    _resolve_events(frame, candidates)
    # if nothing met, the motions are the swept ones and the broad phase's pairs still hold
    met = any(m.collided for m in frame.motions)
    _separate_statically(frame, neighbours=None if met else candidates)
    result: list[CorrectedBody | None] = [None] * len(bodies)
    for rank, original in enumerate(order):
        m, body = frame.motions[rank], frame.bodies[rank]
        velocity = m.velocity
        if m.collided and settings.mode is CollisionMode.NO_PHYSICS:
            velocity = _implied_velocity(body.last, m.end, dt)
        result[original] = CorrectedBody(m.end, velocity, m.collided)
    contacts = tuple(
        ContactEvent(order[c.a], None if c.b is None else order[c.b], c.t, c.point, c.normal)
        for c in frame.contacts
    )
    return Correction(tuple(r for r in result if r is not None), contacts)


def _implied_velocity(last: Pose, corrected: Pose, dt: float) -> Velocity:
    """The velocity the corrected motion implies. Without the physical model the prediction's
    velocity would still drive through the other robot: kept, it turns every measurement
    update's residual (measured against a position set back) into a push along the old
    velocity, and the estimate runs away while the robots are in contact."""
    if dt <= 0.0:
        return Velocity(0.0, 0.0, 0.0)
    return Velocity((corrected.x - last.x) / dt, (corrected.y - last.y) / dt,
                    wrap_angle(corrected.theta - last.theta) / dt)


def _canonical_key(body: MovingBody) -> tuple[float, ...]:
    """Sort key that makes the result independent of the order the robots come in."""
    return (
        body.last.x, body.last.y, body.last.theta, body.pred.x, body.pred.y, body.pred.theta,
        body.mass, body.box.half_length, body.box.half_width,
    )


def _swept_circle(box: Box, start: Pose, end: Pose) -> tuple[Vector, float]:
    centre = ((start.x + end.x) / 2, (start.y + end.y) / 2)
    return centre, math.hypot(end.x - start.x, end.y - start.y) / 2 + box.bounding_radius


def _initial_candidates(frame: _Frame) -> list[tuple[int, int]]:
    """Broad phase over all pairs at once: swept bounding circles that intersect."""
    n = len(frame.bodies)
    if n < 2:
        return []
    last = np.array([[b.last.x, b.last.y] for b in frame.bodies])
    pred = np.array([[b.pred.x, b.pred.y] for b in frame.bodies])
    radius = np.array([b.box.bounding_radius for b in frame.bodies])
    centre = (last + pred) / 2
    radius = radius + np.linalg.norm(pred - last, axis=1) / 2
    gap = np.linalg.norm(centre[:, None, :] - centre[None, :, :], axis=2)
    near = np.triu(gap < radius[:, None] + radius[None, :], k=1)
    return [(int(i), int(j)) for i, j in zip(*np.nonzero(near), strict=True)]


def _motion_circle(frame: _Frame, k: int) -> tuple[Vector, float]:
    """Circle around everything body k sweeps in the rest of the frame (broad phase)."""
    m = frame.motions[k]
    return _swept_circle(frame.bodies[k].box, m.start, m.end)


def _pair_event(frame: _Frame, i: int, j: int):
    """Earliest contact of bodies i and j in what is left of the frame, or None."""
    mi, mj = frame.motions[i], frame.motions[j]
    t_lo = max(mi.t0, mj.t0)
    if t_lo >= 1.0 or (i, j) in frame.resting:
        return None
    bi, bj = frame.bodies[i].box, frame.bodies[j].box
    si, sj = mi.at(t_lo), mj.at(t_lo)
    ci, ri = _swept_circle(bi, si, mi.end)
    cj, rj = _swept_circle(bj, sj, mj.end)
    if not circles_may_touch(ci, ri, cj, rj):
        return None
    s = frame.settings
    contact = first_contact(bi, si, mi.end, bj, sj, mj.end, s.refinements, s.skin)
    if contact is None:
        return None
    return t_lo + contact.t * (1.0 - t_lo), contact


def _wall_event(frame: _Frame, i: int):
    """Earliest contact of body i with any wall in what is left of the frame, or None."""
    m = frame.motions[i]
    if m.t0 >= 1.0 or (i, None) in frame.resting:
        return None
    s = frame.settings
    box = frame.bodies[i].box
    clear = box.bounding_radius + s.skin
    best = None
    for wall in frame.walls:
        # clearance is linear along the path: both ends far from the wall means all of it is
        far_at_start = wall.clearance(m.start.x, m.start.y) > clear
        if far_at_start and wall.clearance(m.end.x, m.end.y) > clear:
            continue
        hit = first_wall_contact(box, m.start, m.end, wall, s.refinements, s.skin)
        if hit is not None and (best is None or hit.t < best.t):
            best = hit
    if best is None:
        return None
    return m.t0 + best.t * (1.0 - m.t0), best


def _resolve_events(frame: _Frame, candidates: list[tuple[int, int]]) -> None:
    """Resolve contacts earliest first until none is left (or the event budget is spent)."""
    n = len(frame.bodies)
    circles = [_motion_circle(frame, k) for k in range(n)]
    pair_events = {(i, j): _pair_event(frame, i, j) for i, j in candidates}
    wall_events = {i: _wall_event(frame, i) for i in range(n)} if frame.walls else {}
    for _ in range(frame.settings.events_per_robot * n + 4):
        best_key, best = None, None
        for key, event in pair_events.items():
            if event is not None and (best is None or event[0] < best[0]):
                best_key, best = key, event
        for i, event in wall_events.items():
            if event is not None and (best is None or event[0] < best[0]):
                best_key, best = i, event
        if best is None:
            return
        if isinstance(best_key, tuple):
            _apply_pair_contact(frame, *best_key, *best)
            touched = set(best_key)
        else:
            _apply_wall_contact(frame, best_key, *best)
            touched = {best_key}
        for k in touched:
            circles[k] = _motion_circle(frame, k)
        for k in touched:
            (kx, ky), kr = circles[k]
            for other in range(n):
                if other == k:
                    continue
                pair = (min(k, other), max(k, other))
                (ox, oy), orad = circles[other]
                reach = kr + orad
                if (ox - kx) ** 2 + (oy - ky) ** 2 < reach * reach:
                    pair_events[pair] = _pair_event(frame, *pair)
                else:  # the whole remaining motions are apart: no contact this frame
                    pair_events.pop(pair, None)
            if frame.walls:
                wall_events[k] = _wall_event(frame, k)


def _share(inverse_a: float, inverse_b: float) -> tuple[float, float]:
    """How a separation is split: in inverse proportion to mass."""
    total = inverse_a + inverse_b
    if total == 0.0:
        return 0.5, 0.5
    return inverse_a / total, inverse_b / total


def _inverse_mass(mass: float) -> float:
    return 0.0 if math.isinf(mass) else 1.0 / mass


def _apply_pair_contact(frame: _Frame, i: int, j: int, t: float, contact) -> None:
    bi, bj = frame.bodies[i], frame.bodies[j]
    mi, mj = frame.motions[i], frame.motions[j]
    mi.collided = mj.collided = True
    if contact.axis is None:
        _separate_overlap(frame, i, j, t, contact.pose_a, contact.pose_b)
        return
    pose_i, pose_j = contact.pose_a, contact.pose_b
    point, normal = robot_contact(bi.box, pose_i, bj.box, pose_j, contact.axis, contact.owner)
    frame.contacts.append(ContactEvent(i, j, t, point, normal))
    if frame.settings.mode is CollisionMode.NO_PHYSICS:  # stay at the pre-collision point
        _stop(mi, t, pose_i)
        _stop(mj, t, pose_j)
        return
    e = frame.restitution_for((i, j), frame.settings.restitution)
    if e is not None:
        body_i = RigidBody.robot(bi.box, pose_i, mi.path_velocity(frame.dt), bi.mass)
        body_j = RigidBody.robot(bj.box, pose_j, mj.path_velocity(frame.dt), bj.mass)
        vi, vj = collide(body_i, body_j, point, normal, e)
        if (vi, vj) != (body_i.velocity, body_j.velocity):
            _finish(frame, mi, t, pose_i, vi)
            _finish(frame, mj, t, pose_j, vj)
            return
    # The contact point already separates (the robots turn apart while their centres still
    # close) or the pair has had its impulses: resting contact for the rest of the frame,
    # left to the final separation.
    frame.resting.add((i, j))


def _separate_overlap(frame: _Frame, i: int, j: int, t: float, pose_i: Pose, pose_j: Pose) -> None:
    """Robots already overlapping at t: move them apart along the minimum translation
    vector, split in inverse proportion to mass, and let them go on with their motion from
    there (the sweep then sees whether they still drive into each other)."""
    bi, bj = frame.bodies[i], frame.bodies[j]
    mi, mj = frame.motions[i], frame.motions[j]
    overlap = penetration(bi.box, pose_i, bj.box, pose_j)
    if overlap is None:
        return
    share_i, share_j = _share(_inverse_mass(bi.mass), _inverse_mass(bj.mass))
    nx, ny = overlap.normal
    di, dj = -overlap.depth * share_i, overlap.depth * share_j
    for m, pose, d in ((mi, pose_i, di), (mj, pose_j, dj)):
        m.t0, m.start, m.end = t, pose.moved(d * nx, d * ny), m.end.moved(d * nx, d * ny)
    point, normal = robot_contact(bi.box, mi.start, bj.box, mj.start, overlap.normal, overlap.owner)
    frame.contacts.append(ContactEvent(i, j, t, point, normal))


def _apply_wall_contact(frame: _Frame, i: int, t: float, contact) -> None:
    body, m = frame.bodies[i], frame.motions[i]
    wall: Wall = contact.wall
    pose = contact.pose
    if contact.through:  # already through the wall: push it back inside, then go on
        depth = max(0.0, wall_penetration(body.box, pose, wall))
        dx, dy = depth * wall.inward[0], depth * wall.inward[1]
        m.t0, m.start, m.end = t, pose.moved(dx, dy), m.end.moved(dx, dy)
        m.collided = True
        return
    clearance = wall.clearance(pose.x, pose.y)
    foot = (pose.x - clearance * wall.inward[0], pose.y - clearance * wall.inward[1])
    point = face_contact_point(body.box.corners(pose), foot, wall.inward, math.inf)
    frame.contacts.append(ContactEvent(i, None, t, point, wall.inward))
    m.collided = True
    if frame.settings.mode is CollisionMode.NO_PHYSICS:
        _slide_along(m, t, pose, wall, body.box)
        return
    e = frame.restitution_for((i, None), frame.settings.wall_restitution)
    if e is not None:
        robot = RigidBody.robot(body.box, pose, m.path_velocity(frame.dt), body.mass)
        v, _ = collide(robot, fixed_body(foot), point, wall.inward, e)
        if v != robot.velocity:
            _finish(frame, m, t, pose, v)
            return
    frame.resting.add((i, None))


def _slide_along(m: _Motion, t: float, pose: Pose, wall: Wall, box: Box) -> None:
    """Without the physical model a wall only takes away the motion into it: the robot
    goes on from the contact point to its prediction held back inside the field."""
    depth = max(0.0, wall_penetration(box, m.end, wall))
    m.t0, m.start = t, pose
    m.end = m.end.moved(depth * wall.inward[0], depth * wall.inward[1])


def _finish(frame: _Frame, m: _Motion, t: float, pose: Pose, v: Velocity) -> None:
    """Finish the frame from the pre-collision point with the new velocity."""
    rest = (1.0 - t) * frame.dt
    m.t0, m.start, m.velocity = t, pose, v
    m.end = Pose(pose.x + rest * v.vx, pose.y + rest * v.vy, pose.theta + rest * v.omega)


def _stop(m: _Motion, t: float, pose: Pose) -> None:
    """Keep the robot at the pre-collision point for the rest of the frame (the paper's
    correction without the physical model)."""
    m.t0, m.start, m.end = t, pose, pose


def _separate_statically(frame: _Frame, at_start: bool = False,
                         neighbours: list[tuple[int, int]] | None = None) -> None:
    """Push apart whatever overlaps, at the end of the frame or (``at_start``) at its start,
    along the minimum translation vector, in Gauss-Seidel passes. At the start the whole
    motion moves with the robot, so its path is kept. Each pass only looks again at robots
    the previous pass moved, among neighbours found every few passes."""
    skin = frame.settings.skin
    radius = np.array([b.box.bounding_radius for b in frame.bodies])
    reach = radius[:, None] + radius[None, :] + _NEIGHBOUR_MARGIN

    def pose(m: _Motion) -> Pose:
        return m.start if at_start else m.end

    drift = [0.0] * len(frame.bodies)  # how far each robot moved since neighbours were found

    def move(k: int, dx: float, dy: float) -> None:
        m = frame.motions[k]
        m.end = m.end.moved(dx, dy)
        if at_start:
            m.start = m.start.moved(dx, dy)
        m.collided = True
        drift[k] += math.hypot(dx, dy)

    dirty = set(range(len(frame.bodies)))
    for _ in range(frame.settings.separation_passes):
        if neighbours is None or max(drift) > _NEIGHBOUR_MARGIN / 2:
            neighbours = _close_pairs([pose(m) for m in frame.motions], reach)
            drift = [0.0] * len(frame.bodies)
        moved: set[int] = set()
        for i, j in neighbours:
            if i not in dirty and j not in dirty:
                continue
            bi, mi, bj, mj = frame.bodies[i], frame.motions[i], frame.bodies[j], frame.motions[j]
            overlap = penetration(bi.box, pose(mi), bj.box, pose(mj))
            if overlap is None or overlap.depth <= skin:
                continue
            share_i, share_j = _share(_inverse_mass(bi.mass), _inverse_mass(bj.mass))
            nx, ny = overlap.normal
            move(i, -overlap.depth * share_i * nx, -overlap.depth * share_i * ny)
            move(j, overlap.depth * share_j * nx, overlap.depth * share_j * ny)
            moved.update((i, j))
        for i in dirty:
            body, m = frame.bodies[i], frame.motions[i]
            for wall in frame.walls:
                here = pose(m)
                if wall.clearance(here.x, here.y) > body.box.bounding_radius:
                    continue
                depth = wall_penetration(body.box, here, wall)
                if depth > skin:
                    move(i, depth * wall.inward[0], depth * wall.inward[1])
                    moved.add(i)
        if not moved:
            return
        dirty = moved


def _close_pairs(poses: list[Pose], reach: np.ndarray) -> list[tuple[int, int]]:
    """Pairs whose bounding circles at these poses intersect."""
    if len(poses) < 2:
        return []
    centres = np.array([[p.x, p.y] for p in poses])
    gap = np.linalg.norm(centres[:, None, :] - centres[None, :, :], axis=2)
    near = np.triu(gap < reach, k=1)
    return [(int(i), int(j)) for i, j in zip(*np.nonzero(near), strict=True)]
