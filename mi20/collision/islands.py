"""The bounded contact solver: contact islands, time-of-impact sub-steps, sequential impulses.

Robots linked by the broad phase's pairs form islands, each solved on its own: its contacts
in time order, at most ``substeps`` contact times, each given its impulses in ``iterations``
sequential passes, and a bounded static separation for what is left. The work per frame grows
with the number of robots, not with how badly they pile up; the result says whether a budget
ran out. The solver's steps and the reasons for its tolerances are in
``docs/notes/collision.md``.

The working state travels between the compiled steps in tuples, unpacked at the top of each
step. The steps run at every contact time are compiled into their caller (numba's
``inline="always"``): called, each would take a reference to every array of its tuples, which
cost a pile-up a sixth of its time (the notes have the figures). The tuples:

- ``bodies``: ``(half_l, half_w, inv_m, inv_i, wall)``, each of shape (n,), as ``solve``
  takes them;
- ``paths``: ``(movable, t0, start, end, last, pred)``: a robot moves uniformly from
  ``start`` (n, 3) at frame fraction ``t0`` (n,) to ``end`` (n, 3) at 1, a wall as given,
  from ``last`` to ``pred`` (n, 3);
- ``robots``: ``(current, v, collided, changed, moved, kicked)``: each body's velocity as the
  contacts leave it and at the current contact time (n, 3), and whether a contact changed
  it, changed its motion, separated it, or pushed it at the current contact time (n,);
- ``pair_state``: ``(impulses, impulse_time, resting, toi, axes, has_axis, owner, contact)``:
  per candidate pair its impulses this frame and the time of the last, whether it is resting
  contact, its next contact time, SAT axis (k, 2) and the box owning it, and its contact at
  the current contact time (k, 8: point x, y, normal x, y, effective mass, target normal
  velocity, accumulated impulse, in use);
- ``log``: ``(records, kept)``: the contact records (``CONTACT_COLUMNS`` wide) and how many
  were written;
- ``scratch``: ``(pa, pb, va)``: three 3-vectors, so the steps allocate nothing;
- ``model``: ``(physics, restitution, wall_restitution, refinements, skin)`` and ``limits``:
  ``(substeps, iterations, passes, max_contacts)``, as ``mi20.collision.correction`` passes
  them.
"""

from __future__ import annotations

import math

import numpy as np

from mi20.collision import _kernels as kernels
from mi20.collision.broad_phase import broad_phase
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


# -- the frame ------------------------------------------------------------------------------
@njit(cache=True)
def solve(bodies, motion, dt, model, limits):
    """Correct one frame of robots and walls: their contacts' impulses and separations.

    ``physics`` (``model[0]``) False is the paper's correction without the physical model:
    robots stop at their pre-collision point, and a wall only takes away the motion into it.

    Parameters
    ----------
    bodies : tuple of numpy.ndarray, each shape (n,)
        ``(half_l, half_w, inv_m, inv_i, wall)``: half sizes (m), inverse mass and inertia
        (0 for walls and for robots of infinite mass), and which bodies are walls.
    motion : tuple of numpy.ndarray, each shape (n, 3)
        ``(last, pred, vel)``: last pose, (uncorrected) prediction and predicted velocity.
    dt : float
        The frame's step (s).
    model, limits : tuple
        The contact model and the solver's budget (see the module's docstring).

    Returns
    -------
    pose, velocity : numpy.ndarray, shape (n, 3)
        Corrected prediction and velocity.
    collided : numpy.ndarray of bool, shape (n,)
        Which robots a contact changed.
    records : numpy.ndarray, shape (k, 7)
        The contacts resolved, at most ``max_contacts``.
    resolved : int
        Contacts resolved (impulses and separations).
    budget_hit : bool
        Whether a budget ran out.
    """
    wall = bodies[4]
    last, pred, vel = motion
    n = last.shape[0]
    movable = ~wall  # robots have motions a contact may change; a robot of infinite mass
    pose = pred.copy()  # is never pushed (its inverse mass is 0), but it can be stopped
    velocity = vel.copy()
    collided = np.zeros(n, np.bool_)
    records = np.empty((limits[3], CONTACT_COLUMNS))
    if n == 0 or dt <= 0.0:
        return pose, velocity, collided, records[:0], 0, False
    pi, pj = _candidate_pairs(bodies, movable, last, pred, model)
    if pi.shape[0] == 0:
        return pose, velocity, collided, records[:0], 0, False
    paths = (movable, np.zeros(n), last.copy(), pred.copy(), last, pred)
    robots = (vel.copy(), np.zeros((n, 3)), collided, np.zeros(n, np.bool_),
              np.zeros(n, np.bool_), np.zeros(n, np.bool_))
    log = (records, np.zeros(1, np.int64))
    resolved, budget_hit = _solve_islands(pi, pj, bodies, paths, robots, log, dt, model, limits)
    _write_back(pose, velocity, paths, robots, dt, model[0])
    return pose, velocity, collided, records[:log[1][0]], resolved, budget_hit


