"""The bounded contact solver: contact islands, time-of-impact sub-steps, sequential impulses.

Every robot moves uniformly from its last estimate to its prediction during the frame. A
broad phase over all pairs (swept boxes, grown by how far an impulse could push a robot
within the frame) finds the pairs that may touch; robots linked by such pairs form an island,
and islands are solved independently. Within an island, time advances from contact to
contact: the earliest first contact t* of any of its pairs (the paper's pre-collision point,
``kernels.first_contact``) moves every robot of the island to where it is at t*; every pair
touching then gets its impulse in a few sequential-impulse passes (for a lone contact the
first pass is exactly the paper's j = -(1 + e) v_AB.n / ..., later passes let a push travel
along a row of touching robots), and the robots finish the frame with their new velocities.
A pair that meets again after its impulses (turning brings it back: a robot spinning while
pushed) is resting contact: both robots stop turning and closing in on each other for the
rest of the frame. A pair touching at a contact time meets then if it closes in along its
contact axis or its paths end pressed together, and not at all if it only slides along
itself; an impulse too small to change a velocity by 1e-9 m/s is none. These replace exact
comparisons on which the solver's choices hung on rounding (the batched and the filterpy
filters, 1e-13 apart, took different branches). A robot no impulse moves (infinite mass)
stops at its contact, or slides along a wall.
At most ``substeps`` contact times are resolved per island; if contacts are left, each robot
of a pair still to meet stops at its first meeting, the rest of the island drives on, and a
bounded static separation takes what still overlaps (including a robot that drove on into
one that stopped). So the work per frame grows with the number of robots, not with how badly
they pile up, and the result says whether a budget ran out.
"""

from __future__ import annotations

import math

import numpy as np

from mi20.collision import _kernels as kernels
from mi20.collision.separation import separate, share
from mi20.jit import njit

#: Events closer together than this (fraction of the frame) are one contact time.
_SIMULTANEOUS = 1e-9
#: Room (m) the broad phase leaves for what separating robots overlapping at the start of
#: the frame moves them (vision noise: a millimetre or two); deeper overlaps get more.
_START_MARGIN = 0.01
#: Pairs this close (m) at a contact time take part in its impulses.
_TOUCHING = 1e-6
#: A contact whose impulses change its normal velocity by less than this (m/s) gave none:
#: rounding leaves 1e-17 where a push is exactly zero, and counting that as a push would make
#: the solver's choices (resting, bounce or not) hang on the last bits of its input.
_NO_PUSH = 1e-9
#: A pair meets again after its impulse when turning brings it back together (a rod's
#: bounces, closer each time): after this many impulses in a frame it is resting contact,
#: left to the separation, and no longer spends the island's contact times.
_IMPULSES_PER_PAIR = 2
#: Columns of the contact records: robot a, robot b, t, contact point x, y, normal x, y.
CONTACT_COLUMNS = 7


@njit(cache=True)
def _pose_at(k, t, movable, t0, start, end, last, pred, out):
    """Pose of body k at frame fraction t: on its current motion (movable) or its given one."""
    if movable[k]:
        if t <= t0[k] or t0[k] >= 1.0:
            out[0], out[1], out[2] = start[k, 0], start[k, 1], start[k, 2]
            return
        f = (t - t0[k]) / (1.0 - t0[k])
        a, b = start, end
    else:
        f = t
        a, b = last, pred
    out[0] = a[k, 0] + f * (b[k, 0] - a[k, 0])
    out[1] = a[k, 1] + f * (b[k, 1] - a[k, 1])
    out[2] = a[k, 2] + f * kernels.wrap(b[k, 2] - a[k, 2])


@njit(cache=True)
def _find(parent, k):
    while parent[k] != k:
        parent[k] = parent[parent[k]]
        k = parent[k]
    return k


