"""The event-ordered contact solver: every contact of the frame, one at a time, earliest first.

The solver the estimator had before contact islands (``islands``), kept as the reference the
bench and the tests compare against. Plain Python over the compiled kernels; its work grows
with how badly robots pile up (``docs/notes/collision.md`` says how it goes).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from mi20.collision import _kernels as kernels
from mi20.collision.broad_phase import broad_phase
from mi20.collision.first_contact import first_contact
from mi20.collision.impulse import RigidBody, collide, robot_contact
from mi20.collision.islands import CONTACT_COLUMNS, canonical_order
from mi20.collision.separation import close_pairs, separate, share
from mi20.geometry import Box, Pose, Velocity, interpolate, wrap_angle

#: Separation looks for neighbours within this much more than touching (m), and again
#: every ``_REFRESH`` passes.
_NEIGHBOUR_MARGIN = 0.02
_REFRESH = 10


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
        return Velocity((self.end.x - self.start.x) / span, (self.end.y - self.start.y) / span,
                        wrap_angle(self.end.theta - self.start.theta) / span)


@dataclass(slots=True)
class _Frame:
    """Working state of one correction: the bodies (robots, then walls) and their motions."""

    boxes: list[Box]
    inv_m: np.ndarray
    inv_i: np.ndarray
    wall: np.ndarray
    motions: list[_Motion]
    dt: float
    physics: bool
    restitution: float
    wall_restitution: float
    refinements: int
    skin: float
    impulses_per_pair: int
    records: list[tuple[float, ...]] = field(default_factory=list)
    impulses: dict[tuple[int, int], int] = field(default_factory=dict)
    resting: set[tuple[int, int]] = field(default_factory=set)

    def restitution_for(self, pair: tuple[int, int]) -> float | None:
        """Restitution of the pair's next impulse this frame: its own first, then 0 for the
        resting contact that follows when their turning brings them together again; None
        once the pair has had its budget of impulses."""
        count = self.impulses.get(pair, 0)
        if count >= self.impulses_per_pair:
            return None
        self.impulses[pair] = count + 1
        if count:
            return 0.0
        return self.wall_restitution if self.wall[list(pair)].any() else self.restitution

    def body(self, k: int, pose: Pose, velocity: Velocity) -> RigidBody:
        return RigidBody((pose.x, pose.y), velocity, float(self.inv_m[k]), float(self.inv_i[k]))


def solve_frame(robots, walls, dt, model, limits):
    """``solve`` for robots (in any order) and walls given apart.

    The same tuples in and arrays out as ``mi20.collision.islands.solve_frame``, but for
    ``limits``: ``(events_per_robot, impulses_per_pair, passes, max_contacts)``.
    """
    half_l, half_w, inv_m, inv_i, last, pred, vel = robots
    wall_l, wall_w, wall_pose = walls
    n, m = last.shape[0], wall_pose.shape[0]
    order = canonical_order(half_l, half_w, inv_m, last, pred)
    bodies = (np.concatenate((half_l[order], wall_l)), np.concatenate((half_w[order], wall_w)),
              np.concatenate((inv_m[order], np.zeros(m))),
              np.concatenate((inv_i[order], np.zeros(m))),
              np.concatenate((np.zeros(n, dtype=bool), np.ones(m, dtype=bool))))
    motion = (np.concatenate((last[order], wall_pose)), np.concatenate((pred[order], wall_pose)),
              np.concatenate((vel[order], np.zeros((m, 3)))))
    pose, velocity, collided, records, resolved, budget_hit = solve(bodies, motion, dt, model,
                                                                    limits)
    back = np.empty(n, dtype=np.int64)
    back[order] = np.arange(n)
    for column in (0, 1):  # robot ranks back to the caller's indices; walls to -1
        ranks = records[:, column].astype(np.int64)
        records[:, column] = np.where(ranks < n, order[np.minimum(ranks, n - 1)], -1)
    return pose[:n][back], velocity[:n][back], collided[:n][back], records, resolved, budget_hit


def solve(bodies, motion, dt, model, limits):
    """Correct one frame, contact by contact, earliest first.

    The same tuples in and arrays out as ``mi20.collision.islands.solve``, but for
    ``limits``: ``(events_per_robot, impulses_per_pair, passes, max_contacts)``: at most
    ``events_per_robot`` contacts a robot, ``impulses_per_pair`` impulses a pair (the second
    and later with restitution 0), ``passes`` static separation passes.
    """
    half_l, half_w, inv_m, inv_i, wall = bodies
    last, pred, vel = motion
    physics, restitution, wall_restitution, refinements, skin = model
    events_per_robot, impulses_per_pair, passes, max_contacts = limits
    n = last.shape[0]
    poses = [(Pose(*a), Pose(*b)) for a, b in zip(last.tolist(), pred.tolist(), strict=True)]
    frame = _Frame([Box(a, b) for a, b in zip(half_l, half_w, strict=True)], inv_m, inv_i,
                   wall, [_Motion(0.0, a, b, Velocity(*v)) for (a, b), v
                          in zip(poses, vel.tolist(), strict=True)],
                   dt, physics, restitution, wall_restitution, refinements, skin,
                   impulses_per_pair)
    movable = ~wall
    pi, pj = broad_phase(half_l, half_w, last, pred, movable, skin)
    candidates = list(zip(pi.tolist(), pj.tolist(), strict=True))
    resolved, converged = _separate(frame, at_start=True, passes=passes)
    budget_hit = not converged
    budget_hit |= _resolve_events(frame, candidates, events_per_robot * int(movable.sum()) + 4)
    resolved += len(frame.records)
    separations, converged = _separate(frame, at_start=False, passes=passes)
    resolved += separations
    budget_hit |= not converged
    pose, velocity = pred.copy(), vel.copy()
    collided = np.zeros(n, dtype=bool)
    for k, m in enumerate(frame.motions):
        if not movable[k] or not m.collided:
            continue
        collided[k] = True
        pose[k] = (m.end.x, m.end.y, wrap_angle(m.end.theta))
        if physics:
            velocity[k] = (m.velocity.vx, m.velocity.vy, m.velocity.omega)
        else:  # the velocity the corrected motion implies
            velocity[k] = ((m.end.x - last[k, 0]) / dt, (m.end.y - last[k, 1]) / dt,
                           wrap_angle(m.end.theta - last[k, 2]) / dt)
    records = np.array(frame.records[:max_contacts], dtype=float).reshape(-1, CONTACT_COLUMNS)
    return pose, velocity, collided, records, resolved, budget_hit


def _may_touch(frame: _Frame, i: int, j: int) -> bool:
    """Broad phase for the rest of the frame: bounding circles around what each sweeps, or a
    wall's own box."""
    if frame.wall[i] and frame.wall[j]:
        return False
    lo, hi = [], []
    for k in (i, j):
        m, box = frame.motions[k], frame.boxes[k]
        if frame.wall[k]:
            c, s = abs(math.cos(m.start.theta)), abs(math.sin(m.start.theta))
            ex = c * box.half_length + s * box.half_width
            ey = s * box.half_length + c * box.half_width
        else:
            ex = ey = box.bounding_radius
        lo.append((min(m.start.x, m.end.x) - ex, min(m.start.y, m.end.y) - ey))
        hi.append((max(m.start.x, m.end.x) + ex, max(m.start.y, m.end.y) + ey))
    return all(lo[0][d] <= hi[1][d] and lo[1][d] <= hi[0][d] for d in (0, 1))


