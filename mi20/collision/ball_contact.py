"""The ball against the robots' boxes over one frame: first contact, impulse, the rest.

The ball is a circle rolling with constant deceleration; each robot a box whose pose runs
linearly in x, y and theta from its pose at the frame's start to its corrected pose at the
end, as the robots' own contact solver moves them (``first_contact``), so the ball meets
the robot where the correction put it. Contacts are taken earliest first, at most a
budget of them a frame; at the end the ball is pushed out of any box it is left in (a ball
pushed, or squeezed between two robots or a robot and a wall). Plain Python: one ball, a
few robots near it (``docs/notes/ball.md``), but the first-contact search, the hot loop,
compiled (``_ball_kernels.first_hit``).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from mi20.collision import _ball_kernels

#: How near (m) the ball's surface counts as touching a box.
TOUCHING = 1e-7
#: Within this gap (m) the last stretch is taken at the closing speed (a Newton step).
CLOSE = 1e-5
#: A closing speed (m/s) below this is rounding, not an approach: a ball squeezed between
#: robots is set out of each in turn with speeds of 1e-17 m/s left, which must not count.
MOVING = 1e-9
#: An approach slower than this (m/s) does not bounce: a robot pushing the ball, not hitting it.
RESTING_SPEED = 0.05
#: Conservative-advancement steps per robot and contact search.
STEPS = 64
#: Passes of the end-of-frame projection out of the boxes and walls.
PASSES = 4
#: Within this share of its radius of a second robot's box, a ball set against one is
#: squeezed between the two (``_pinched``).
PINCH = 0.5
#: Within this share of its radius of touching a wall, a ball held there has no speed into
#: it (``hold_inside``; wider, a ball the robot pushed that hits the wall a few ms after
#: the picture lost the speed it really has: measured on ``pinch-mm``, docs/notes/ball.md).
AT_WALL = 0.1
#: How far (m) beyond a wall a ball can be that crossed it this frame (farther: elsewhere).
CROSSED = 0.25

@dataclass(frozen=True, slots=True)
class BallContactModel:
    """What the contact needs of the ball and the robots: radius (m), rolling deceleration
    (m/s^2), restitution and friction against a robot, the robots' half sides (m), the
    budget of contacts a frame, and the walls' restitution."""

    radius: float
    deceleration: float
    restitution: float
    friction: float
    half_length: float
    half_width: float
    budget: int = 8
    wall_restitution: float = 0.6


@dataclass(frozen=True, slots=True)
class BallHit:
    """One contact: which robot (its index among those given), when (s after the frame's
    start), where on its surface (m), the unit normal from the robot to the ball, the
    ball's velocity before and after (m/s), the approach speed (m/s, >= 0), the
    restitution applied (0 for a push) and the share of its tangential speed against the
    surface the ball kept."""

    robot: int
    t: float
    point: tuple[float, float]
    normal: tuple[float, float]
    before: tuple[float, float]
    after: tuple[float, float]
    approach: float
    restitution: float
    kept: float


@dataclass(frozen=True, slots=True)
class BallPath:
    """The ball over one frame: its state (x, y, vx, vy) at the end, the contacts resolved
    (each an impulse), whether the budget ran out, and whether it was only set out of a box
    (found inside one, or by the end-of-frame projection)."""

    state: np.ndarray
    hits: tuple[BallHit, ...]
    budget_hit: bool
    pushed: bool