@njit(cache=True)
def _broad_phase(half_l, half_w, last, pred, movable, margin):
    """Candidate pairs (i < j, at least one movable) whose swept boxes come within ``margin``
    of each other: movable bodies (robots) sweep a circle along their path, walls are their
    own box."""
    n = last.shape[0]
    lo = np.empty((n, 2))
    hi = np.empty((n, 2))
    for k in range(n):
        if movable[k]:
            r = math.hypot(half_l[k], half_w[k]) + margin
            ex, ey = r, r
        else:  # a wall: its own box
            c, s = abs(math.cos(last[k, 2])), abs(math.sin(last[k, 2]))
            ex, ey = c * half_l[k] + s * half_w[k], s * half_l[k] + c * half_w[k]
        for d, e in ((0, ex), (1, ey)):
            lo[k, d] = min(last[k, d], pred[k, d]) - e
            hi[k, d] = max(last[k, d], pred[k, d]) + e
    count = 0
    pi = np.empty(n * (n - 1) // 2, np.int64)
    pj = np.empty(n * (n - 1) // 2, np.int64)
    for i in range(n):
        if not movable[i]:
            continue
        for j in range(n):
            if j == i or (j < i and movable[j]):  # each pair once, the robot first
                continue
            if lo[i, 0] > hi[j, 0] or lo[j, 0] > hi[i, 0]:
                continue
            if lo[i, 1] > hi[j, 1] or lo[j, 1] > hi[i, 1]:
                continue
            pi[count], pj[count] = i, j
            count += 1
    return pi[:count], pj[:count]


@njit(cache=True)
def _deepest_overlap(half_l, half_w, last, pi, pj):
    """The deepest overlap at the frame's start among the candidate pairs (two robots, or a
    robot and a wall): separating them pushes a robot about that far, which the broad
    phase must allow for."""
    deepest = 0.0
    for p in range(pi.shape[0]):
        i, j = pi[p], pj[p]
        hit, depth, _, _, _ = kernels.penetration(
            half_l[i], half_w[i], last[i, 0], last[i, 1], last[i, 2],
            half_l[j], half_w[j], last[j, 0], last[j, 1], last[j, 2])
        if hit:
            deepest = max(deepest, depth)
    return deepest


@njit(cache=True)
def _islands(n, pi, pj, movable):
    """Island of every movable body (-1 for walls) and of every pair, and their count:
    robots linked by candidate pairs; a wall links nothing."""
    parent = np.arange(n)
    for p in range(pi.shape[0]):
        i, j = pi[p], pj[p]
        if movable[i] and movable[j]:
            ri, rj = _find(parent, i), _find(parent, j)
            if ri != rj:
                parent[max(ri, rj)] = min(ri, rj)
    label = -np.ones(n, np.int64)
    count = 0
    for k in range(n):
        if movable[k]:
            r = _find(parent, k)
            if label[r] < 0:
                label[r] = count
                count += 1
            label[k] = label[r]
    pair_island = np.empty(pi.shape[0], np.int64)
    for p in range(pi.shape[0]):
        pair_island[p] = label[pi[p]] if movable[pi[p]] else label[pj[p]]
    return label, pair_island, count


@njit(cache=True)
def _reach(a, b, hl, hw, moving):
    """A circle around all a body sweeps from pose a to pose b: (x, y, radius). A wall (not
    moving) is its box's circumscribed circle only along its face: its half-width and the
    distance along it are taken exactly by ``_apart``."""
    cx, cy = 0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])
    return cx, cy, 0.5 * math.hypot(b[0] - a[0], b[1] - a[1]) + math.hypot(hl, hw)


@njit(cache=True)
def _apart(pa, ea, hla, hwa, moving_a, pb, eb, hlb, hwb, moving_b, skin):
    """True if two bodies cannot touch in the rest of the frame: the circles around what
    each sweeps are apart (for a wall, the robot's circle is clear of its box's slab)."""
    if moving_a and moving_b:
        ax, ay, ra = _reach(pa, ea, hla, hwa, True)
        bx, by, rb = _reach(pb, eb, hlb, hwb, True)
        return math.hypot(bx - ax, by - ay) > ra + rb + skin
    if moving_a:  # b is a wall
        return _clear_of_wall(pa, ea, hla, hwa, pb, hlb, hwb, skin)
    return _clear_of_wall(pb, eb, hlb, hwb, pa, hla, hwa, skin)


@njit(cache=True)
def _pressed(ea, eb, hla, hwa, hlb, hwb):
    """Whether two boxes at the ends of their paths overlap by more than ``_TOUCHING``."""
    hit, depth, _, _, _ = kernels.penetration(hla, hwa, ea[0], ea[1], ea[2],
                                              hlb, hwb, eb[0], eb[1], eb[2])
    return hit and depth > _TOUCHING


@njit(cache=True)
def _clear_of_wall(a, b, hl, hw, wall, wl, ww, skin):
    """A robot sweeping from a to b stays clear of a wall's box: its swept circle lies
    beyond the box's long sides or ends."""
    cx, cy, r = _reach(a, b, hl, hw, True)
    c, s = math.cos(wall[2]), math.sin(wall[2])
    dx, dy = cx - wall[0], cy - wall[1]
    return abs(-s * dx + c * dy) > ww + r + skin or abs(c * dx + s * dy) > wl + r + skin