@njit(cache=True)
def _candidate_pairs(bodies, movable, last, pred, model):
    """The broad phase's pairs, its margin grown by how far an impulse could push a robot
    within the frame and by the overlaps separated at its start."""
    half_l, half_w, inv_m, _, _ = bodies
    physics, restitution, wall_restitution, _, skin = model
    furthest = 0.0  # an impulse pushes a robot at most about as far as the fastest moves
    for k in range(last.shape[0]):
        if movable[k] and inv_m[k] > 0.0:
            furthest = max(furthest, math.hypot(pred[k, 0] - last[k, 0], pred[k, 1] - last[k, 1]))
    e_max = max(restitution, wall_restitution) if physics else 0.0
    margin = (1.0 + e_max) * furthest + skin
    pi, pj = broad_phase(half_l, half_w, last, pred, movable, margin + _START_MARGIN)
    deepest = _deepest_overlap(half_l, half_w, last, pi, pj)  # overlapping pairs are in it
    if 2.0 * deepest > _START_MARGIN:  # pushing them apart may reach further: look again
        pi, pj = broad_phase(half_l, half_w, last, pred, movable, margin + 2.0 * deepest)
    return pi, pj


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
def _write_back(pose, velocity, paths, robots, dt, physics):
    """Every robot a contact or the separation changed ends the frame at the end of its
    path, with the velocity the impulses left it (or, without the physical model, the one
    its corrected motion implies)."""
    movable, _, _, end, last, _ = paths
    current, _, collided, changed, moved, _ = robots
    for k in range(pose.shape[0]):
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


# -- islands --------------------------------------------------------------------------------
@njit(cache=True)
def _find(parent, k):
    """Root of k's set in the union-find forest ``parent``, halving the path on the way."""
    while parent[k] != k:
        parent[k] = parent[parent[k]]
        k = parent[k]
    return k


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


@njit(cache=True, inline="always")
def _solve_islands(pi, pj, bodies, paths, robots, log, dt, model, limits):
    """Every island of the candidate pairs, one after the other: (contacts resolved, whether
    a budget ran out)."""
    n_pairs = pi.shape[0]
    _, pair_island, n_islands = _islands(bodies[0].shape[0], pi, pj, paths[0])
    pair_state = (np.zeros(n_pairs, np.int64), -np.ones(n_pairs), np.zeros(n_pairs, np.bool_),
                  np.empty(n_pairs), np.empty((n_pairs, 2)), np.zeros(n_pairs, np.bool_),
                  np.zeros(n_pairs, np.int64), np.zeros((n_pairs, 8)))
    scratch = (np.empty(3), np.empty(3), np.empty(3))
    resolved = 0
    budget_hit = False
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
        count, hit = _solve_island(pairs, pi, pj, bodies, paths, robots, pair_state, log,
                                   scratch, dt, model, limits)
        resolved += count
        budget_hit |= hit
    return resolved, budget_hit


