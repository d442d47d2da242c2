"""Compiled arithmetic of the batched filter bank: the drive model, predict and update.

One call works on every row it is given, with no numpy call per row: on this 2-core machine
a numpy operation on a small array costs 1-50 us (an inverse of eleven 3 x 3 matrices, 48),
so a bank step written in numpy took longer than the whole frame budget. The formulas are
those of ``filterpy.kalman.ExtendedKalmanFilter`` (x = f(x), P = F P F' + Q; the update in
Joseph form) and the drive model of ``mi20.estimator.motion``; the reference bank checks them.
"""

from __future__ import annotations

import math

import numpy as np

from mi20.collision import _kernels as kernels
from mi20.jit import njit


@njit(cache=True)
def _lag(value, target, alpha, limit):
    """One lagged, rate-limited step towards target: (new value, d new / d value)."""
    step = alpha * (target - value)
    if abs(step) > limit:
        return value + math.copysign(limit, step), 1.0
    return value + step, 1.0 - alpha


@njit(cache=True)
def drive_row(x, v_cmd, w_cmd, dt, tau, max_acc, max_ang_acc, lateral, out, jac):
    """One own robot (state x, 6) driven by its command (c_v, c_omega): speed along the
    heading and turn rate lag towards the command with the motor time constant tau, within
    the acceleration limits; the sideways velocity decays at ``lateral`` (m/s^2); the pose
    integrates at the midpoint. Writes the new state and its Jacobian (6 x 6)."""
    theta, vx, vy, omega = x[2], x[3], x[4], x[5]
    c, s = math.cos(theta), math.sin(theta)
    v, u = vx * c + vy * s, -vx * s + vy * c  # forward and sideways speed
    alpha = -math.expm1(-dt / tau)
    v1, kv = _lag(v, v_cmd, alpha, max_acc * dt)
    w1, kw = _lag(omega, w_cmd, alpha, max_ang_acc * dt)
    brake = lateral * dt  # tyres brake the sideways slide (Coulomb friction)
    if abs(u) > brake:
        u1, beta = u - math.copysign(brake, u), 1.0
    else:
        u1, beta = 0.0, 0.0
    v_avg, u_avg, w_avg = (v + v1) / 2, (u + u1) / 2, (omega + w1) / 2
    th_mid, th1 = theta + w_avg * dt / 2, theta + w_avg * dt
    cm, sm, c1, s1 = math.cos(th_mid), math.sin(th_mid), math.cos(th1), math.sin(th1)
    out[0] = x[0] + dt * (v_avg * cm - u_avg * sm)
    out[1] = x[1] + dt * (v_avg * sm + u_avg * cm)
    out[2] = th1
    out[3] = v1 * c1 - u1 * s1
    out[4] = v1 * s1 + u1 * c1
    out[5] = w1
    # chain rule through (v, u, omega, theta); ka, kb, kc: d(mean)/d(start) of v, u, omega
    ka, kb, kc = (1.0 + kv) / 2, (1.0 + beta) / 2, (1.0 + kw) / 2
    turn_mid, turn_end = kc * dt / 2, kc * dt
    jac[:, :] = 0.0
    jac[0, 0] = jac[1, 1] = jac[2, 2] = 1.0
    jac[0, 2] = dt * (ka * u * cm - v_avg * sm + kb * v * sm - u_avg * cm)
    jac[0, 3] = dt * (ka * c * cm + kb * s * sm)
    jac[0, 4] = dt * (ka * s * cm - kb * c * sm)
    jac[0, 5] = dt * (-v_avg * sm - u_avg * cm) * turn_mid
    jac[1, 2] = dt * (ka * u * sm + v_avg * cm - kb * v * cm - u_avg * sm)
    jac[1, 3] = dt * (ka * c * sm - kb * s * cm)
    jac[1, 4] = dt * (ka * s * sm + kb * c * cm)
    jac[1, 5] = dt * (v_avg * cm - u_avg * sm) * turn_mid
    jac[2, 5] = turn_end
    jac[3, 2] = kv * u * c1 - v1 * s1 + beta * v * s1 - u1 * c1
    jac[3, 3] = kv * c * c1 + beta * s * s1
    jac[3, 4] = kv * s * c1 - beta * c * s1
    jac[3, 5] = (-v1 * s1 - u1 * c1) * turn_end
    jac[4, 2] = kv * u * s1 + v1 * c1 - beta * v * c1 - u1 * s1
    jac[4, 3] = kv * c * s1 - beta * s * c1
    jac[4, 4] = kv * s * s1 + beta * c * c1
    jac[4, 5] = (v1 * c1 - u1 * s1) * turn_end
    jac[5, 5] = kw