@njit(cache=True)
def _path_velocity(k, dt, movable, t0, start, end, last, pred, out):
    """Velocity of body k's current uniform motion (what the sweep saw)."""
    if movable[k]:
        span = (1.0 - t0[k]) * dt
        a, b = start, end
    else:
        span = dt
        a, b = last, pred
    if span <= 0.0:
        out[0] = out[1] = out[2] = 0.0
        return
    out[0] = (b[k, 0] - a[k, 0]) / span
    out[1] = (b[k, 1] - a[k, 1]) / span
    out[2] = kernels.wrap(b[k, 2] - a[k, 2]) / span


@njit(cache=True)
def solve(half_l, half_w, inv_m, inv_i, wall, last, pred, vel, dt, physics, restitution,
          wall_restitution, refinements, skin, substeps, iterations, passes, max_contacts):
    """Correct one frame. Bodies: half sizes, inverse mass and inertia (0 for walls and for
    robots of infinite mass), which are walls, last pose, prediction and predicted velocity
    (N x 3).

    ``physics`` False is the paper's correction without the physical model: robots stop at
    their pre-collision point, and a wall only takes away the motion into it. Returns (pose,
    velocity, collided, contact records (K x 7), contacts resolved, budget hit).
    """
    n = last.shape[0]
    movable = ~wall  # robots have motions a contact may change; a robot of infinite mass
    pose = pred.copy()  # is never pushed (its inverse mass is 0), but it can be stopped
    velocity = vel.copy()
    collided = np.zeros(n, np.bool_)
    records = np.empty((max_contacts, CONTACT_COLUMNS))
    kept = np.zeros(1, np.int64)  # records written
    resolved = 0
    budget_hit = False
    if n == 0 or dt <= 0.0:
        return pose, velocity, collided, records[:0], resolved, budget_hit

    furthest = 0.0  # an impulse pushes a robot at most about as far as the fastest moves
    for k in range(n):
        if movable[k] and inv_m[k] > 0.0:
            furthest = max(furthest, math.hypot(pred[k, 0] - last[k, 0], pred[k, 1] - last[k, 1]))
    e_max = max(restitution, wall_restitution) if physics else 0.0
    margin = (1.0 + e_max) * furthest + skin
    pi, pj = _broad_phase(half_l, half_w, last, pred, movable, margin + _START_MARGIN)
    deepest = _deepest_overlap(half_l, half_w, last, pi, pj)  # overlapping pairs are in it
    if 2.0 * deepest > _START_MARGIN:  # pushing them apart may reach further: look again
        pi, pj = _broad_phase(half_l, half_w, last, pred, movable, margin + 2.0 * deepest)
    n_pairs = pi.shape[0]
    if n_pairs == 0:
        return pose, velocity, collided, records[:0], resolved, budget_hit
    _, pair_island, n_islands = _islands(n, pi, pj, movable)

    t0 = np.zeros(n)
    start = last.copy()
    end = pred.copy()
    changed = np.zeros(n, np.bool_)  # its motion was changed by a contact
    current = vel.copy()  # each body's velocity, as the contacts leave it
    moved = np.zeros(n, np.bool_)  # pushed apart by the static separation
    kicked = np.zeros(n, np.bool_)  # given an impulse at the current contact time
    stop_at = np.full(n, math.inf)  # out of contact times: where each robot stops
    impulses = np.zeros(n_pairs, np.int64)  # contacts each pair had this frame ...
    impulse_time = -np.ones(n_pairs)  # ... and when its last one was
    resting = np.zeros(n_pairs, np.bool_)  # touching without a push: left to the separation
    toi = np.empty(n_pairs)
    axes = np.empty((n_pairs, 2))
    has_axis = np.zeros(n_pairs, np.bool_)
    owner = np.zeros(n_pairs, np.int64)
    pa = np.empty(3)
    pb = np.empty(3)
    va = np.empty(3)
    v = np.zeros((n, 3))
    contact = np.zeros((n_pairs, 8))  # px, py, nx, ny, k_eff, target, accumulated j, in use
    order = np.argsort(pair_island, kind="mergesort")
    first = 0
    for island in range(n_islands):
        last_pair = first
        while last_pair < n_pairs and pair_island[order[last_pair]] == island:
            last_pair += 1
        pairs = order[first:last_pair]
        first = last_pair
        if pairs.shape[0] == 0:
            continue
        # 1. robots already overlapping when the frame starts (vision noise, or one pressed
        # into another): apart first, each with its whole path, without their approach
        count, done = separate(start, end, True, half_l, half_w, inv_m, pi[pairs], pj[pairs],
                               passes, skin, moved, current, physics)
        resolved += count
        budget_hit |= not done
        # 2. contact times, earliest first, at most `substeps` of them
        t_now = 0.0
        for step in range(substeps + 1):
            t_min = math.inf
            for q in range(pairs.shape[0]):
                p = pairs[q]
                toi[p] = math.inf
                if resting[p]:
                    continue
                i, j = pi[p], pj[p]
                _pose_at(i, t_now, movable, t0, start, end, last, pred, pa)
                _pose_at(j, t_now, movable, t0, start, end, last, pred, pb)
                ei = end[i] if movable[i] else pred[i]
                ej = end[j] if movable[j] else pred[j]
                if _apart(pa, ei, half_l[i], half_w[i], movable[i],
                          pb, ej, half_l[j], half_w[j], movable[j], skin):
                    continue
                gap, tax, tay, town = kernels.widest_axis(
                    half_l[i], half_w[i], pa[0], pa[1], pa[2],
                    half_l[j], half_w[j], pb[0], pb[1], pb[2])
                if abs(gap) <= _TOUCHING:
                    # touching now (a contact time leaves a pair `skin` apart): they meet now
                    # if they close in along their contact axis or their paths end pressed
                    # together, and not at all if they only slide along each other. Asking
                    # the sweep instead would hang on rounding (a gap of skin less 1e-17 is
                    # a contact now, plus 1e-17 one much later)
                    closing = ((ej[0] - pb[0]) - (ei[0] - pa[0])) * tax \
                        + ((ej[1] - pb[1]) - (ei[1] - pa[1])) * tay
                    if closing >= -_TOUCHING and not _pressed(
                            ei, ej, half_l[i], half_w[i], half_l[j], half_w[j]):
                        continue
                    found, t, has, ax, ay, own = True, 0.0, True, tax, tay, town
                else:
                    found, t, _, _, has, ax, ay, own = kernels.first_contact(
                        half_l[i], half_w[i], pa[0], pa[1], pa[2], ei[0], ei[1], ei[2],
                        half_l[j], half_w[j], pb[0], pb[1], pb[2], ej[0], ej[1], ej[2],
                        refinements, skin)
                if found:
                    at = t_now + t * (1.0 - t_now)
                    if impulses[p] >= _IMPULSES_PER_PAIR or at <= impulse_time[p] + _SIMULTANEOUS:
                        # met again after its impulses, or the instant they were given: their
                        # turning brings them back together (a rod's bounces, a robot turning
                        # on the spot while pushed). Pressed together, two robots stop turning
                        # for the rest of the frame, while a robot on a wall turns on (it
                        # pivots on a post into a goal): resting contact, left to the separation
                        resting[p] = True
                        if movable[i] and movable[j]:
                            for k in (i, j):
                                _hold_heading(k, t_now, movable, t0, start, end, last, pred,
                                              current, collided, changed, pa)
                            _stop_approach(i, j, t_now, dt, has, ax, ay, inv_m, start, end,
                                           current)
                        continue
                    toi[p] = at
                    has_axis[p], axes[p, 0], axes[p, 1], owner[p] = has, ax, ay, own
                    t_min = min(t_min, toi[p])
            if t_min == math.inf:
                break
            if step == substeps:  # contacts left over: each robot of a pair still to meet
                budget_hit = True  # stops at its first meeting (instead of passing through);
                stop_at[:] = math.inf  # the rest of the island drives on
                for q in range(pairs.shape[0]):
                    p = pairs[q]
                    for k in (pi[p], pj[p]):
                        if movable[k]:
                            stop_at[k] = min(stop_at[k], toi[p])
                for q in range(pairs.shape[0]):
                    for k in (pi[pairs[q]], pj[pairs[q]]):
                        if stop_at[k] < math.inf:
                            _pose_at(k, stop_at[k], movable, t0, start, end, last, pred, pa)
                            start[k, 0], start[k, 1], start[k, 2] = pa[0], pa[1], pa[2]
                            end[k, 0], end[k, 1], end[k, 2] = pa[0], pa[1], pa[2]
                            t0[k] = stop_at[k]
                            stop_at[k] = math.inf
                            collided[k] = changed[k] = True
                break
            t_now = t_min
            _advance(pairs, pi, pj, t_now, dt, movable, t0, start, end, last, pred, v, pa, va)
            in_contact = _contacts(pairs, pi, pj, t_now, t_min, physics, restitution,
                                   wall_restitution, skin, half_l, half_w, inv_m, inv_i, wall,
                                   movable, t0, start, end, last, pred, v, toi, has_axis, axes,
                                   owner, impulses, contact, pa, pb)
            for q in range(pairs.shape[0]):  # overlapping at t*: apart, then on
                p = pairs[q]
                if toi[p] <= t_min + _SIMULTANEOUS and not has_axis[p]:
                    resolved += _separate_pair(pi[p], pj[p], t_now, half_l, half_w, inv_m,
                                               movable, t0, start, end, last, pred, collided,
                                               records, kept, pa, pb)
            if in_contact == 0:
                continue
            if physics:
                _impulses(pairs, pi, pj, contact, v, inv_m, inv_i, movable, t_now,
                          t0, start, end, last, pred, iterations, pa, pb)
            for q in range(pairs.shape[0]):
                p = pairs[q]
                kicked[pi[p]] = kicked[pj[p]] = False
            for q in range(pairs.shape[0]):
                p = pairs[q]
                if contact[p, 7] == 0.0:
                    continue
                i, j = pi[p], pj[p]
                if physics and contact[p, 4] <= 0.0:
                    # no impulse moves either (a robot of infinite mass against a wall or
                    # another): meeting now, it stops at the contact, or slides along the
                    # wall; merely touching (no contact time now), it goes on
                    if toi[p] > t_min + _SIMULTANEOUS:
                        continue
                    _stop_immovable(i, j, t_now, dt, wall, movable, contact[p, 2],
                                    contact[p, 3], start, end, v, collided, changed)
                    impulses[p] += 1
                    impulse_time[p] = t_now
                    resolved += 1
                    _record_point(records, kept, i, j, t_now, contact[p, 0], contact[p, 1],
                                  contact[p, 2], contact[p, 3])
                    continue
                if physics and contact[p, 6] * contact[p, 4] <= _NO_PUSH:
                    if toi[p] <= t_min + _SIMULTANEOUS:  # its contact point already parts
                        resting[p] = True
                    continue
                kicked[i], kicked[j] = movable[i], movable[j]
                impulses[p] += 1
                impulse_time[p] = t_now
                resolved += 1
                _record_point(records, kept, i, j, t_now, contact[p, 0], contact[p, 1],
                              contact[p, 2], contact[p, 3])
                for k in (i, j):
                    if movable[k]:
                        collided[k] = changed[k] = True
                if not physics:
                    _stop_or_slide(i, j, wall, contact[p, 2], contact[p, 3], start, end)
            if physics:  # finish the frame from t* with the new velocities
                for q in range(pairs.shape[0]):
                    for k in (pi[pairs[q]], pj[pairs[q]]):
                        if movable[k] and changed[k] and t0[k] == t_now:
                            rest = (1.0 - t_now) * dt
                            end[k, 0] = start[k, 0] + rest * v[k, 0]
                            end[k, 1] = start[k, 1] + rest * v[k, 1]
                            end[k, 2] = start[k, 2] + rest * v[k, 2]
                            current[k, 0], current[k, 1], current[k, 2] = v[k, 0], v[k, 1], v[k, 2]
            for q in range(pairs.shape[0]):  # a resting pair one of whose robots was
                p = pairs[q]  # pushed now may be driven together again: watch it
                if resting[p] and (kicked[pi[p]] or kicked[pj[p]]):
                    resting[p] = False
        # 3. what still overlaps at the end of the frame
        count, done = separate(end, end, False, half_l, half_w, inv_m, pi[pairs], pj[pairs],
                               passes, skin, moved, current, physics)
        resolved += count
        budget_hit |= not done
    for k in range(n):
        if not movable[k] or not (collided[k] or moved[k] or changed[k]):
            continue
        collided[k] = True
        pose[k, 0], pose[k, 1], pose[k, 2] = end[k, 0], end[k, 1], kernels.wrap(end[k, 2])
        if physics:  # its velocity after the impulses and the separation
            velocity[k, 0], velocity[k, 1], velocity[k, 2] = current[k, 0], current[k, 1], \
                current[k, 2]
        else:  # the velocity the corrected motion implies
            velocity[k, 0] = (end[k, 0] - last[k, 0]) / dt
            velocity[k, 1] = (end[k, 1] - last[k, 1]) / dt
            velocity[k, 2] = kernels.wrap(end[k, 2] - last[k, 2]) / dt
    return pose, velocity, collided, records[:kept[0]], resolved, budget_hit