def box_distance(px: float, py: float, pose: tuple[float, float, float], half_length: float,
                 half_width: float) -> tuple[float, float, float, float, float]:
    """Signed distance (m, negative inside) of a point from a box's surface, the unit
    outward normal there and the nearest surface point: (d, nx, ny, qx, qy)."""
    x, y, theta = pose
    c, s = math.cos(theta), math.sin(theta)
    dx, dy = px - x, py - y
    lx, ly = c * dx + s * dy, -s * dx + c * dy
    ex, ey = abs(lx) - half_length, abs(ly) - half_width
    if ex > 0.0 or ey > 0.0:  # outside: the nearest point is the clamped one
        qlx, qly = min(max(lx, -half_length), half_length), min(max(ly, -half_width),
                                                               half_width)
        ox, oy = lx - qlx, ly - qly
        d = math.hypot(ox, oy)
        nlx, nly = ox / d, oy / d
    elif ex > ey:  # inside, nearest to an end face
        d, nlx, nly = ex, math.copysign(1.0, lx), 0.0
        qlx, qly = nlx * half_length, ly
    else:  # inside, nearest to a side face
        d, nlx, nly = ey, 0.0, math.copysign(1.0, ly)
        qlx, qly = lx, nly * half_width
    return (d, c * nlx - s * nly, s * nlx + c * nly, x + c * qlx - s * qly,
            y + s * qlx + c * qly)


def rolled(state: np.ndarray | tuple[float, ...], tau: float,
           deceleration: float) -> tuple[float, ...]:
    """The ball (x, y, vx, vy) after rolling ``tau`` s on an open floor, as
    ``_motion_kernels.roll_row`` rolls it between walls."""
    px, py, vx, vy = state.tolist() if isinstance(state, np.ndarray) else state
    speed, slow = math.hypot(vx, vy), deceleration * tau
    if speed > slow:
        keep = 1.0 - slow / speed
        mean = (1.0 + keep) / 2.0
    elif speed > 0.0:  # stops within tau, after speed^2 / (2 a)
        keep, mean = 0.0, speed / (2.0 * slow)
    else:
        keep, mean = 0.0, 0.0
    return px + mean * vx * tau, py + mean * vy * tau, keep * vx, keep * vy


def near(ball: np.ndarray, dt: float, starts: np.ndarray, ends: np.ndarray, radius: float,
         reach: float) -> list[int]:
    """The broad phase: which robots (indices into ``starts``/``ends``, (n, 3)) the ball can
    touch this frame. The ball stays within its speed times dt of where it starts; a
    robot's box within ``reach`` (its circumradius) of the segment its centre runs along,
    which stays farther from the ball than its end minus its length. Plain floats: a few
    robots cost less so than a numpy call."""
    px, py, vx, vy = ball.tolist()
    limit = radius + reach + math.hypot(vx, vy) * dt + 1e-6
    out = []
    for k, ((x0, y0, _), (x1, y1, _)) in enumerate(zip(starts.tolist(), ends.tolist(),
                                                       strict=True)):
        if math.hypot(x1 - px, y1 - py) - math.hypot(x1 - x0, y1 - y0) <= limit:
            out.append(k)
    return out


