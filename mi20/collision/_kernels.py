"""The paper's contact mathematics as compiled kernels: SAT, first contact t*, contact, impulse.

One implementation of each formula of ``docs/design/estimator.md``, sections 3-5, compiled
with numba so that the contact solver can afford them dozens of times a frame in a pile-up
(``docs/notes/collision.md`` has the figures). Floats in, tuples out; ``sat``,
``first_contact`` and ``impulse`` are the readable API around them.

A box is (hl, hw): half-length along its heading, half-width across; a pose is (x, y, theta).
Compiled code is cached beside this file (numba ``cache=True``), so only the first run after
an install pays for compiling.
"""

from __future__ import annotations

import math

from mi20.jit import njit

TAU = 2.0 * math.pi
#: Slopes of the projected offset below this (m per frame) count as no relative motion.
STILL = 1e-15
#: Touching boxes must close faster than this (m per frame, 3 mm/s at 30 frames/s) to make a
#: new contact: slower approaches are resting contact, left to the final separation.
CLOSING = 1e-4
#: Overlaps shallower than this (m) are touching: what a separation leaves (``separation``).
SEPARATED = 1e-6
#: Corners within this (m) of the deepest one along the normal count as one touching edge:
#: two 7.5 cm faces within about 3 degrees of parallel touch face to face.
FACE_TOLERANCE = 0.004


@njit(cache=True)
def wrap(angle: float) -> float:
    """Angle wrapped to (-pi, pi]."""
    wrapped = angle - TAU * math.floor(angle / TAU + 0.5)
    return math.pi if wrapped <= -math.pi else wrapped


@njit(cache=True)
def axis(k, ca, sa, cb, sb, la, wa, lb, wb):
    """SAT axis k of two boxes at headings (ca, sa) and (cb, sb): (ax, ay, owner, reach).

    Axes 0 and 1 are A's heading and normal, 2 and 3 B's; reach = R_a(axis) + R_b(axis), and
    on a box's own axes its radius is just l or w, the other's depends on the angle between.
    """
    c = abs(ca * cb + sa * sb)  # |cos(theta_a - theta_b)|
    s = abs(sa * cb - ca * sb)  # |sin(theta_a - theta_b)|
    if k == 0:
        return ca, sa, 0, la + lb * c + wb * s
    if k == 1:
        return -sa, ca, 0, wa + lb * s + wb * c
    if k == 2:
        return cb, sb, 1, lb + la * c + wa * s
    return -sb, cb, 1, wb + la * s + wa * c


@njit(cache=True)
def penetration(la, wa, xa, ya, ta, lb, wb, xb, yb, tb):
    """SAT overlap test: (overlapping, depth, nx, ny, owner), the minimum translation vector.

    Moving B by depth * n (or A by the opposite) separates them; n is a unit vector from A
    towards B along the axis of least overlap, owned by box ``owner`` (0 = A, 1 = B). Boxes
    that only touch do not overlap.
    """
    dx, dy = xb - xa, yb - ya
    ca, sa, cb, sb = math.cos(ta), math.sin(ta), math.cos(tb), math.sin(tb)
    best, bx, by, bo = math.inf, 0.0, 0.0, 0
    for k in range(4):
        ax, ay, owner, reach = axis(k, ca, sa, cb, sb, la, wa, lb, wb)
        gap = dx * ax + dy * ay
        depth = reach - abs(gap)
        if depth <= 0.0:
            return False, 0.0, 0.0, 0.0, 0
        if depth < best:
            sign = 1.0 if gap >= 0.0 else -1.0
            best, bx, by, bo = depth, sign * ax, sign * ay, owner
    return True, best, bx, by, bo


@njit(cache=True)
def widest_axis(la, wa, xa, ya, ta, lb, wb, xb, yb, tb):
    """The SAT axis along which two boxes are furthest apart: (gap, ax, ay, owner), the gap
    positive when apart, 0 when touching, minus the depth when overlapping; the axis points
    from A to B and belongs to box ``owner``. For touching boxes it is their contact's axis."""
    dx, dy = xb - xa, yb - ya
    ca, sa, cb, sb = math.cos(ta), math.sin(ta), math.cos(tb), math.sin(tb)
    widest, wx, wy, wo = -math.inf, 1.0, 0.0, 0
    for k in range(4):
        ax, ay, owner, reach = axis(k, ca, sa, cb, sb, la, wa, lb, wb)
        offset = dx * ax + dy * ay
        if abs(offset) - reach > widest:
            sign = 1.0 if offset >= 0.0 else -1.0
            widest, wx, wy, wo = abs(offset) - reach, sign * ax, sign * ay, owner
    return widest, wx, wy, wo