@njit(cache=True)
def _advance(pairs, pi, pj, t_now, dt, movable, t0, start, end, last, pred, v, pa, va):
    """Every robot of the island to where it is at t_now, and its velocity there."""
    for q in range(pairs.shape[0]):
        for k in (pi[pairs[q]], pj[pairs[q]]):
            if movable[k] and t0[k] < t_now:
                _pose_at(k, t_now, movable, t0, start, end, last, pred, pa)
                start[k, 0], start[k, 1], start[k, 2] = pa[0], pa[1], pa[2]
                t0[k] = t_now
            _path_velocity(k, dt, movable, t0, start, end, last, pred, va)
            v[k, 0], v[k, 1], v[k, 2] = va[0], va[1], va[2]


@njit(cache=True)
def _contacts(pairs, pi, pj, t_now, t_min, physics, restitution, wall_restitution, skin,
              half_l, half_w, inv_m, inv_i, wall, movable, t0, start, end, last, pred, v,
              toi, has_axis, axes, owner, impulses, contact, pa, pb):
    """Which pairs take part in the impulses at t_now, with contact point, normal, effective
    mass and target normal velocity: the pairs whose first contact is now, and (with the
    physical model) every other pair touching now, so a push travels along a row."""
    in_contact = 0
    for q in range(pairs.shape[0]):
        p = pairs[q]
        contact[p, 7] = 0.0
        event = toi[p] <= t_min + _SIMULTANEOUS
        if event and not has_axis[p]:
            continue  # overlapping: separated instead
        if not event and not physics:
            continue
        i, j = pi[p], pj[p]
        _pose_at(i, t_now, movable, t0, start, end, last, pred, pa)
        _pose_at(j, t_now, movable, t0, start, end, last, pred, pb)
        if event:
            ax, ay, own = axes[p, 0], axes[p, 1], owner[p]
        else:
            g, ax, ay, own = kernels.widest_axis(half_l[i], half_w[i], pa[0], pa[1], pa[2],
                                                 half_l[j], half_w[j], pb[0], pb[1], pb[2])
            if g > _TOUCHING + skin:
                continue
        px, py, nx, ny = kernels.contact(half_l[i], half_w[i], pa[0], pa[1], pa[2],
                                         half_l[j], half_w[j], pb[0], pb[1], pb[2], ax, ay, own)
        rix, riy, rjx, rjy = px - pa[0], py - pa[1], px - pb[0], py - pb[1]
        k_eff = kernels.effective_mass(rix, riy, rjx, rjy, nx, ny,
                                       inv_m[i], inv_i[i], inv_m[j], inv_i[j])
        closing = kernels.approach_speed(v[i, 0], v[i, 1], v[i, 2], rix, riy,
                                         v[j, 0], v[j, 1], v[j, 2], rjx, rjy, nx, ny)
        e = wall_restitution if (wall[i] or wall[j]) else restitution
        if impulses[p] > 0:
            e = 0.0  # turned back into each other: resting contact now
        contact[p, 0], contact[p, 1], contact[p, 2], contact[p, 3] = px, py, nx, ny
        contact[p, 4] = k_eff
        contact[p, 5] = -e * closing if closing < 0.0 else 0.0
        contact[p, 6] = 0.0
        contact[p, 7] = 1.0
        in_contact += 1
    return in_contact