def advance(start: np.ndarray, predicted: np.ndarray, dt: float,
            starts: np.ndarray | Poses, ends: np.ndarray | Poses, model: BallContactModel,
            walls: Walls | None = None) -> BallPath:
    """The ball over one frame among moving robots.

    Parameters
    ----------
    start : numpy.ndarray, shape (4,)
        The ball's state (x, y, vx, vy) at the frame's start.
    predicted : numpy.ndarray, shape (4,)
        Its state at the end without the robots (what the filter predicted): the answer
        when it touches none.
    dt : float
        The frame (s).
    starts, ends : numpy.ndarray, shape (n, 3), or lists of [x, y, theta]
        The robots' poses at the frame's start and end (the corrected ones).
    model : BallContactModel
    walls : list of tuple, optional
        The walls as ``wall_rows`` gives them: after a contact the ball rolls on the open
        floor to the frame's end, then bounces back off any wall it crossed.

    Returns
    -------
    BallPath
    """
    if isinstance(starts, np.ndarray):  # floats: cheaper than numpy for a few robots
        starts, ends = starts.tolist(), ends.tolist()
    rates = _robot_rates(starts, ends, dt)
    start_rows, rate_rows = np.array(starts, dtype=float).reshape(-1, 3), np.array(
        rates, dtype=float).reshape(-1, 3)  # the compiled search's
    hits: list[BallHit] = []
    t, state, last, budget_hit = 0.0, tuple(np.asarray(start, dtype=float).tolist()), -1, \
        False
    resolved = 0  # contacts resolved, hits or a ball only set out of a box it was in
    while True:
        t_hit, k = _ball_kernels.first_hit(*state, t, dt, start_rows, rate_rows,
                                           model.deceleration, model.radius,
                                           model.half_length, model.half_width, last, STEPS,
                                           CLOSE, TOUCHING, MOVING)
        if k < 0:
            break
        t_hit = float(t_hit)  # interpreted, a numpy float
        if resolved == model.budget:
            budget_hit = True
            break
        state, hit = _resolve(state, t, t_hit, k, starts, ends, rates, dt, model)
        pinched = last >= 0 and k != last and _pinched(state, t_hit, last, starts, rates,
                                                       model)
        if pinched:  # between two robots: carried by both, not bounced from one to the other
            state, hit = _carried(state, t_hit, k, last, starts, rates, hit)
        if hit.approach > 0.0:  # an impulse: a contact; else only set out of the box
            hits.append(hit)
        resolved += 1
        t, last = t_hit, k
        if pinched:
            break
    if resolved:
        state = np.array(rolled(state, dt - t, model.deceleration))
    else:  # untouched: the filter's own prediction (walls and all)
        state = np.asarray(predicted, dtype=float).copy()
    pushed = _project(state, ends, rates, model, walls, bool(resolved)) \
        or resolved > len(hits)
    holding = _holding(state, ends, model) if pushed else []
    if len(holding) >= 2 and _holding(np.asarray(start, dtype=float), starts, model):
        # held through the frame and set out of a box: carried with the pair, not
        # squeezed out of its side (their estimated boxes leave it no room, the real
        # ones do); its velocity is theirs already (``_held``)
        x0, y0 = float(start[0]), float(start[1])
        state[0] = x0 + sum(rates[k][0] for k in holding) / len(holding) * dt
        state[1] = y0 + sum(rates[k][1] for k in holding) / len(holding) * dt
    return BallPath(state, tuple(hits), budget_hit, pushed)


Poses = list[list[float]]  # (x, y, theta) per robot
Rates = list[tuple[float, float, float]]  # (vx, vy, omega) per robot
Walls = list[tuple[float, ...]]  # (start x, y, inward x, y, direction x, y, length) per wall


def wall_rows(walls: tuple[np.ndarray, ...]) -> Walls:
    """``WallLines``' arrays (start, inward, direction, length) as ``advance`` takes them."""
    starts, inward, direction, length = (np.asarray(a, dtype=float) for a in walls)
    return [(*s_, *i, *d, n) for s_, i, d, n in zip(
        starts.tolist(), inward.tolist(), direction.tolist(), length.tolist(), strict=True)]


def _robot_rates(starts: Poses, ends: Poses, dt: float) -> Rates:
    """Each robot's (vx, vy, omega) of its linear motion over the frame."""
    if dt <= 0.0:
        return [(0.0, 0.0, 0.0)] * len(starts)
    out = []
    for (x0, y0, theta0), (x1, y1, theta1) in zip(starts, ends, strict=True):
        turn = math.remainder(theta1 - theta0, math.tau)
        out.append(((x1 - x0) / dt, (y1 - y0) / dt, turn / dt))
    return out


def _pose_at(starts: Poses, rates: Rates, k: int, t: float) -> tuple[float, float, float]:
    """Robot k's pose t s into the frame."""
    x, y, theta = starts[k]
    vx, vy, omega = rates[k]
    return x + vx * t, y + vy * t, theta + omega * t


def _surface_velocity(pose: tuple[float, float, float], rate: tuple[float, float, float],
                      qx: float, qy: float) -> tuple[float, float]:
    """The velocity of the robot's surface point (qx, qy): v + omega x r."""
    vx, vy, omega = rate
    return vx - omega * (qy - pose[1]), vy + omega * (qx - pose[0])