@njit(cache=True)
def drive_rows(x, commands, dt, tau, max_acc, max_ang_acc, lateral):
    """``drive_row`` for every row of x (n, 6): new states and Jacobians (n, 6, 6)."""
    n = x.shape[0]
    out = np.empty((n, 6))
    jac = np.empty((n, 6, 6))
    for k in range(n):
        drive_row(x[k], commands[k, 0], commands[k, 1], dt, tau, max_acc, max_ang_acc, lateral,
                  out[k], jac[k])
    return out, jac


@njit(cache=True)
def propagate(P, F, Q):
    """F P F' + Q for one filter."""
    d = P.shape[0]
    fp = np.zeros((d, d))
    for i in range(d):
        for k in range(d):
            f = F[i, k]
            if f != 0.0:
                for j in range(d):
                    fp[i, j] += f * P[k, j]
    out = Q.copy()
    for i in range(d):
        for j in range(d):
            acc = 0.0
            for k in range(d):
                acc += fp[i, k] * F[j, k]
            out[i, j] += acc
    return out


@njit(cache=True)
def predict_drive(x, P, rows, commands, dt, tau, max_acc, max_ang_acc, lateral, Q):
    """Time update of the given rows of a robot bank, each driven by its command."""
    new = np.empty(6)
    jac = np.empty((6, 6))
    for k in range(rows.shape[0]):
        r = rows[k]
        drive_row(x[r], commands[k, 0], commands[k, 1], dt, tau, max_acc, max_ang_acc,
                  lateral, new, jac)
        x[r, :] = new
        x[r, 2] = kernels.wrap(x[r, 2])
        P[r] = propagate(P[r], jac, Q)


@njit(cache=True)
def predict_constant(x, P, rows, dt, Q, angle):
    """Time update of the given rows at constant velocity (d = 2 m: m positions, then their
    velocities); ``angle`` is the position component to wrap, or -1."""
    d = x.shape[1]
    m = d // 2
    jac = np.eye(d)
    for i in range(m):
        jac[i, i + m] = dt
    for k in range(rows.shape[0]):
        r = rows[k]
        for i in range(m):
            x[r, i] += dt * x[r, i + m]
        if angle >= 0:
            x[r, angle] = kernels.wrap(x[r, angle])
        P[r] = propagate(P[r], jac, Q)


@njit(cache=True)
def inverse_3(s):
    """The inverse of a 3 x 3 matrix by its adjugate."""
    a, b, c = s[0, 0], s[0, 1], s[0, 2]
    d, e, f = s[1, 0], s[1, 1], s[1, 2]
    g, h, i = s[2, 0], s[2, 1], s[2, 2]
    co_a, co_b, co_c = e * i - f * h, f * g - d * i, d * h - e * g
    det = a * co_a + b * co_b + c * co_c
    out = np.empty((3, 3))
    out[0, 0], out[0, 1], out[0, 2] = co_a / det, (c * h - b * i) / det, (b * f - c * e) / det
    out[1, 0], out[1, 1], out[1, 2] = co_b / det, (a * i - c * g) / det, (c * d - a * f) / det
    out[2, 0], out[2, 1], out[2, 2] = co_c / det, (b * g - a * h) / det, (a * e - b * d) / det
    return out