@njit(cache=True)
def _separate_pair(i, j, t_now, half_l, half_w, inv_m, movable, t0, start, end, last, pred,
                   collided, records, kept, pa, pb):
    """Two robots found overlapping at t_now: apart along the minimum translation vector,
    each keeping the rest of its motion. Returns 1 if they were separated."""
    _pose_at(i, t_now, movable, t0, start, end, last, pred, pa)
    _pose_at(j, t_now, movable, t0, start, end, last, pred, pb)
    hit, depth, nx, ny, _ = kernels.penetration(half_l[i], half_w[i], pa[0], pa[1], pa[2],
                                                half_l[j], half_w[j], pb[0], pb[1], pb[2])
    if not hit:
        return 0
    share_i, share_j = share(inv_m[i], inv_m[j])
    for k, d in ((i, -depth * share_i), (j, depth * share_j)):
        if d != 0.0:
            start[k, 0] += d * nx
            start[k, 1] += d * ny
            end[k, 0] += d * nx
            end[k, 1] += d * ny
            collided[k] = True
    _record(records, kept, i, j, t_now, pa, pb, nx, ny)
    return 1


@njit(cache=True)
def _impulses(pairs, pi, pj, contact, v, inv_m, inv_i, movable, t_now, t0, start, end, last,
              pred, iterations, pa, pb):
    """Sequential impulses over the pairs in contact: each pass gives each contact the impulse
    that brings its normal velocity to its target (its restitution's bounce, or 0), keeping
    the accumulated impulse of every contact a push (j >= 0)."""
    for _ in range(iterations):
        for q in range(pairs.shape[0]):
            p = pairs[q]
            if contact[p, 7] == 0.0 or contact[p, 4] <= 0.0:  # none, or no impulse moves it
                continue
            i, j = pi[p], pj[p]
            _pose_at(i, t_now, movable, t0, start, end, last, pred, pa)
            _pose_at(j, t_now, movable, t0, start, end, last, pred, pb)
            px, py, nx, ny = contact[p, 0], contact[p, 1], contact[p, 2], contact[p, 3]
            rix, riy, rjx, rjy = px - pa[0], py - pa[1], px - pb[0], py - pb[1]
            closing = kernels.approach_speed(v[i, 0], v[i, 1], v[i, 2], rix, riy,
                                             v[j, 0], v[j, 1], v[j, 2], rjx, rjy, nx, ny)
            dj = (contact[p, 5] - closing) / contact[p, 4]
            total = max(0.0, contact[p, 6] + dj)
            dj = total - contact[p, 6]
            contact[p, 6] = total
            if dj == 0.0:
                continue
            jx, jy = dj * nx, dj * ny
            v[i, 0] += jx * inv_m[i]
            v[i, 1] += jy * inv_m[i]
            v[i, 2] += (-riy * jx + rix * jy) * inv_i[i]
            v[j, 0] -= jx * inv_m[j]
            v[j, 1] -= jy * inv_m[j]
            v[j, 2] -= (-rjy * jx + rjx * jy) * inv_i[j]