@njit(cache=True)
def overlap_interval(la, wa, sax, say, eax, eay, ta, lb, wb, sbx, sby, ebx, eby, tb, skin):
    """When the boxes, moving uniformly start -> end and held at headings ta and tb, come
    within ``skin`` of each other: (found, t_enter, t_exit, has_axis, ax, ay, owner).

    Each SAT axis gives an interval of t in [0, 1] where the projections overlap; the boxes
    overlap on the intersection of the four (``docs/design/estimator.md``, section 4: the slab
    form of the mutual collision area). The axis that closed last points from A to B and
    belongs to box ``owner``. At t_enter = 0, has_axis is False if they really overlap at the
    start, and the axis is that of their contact if they start touching and drive further
    into each other.
    """
    dx0, dy0 = sbx - sax, sby - say
    dx1, dy1 = ebx - eax, eby - eay
    ca, sa, cb, sb = math.cos(ta), math.sin(ta), math.cos(tb), math.sin(tb)
    t_enter, t_exit = 0.0, 1.0
    closing, cx, cy, co = False, 0.0, 0.0, 0
    w_gap, w_ax, w_ay, w_owner, w_p0, w_slope = -math.inf, 1.0, 0.0, 0, 0.0, 0.0
    for k in range(4):
        ax, ay, owner, reach = axis(k, ca, sa, cb, sb, la, wa, lb, wb)
        p0 = dx0 * ax + dy0 * ay
        slope = (dx1 * ax + dy1 * ay) - p0
        if abs(p0) - reach > w_gap:
            w_gap, w_ax, w_ay, w_owner, w_p0, w_slope = abs(p0) - reach, ax, ay, owner, p0, slope
        reach += skin
        if abs(slope) < STILL:
            if abs(p0) >= reach:
                return False, 0.0, 0.0, False, 0.0, 0.0, 0
            continue
        lo, hi = (-reach - p0) / slope, (reach - p0) / slope
        if lo > hi:
            lo, hi = hi, lo
        if lo > t_enter:
            t_enter = lo
            sign = 1.0 if p0 + slope * lo >= 0.0 else -1.0
            closing, cx, cy, co = True, sign * ax, sign * ay, owner
        t_exit = min(t_exit, hi)
        if t_enter >= t_exit:
            return False, 0.0, 0.0, False, 0.0, 0.0, 0
    if closing:
        return True, t_enter, t_exit, True, cx, cy, co
    if w_gap < -max(skin, SEPARATED):  # overlapping on every axis: a real overlap
        return True, 0.0, t_exit, False, 0.0, 0.0, 0
    sign = 1.0 if w_p0 >= 0.0 else -1.0
    if -sign * w_slope <= CLOSING:  # touching, but not driving further into each other
        return False, 0.0, 0.0, False, 0.0, 0.0, 0
    return True, 0.0, t_exit, True, sign * w_ax, sign * w_ay, w_owner