@njit(cache=True, inline="always")
def _solve_island(pairs, pi, pj, bodies, paths, robots, pair_state, log, scratch, dt, model,
                  limits):
    """One island: what overlaps at the frame's start apart, then its contact times, then
    what still overlaps at its end apart. Returns (contacts resolved, budget hit)."""
    half_l, half_w, inv_m, _, _ = bodies
    _, _, start, end, _, _ = paths
    current, _, _, _, moved, _ = robots
    physics, _, _, _, skin = model
    passes = limits[2]
    # robots already overlapping when the frame starts (vision noise, or one pressed into
    # another): apart first, each with its whole path, without their approach
    resolved, done = separate(start, end, True, half_l, half_w, inv_m, pi[pairs], pj[pairs],
                              passes, skin, moved, current, physics)
    budget_hit = not done
    count, hit = _contact_times(pairs, pi, pj, bodies, paths, robots, pair_state, log, scratch,
                                dt, model, limits)
    resolved += count
    budget_hit |= hit
    count, done = separate(end, end, False, half_l, half_w, inv_m, pi[pairs], pj[pairs],
                           passes, skin, moved, current, physics)
    resolved += count
    budget_hit |= not done
    return resolved, budget_hit


# -- contact times --------------------------------------------------------------------------
@njit(cache=True, inline="always")
def _contact_times(pairs, pi, pj, bodies, paths, robots, pair_state, log, scratch, dt, model,
                   limits):
    """The island's contact times, earliest first, at most ``substeps`` of them: (contacts
    resolved, whether contacts were left when the budget ran out)."""
    substeps = limits[0]
    resolved = 0
    t_now = 0.0
    for step in range(substeps + 1):
        t_min = _next_contact_time(pairs, pi, pj, t_now, bodies, paths, robots, pair_state,
                                   scratch, dt, model)
        if t_min == math.inf:
            break
        if step == substeps:
            _stop_at_first_meeting(pairs, pi, pj, paths, robots, pair_state, scratch)
            return resolved, True
        t_now = t_min
        resolved += _contact_step(pairs, pi, pj, t_now, bodies, paths, robots, pair_state, log,
                                  scratch, dt, model, limits)
    return resolved, False


@njit(cache=True, inline="always")
def _next_contact_time(pairs, pi, pj, t_now, bodies, paths, robots, pair_state, scratch, dt,
                       model):
    """Earliest contact time after t_now of the island's pairs (inf if none), each pair's in
    ``toi``. A pair that meets again after its impulses, or the instant they were given, is
    resting contact instead: its turning brings it back (a rod's bounces, a robot turning on
    the spot while pushed)."""
    half_l, half_w, _, _, _ = bodies
    movable, t0, start, end, last, pred = paths
    impulses, impulse_time, resting, toi, axes, has_axis, owner, _ = pair_state
    pa, pb, _ = scratch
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
                  pb, ej, half_l[j], half_w[j], movable[j], model[4]):
            continue
        found, t, has, ax, ay, own = _first_meeting(i, j, pa, pb, ei, ej, half_l, half_w,
                                                    model)
        if not found:
            continue
        at = t_now + t * (1.0 - t_now)
        if impulses[p] >= _IMPULSES_PER_PAIR or at <= impulse_time[p] + _SIMULTANEOUS:
            resting[p] = True
            if movable[i] and movable[j]:
                _rest(i, j, t_now, dt, has, ax, ay, bodies, paths, robots, pa)
            continue
        toi[p] = at
        has_axis[p], axes[p, 0], axes[p, 1], owner[p] = has, ax, ay, own
        t_min = min(t_min, toi[p])
    return t_min


@njit(cache=True, inline="always")
def _first_meeting(i, j, pa, pb, ei, ej, half_l, half_w, model):
    """When (as a fraction of what is left of the frame) bodies i and j, now at pa and pb,
    first meet on their way to ei and ej: (found, t, has_axis, ax, ay, owner).

    A pair touching now meets now if it closes in along its contact axis or its paths end
    pressed together, and not at all if it only slides along itself. Asking the sweep
    instead would hang on rounding (a gap of skin less 1e-17 is a contact now, plus 1e-17
    one much later).
    """
    gap, tax, tay, town = kernels.widest_axis(
        half_l[i], half_w[i], pa[0], pa[1], pa[2],
        half_l[j], half_w[j], pb[0], pb[1], pb[2])
    if abs(gap) <= _TOUCHING:
        closing = ((ej[0] - pb[0]) - (ei[0] - pa[0])) * tax \
            + ((ej[1] - pb[1]) - (ei[1] - pa[1])) * tay
        if closing >= -_TOUCHING and not _pressed(
                ei, ej, half_l[i], half_w[i], half_l[j], half_w[j]):
            return False, 0.0, False, tax, tay, town
        return True, 0.0, True, tax, tay, town
    found, t, _, _, has, ax, ay, own = kernels.first_contact(
        half_l[i], half_w[i], pa[0], pa[1], pa[2], ei[0], ei[1], ei[2],
        half_l[j], half_w[j], pb[0], pb[1], pb[2], ej[0], ej[1], ej[2],
        model[3], model[4])
    return found, t, has, ax, ay, own