@njit(cache=True)
def _hold_heading(k, t_now, movable, t0, start, end, last, pred, current, collided, changed,
                  pa):
    """Robot k keeps the heading it has at t_now for the rest of the frame (its motion
    along its path goes on): a contact that keeps meeting it stops it turning."""
    if t0[k] < t_now:
        _pose_at(k, t_now, movable, t0, start, end, last, pred, pa)
        start[k, 0], start[k, 1], start[k, 2] = pa[0], pa[1], pa[2]
        t0[k] = t_now
    end[k, 2] = start[k, 2]
    current[k, 2] = 0.0
    collided[k] = changed[k] = True


@njit(cache=True)
def _stop_approach(i, j, t_now, dt, has_axis, ax, ay, inv_m, start, end, current):
    """Robots i and j, both at t_now (``_hold_heading``), stop closing in on each other along
    their contact axis for the rest of the frame (shared as a push is): resting contact is
    touching, not driving through each other until the end's separation, which could only
    guess which side each belongs on."""
    rest = (1.0 - t_now) * dt
    if rest <= 0.0:
        return
    dx, dy = start[j, 0] - start[i, 0], start[j, 1] - start[i, 1]
    if has_axis:
        nx, ny = ax, ay
    else:
        norm = math.hypot(dx, dy)
        if norm == 0.0:
            return
        nx, ny = dx / norm, dy / norm
    if nx * dx + ny * dy < 0.0:  # from i to j
        nx, ny = -nx, -ny
    uix, uiy = (end[i, 0] - start[i, 0]) / rest, (end[i, 1] - start[i, 1]) / rest
    ujx, ujy = (end[j, 0] - start[j, 0]) / rest, (end[j, 1] - start[j, 1]) / rest
    closing = (ujx - uix) * nx + (ujy - uiy) * ny
    if closing >= 0.0:
        return
    share_i, share_j = share(inv_m[i], inv_m[j])
    uix, uiy = uix + share_i * closing * nx, uiy + share_i * closing * ny
    ujx, ujy = ujx - share_j * closing * nx, ujy - share_j * closing * ny
    end[i, 0], end[i, 1] = start[i, 0] + rest * uix, start[i, 1] + rest * uiy
    end[j, 0], end[j, 1] = start[j, 0] + rest * ujx, start[j, 1] + rest * ujy
    current[i, 0], current[i, 1] = uix, uiy
    current[j, 0], current[j, 1] = ujx, ujy