@njit(cache=True)
def _det_small(s):
    """The determinant of a 2 x 2 or 3 x 3 matrix."""
    if s.shape[0] == 2:
        return s[0, 0] * s[1, 1] - s[0, 1] * s[1, 0]
    return (s[0, 0] * (s[1, 1] * s[2, 2] - s[1, 2] * s[2, 1])
            - s[0, 1] * (s[1, 0] * s[2, 2] - s[1, 2] * s[2, 0])
            + s[0, 2] * (s[1, 0] * s[2, 1] - s[1, 1] * s[2, 0]))


@njit(cache=True)
def inverse_small(s):
    """The inverse of a 2 x 2 or 3 x 3 matrix."""
    if s.shape[0] == 3:
        return inverse_3(s)
    det = s[0, 0] * s[1, 1] - s[0, 1] * s[1, 0]
    out = np.empty((2, 2))
    out[0, 0], out[0, 1] = s[1, 1] / det, -s[0, 1] / det
    out[1, 0], out[1, 1] = -s[1, 0] / det, s[0, 0] / det
    return out


@njit(cache=True)
def update(x, P, rows, z, R, angle):
    """Measurement update of the given rows (H = [I 0], m = z's width), filterpy's Joseph
    form: K = P H' S^-1, x += K y, P = (I - K H) P (I - K H)' + K R K'."""
    d, m = x.shape[1], z.shape[1]
    for k in range(rows.shape[0]):
        r = rows[k]
        p = P[r]
        s = p[:m, :m] + R
        si = inverse_small(s)
        gain = np.zeros((d, m))
        for i in range(d):
            for j in range(m):
                for q in range(m):
                    gain[i, j] += p[i, q] * si[q, j]
        y = z[k] - x[r, :m]
        if angle >= 0:
            y[angle] = kernels.wrap(y[angle])
        for i in range(d):
            acc = 0.0
            for j in range(m):
                acc += gain[i, j] * y[j]
            x[r, i] += acc
        if angle >= 0:
            x[r, angle] = kernels.wrap(x[r, angle])
        i_kh = np.eye(d)
        i_kh[:, :m] -= gain
        P[r] = i_kh @ p @ i_kh.T + gain @ R @ gain.T


@njit(cache=True)
def innovation(x, P, rows, R):
    """Predicted measurements (k, m) and the inverses of S = H P H' + R (k, m, m)."""
    m = R.shape[0]
    z = np.empty((rows.shape[0], m))
    si = np.empty((rows.shape[0], m, m))
    for k in range(rows.shape[0]):
        r = rows[k]
        z[k] = x[r, :m]
        si[k] = inverse_small(P[r][:m, :m] + R)
    return z, si


@njit(cache=True)
def mix(x_drive, p_drive, x_constant, p_constant, trust, angle):
    """The two predictions of each row mixed by its trust: the mean, and the covariance
    with the spread between the two means (moment matching). Component ``angle`` is mixed
    the short way round."""
    n, d = x_drive.shape
    x = np.empty((n, d))
    p = np.empty((n, d, d))
    a = np.empty(d)
    b = np.empty(d)
    for k in range(n):
        w = trust[k]
        for i in range(d):
            diff = x_drive[k, i] - x_constant[k, i]
            if i == angle:
                diff = kernels.wrap(diff)
            x[k, i] = x_constant[k, i] + w * diff
            a[i] = (1.0 - w) * diff  # the drive prediction's offset from the mean
            b[i] = -w * diff  # the constant-velocity one's
        if angle >= 0:
            x[k, angle] = kernels.wrap(x[k, angle])
        for i in range(d):
            for j in range(d):
                p[k, i, j] = (w * (p_drive[k, i, j] + a[i] * a[j])
                              + (1.0 - w) * (p_constant[k, i, j] + b[i] * b[j]))
    return x, p