def _pair_event(frame: _Frame, i: int, j: int):
    """Earliest contact of bodies i and j in what is left of the frame, or None."""
    mi, mj = frame.motions[i], frame.motions[j]
    t_lo = max(mi.t0, mj.t0)
    if t_lo >= 1.0 or (i, j) in frame.resting:
        return None
    si, sj = mi.at(t_lo), mj.at(t_lo)
    contact = first_contact(frame.boxes[i], si, mi.end, frame.boxes[j], sj, mj.end,
                            frame.refinements, frame.skin)
    if contact is None:
        return None
    return t_lo + contact.t * (1.0 - t_lo), contact


def _resolve_events(frame: _Frame, candidates: list[tuple[int, int]], budget: int) -> bool:
    """Resolve contacts earliest first until none is left; True if the budget ran out."""
    n = len(frame.motions)
    events = {(i, j): _pair_event(frame, i, j) for i, j in candidates}
    for _ in range(budget):
        best_key, best = None, None
        for key, event in events.items():
            if event is not None and (best is None or event[0] < best[0]):
                best_key, best = key, event
        if best is None:
            return False
        _apply_contact(frame, *best_key, *best)
        for k in best_key:
            if frame.wall[k]:
                continue
            for other in range(n):
                if other == k:
                    continue
                pair = (min(k, other), max(k, other))
                if _may_touch(frame, *pair):
                    events[pair] = _pair_event(frame, *pair)
                else:  # the whole remaining motions are apart: no contact this frame
                    events.pop(pair, None)
    return any(event is not None for event in events.values())