@njit(cache=True)
def _stop_immovable(i, j, t_now, dt, wall, movable, nx, ny, start, end, v, collided, changed):
    """``_stop_or_slide`` for bodies no impulse moves, with the physical model: their
    velocities (``v``, with which they finish the frame) follow the motion left to them."""
    _stop_or_slide(i, j, wall, nx, ny, start, end)
    rest = (1.0 - t_now) * dt
    for k in (i, j):
        if movable[k]:
            if rest > 0.0:
                v[k, 0] = (end[k, 0] - start[k, 0]) / rest
                v[k, 1] = (end[k, 1] - start[k, 1]) / rest
                v[k, 2] = kernels.wrap(end[k, 2] - start[k, 2]) / rest
            collided[k] = changed[k] = True


@njit(cache=True)
def _stop_or_slide(i, j, wall, nx, ny, start, end):
    """Without the physical model: robots in contact stay at their pre-collision point; one
    against a wall keeps the part of its motion along it."""
    for k, sign in ((i, 1.0), (j, -1.0)):
        if wall[k]:
            continue
        if not (wall[i] or wall[j]):
            end[k, 0], end[k, 1], end[k, 2] = start[k, 0], start[k, 1], start[k, 2]
            continue
        dx, dy = end[k, 0] - start[k, 0], end[k, 1] - start[k, 1]
        into = (dx * nx + dy * ny) * sign  # n points from j to i: i moves into it if < 0
        if into < 0.0:
            end[k, 0] -= into * nx * sign
            end[k, 1] -= into * ny * sign