@njit(cache=True)
def log_likelihood(z, predicted, s, angle):
    """log N(z; predicted, s) of each row (z and predicted (n, m), s (n, m, m))."""
    n, m = z.shape
    out = np.empty(n)
    for k in range(n):
        y = z[k] - predicted[k]
        if angle >= 0:
            y[angle] = kernels.wrap(y[angle])
        si = inverse_small(s[k])
        q = 0.0
        for i in range(m):
            for j in range(m):
                q += y[i] * si[i, j] * y[j]
        out[k] = -0.5 * (q + math.log(_det_small(s[k])) + m * math.log(2.0 * math.pi))
    return out


@njit(cache=True)
def predict_mixed(x, P, rows, commands, trust, dt, tau, max_acc, max_ang_acc, lateral, Q, R):
    """The robots of the given rows predicted by the drive model with their commands and at
    constant velocity from the same estimate, mixed by their trust, in place. Returns each
    model's predicted measurement (k, 3) and innovation covariance (k, 3, 3)."""
    k = rows.shape[0]
    x_drive, p_drive = np.empty((k, 6)), np.empty((k, 6, 6))
    x_constant, p_constant = np.empty((k, 6)), np.empty((k, 6, 6))
    jac = np.empty((6, 6))
    cv = np.eye(6)
    for i in range(3):
        cv[i, i + 3] = dt
    for j in range(k):
        r = rows[j]
        drive_row(x[r], commands[j, 0], commands[j, 1], dt, tau, max_acc, max_ang_acc, lateral,
                  x_drive[j], jac)
        x_drive[j, 2] = kernels.wrap(x_drive[j, 2])
        p_drive[j] = propagate(P[r], jac, Q)
        for i in range(6):
            x_constant[j, i] = x[r, i]
        for i in range(3):
            x_constant[j, i] += dt * x[r, i + 3]
        x_constant[j, 2] = kernels.wrap(x_constant[j, 2])
        p_constant[j] = propagate(P[r], cv, Q)
    mixed_x, mixed_p = mix(x_drive, p_drive, x_constant, p_constant, trust, 2)
    drive_z, drive_s = np.empty((k, 3)), np.empty((k, 3, 3))
    constant_z, constant_s = np.empty((k, 3)), np.empty((k, 3, 3))
    for j in range(k):
        r = rows[j]
        x[r] = mixed_x[j]
        P[r] = mixed_p[j]
        drive_z[j], constant_z[j] = x_drive[j, :3], x_constant[j, :3]
        drive_s[j] = p_drive[j, :3, :3] + R
        constant_s[j] = p_constant[j, :3, :3] + R
    return drive_z, drive_s, constant_z, constant_s


@njit(cache=True)
def trust_update(z, drive, drive_s, constant, constant_s, prior, floor, ceiling):
    """Bayes on the two models' likelihoods of each measurement: the trust after it."""
    log_drive = log_likelihood(z, drive, drive_s, 2)
    log_constant = log_likelihood(z, constant, constant_s, 2)
    out = np.empty(z.shape[0])
    for k in range(z.shape[0]):
        odds = math.log(prior[k]) - math.log1p(-prior[k]) + log_drive[k] - log_constant[k]
        odds = min(50.0, max(-50.0, odds))
        out[k] = min(ceiling, max(floor, 1.0 / (1.0 + math.exp(-odds))))
    return out


@njit(cache=True)
def nearest(predicted, measured, thresholds):
    """Closest-first matching of predicted (n, 2) to measured (m, 2) positions: each pair is
    taken if both are free and the distance is under the prediction's threshold; ties go
    to the lower prediction, then the lower measurement. Returns (k, 2) index pairs."""
    n, m = predicted.shape[0], measured.shape[0]
    count = 0
    dist = np.empty(n * m)
    rows = np.empty(n * m, np.int64)
    cols = np.empty(n * m, np.int64)
    for i in range(n):
        for j in range(m):
            d = math.hypot(predicted[i, 0] - measured[j, 0], predicted[i, 1] - measured[j, 1])
            if d < thresholds[i]:
                dist[count], rows[count], cols[count] = d, i, j
                count += 1
    order = np.argsort(dist[:count], kind="mergesort")  # stable: ties keep (row, col) order
    used_rows = np.zeros(n, np.bool_)
    used_cols = np.zeros(m, np.bool_)
    pairs = np.empty((min(n, m), 2), np.int64)
    taken = 0
    for q in order:
        r, c = rows[q], cols[q]
        if not used_rows[r] and not used_cols[c]:
            used_rows[r] = used_cols[c] = True
            pairs[taken, 0], pairs[taken, 1] = r, c
            taken += 1
    return pairs[:taken]