@njit(cache=True)
def first_contact(la, wa, sax, say, sat, eax, eay, eat,
                  lb, wb, sbx, sby, sbt, ebx, eby, ebt, refinements, skin):
    """First contact of A moving start -> end and B likewise, both uniformly over [0, 1]:
    (found, t, (xa, ya, ta), (xb, yb, tb), has_axis, ax, ay, owner).

    Orientations are taken at the start, then at the current estimate of t* (``refinements``
    times); the poses returned use the orientations t* was computed with, so they touch and
    do not overlap (stopping up to ``skin`` short). has_axis is False when the boxes already
    overlap at the start: they must be separated along the minimum translation vector. When
    only turning brings them together (held at their start orientations they would pass),
    the contact time is found by bisection on the true poses.
    """
    dta, dtb = wrap(eat - sat), wrap(ebt - sbt)
    ta, tb = sat, sbt
    found, t, _, has, ax, ay, owner = overlap_interval(
        la, wa, sax, say, eax, eay, ta, lb, wb, sbx, sby, ebx, eby, tb, skin)
    if not found:
        ta, tb = sat + dta, sbt + dtb
        found, t, _, has, ax, ay, owner = overlap_interval(
            la, wa, sax, say, eax, eay, ta, lb, wb, sbx, sby, ebx, eby, tb, skin)
        if not found:
            return False, 0.0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), False, 0.0, 0.0, 0
        if not has:  # held at their end orientations they overlap at the start: not so
            return _turning_contact(la, wa, sax, say, sat, eax, eay, dta,
                                    lb, wb, sbx, sby, sbt, ebx, eby, dtb, skin)
    for _ in range(refinements):
        at_a, at_b = sat + t * dta, sbt + t * dtb
        r_found, r_t, _, r_has, r_ax, r_ay, r_owner = overlap_interval(
            la, wa, sax, say, eax, eay, at_a, lb, wb, sbx, sby, ebx, eby, at_b, skin)
        if not r_found or (has and not r_has):  # keep a contact found, never a phantom
            break
        t, has, ax, ay, owner, ta, tb = r_t, r_has, r_ax, r_ay, r_owner, at_a, at_b
    pose_a = (sax + t * (eax - sax), say + t * (eay - say), ta)
    pose_b = (sbx + t * (ebx - sbx), sby + t * (eby - sby), tb)
    return True, t, pose_a, pose_b, has, ax, ay, owner


@njit(cache=True)
def _turning_contact(la, wa, sax, say, sat, eax, eay, dta, lb, wb, sbx, sby, sbt, ebx, eby, dtb,
                     skin):
    """First contact of two boxes that turning brings together: bisection on t for the
    earliest overlap of the true (interpolated) poses, if they overlap at the end."""
    hit, _, _, _, _ = penetration(la, wa, eax, eay, sat + dta, lb, wb, ebx, eby, sbt + dtb)
    if not hit:
        return False, 0.0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), False, 0.0, 0.0, 0
    lo, hi = 0.0, 1.0
    for _ in range(30):  # to 1e-9 of the frame
        mid = 0.5 * (lo + hi)
        hit, _, _, _, _ = penetration(
            la, wa, sax + mid * (eax - sax), say + mid * (eay - say), sat + mid * dta,
            lb, wb, sbx + mid * (ebx - sbx), sby + mid * (eby - sby), sbt + mid * dtb)
        if hit:
            hi = mid
        else:
            lo = mid
    pose_a = (sax + lo * (eax - sax), say + lo * (eay - say), sat + lo * dta)
    pose_b = (sbx + lo * (ebx - sbx), sby + lo * (eby - sby), sbt + lo * dtb)
    _, ax, ay, owner = widest_axis(la, wa, pose_a[0], pose_a[1], pose_a[2],
                                   lb, wb, pose_b[0], pose_b[1], pose_b[2])
    return True, lo, pose_a, pose_b, True, ax, ay, owner


@njit(cache=True)
def face_contact_point(hl, hw, x, y, t, fx, fy, nx, ny, extent):
    """Contact point of box (hl, hw) at (x, y, t) resting on a face through (fx, fy) spanning
    ``extent`` either side along its tangent, ``(nx, ny)`` pointing from the face to the box.

    A single deepest corner is the point (vertex on edge); an edge lying on the face gives
    the middle of the segment the two share.
    """
    c, s = math.cos(t), math.sin(t)
    dx, dy = hl * c, hl * s
    px, py = -hw * s, hw * c
    deepest = math.inf
    for k in range(4):
        sx = 1.0 if k in (0, 3) else -1.0  # front-left, rear-left, rear-right, front-right
        sy = 1.0 if k < 2 else -1.0
        cx, cy = x + sx * dx + sy * px, y + sx * dy + sy * py
        deepest = min(deepest, (cx - fx) * nx + (cy - fy) * ny)
    tx, ty = -ny, nx
    lo, hi = math.inf, -math.inf
    for k in range(4):
        sx = 1.0 if k in (0, 3) else -1.0
        sy = 1.0 if k < 2 else -1.0
        cx, cy = x + sx * dx + sy * px, y + sx * dy + sy * py
        if (cx - fx) * nx + (cy - fy) * ny - deepest <= FACE_TOLERANCE:
            along = (cx - fx) * tx + (cy - fy) * ty
            lo, hi = min(lo, along), max(hi, along)
    shared_lo, shared_hi = max(lo, -extent), min(hi, extent)
    if shared_lo <= shared_hi:
        middle = 0.5 * (shared_lo + shared_hi)
    else:  # corner against corner, just beyond the face's end: the face's own corner
        middle = max(-extent, min(extent, 0.5 * (lo + hi)))
    return fx + tx * middle + nx * deepest, fy + ty * middle + ny * deepest