def _resolve(state: tuple[float, ...], t0: float, t: float, k: int, starts: Poses,
             ends: Poses, rates: Rates, dt: float, model: BallContactModel
             ) -> tuple[tuple[float, ...], BallHit]:
    """The ball at its contact with robot k at t: placed touching the box, its velocity
    relative to the robot's surface reflected with the restitution in the normal and
    slowed by the friction along the surface (Coulomb-limited), ``docs/notes/ball.md``."""
    px, py, bvx, bvy = rolled(state, t - t0, model.deceleration)
    pose = _pose_at(starts, rates, k, t)
    d, nx, ny, qx, qy = box_distance(px, py, pose, model.half_length, model.half_width)
    px, py = px + (model.radius - d) * nx, py + (model.radius - d) * ny
    sx, sy = _surface_velocity(pose, rates[k], qx, qy)
    rx, ry = bvx - sx, bvy - sy
    normal = rx * nx + ry * ny
    after, e, cut = (bvx, bvy), 0.0, 0.0
    if normal < -MOVING:
        e = model.restitution if -normal > RESTING_SPEED else 0.0
        jn = -(1.0 + e) * normal  # the normal velocity change, > 0
        tx, ty = rx - normal * nx, ry - normal * ny
        tangential = math.hypot(tx, ty)
        loss = model.friction * min(tangential, jn)  # at most mu * jn: Coulomb
        cut = loss / tangential if tangential > 0.0 else 0.0
        after = (sx + rx + jn * nx - cut * tx, sy + ry + jn * ny - cut * ty)
    hit = BallHit(k, t, (qx, qy), (nx, ny), (bvx, bvy), after,
                  -normal if normal < -MOVING else 0.0, e,
                  1.0 - cut)
    return (px, py, after[0], after[1]), hit


def _pinched(state: tuple[float, ...], t: float, other: int, starts: Poses, rates: Rates,
             model: BallContactModel) -> bool:
    """Whether the ball, just set touching one robot at t, is within ``PINCH`` of robot
    ``other`` too (the one it touched before in this frame): squeezed between the two."""
    pose = _pose_at(starts, rates, other, t)
    d = box_distance(state[0], state[1], pose, model.half_length, model.half_width)[0]
    return d - model.radius < PINCH * model.radius


def _carried(state: tuple[float, ...], t: float, k: int, other: int, starts: Poses,
             rates: Rates, hit: BallHit) -> tuple[tuple[float, ...], BallHit]:
    """The ball squeezed between robots k and ``other`` at t: it moves with them, at the
    mean of their surfaces' velocities where it is (no bounce: bounced from one to the
    other it would gain the speed of both at every contact and be shot out of the pinch,
    which a real ball, held by both, is not). Its hit says so (restitution 0)."""
    px, py = state[0], state[1]
    ax, ay = _surface_velocity(_pose_at(starts, rates, k, t), rates[k], px, py)
    bx, by = _surface_velocity(_pose_at(starts, rates, other, t), rates[other], px, py)
    after = ((ax + bx) / 2.0, (ay + by) / 2.0)
    return (px, py, *after), dataclasses.replace(hit, after=after, restitution=0.0)


