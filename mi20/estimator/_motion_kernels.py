"""Compiled time-update models of ``mi20.estimator.motion``: the drive model and the rolling ball.

Each writes one row's new state and its Jacobian F = df/dx into buffers it is given, so that
the banks call it row by row without allocating (``docs/notes/estimator.md``, "Why compiled").
"""

from __future__ import annotations

import math

import numpy as np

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
    """One own robot driven by its command, the drive model of ``motion.DriveModel``.

    Speed along the heading and turn rate lag towards the command with the motor time
    constant, within the acceleration limits; the sideways velocity decays at ``lateral``;
    the pose integrates at the midpoint.

    Parameters
    ----------
    x : numpy.ndarray, shape (6,)
        The state (x, y, theta, vx, vy, omega).
    v_cmd, w_cmd : float
        The command: speed (m/s) and turn rate (rad/s).
    dt : float
        The step (s).
    tau, max_acc, max_ang_acc, lateral : float
        ``DriveModel.parameters``: motor time constant (s), acceleration limits (m/s^2,
        rad/s^2) and the sideways braking (m/s^2).
    out : numpy.ndarray, shape (6,)
        Receives the new state.
    jac : numpy.ndarray, shape (6, 6)
        Receives the Jacobian.
    """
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
    """``drive_row`` for every row.

    Parameters
    ----------
    x : numpy.ndarray, shape (n, 6)
        The states.
    commands : numpy.ndarray, shape (n, 2)
        Each row's (c_v, c_omega).
    dt, tau, max_acc, max_ang_acc, lateral : float
        As for ``drive_row``.

    Returns
    -------
    out : numpy.ndarray, shape (n, 6)
        The new states.
    jac : numpy.ndarray, shape (n, 6, 6)
        Their Jacobians.
    """
    n = x.shape[0]
    out = np.empty((n, 6))
    jac = np.empty((n, 6, 6))
    for k in range(n):
        drive_row(x[k], commands[k, 0], commands[k, 1], dt, tau, max_acc, max_ang_acc, lateral,
                  out[k], jac[k])
    return out, jac


@njit(cache=True)
def roll_row(x, dt, decel, radius, restitution, starts, inward, direction, length, out, jac):
    """A rolling ball: its speed falls by ``decel`` to a stop, and it bounces off the walls.

    The walls it crosses on its way are taken earliest first, each within its extent (the
    ball rolls through a goal's mouth), at most three in one step.

    Parameters
    ----------
    x : numpy.ndarray, shape (4,)
        The state (x, y, vx, vy).
    dt : float
        The step (s).
    decel, radius, restitution : float
        ``BallModel``: rolling deceleration (m/s^2), radius (m), wall restitution.
    starts, inward, direction : numpy.ndarray, shape (w, 2)
        ``WallLines``: each wall's start (m), unit inward normal and unit direction.
    length : numpy.ndarray, shape (w,)
        Each wall's length (m).
    out : numpy.ndarray, shape (4,)
        Receives the new state.
    jac : numpy.ndarray, shape (4, 4)
        Receives the Jacobian.
    """
    px, py, vx, vy = x[0], x[1], x[2], x[3]
    speed = math.hypot(vx, vy)
    slow = decel * dt
    if speed > slow:  # still rolling at the end of the step: speed drops by `slow`
        keep = 1.0 - slow / speed
        cube = speed * speed * speed  # as numba computes speed**3: Python gives the same
        dk0, dk1 = slow * vx / cube, slow * vy / cube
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