@njit(cache=True)
def _rest(i, j, t_now, dt, has_axis, ax, ay, bodies, paths, robots, pa):
    """Two robots pressed together again: resting contact, left to the separation. Both stop
    turning and closing in on each other for the rest of the frame (a robot on a wall turns
    on: it pivots on a post into a goal)."""
    _, _, start, end, _, _ = paths
    current = robots[0]
    for k in (i, j):
        _hold_heading(k, t_now, paths, robots, pa)
    _stop_approach(i, j, t_now, dt, has_axis, ax, ay, bodies[2], start, end, current)


@njit(cache=True)
def _stop_at_first_meeting(pairs, pi, pj, paths, robots, pair_state, scratch):
    """Out of contact times with contacts left: each robot of a pair still to meet stops at
    its first meeting (instead of passing through); the rest of the island drives on."""
    movable, t0, start, end, last, pred = paths
    _, _, collided, changed, _, _ = robots
    toi = pair_state[3]
    pa = scratch[0]
    stop_at = np.full(movable.shape[0], math.inf)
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


# -- one contact time -----------------------------------------------------------------------
@njit(cache=True, inline="always")
def _contact_step(pairs, pi, pj, t_now, bodies, paths, robots, pair_state, log, scratch, dt,
                  model, limits):
    """Resolve the contact time t_now: the island's robots to where they are then, the pairs
    overlapping apart, the pairs in contact given their impulses, and the robots pushed on
    to finish the frame with their new velocities. Returns the contacts resolved."""
    physics = model[0]
    v = robots[1]
    _advance(pairs, pi, pj, t_now, dt, paths, v, scratch)
    in_contact = _contacts(pairs, pi, pj, t_now, bodies, paths, v, pair_state, scratch, model)
    resolved = _separate_overlapping(pairs, pi, pj, t_now, bodies, paths, robots, pair_state,
                                     log, scratch)
    if in_contact == 0:
        return resolved
    if physics:
        _impulses(pairs, pi, pj, t_now, bodies, paths, v, pair_state[7], scratch, limits[1])
    resolved += _respond(pairs, pi, pj, t_now, bodies, paths, robots, pair_state, log, dt,
                         physics)
    if physics:
        _finish_frame(pairs, pi, pj, t_now, dt, paths, robots)
    _wake(pairs, pi, pj, robots, pair_state)
    return resolved


@njit(cache=True, inline="always")
def _advance(pairs, pi, pj, t_now, dt, paths, v, scratch):
    """Every robot of the island to where it is at t_now, and its velocity there."""
    movable, t0, start, end, last, pred = paths
    pa, _, va = scratch
    for q in range(pairs.shape[0]):
        for k in (pi[pairs[q]], pj[pairs[q]]):
            if movable[k] and t0[k] < t_now:
                _pose_at(k, t_now, movable, t0, start, end, last, pred, pa)
                start[k, 0], start[k, 1], start[k, 2] = pa[0], pa[1], pa[2]
                t0[k] = t_now
            _path_velocity(k, dt, movable, t0, start, end, last, pred, va)
            v[k, 0], v[k, 1], v[k, 2] = va[0], va[1], va[2]


@njit(cache=True, inline="always")
def _contacts(pairs, pi, pj, t_now, bodies, paths, v, pair_state, scratch, model):
    """Which pairs take part in the impulses at t_now, with contact point, normal, effective
    mass and target normal velocity: the pairs whose first contact is now, and (with the
    physical model) every other pair touching now, so a push travels along a row."""
    movable, t0, start, end, last, pred = paths
    half_l, half_w, inv_m, inv_i, wall = bodies
    impulses, _, _, toi, axes, has_axis, owner, contact = pair_state
    physics, restitution, wall_restitution, _, skin = model
    pa, pb, _ = scratch
    in_contact = 0
    for q in range(pairs.shape[0]):
        p = pairs[q]
        contact[p, 7] = 0.0
        event = toi[p] <= t_now + _SIMULTANEOUS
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