@njit(cache=True)
def roll_row(x, dt, decel, radius, restitution, starts, inward, direction, length, out, jac):
    """A rolling ball (state x: x, y, vx, vy): speed falls by ``decel`` (m/s^2) to a stop,
    and the ball bounces off the walls it crosses on its way (edges from ``starts`` along
    ``direction``, ``length`` long, with their ``inward`` normals), earliest first, within
    each wall's extent (it rolls through a goal's mouth). Writes the new state and its
    Jacobian (4 x 4)."""
    px, py, vx, vy = x[0], x[1], x[2], x[3]
    speed = math.hypot(vx, vy)
    slow = decel * dt
    if speed > slow:  # still rolling at the end of the step: speed drops by `slow`
        keep = 1.0 - slow / speed
        dk0, dk1 = slow * vx / speed**3, slow * vy / speed**3
        mean, dm0, dm1 = (1.0 + keep) / 2.0, dk0 / 2.0, dk1 / 2.0
    elif speed > 0.0:  # stops within the step, after speed^2 / (2 a)
        keep, dk0, dk1 = 0.0, 0.0, 0.0
        mean = speed / (2.0 * slow)
        dm0, dm1 = (vx / speed) / (2.0 * slow), (vy / speed) / (2.0 * slow)
    else:
        keep, dk0, dk1, mean, dm0, dm1 = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    out[0], out[1] = px + mean * vx * dt, py + mean * vy * dt
    out[2], out[3] = keep * vx, keep * vy
    jac[:, :] = 0.0
    jac[0, 0] = jac[1, 1] = 1.0
    jac[0, 2], jac[0, 3] = dt * (mean + vx * dm0), dt * vx * dm1
    jac[1, 2], jac[1, 3] = dt * vy * dm0, dt * (mean + vy * dm1)
    jac[2, 2], jac[2, 3] = keep + vx * dk0, vx * dk1
    jac[3, 2], jac[3, 3] = vy * dk0, keep + vy * dk1
    sx, sy = px, py
    for _ in range(3):  # a ball bounces at most a few times in one frame
        first, hit, past, hx, hy = 2.0, -1, 0.0, 0.0, 0.0
        for k in range(starts.shape[0]):
            c0 = inward[k, 0] * (sx - starts[k, 0]) + inward[k, 1] * (sy - starts[k, 1])
            c1 = inward[k, 0] * (out[0] - starts[k, 0]) + inward[k, 1] * (out[1] - starts[k, 1])
            if c1 >= radius or c0 < radius - 1e-9:  # not beyond at the end, or already was
                continue
            f = (c0 - radius) / (c0 - c1)
            cx, cy = sx + f * (out[0] - sx), sy + f * (out[1] - sy)
            along = (cx - starts[k, 0]) * direction[k, 0] + (cy - starts[k, 1]) * direction[k, 1]
            if f < first and 0.0 <= along <= length[k]:
                first, hit, past, hx, hy = f, k, radius - c1, cx, cy
        if hit < 0:
            return
        nx, ny = inward[hit, 0], inward[hit, 1]
        e = 1.0 + restitution
        out[0] += e * past * nx
        out[1] += e * past * ny
        normal = out[2] * nx + out[3] * ny
        out[2] -= e * normal * nx
        out[3] -= e * normal * ny
        # the Jacobian's position and velocity rows follow the mirror M = I - (1 + e) n n'
        for r in (0, 2):
            for c in range(4):
                a, b = jac[r, c], jac[r + 1, c]
                dot = nx * a + ny * b
                jac[r, c] = a - e * nx * dot
                jac[r + 1, c] = b - e * ny * dot
        sx, sy = hx, hy