@njit(cache=True)
def _record(records, kept, i, j, t, pa, pb, nx, ny):
    """Keep a separation's record: midway between the centres, the normal from j to i (the
    MTV points from i to j)."""
    _record_point(records, kept, i, j, t, 0.5 * (pa[0] + pb[0]), 0.5 * (pa[1] + pb[1]),
                  -nx, -ny)


@njit(cache=True)
def _record_point(records, kept, i, j, t, px, py, nx, ny):
    """Keep a contact's record, while there is room."""
    if kept[0] < records.shape[0]:
        r = records[kept[0]]
        r[0], r[1], r[2], r[3], r[4], r[5], r[6] = i, j, t, px, py, nx, ny
        kept[0] += 1


@njit(cache=True)
def canonical_order(half_l, half_w, inv_m, last, pred):
    """An order of the robots that does not depend on the order they came in: by last pose,
    then prediction, inverse mass and size (an insertion sort: there are at most a few
    dozen)."""
    n = last.shape[0]
    order = np.arange(n)
    for a in range(1, n):
        k = order[a]
        b = a - 1
        while b >= 0 and _before(k, order[b], half_l, half_w, inv_m, last, pred):
            order[b + 1] = order[b]
            b -= 1
        order[b + 1] = k
    return order


@njit(cache=True)
def _before(i, j, half_l, half_w, inv_m, last, pred):
    for c in range(3):
        if last[i, c] != last[j, c]:
            return last[i, c] < last[j, c]
    for c in range(3):
        if pred[i, c] != pred[j, c]:
            return pred[i, c] < pred[j, c]
    for a, b in ((inv_m[i], inv_m[j]), (half_l[i], half_l[j]), (half_w[i], half_w[j])):
        if a != b:
            return a < b
    return False


@njit(cache=True)
def solve_frame(half_l, half_w, inv_m, inv_i, last, pred, vel, wall_l, wall_w, wall_pose, dt,
                physics, restitution, wall_restitution, refinements, skin, substeps,
                iterations, passes, max_contacts):
    """``solve`` for robots (in any order) and walls given apart: the robots in canonical
    order, then the walls; the results in the robots' own order, contact records naming
    robots by their index and walls as -1."""
    n, m = last.shape[0], wall_pose.shape[0]
    order = canonical_order(half_l, half_w, inv_m, last, pred)
    total = n + m
    hl, hw, im, ii = np.empty(total), np.empty(total), np.zeros(total), np.zeros(total)
    wall = np.zeros(total, np.bool_)
    a, b, v = np.empty((total, 3)), np.empty((total, 3)), np.zeros((total, 3))
    for k in range(n):
        r = order[k]
        hl[k], hw[k], im[k], ii[k] = half_l[r], half_w[r], inv_m[r], inv_i[r]
        a[k], b[k], v[k] = last[r], pred[r], vel[r]
    for k in range(m):
        hl[n + k], hw[n + k], wall[n + k] = wall_l[k], wall_w[k], True
        a[n + k] = wall_pose[k]
        b[n + k] = wall_pose[k]
    pose, velocity, collided, records, resolved, budget_hit = solve(
        hl, hw, im, ii, wall, a, b, v, dt, physics, restitution, wall_restitution, refinements,
        skin, substeps, iterations, passes, max_contacts)
    out_pose, out_velocity = np.empty((n, 3)), np.empty((n, 3))
    out_collided = np.zeros(n, np.bool_)
    for k in range(n):
        r = order[k]
        out_pose[r], out_velocity[r], out_collided[r] = pose[k], velocity[k], collided[k]
    for k in range(records.shape[0]):
        for c in (0, 1):
            rank = int(records[k, c])
            records[k, c] = order[rank] if rank < n else -1
    return out_pose, out_velocity, out_collided, records, resolved, budget_hit