def _apply_contact(frame: _Frame, i: int, j: int, t: float, contact) -> None:
    mi, mj = frame.motions[i], frame.motions[j]
    for k, m in ((i, mi), (j, mj)):
        m.collided = m.collided or not frame.wall[k]
    if contact.axis is None:
        _separate_overlap(frame, i, j, t, contact.pose_a, contact.pose_b)
        return
    pose_i, pose_j = contact.pose_a, contact.pose_b
    point, normal = robot_contact(frame.boxes[i], pose_i, frame.boxes[j], pose_j,
                                  contact.axis, contact.owner)
    frame.records.append((i, j, t, *point, *normal))
    if not frame.physics:  # stay at the pre-collision point; along a wall, slide
        for k, m, pose, sign in ((i, mi, pose_i, 1.0), (j, mj, pose_j, -1.0)):
            if frame.wall[k]:
                continue
            if not (frame.wall[i] or frame.wall[j]):
                m.t0, m.start, m.end = t, pose, pose
                continue
            dx, dy = m.end.x - pose.x, m.end.y - pose.y
            into = sign * (dx * normal[0] + dy * normal[1])
            m.t0, m.start = t, pose
            if into < 0.0:
                m.end = m.end.moved(-into * sign * normal[0], -into * sign * normal[1])
        return
    e = frame.restitution_for((i, j))
    if e is not None:
        body_i = frame.body(i, pose_i, mi.path_velocity(frame.dt))
        body_j = frame.body(j, pose_j, mj.path_velocity(frame.dt))
        vi, vj = collide(body_i, body_j, point, normal, e)
        if (vi, vj) != (body_i.velocity, body_j.velocity):
            for k, m, pose, v in ((i, mi, pose_i, vi), (j, mj, pose_j, vj)):
                if not frame.wall[k]:
                    _finish(frame, m, t, pose, v)
            return
    # The contact point already separates (the robots turn apart while their centres still
    # close) or the pair has had its impulses: resting contact for the rest of the frame,
    # left to the final separation.
    frame.resting.add((i, j))


def _separate_overlap(frame: _Frame, i: int, j: int, t: float, pose_i: Pose,
                      pose_j: Pose) -> None:
    """Bodies already overlapping at t: apart along the minimum translation vector, split in
    inverse proportion to mass, each going on with its motion from there."""
    hit, depth, nx, ny, _ = kernels.penetration(
        frame.boxes[i].half_length, frame.boxes[i].half_width, pose_i.x, pose_i.y, pose_i.theta,
        frame.boxes[j].half_length, frame.boxes[j].half_width, pose_j.x, pose_j.y, pose_j.theta)
    if not hit:
        return
    share_i, share_j = share(frame.inv_m[i], frame.inv_m[j])
    for k, pose, d in ((i, pose_i, -depth * share_i), (j, pose_j, depth * share_j)):
        if d != 0.0:
            m = frame.motions[k]
            m.t0, m.start, m.end = t, pose.moved(d * nx, d * ny), m.end.moved(d * nx, d * ny)
    frame.records.append((i, j, t, (pose_i.x + pose_j.x) / 2, (pose_i.y + pose_j.y) / 2,
                          -nx, -ny))


def _finish(frame: _Frame, m: _Motion, t: float, pose: Pose, v: Velocity) -> None:
    """Finish the frame from the pre-collision point with the new velocity."""
    rest = (1.0 - t) * frame.dt
    m.t0, m.start, m.velocity = t, pose, v
    m.end = Pose(pose.x + rest * v.vx, pose.y + rest * v.vy, pose.theta + rest * v.omega)


def _separate(frame: _Frame, at_start: bool, passes: int) -> tuple[int, bool]:
    """Push apart whatever overlaps, at the start of the frame (moving the whole motion) or
    at its end, in Gauss-Seidel passes over neighbours found every few passes; returns the
    separations made and whether nothing overlaps any more."""
    motions = frame.motions
    start = np.array([(m.start.x, m.start.y, m.start.theta) for m in motions])
    end = np.array([(m.end.x, m.end.y, m.end.theta) for m in motions])
    here = start if at_start else end
    moved = np.zeros(len(motions), dtype=bool)
    radius = np.array([b.bounding_radius for b in frame.boxes])
    separations, left, done = 0, passes, True
    while left > 0:
        pi, pj = close_pairs(here, radius, ~frame.wall, _NEIGHBOUR_MARGIN)
        count, done = separate(here, end, at_start, np.array([b.half_length for b in frame.boxes]),
                               np.array([b.half_width for b in frame.boxes]), frame.inv_m,
                               pi, pj, min(left, _REFRESH), frame.skin, moved,
                               np.zeros((len(motions), 3)), False)
        separations += count
        left -= _REFRESH
        if done and count == 0:
            break  # nothing overlapped, among neighbours found after the last push
        done = done and count == 0  # pushed: converged only once fresh neighbours say so
    for k in np.nonzero(moved)[0]:
        m = motions[k]
        m.start, m.end = Pose(*start[k]), Pose(*end[k])
        m.collided = True
    return separations, done