@njit(cache=True)
def predict_ball(x, P, dt, decel, radius, restitution, starts, inward, direction, length, Q):
    """Time update of a ball bank's rows by ``roll_row``, in place."""
    new = np.empty(4)
    jac = np.empty((4, 4))
    for r in range(x.shape[0]):
        roll_row(x[r], dt, decel, radius, restitution, starts, inward, direction, length,
                 new, jac)
        x[r, :] = new
        P[r] = propagate(P[r], jac, Q)


@njit(cache=True)
def gate_costs(z_hat, s_inv, measured, thresholds, gate):
    """Squared Mahalanobis distances (n, m) of measured rows (m, 3) from predicted ones
    (n, 3) with the inverses of their covariances (n, 3, 3), the heading residual wrapped,
    and which pairs are admissible: inside the chi-square ``gate``, or within the track's
    distance threshold (m). Inadmissible pairs cost more than any admissible assignment."""
    n, m = z_hat.shape[0], measured.shape[0]
    costs = np.empty((n, m))
    admissible = np.empty((n, m), np.bool_)
    y = np.empty(3)
    for i in range(n):
        for j in range(m):
            y[0] = measured[j, 0] - z_hat[i, 0]
            y[1] = measured[j, 1] - z_hat[i, 1]
            y[2] = kernels.wrap(measured[j, 2] - z_hat[i, 2])
            costs[i, j] = _quadratic(y, s_inv[i], y)
            admissible[i, j] = costs[i, j] <= gate or math.hypot(y[0], y[1]) < thresholds[i]
    _price_out(costs, admissible)
    return costs, admissible


@njit(cache=True)
def hypothesis_gate_costs(z_hat, moved, s_inv, measured, thresholds, gate, partial):
    """``gate_costs`` for robots the collision correction moved: the correction, built on
    commands, is a hypothesis. Each pair costs -2 ln of the detection's likelihood under
    three: the correction was right (the robot is at ``z_hat``), wrong (it is where it was
    predicted, ``z_hat - moved``), each with prior ``(1 - partial) / 2``, or partly right
    (anywhere on the segment between, uniformly, prior ``partial``), all with the same
    innovation covariance (``s_inv`` is its inverse); the heading residual is wrapped at the
    segment's middle and runs on from there. A pair is admissible when some
    hypothesis admits it: the segment's Mahalanobis-closest point lies inside the
    chi-square ``gate`` or within the track's distance threshold (m); the priors, which
    only add a constant to a robot's costs, must not shrink its gate. Not moved
    (``moved`` zero): the plain gate."""
    n, m = z_hat.shape[0], measured.shape[0]
    costs = np.empty((n, m))
    admissible = np.empty((n, m), np.bool_)
    at_prediction, at_correction, on_segment = np.empty(3), np.empty(3), np.empty(3)
    for i in range(n):
        a = _quadratic(moved[i], s_inv[i], moved[i])
        for j in range(m):
            at_prediction[0] = measured[j, 0] - (z_hat[i, 0] - moved[i, 0])
            at_prediction[1] = measured[j, 1] - (z_hat[i, 1] - moved[i, 1])
            # the heading residual wrapped once, at the segment's middle, so that it runs on
            # unwrapped along the segment and both ends lie on the one quadratic q(s)
            middle = kernels.wrap(measured[j, 2] - (z_hat[i, 2] - 0.5 * moved[i, 2]))
            at_prediction[2] = middle + 0.5 * moved[i, 2]
            for k in range(2):
                at_correction[k] = at_prediction[k] - moved[i, k]
            at_correction[2] = middle - 0.5 * moved[i, 2]
            right = _quadratic(at_correction, s_inv[i], at_correction)
            if a <= 1e-12:  # moved by a millionth of a sigma or less: the plain gate
                costs[i, j] = closest = right
                distance = math.hypot(at_correction[0], at_correction[1])
            else:
                wrong = _quadratic(at_prediction, s_inv[i], at_prediction)
                b = _quadratic(moved[i], s_inv[i], at_prediction)
                costs[i, j] = _mixture_cost(right, wrong, a, b, partial)
                s = min(1.0, max(0.0, b / a))
                for k in range(3):
                    on_segment[k] = at_prediction[k] - s * moved[i, k]
                on_segment[2] = kernels.wrap(on_segment[2])
                closest = _quadratic(on_segment, s_inv[i], on_segment)
                distance = math.hypot(on_segment[0], on_segment[1])
            admissible[i, j] = closest <= gate or distance < thresholds[i]
    _price_out(costs, admissible)
    return costs, admissible


