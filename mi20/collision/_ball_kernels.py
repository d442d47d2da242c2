"""The ball's contact search (``ball_contact``) compiled: the conservative advancement of
the ball's gap to each robot's box, the frame's hot loop where a robot is near the ball.

The same arithmetic, operation for operation, as the plain Python it replaced, with
Python's own ``math.hypot`` (:func:`py_hypot`): neither numba's nor the C library's hypot
rounds as Python's does (about 1 pair in 300 differs in the last bit), and the estimator's
numbers must not change by being compiled or not (``docs/notes/ball.md``, "Cost").
"""

from __future__ import annotations

import math

from mi20.jit import njit

#: Veltkamp's constant, 2^27 + 1: splits a double into two halves whose products are exact.
_SPLIT = 134217729.0


@njit(cache=True)
def _mul(x: float, y: float) -> tuple[float, float]:
    """x * y as an exact sum of two doubles (Dekker's mul12, as CPython's ``dl_mul``)."""
    t = x * _SPLIT
    xh = t - (t - x)
    xl = x - xh
    t = y * _SPLIT
    yh = t - (t - y)
    yl = y - yh
    p = xh * yh
    q = xh * yl + xl * yh
    z = p + q
    return z, p - z + q + xl * yl


@njit(cache=True)
def py_hypot(x: float, y: float) -> float:
    """``math.hypot(x, y)`` to the bit as CPython 3.11 computes it (``vector_norm``): scaled
    to [0.5, 1) by a power of two, the squares summed exactly but for a last rounding, a
    square root and one correction step; below 2^-1023, divided by the larger instead."""
    x, y = abs(x), abs(y)
    if math.isinf(x) or math.isinf(y):  # even with a NaN
        return math.inf
    top = max(x, y)
    if math.isnan(x) or math.isnan(y):
        return math.nan
    if top == 0.0:
        return top
    exponent = math.frexp(top)[1]
    if exponent < -1023:  # 2^exponent would overflow: CPython divides by the larger instead
        csum, frac = 1.0, 0.0
        for v in (x / top, y / top):
            square = v * v
            old = csum
            csum += square
            frac += (old - csum) + square
        return top * math.sqrt(csum - 1.0 + frac)
    scale = math.ldexp(1.0, -exponent)
    csum, frac1, frac2 = 1.0, 0.0, 0.0
    for v in (x * scale, y * scale):
        hi, lo = _mul(v, v)
        s = csum + hi
        frac2 += (csum - s) + hi
        csum = s
        frac1 += lo
    h = math.sqrt(csum - 1.0 + (frac1 + frac2))
    hi, lo = _mul(-h, h)
    s = csum + hi
    frac2 += (csum - s) + hi
    csum = s
    frac1 += lo
    h += (csum - 1.0 + (frac1 + frac2)) / (2.0 * h)
    return h / scale


@njit(cache=True)
def box_distance(px: float, py: float, x: float, y: float, theta: float, half_length: float,
                 half_width: float) -> tuple[float, float, float, float, float]:
    """``ball_contact.box_distance``: signed distance of a point from a box's surface, the
    outward normal there and the nearest surface point, (d, nx, ny, qx, qy)."""
    c, s = math.cos(theta), math.sin(theta)
    dx, dy = px - x, py - y
    lx, ly = c * dx + s * dy, -s * dx + c * dy
    ex, ey = abs(lx) - half_length, abs(ly) - half_width
    if ex > 0.0 or ey > 0.0:
        qlx, qly = min(max(lx, -half_length), half_length), min(max(ly, -half_width),
                                                               half_width)
        ox, oy = lx - qlx, ly - qly
        d = py_hypot(ox, oy)
        nlx, nly = ox / d, oy / d
    elif ex > ey:
        d, nlx, nly = ex, math.copysign(1.0, lx), 0.0
        qlx, qly = nlx * half_length, ly
    else:
        d, nlx, nly = ey, 0.0, math.copysign(1.0, ly)
        qlx, qly = lx, nly * half_width
    return (d, c * nlx - s * nly, s * nlx + c * nly, x + c * qlx - s * qly,
            y + s * qlx + c * qly)


@njit(cache=True)
def contact_time(bx, by, bvx0, bvy0, t0, until, x0, y0, theta0, vx, vy, omega, decel,
                 radius, half_length, half_width, steps, close, touching, moving):
    """``ball_contact._contact_time`` for one robot (its start pose and rates given): when
    the ball first touches it moving into it, or is found inside it; -1.0 for never by
    ``until`` (or not within ``steps`` steps)."""
    spin = abs(omega)
    speed = py_hypot(bvx0, bvy0)
    t = t0
    for _ in range(steps):
        tau = t - t0
        slow = decel * tau
        if speed > slow:
            keep = 1.0 - slow / speed
            mean = (1.0 + keep) / 2.0
        elif speed > 0.0:
            keep, mean = 0.0, speed / (2.0 * slow)
        else:
            keep, mean = 0.0, 0.0
        px, py, bvx, bvy = bx + mean * bvx0 * tau, by + mean * bvy0 * tau, keep * bvx0, \
            keep * bvy0
        rx, ry, rtheta = x0 + vx * t, y0 + vy * t, theta0 + omega * t
        d, nx, ny, qx, qy = box_distance(px, py, rx, ry, rtheta, half_length, half_width)
        gap = d - radius
        if gap <= close:
            sx, sy = vx - omega * (qy - ry), vy + omega * (qx - rx)
            closing = -((bvx - sx) * nx + (bvy - sy) * ny)
            if gap < -touching:
                return t
            if closing > moving:
                t += max(gap, 0.0) / closing
                return t if t <= until else -1.0
            if gap <= touching:
                return -1.0
        centre = py_hypot(px - rx, py - ry)
        rate = py_hypot(bvx - vx, bvy - vy) + decel * (until - t) + spin * (centre + gap)
        if rate <= 0.0:
            return -1.0
        step = gap / rate
        t += step
        if t > until:
            return -1.0
    return -1.0


@njit(cache=True)
def first_hit(bx, by, bvx, bvy, t0, dt, starts, rates, decel, radius, half_length,
              half_width, skip, steps, close, touching, moving):
    """``ball_contact._first_hit``: the earliest contact after t0 with any robot but
    ``skip`` (rows of ``starts`` and ``rates``, (n, 3) each): (t, robot), robot -1 for
    none."""
    best_t, best_k = dt, -1
    for k in range(starts.shape[0]):
        if k == skip:
            continue
        t = contact_time(bx, by, bvx, bvy, t0, best_t, starts[k, 0], starts[k, 1],
                         starts[k, 2], rates[k, 0], rates[k, 1], rates[k, 2], decel, radius,
                         half_length, half_width, steps, close, touching, moving)
        if t >= 0.0 and (best_k < 0 or t < best_t):
            best_t, best_k = t, k
    return best_t, best_k