def _project(state: np.ndarray, ends: Poses, rates: Rates, model: BallContactModel,
             walls: Walls | None, rolled_open: bool = True) -> bool:
    """Push the ball (in place) out of every box it ends in, and its velocity's part into
    the box to the box's; and (given ``walls``) back inside the walls: after a contact,
    which rolled it on the open floor (``rolled_open``), or once a box pushed it (the
    filter's own prediction lies inside the walls, but a box ending over it pushed it
    past one: ``pinch-mm`` seed 7, 1.9 mm past, moving into it at 1 m/s). A few passes,
    boxes last; then, squeezed between a box and a wall without room, the wall wins: set
    against it, its speed into it gone (the robot's estimated box overlaps it, but no ball
    goes through a wall, and one left beyond it is never brought back). A ball past a
    wall is set against it, not mirrored back as the free roll bounces it: mirrored, a
    ball the box pushed past the wall lands back inside the box and is pushed out of its
    far side. Whether it moved."""
    moved = walled = boxed = False
    for _ in range(PASSES):
        again = walls is not None and (rolled_open or boxed) and _inside_walls(
            state, model.radius, model.wall_restitution, walls)
        moved |= again
        walled |= again
        for k in range(len(ends)):
            pose = tuple(ends[k])
            d, nx, ny, qx, qy = box_distance(state[0], state[1], pose, model.half_length,
                                             model.half_width)
            if d - model.radius >= -TOUCHING:
                continue
            state[0] += (model.radius - d) * nx
            state[1] += (model.radius - d) * ny
            sx, sy = _surface_velocity(pose, rates[k], qx, qy)
            into = (state[2] - sx) * nx + (state[3] - sy) * ny
            if into < 0.0:
                state[2] -= into * nx
                state[3] -= into * ny
            again = moved = boxed = True
        if not again:
            break
    moved |= _held(state, ends, rates, model)
    if walls is not None and (rolled_open or boxed) and (
            _inside_walls(state, model.radius, 0.0, walls) or (walled and boxed)):
        # squeezed against a wall: the wall holds it, the robot's box yields, and it
        # neither goes into the wall nor bounces off it (the robot presses it there)
        _inside_walls(state, model.radius, -1.0, walls, PINCH * model.radius)
        moved = True
    return moved


def _holding(state: np.ndarray, poses: Poses, model: BallContactModel) -> list[int]:
    """The robots whose boxes the ball is within ``PINCH`` of."""
    out = []
    for k in range(len(poses)):
        d = box_distance(state[0], state[1], tuple(poses[k]), model.half_length,
                         model.half_width)[0]
        if d - model.radius < PINCH * model.radius:
            out.append(k)
    return out


def _held(state: np.ndarray, ends: Poses, rates: Rates, model: BallContactModel) -> bool:
    """A ball left (in place) within ``PINCH`` of two or more boxes is held between them:
    it moves at the mean of their surfaces' velocities where it is, not at the last one's
    that pushed it, nor shot out of the pinch at the speed its bounces gained. Whether it
    was."""
    holding = []
    for k in range(len(ends)):
        pose = tuple(ends[k])
        d = box_distance(state[0], state[1], pose, model.half_length, model.half_width)[0]
        if d - model.radius < PINCH * model.radius:
            holding.append(_surface_velocity(pose, rates[k], state[0], state[1]))
    if len(holding) < 2:
        return False
    state[2] = sum(v[0] for v in holding) / len(holding)
    state[3] = sum(v[1] for v in holding) / len(holding)
    return True


def hold_inside(state: np.ndarray, radius: float, walls: Walls) -> bool:
    """Set the ball (x, y, vx, vy, in place) against every wall it crossed (its centre
    nearer the wall than its radius, within ``CROSSED`` beyond it), a hair inside, with no
    speed across the wall either way: held there, as the end of a frame's contact holds a
    ball a robot squeezes against a wall. A ball not past a wall but within ``AT_WALL`` of
    its radius of touching it loses its speed into the wall (a ball held at a robot's front
    by the wall, given the robot's velocity, pressed on into the wall at it: the roll then
    bounced it off the wall, away from the front that holds it there). Whether it moved."""
    moved = _inside_walls(state, radius, -1.0, walls)
    px, py, vx, vy = state.tolist()
    for sx, sy, nx, ny, dx, dy, length in walls:
        ox, oy = px - sx, py - sy
        c, into = ox * nx + oy * ny, vx * nx + vy * ny
        if into < 0.0 and c < radius + AT_WALL * radius and 0.0 <= ox * dx + oy * dy <= length:
            vx, vy = vx - into * nx, vy - into * ny
            moved = True
    state[2:] = vx, vy
    return moved