@njit(cache=True)
def _mixture_cost(right, wrong, a, b, partial):
    """-2 ln of ((1 - partial)/2) (e^(-right/2) + e^(-wrong/2)) + partial * the mean over
    s in [0, 1] of e^(-q(s)/2), where q(s) = a s^2 - 2 b s + wrong is the squared
    Mahalanobis distance to the point s of the segment. The mean has a closed form in erf;
    everything is taken relative to the least exponent (and the tails through erfcx), so
    that nothing underflows however far the detection lies."""
    s_star = b / a
    least_on_line = wrong - b * b / a
    r = math.sqrt(a / 2.0)
    scale = math.sqrt(math.pi / (2.0 * a))
    if 0.0 <= s_star <= 1.0:  # the segment holds the line's closest point
        lowest = min(least_on_line, right, wrong)  # (equal to the first, but for rounding)
        segment = scale * (math.erf(r * (1.0 - s_star)) + math.erf(r * s_star))
    else:  # the closest point is an end, u_near from it along the line, u_near + r the other
        lowest = min(right, wrong)
        u_near = r * (s_star - 1.0) if s_star > 1.0 else -r * s_star
        u_far = u_near + r
        segment = scale * (_erfcx(u_near) - _erfcx(u_far) * math.exp(-r * (u_near + u_far)))
    likelihood = ((1.0 - partial) / 2.0 * (math.exp(-0.5 * (right - lowest))
                                           + math.exp(-0.5 * (wrong - lowest)))
                  + partial * max(segment, 0.0))
    return lowest - 2.0 * math.log(max(likelihood, 1e-300))


@njit(cache=True)
def _erfcx(x):
    """The scaled complementary error function e^(x^2) erfc(x) for x >= 0, by its
    asymptotic series where erfc itself would underflow (relative error below 1e-12)."""
    if x < 25.0:
        return math.exp(x * x) * math.erfc(x)
    inv = 1.0 / (x * x)
    series = 1.0 + inv * (-0.5 + inv * (0.75 + inv * (-1.875 + inv * 6.5625)))
    return series / (x * math.sqrt(math.pi))


@njit(cache=True)
def _quadratic(u, a, w):
    """u' A w for 3-vectors and a 3 x 3 matrix."""
    q = 0.0
    for i in range(3):
        for j in range(3):
            q += u[i] * a[i, j] * w[j]
    return q


@njit(cache=True)
def _price_out(costs, admissible):
    """Inadmissible pairs, in place, cost more than any admissible assignment can."""
    largest = 0.0
    for i in range(costs.shape[0]):
        for j in range(costs.shape[1]):
            largest = max(largest, costs[i, j])
    big = largest * 1e3 + 1e6
    for i in range(costs.shape[0]):
        for j in range(costs.shape[1]):
            if not admissible[i, j]:
                costs[i, j] = big


@njit(cache=True)
def wrap_rows(x, rows, column):
    """Wrap one column of the given rows to (-pi, pi], in place."""
    for r in rows:
        x[r, column] = kernels.wrap(x[r, column])