@njit(cache=True, inline="always")
def _separate_overlapping(pairs, pi, pj, t_now, bodies, paths, robots, pair_state, log,
                          scratch):
    """The pairs found overlapping at t_now apart, each robot going on from there; returns
    how many were separated."""
    toi, has_axis = pair_state[3], pair_state[5]
    resolved = 0
    for q in range(pairs.shape[0]):
        p = pairs[q]
        if toi[p] <= t_now + _SIMULTANEOUS and not has_axis[p]:
            resolved += _separate_pair(pi[p], pj[p], t_now, bodies, paths, robots[2], log,
                                       scratch)
    return resolved


@njit(cache=True)
def _separate_pair(i, j, t_now, bodies, paths, collided, log, scratch):
    """Two robots found overlapping at t_now: apart along the minimum translation vector,
    each keeping the rest of its motion. Returns 1 if they were separated."""
    half_l, half_w, inv_m, _, _ = bodies
    movable, t0, start, end, last, pred = paths
    pa, pb, _ = scratch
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
    _record(log, i, j, t_now, pa, pb, nx, ny)
    return 1


@njit(cache=True, inline="always")
def _impulses(pairs, pi, pj, t_now, bodies, paths, v, contact, scratch, iterations):
    """Sequential impulses over the pairs in contact: each pass gives each contact the impulse
    that brings its normal velocity to its target (its restitution's bounce, or 0), keeping
    the accumulated impulse of every contact a push (j >= 0)."""
    movable, t0, start, end, last, pred = paths
    _, _, inv_m, inv_i, _ = bodies
    pa, pb, _ = scratch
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


@njit(cache=True, inline="always")
def _respond(pairs, pi, pj, t_now, bodies, paths, robots, pair_state, log, dt, physics):
    """What each pair in contact at t_now does with its impulses: a push counted and
    recorded, resting contact, or (no impulse moving either) a stop at the contact. Returns
    the contacts resolved."""
    wall = bodies[4]
    movable, _, start, end, _, _ = paths
    _, _, collided, changed, _, kicked = robots
    _, _, resting, toi, _, _, _, contact = pair_state
    for q in range(pairs.shape[0]):
        p = pairs[q]
        kicked[pi[p]] = kicked[pj[p]] = False
    resolved = 0
    for q in range(pairs.shape[0]):
        p = pairs[q]
        if contact[p, 7] == 0.0:
            continue
        i, j = pi[p], pj[p]
        if physics and contact[p, 4] <= 0.0:
            # no impulse moves either (a robot of infinite mass against a wall or another):
            # meeting now, it stops at the contact, or slides along the wall; merely
            # touching (no contact time now), it goes on
            if toi[p] > t_now + _SIMULTANEOUS:
                continue
            _stop_immovable(i, j, t_now, dt, contact[p, 2], contact[p, 3], bodies, paths,
                            robots)
            resolved += _count_contact(p, i, j, t_now, pair_state, log)
            continue
        if physics and contact[p, 6] * contact[p, 4] <= _NO_PUSH:
            if toi[p] <= t_now + _SIMULTANEOUS:  # its contact point already parts
                resting[p] = True
            continue
        kicked[i], kicked[j] = movable[i], movable[j]
        resolved += _count_contact(p, i, j, t_now, pair_state, log)
        for k in (i, j):
            if movable[k]:
                collided[k] = changed[k] = True
        if not physics:
            _stop_or_slide(i, j, wall, contact[p, 2], contact[p, 3], start, end)
    return resolved


@njit(cache=True, inline="always")
def _count_contact(p, i, j, t_now, pair_state, log):
    """Pair p (bodies i, j) had a contact at t_now: counted, its time kept, recorded.
    Returns 1, the contact resolved."""
    impulses, impulse_time, _, _, _, _, _, contact = pair_state
    impulses[p] += 1
    impulse_time[p] = t_now
    _record_point(log, i, j, t_now, contact[p, 0], contact[p, 1], contact[p, 2], contact[p, 3])
    return 1