def _inside_walls(state: np.ndarray, radius: float, restitution: float,
                  walls: Walls, within: float = 0.0) -> bool:
    """Set the ball (in place) against every wall it crossed or is ``within`` m of
    (within the wall's extent), a hair inside (``TOUCHING``, so the filter's next roll does
    not find it already past), its velocity into the wall reflected with ``restitution``
    (-1: kept; and then its speed away from the wall is taken too: held against it)."""
    px, py, vx, vy = state.tolist()
    moved, e = False, 1.0 + restitution
    for sx, sy, nx, ny, dx, dy, length in walls:
        ox, oy = px - sx, py - sy
        c = ox * nx + oy * ny
        if c >= radius + within or c < -CROSSED or not 0.0 <= ox * dx + oy * dy <= length:
            continue
        if c < radius + TOUCHING:
            px, py = px + (radius + TOUCHING - c) * nx, py + (radius + TOUCHING - c) * ny
        into = vx * nx + vy * ny
        if restitution < 0.0:  # held: no speed along the normal either way
            vx, vy = vx - into * nx, vy - into * ny
        elif into < 0.0:
            vx, vy = vx - e * into * nx, vy - e * into * ny
        moved = True
    if moved:
        state[:] = px, py, vx, vy
    return moved


def contact_covariance(P: np.ndarray, hits: tuple[BallHit, ...], dt: float,
                       spread: float) -> np.ndarray:
    """The ball's covariance (4, 4) after its contacts: its velocity's through each
    bounce's linear map (the normal part times -e, the tangential times what it kept; a
    push, too slow to bounce, leaves it: the map would jump as the approach speed falls to
    nothing, and the covariance with it), then widened along the normal by what an unknown
    restitution (standard deviation ``spread``) leaves unknown: the normal speed by spread
    times the approach speed, the position by that over the rest of the frame
    (``docs/notes/ball.md``, "Robustness")."""
    P = np.array(P, dtype=float)
    for hit in hits:
        nx, ny = hit.normal
        if hit.approach > RESTING_SPEED:  # a bounce: M = -e n n' + kept t t', t = (-ny, nx)
            a, b = -hit.restitution, hit.kept
            m00, m11, m01 = a * nx * nx + b * ny * ny, a * ny * ny + b * nx * nx, \
                (a - b) * nx * ny
            # A = diag(I, M): the position block stays, P_pv becomes P_pv M', P_vv M P_vv M'
            (_, _, p02, p03), (_, _, p12, p13), (_, _, p22, p23), (_, _, _, p33) = P.tolist()
            P[0, 2], P[0, 3] = p02 * m00 + p03 * m01, p02 * m01 + p03 * m11
            P[1, 2], P[1, 3] = p12 * m00 + p13 * m01, p12 * m01 + p13 * m11
            P[2, 0], P[3, 0], P[2, 1], P[3, 1] = P[0, 2], P[0, 3], P[1, 2], P[1, 3]
            q00, q01 = m00 * p22 + m01 * p23, m00 * p23 + m01 * p33  # (M P_vv) row 0
            q10, q11 = m01 * p22 + m11 * p23, m01 * p23 + m11 * p33  # row 1
            P[2, 2], P[2, 3] = q00 * m00 + q01 * m01, q00 * m01 + q01 * m11
            P[3, 2], P[3, 3] = P[2, 3], q10 * m01 + q11 * m11
        sigma_v = spread * hit.approach
        sigma_p = sigma_v * max(dt - hit.t, 0.0)
        g = (sigma_p * nx, sigma_p * ny, sigma_v * nx, sigma_v * ny)
        for r in range(4):  # the position's and the speed's doubt along n, correlated
            for c in range(4):
                P[r, c] += g[r] * g[c]
    return P
