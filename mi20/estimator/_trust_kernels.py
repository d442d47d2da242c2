"""Compiled trust mixture of ``mi20.estimator.trust``: predict twice, mix, weigh, drift.

An own robot is predicted by the drive model and at constant velocity from the same
estimate; the two are mixed by its trust, which the measurement then updates by Bayes.
"""

from __future__ import annotations

import math

import numpy as np

from mi20.collision import _kernels as kernels
from mi20.estimator._bank_kernels import det_small, inverse_small, propagate
from mi20.estimator._motion_kernels import drive_row
from mi20.jit import njit


@njit(cache=True)
def mix(x_drive, p_drive, x_constant, p_constant, trust, angle):
    """The two predictions of each row mixed by its trust, by moment matching.

    The covariance holds the spread between the two means; component ``angle`` is mixed
    the short way round.

    Parameters
    ----------
    x_drive, x_constant : numpy.ndarray, shape (n, d)
        The drive model's and the constant-velocity predictions.
    p_drive, p_constant : numpy.ndarray, shape (n, d, d)
        Their covariances.
    trust : numpy.ndarray, shape (n,)
        The weight of the drive model.
    angle : int
        The component that is an angle, or -1.

    Returns
    -------
    x : numpy.ndarray, shape (n, d)
    p : numpy.ndarray, shape (n, d, d)
    """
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
        out[k] = -0.5 * (q + math.log(det_small(s[k])) + m * math.log(2.0 * math.pi))
    return out


@njit(cache=True)
def predict_mixed(x, P, rows, commands, trust, dt, tau, max_acc, max_ang_acc, lateral, Q, R):
    """The given robots predicted by both models and mixed by their trust, in place.

    Parameters
    ----------
    x : numpy.ndarray, shape (n, 6)
    P : numpy.ndarray, shape (n, 6, 6)
    rows : numpy.ndarray of int64, shape (k,)
    commands : numpy.ndarray, shape (k, 2)
        Each row's (c_v, c_omega).
    trust : numpy.ndarray, shape (k,)
        Each row's trust before the measurement.
    dt, tau, max_acc, max_ang_acc, lateral : float
        The step (s) and ``DriveModel.parameters``.
    Q : numpy.ndarray, shape (6, 6)
        The process noise over dt.
    R : numpy.ndarray, shape (3, 3)
        The measurement noise.

    Returns
    -------
    drive_z, constant_z : numpy.ndarray, shape (k, 3)
        Each model's predicted measurement.
    drive_s, constant_s : numpy.ndarray, shape (k, 3, 3)
        Each model's innovation covariance.
    """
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
    """Bayes on the two models' likelihoods of each measurement: the trust after it.

    ``z``, ``drive`` and ``constant`` are (n, 3), ``drive_s`` and ``constant_s`` (n, 3, 3),
    ``prior`` (n,); the trust stays within [floor, ceiling].
    """
    log_drive = log_likelihood(z, drive, drive_s, 2)
    log_constant = log_likelihood(z, constant, constant_s, 2)
    out = np.empty(z.shape[0])
    for k in range(z.shape[0]):
        odds = math.log(prior[k]) - math.log1p(-prior[k]) + log_drive[k] - log_constant[k]
        odds = min(50.0, max(-50.0, odds))
        out[k] = min(ceiling, max(floor, 1.0 / (1.0 + math.exp(-odds))))
    return out


@njit(cache=True)
def trust_posterior(trust, model_rows, prior, drive, drive_s, constant, constant_s,
                    measured_rows, measured, floor, ceiling):
    """The trust of each robot predicted by both models, in place.

    Bayes on the models' likelihoods of its measurement where it was measured, the
    chain's prior where it was not.

    Parameters
    ----------
    trust : numpy.ndarray, shape (n,)
        The own tracks' trust, updated in place.
    model_rows : numpy.ndarray of int64, shape (k,)
        The rows predicted by both models.
    prior : numpy.ndarray, shape (k,)
        Their trust before the measurement.
    drive, constant : numpy.ndarray, shape (k, 3)
        Each model's predicted measurement.
    drive_s, constant_s : numpy.ndarray, shape (k, 3, 3)
        Each model's innovation covariance.
    measured_rows : numpy.ndarray of int64, shape (j,)
        The rows measured this frame, sorted.
    measured : numpy.ndarray, shape (j, 3)
        Their measurements.
    floor, ceiling : float
        The bounds of the trust.
    """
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
def drift(trust, rows, lose_rate, regain_rate, dt):
    """The trust of the given rows after dt without a measurement: a two-state chain's step.

    The robot stops following its commands at ``lose_rate`` and starts again at
    ``regain_rate`` (1/s).

    Parameters
    ----------
    trust : numpy.ndarray, shape (n,)
    rows : numpy.ndarray of int64, shape (k,)
    lose_rate, regain_rate, dt : float

    Returns
    -------
    numpy.ndarray, shape (k,)
    """
    lose = -math.expm1(-lose_rate * dt)
    regain = -math.expm1(-regain_rate * dt)
    out = np.empty(rows.shape[0])
    for k in range(rows.shape[0]):
        w = trust[rows[k]]
        out[k] = w * (1.0 - lose) + (1.0 - w) * regain
    return out