@njit(cache=True, inline="always")
def _finish_frame(pairs, pi, pj, t_now, dt, paths, robots):
    """Every robot whose motion a contact at t_now changed finishes the frame from t_now with
    its new velocity."""
    movable, t0, start, end, _, _ = paths
    current, v, _, changed, _, _ = robots
    for q in range(pairs.shape[0]):
        for k in (pi[pairs[q]], pj[pairs[q]]):
            if movable[k] and changed[k] and t0[k] == t_now:
                rest = (1.0 - t_now) * dt
                end[k, 0] = start[k, 0] + rest * v[k, 0]
                end[k, 1] = start[k, 1] + rest * v[k, 1]
                end[k, 2] = start[k, 2] + rest * v[k, 2]
                current[k, 0], current[k, 1], current[k, 2] = v[k, 0], v[k, 1], v[k, 2]


@njit(cache=True, inline="always")
def _wake(pairs, pi, pj, robots, pair_state):
    """A resting pair one of whose robots was pushed now may be driven together again: it is
    watched again."""
    kicked = robots[5]
    resting = pair_state[2]
    for q in range(pairs.shape[0]):
        p = pairs[q]
        if resting[p] and (kicked[pi[p]] or kicked[pj[p]]):
            resting[p] = False


# -- paths ----------------------------------------------------------------------------------
@njit(cache=True, inline="always")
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


@njit(cache=True, inline="always")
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


# -- changed motions ------------------------------------------------------------------------
@njit(cache=True)
def _hold_heading(k, t_now, paths, robots, pa):
    """Robot k keeps the heading it has at t_now for the rest of the frame (its motion
    along its path goes on): a contact that keeps meeting it stops it turning."""
    movable, t0, start, end, last, pred = paths
    current, _, collided, changed, _, _ = robots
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
def _stop_immovable(i, j, t_now, dt, nx, ny, bodies, paths, robots):
    """``_stop_or_slide`` for bodies no impulse moves, with the physical model: their
    velocities (``v``, with which they finish the frame) follow the motion left to them."""
    wall = bodies[4]
    movable, _, start, end, _, _ = paths
    _, v, collided, changed, _, _ = robots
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


# -- contact records ------------------------------------------------------------------------
@njit(cache=True)
def _record(log, i, j, t, pa, pb, nx, ny):
    """Keep a separation's record: midway between the centres, the normal from j to i (the
    MTV points from i to j)."""
    _record_point(log, i, j, t, 0.5 * (pa[0] + pb[0]), 0.5 * (pa[1] + pb[1]), -nx, -ny)


@njit(cache=True, inline="always")
def _record_point(log, i, j, t, px, py, nx, ny):
    """Keep a contact's record, while there is room."""
    records, kept = log
    if kept[0] < records.shape[0]:
        r = records[kept[0]]
        r[0], r[1], r[2], r[3], r[4], r[5], r[6] = i, j, t, px, py, nx, ny
        kept[0] += 1


# -- robots and walls given apart -----------------------------------------------------------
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
def solve_frame(robots, walls, dt, model, limits):
    """``solve`` for robots (in any order) and walls given apart.

    The robots are solved in canonical order, then the walls; the results come back in the
    robots' own order, the contact records naming robots by their index and walls as -1.

    Parameters
    ----------
    robots : tuple of numpy.ndarray
        ``(half_l, half_w, inv_m, inv_i, last, pred, vel)``: half sizes (m), inverse mass
        and inertia (n,), last pose, prediction and predicted velocity (n, 3).
    walls : tuple of numpy.ndarray
        ``(half_l, half_w, pose)``: the walls' half sizes (m,) and poses (m, 3).
    dt : float
        The frame's step (s).
    model, limits : tuple
        The contact model and the solver's budget, as ``solve`` takes them.

    Returns
    -------
    tuple
        ``solve``'s answer, for the robots only.
    """
    half_l, half_w, inv_m, inv_i, last, pred, vel = robots
    wall_l, wall_w, wall_pose = walls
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
        (hl, hw, im, ii, wall), (a, b, v), dt, model, limits)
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