@njit(cache=True)
def box_face(hl, hw, x, y, t, ox, oy):
    """Centre of the face of box (hl, hw) at (x, y, t) whose outward normal is (ox, oy), one of
    its SAT axes, and that face's half extent along its tangent: (fx, fy, extent)."""
    c, s = math.cos(t), math.sin(t)
    if abs(ox * c + oy * s) >= abs(-ox * s + oy * c):
        offset, extent = hl, hw
    else:
        offset, extent = hw, hl
    return x + ox * offset, y + oy * offset, extent


@njit(cache=True)
def contact(la, wa, xa, ya, ta, lb, wb, xb, yb, tb, ax, ay, owner):
    """Contact point P and normal n (unit, from B towards A) of two touching boxes:
    (px, py, nx, ny). ``(ax, ay)`` is the unit SAT axis of the contact, pointing from A to B,
    owned by box ``owner``: the face on that axis holds P, the other box's corner or edge
    touches it."""
    if owner == 0:  # A's face, outward towards B; B's corners rest on it
        fx, fy, extent = box_face(la, wa, xa, ya, ta, ax, ay)
        px, py = face_contact_point(lb, wb, xb, yb, tb, fx, fy, ax, ay, extent)
    else:  # B's face, outward towards A; A's corners rest on it
        fx, fy, extent = box_face(lb, wb, xb, yb, tb, -ax, -ay)
        px, py = face_contact_point(la, wa, xa, ya, ta, fx, fy, -ax, -ay, extent)
    return px, py, -ax, -ay


@njit(cache=True)
def effective_mass(ra_x, ra_y, rb_x, rb_y, nx, ny, inv_ma, inv_ia, inv_mb, inv_ib):
    """The impulse formula's denominator: n.n (1/M_A + 1/M_B) + (r_AP_perp . n)^2 / I_A +
    (r_BP_perp . n)^2 / I_B, with r the offsets from each centre to the contact point."""
    ta = -ra_y * nx + ra_x * ny  # r_AP_perp . n
    tb = -rb_y * nx + rb_x * ny
    return (nx * nx + ny * ny) * (inv_ma + inv_mb) + ta * ta * inv_ia + tb * tb * inv_ib


@njit(cache=True)
def approach_speed(va_x, va_y, wa, ra_x, ra_y, vb_x, vb_y, wb, rb_x, rb_y, nx, ny):
    """v_AB . n at the contact point: v_AP = v_A + omega_A r_AP_perp, likewise for B;
    negative when the bodies close."""
    vap_x, vap_y = va_x - wa * ra_y, va_y + wa * ra_x
    vbp_x, vbp_y = vb_x - wb * rb_y, vb_y + wb * rb_x
    return (vap_x - vbp_x) * nx + (vap_y - vbp_y) * ny


@njit(cache=True)
def impulse(va_x, va_y, wa, ra_x, ra_y, inv_ma, inv_ia, vb_x, vb_y, wb, rb_x, rb_y,
            inv_mb, inv_ib, nx, ny, restitution):
    """Impulse magnitude j along n (from B to A): j = -(1 + e) v_AB.n / denominator; 0 when
    the bodies already separate or neither can move."""
    closing = approach_speed(va_x, va_y, wa, ra_x, ra_y, vb_x, vb_y, wb, rb_x, rb_y, nx, ny)
    if closing >= 0.0:
        return 0.0
    k = effective_mass(ra_x, ra_y, rb_x, rb_y, nx, ny, inv_ma, inv_ia, inv_mb, inv_ib)
    if k <= 0.0:
        return 0.0
    return -(1.0 + restitution) * closing / k
