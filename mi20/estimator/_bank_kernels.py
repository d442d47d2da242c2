"""Compiled arithmetic of ``mi20.estimator.banks.BatchedBank``: predict, update, innovation.

One call works on every row it is given, with no numpy call per row
(``docs/notes/estimator.md``, "Why compiled"). The formulas are those of
``filterpy.kalman.ExtendedKalmanFilter`` (x = f(x), P = F P F' + Q; the update in Joseph
form), and ``FilterpyBank`` checks them.
"""

from __future__ import annotations

import numpy as np

from mi20.collision import _kernels as kernels
from mi20.estimator._gating_kernels import gate_costs
from mi20.estimator._motion_kernels import drive_row, roll_row
from mi20.jit import njit


@njit(cache=True)
def propagate(P, F, Q):
    """F P F' + Q for one filter (P, F and Q of shape (d, d))."""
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
    """Time update of the given rows of a robot bank, in place, each driven by its command.

    Parameters
    ----------
    x : numpy.ndarray, shape (n, 6)
    P : numpy.ndarray, shape (n, 6, 6)
    rows : numpy.ndarray of int64, shape (k,)
    commands : numpy.ndarray, shape (k, 2)
        Each row's (c_v, c_omega).
    dt, tau, max_acc, max_ang_acc, lateral : float
        The step (s) and ``DriveModel.parameters``.
    Q : numpy.ndarray, shape (6, 6)
        The process noise over dt.
    """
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
    """Time update of the given rows at constant velocity, in place.

    Parameters
    ----------
    x : numpy.ndarray, shape (n, d)
        d = 2 m: m positions, then their velocities.
    P : numpy.ndarray, shape (n, d, d)
    rows : numpy.ndarray of int64, shape (k,)
    dt : float
    Q : numpy.ndarray, shape (d, d)
    angle : int
        The position component to wrap, or -1.
    """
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
def predict_ball(x, P, dt, decel, radius, restitution, starts, inward, direction, length, Q):
    """Time update of every row of a ball bank by ``roll_row``, in place.

    ``x`` (n, 4) and ``P`` (n, 4, 4) are the bank's; the other arguments are those of
    ``_motion_kernels.roll_row``, and ``Q`` (4, 4) the process noise over dt.
    """
    new = np.empty(4)
    jac = np.empty((4, 4))
    for r in range(x.shape[0]):
        roll_row(x[r], dt, decel, radius, restitution, starts, inward, direction, length,
                 new, jac)
        x[r, :] = new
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
def det_small(s):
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
    """Measurement update of the given rows in filterpy's Joseph form, in place.

    H = [I 0]: K = P H' S^-1, x += K y, P = (I - K H) P (I - K H)' + K R K'.

    Parameters
    ----------
    x : numpy.ndarray, shape (n, d)
    P : numpy.ndarray, shape (n, d, d)
    rows : numpy.ndarray of int64, shape (k,)
    z : numpy.ndarray, shape (k, m)
        One measurement per row.
    R : numpy.ndarray, shape (m, m)
    angle : int
        The measured component whose residual is wrapped, or -1.
    """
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
    """Predicted measurements and the inverses of S = H P H' + R of the given rows.

    Returns
    -------
    z : numpy.ndarray, shape (k, m)
    s_inv : numpy.ndarray, shape (k, m, m)
    """
    m = R.shape[0]
    z = np.empty((rows.shape[0], m))
    si = np.empty((rows.shape[0], m, m))
    for k in range(rows.shape[0]):
        r = rows[k]
        z[k] = x[r, :m]
        si[k] = inverse_small(P[r][:m, :m] + R)
    return z, si


@njit(cache=True)
def gate_rows(x, P, rows, R, measured, thresholds, gate):
    """``innovation`` and ``_gating_kernels.gate_costs`` of the given rows in one call."""
    z_hat, s_inv = innovation(x, P, rows, R)
    return gate_costs(z_hat, s_inv, measured, thresholds, gate)


@njit(cache=True)
def wrap_rows(x, rows, column):
    """Wrap one column of the given rows to (-pi, pi], in place."""
    for r in rows:
        x[r, column] = kernels.wrap(x[r, column])


@njit(cache=True)
def apply_correction(x, P, rows, pose, velocity, noise):
    """Corrected robots into a robot bank, in place.

    Each row takes its corrected pose and velocity, and its covariance grows by ``noise``
    and by the square of how far the correction moved it (position and heading), so that
    the gate can still take its own detection if the correction, built on commands, was
    wrong.

    Parameters
    ----------
    x : numpy.ndarray, shape (n, 6)
    P : numpy.ndarray, shape (n, 6, 6)
    rows : numpy.ndarray of int64, shape (k,)
    pose, velocity : numpy.ndarray, shape (k, 3)
        The corrected poses and velocities.
    noise : numpy.ndarray, shape (6, 6)
        What a corrected collision adds to the covariance.
    """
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