@njit(cache=True)
def apply_correction(x, P, rows, pose, velocity, noise):
    """Corrected robots into a robot bank: each row takes its corrected pose and velocity,
    and its covariance grows by ``noise`` (6 x 6) and by the square of how far the
    correction moved it (position and heading), so the gate can still take its own
    detection if the correction, built on commands, was wrong."""
    moved = np.empty(3)
    for k in range(rows.shape[0]):
        r = rows[k]
        moved[0] = pose[k, 0] - x[r, 0]
        moved[1] = pose[k, 1] - x[r, 1]
        moved[2] = kernels.wrap(pose[k, 2] - x[r, 2])
        for i in range(3):
            x[r, i] = pose[k, i]
            x[r, i + 3] = velocity[k, i]
        x[r, 2] = kernels.wrap(x[r, 2])
        for i in range(6):
            for j in range(6):
                P[r, i, j] += noise[i, j]
        for i in range(3):
            for j in range(3):
                P[r, i, j] += moved[i] * moved[j]


@njit(cache=True)
def gate_rows(x, P, rows, R, measured, thresholds, gate):
    """``innovation`` and ``gate_costs`` of the given rows of a robot bank in one call."""
    z_hat, s_inv = innovation(x, P, rows, R)
    return gate_costs(z_hat, s_inv, measured, thresholds, gate)


@njit(cache=True)
def trust_posterior(trust, model_rows, prior, drive, drive_s, constant, constant_s,
                    measured_rows, measured, floor, ceiling):
    """The trust of each robot predicted by both models (``model_rows``), in place: Bayes
    on the models' likelihoods of its measurement where it was measured (``measured_rows``,
    sorted, with ``measured``), the chain's prior where it was not."""
    for k in range(model_rows.shape[0]):
        row = model_rows[k]
        trust[row] = prior[k]
        at = np.searchsorted(measured_rows, row)
        if at < measured_rows.shape[0] and measured_rows[at] == row:
            z = measured[at:at + 1]
            log_drive = log_likelihood(z, drive[k:k + 1], drive_s[k:k + 1], 2)[0]
            log_constant = log_likelihood(z, constant[k:k + 1], constant_s[k:k + 1], 2)[0]
            odds = math.log(prior[k]) - math.log1p(-prior[k]) + log_drive - log_constant
            odds = min(50.0, max(-50.0, odds))
            trust[row] = min(ceiling, max(floor, 1.0 / (1.0 + math.exp(-odds))))


@njit(cache=True)
def bookkeep(state, last_seen, threshold, matched, now, first, growth, most, timeout, drop):
    """A kind's tracks after the measurement update: the matched rows (sorted) are seen, at
    the first threshold again; the others coast with a growing threshold, and after
    ``timeout`` s unseen are lost (own robots) or, with ``drop``, dropped (opponents).
    Returns the rows lost just now, and the rows to keep."""
    n = state.shape[0]
    seen = np.zeros(n, np.bool_)
    for r in matched:
        seen[r] = True
    newly_lost = np.empty(n, np.int64)
    kept = np.empty(n, np.int64)
    lost = keep = 0
    for r in range(n):
        if seen[r]:
            state[r], last_seen[r], threshold[r] = 0, now, first
        else:
            if math.isnan(last_seen[r]):
                last_seen[r] = now
            threshold[r] = min(threshold[r] * growth, most)
            gone = now - last_seen[r] > timeout
            if gone and not drop:
                if state[r] != 2:
                    newly_lost[lost] = r
                    lost += 1
                state[r] = 2
            else:
                state[r] = 1
            if gone and drop:
                continue
        kept[keep] = r
        keep += 1
    return newly_lost[:lost], kept[:keep]


@njit(cache=True)
def drift(trust, rows, lose_rate, regain_rate, dt):
    """The trust of the given rows after dt without a measurement: a two-state Markov
    chain's step (it stops following its commands at ``lose_rate``, starts again at
    ``regain_rate``, per second)."""
    lose = -math.expm1(-lose_rate * dt)
    regain = -math.expm1(-regain_rate * dt)
    out = np.empty(rows.shape[0])
    for k in range(rows.shape[0]):
        w = trust[rows[k]]
        out[k] = w * (1.0 - lose) + (1.0 - w) * regain
    return out
