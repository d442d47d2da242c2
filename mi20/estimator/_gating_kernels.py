"""Compiled gating of ``mi20.estimator.gating``: nearest matching and the global gate's costs.

The costs of ``gate_costs`` and ``hypothesis_gate_costs`` price inadmissible pairs out, so
``gating.assign_gated`` hands them to the assignment as they are.
"""

from __future__ import annotations

import math

import numpy as np

from mi20.collision import _kernels as kernels
from mi20.jit import njit


@njit(cache=True)
def nearest(predicted, measured, thresholds):
    """Closest-first matching of predicted to measured positions.

    Each pair is taken if both are free and the distance is under the prediction's
    threshold; ties go to the lower prediction, then the lower measurement.

    Parameters
    ----------
    predicted : numpy.ndarray, shape (n, 2)
        Predicted positions (m).
    measured : numpy.ndarray, shape (m, 2)
        Measured positions (m).
    thresholds : numpy.ndarray, shape (n,)
        Each prediction's distance threshold (m).

    Returns
    -------
    numpy.ndarray, shape (k, 2)
        (prediction, measurement) index pairs, closest first.
    """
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
def gate_costs(z_hat, s_inv, measured, thresholds, gate):
    """Squared Mahalanobis distances of measured from predicted rows, and which are admissible.

    The heading residual is wrapped. A pair is admissible inside the chi-square ``gate`` or
    within the track's distance threshold; inadmissible pairs cost more than any admissible
    assignment.

    Parameters
    ----------
    z_hat : numpy.ndarray, shape (n, 3)
        Predicted measurements.
    s_inv : numpy.ndarray, shape (n, 3, 3)
        The inverses of their innovation covariances.
    measured : numpy.ndarray, shape (m, 3)
        Measurements.
    thresholds : numpy.ndarray, shape (n,)
        Each track's distance threshold (m).
    gate : float
        The chi-square gate (a squared Mahalanobis distance).

    Returns
    -------
    costs : numpy.ndarray, shape (n, m)
    admissible : numpy.ndarray of bool, shape (n, m)
    """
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
    """``gate_costs`` for robots the collision correction moved: the correction is a hypothesis.

    Each pair costs -2 ln of the detection's likelihood under three hypotheses: the
    correction was right (the robot is at ``z_hat``), wrong (it is where it was predicted,
    ``z_hat - moved``), each with prior ``(1 - partial) / 2``, or partly right (anywhere on
    the segment between, uniformly, prior ``partial``), all with the same innovation
    covariance. The heading residual is wrapped at the segment's middle and runs on from
    there. A pair is admissible when the segment's Mahalanobis-closest point lies inside
    the ``gate`` or within the track's distance threshold (the priors, which only add a
    constant to a robot's costs, must not shrink its gate). A robot not moved gets the
    plain gate.

    Parameters
    ----------
    z_hat : numpy.ndarray, shape (n, 3)
        Corrected predicted measurements.
    moved : numpy.ndarray, shape (n, 3)
        How far the correction moved each robot (its heading part wrapped).
    s_inv : numpy.ndarray, shape (n, 3, 3)
        The inverses of the innovation covariances before the correction.
    measured : numpy.ndarray, shape (m, 3)
        Measurements.
    thresholds : numpy.ndarray, shape (n,)
        Each track's distance threshold (m).
    gate : float
        The chi-square gate.
    partial : float
        The prior of "partly right".

    Returns
    -------
    costs : numpy.ndarray, shape (n, m)
    admissible : numpy.ndarray of bool, shape (n, m)
    """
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
    """-2 ln of the three hypotheses' likelihood, in closed form and without underflow.

    The likelihood is ((1 - partial)/2) (e^(-right/2) + e^(-wrong/2)) + partial times the
    mean over s in [0, 1] of e^(-q(s)/2), with q(s) = a s^2 - 2 b s + wrong the squared
    Mahalanobis distance to the point s of the segment. The mean has a closed form in erf;
    everything is taken relative to the least exponent (the tails through erfcx), so
    nothing underflows however far the detection lies.
    """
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
    """The scaled complementary error function e^(x^2) erfc(x) for x >= 0.

    By its asymptotic series where erfc itself would underflow (relative error below 1e-12).
    """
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
def kept_pairs(chosen, detections, admissible, rows):
    """scipy's assignment (``chosen[q]`` to ``detections[q]``) as (``rows[i]``, detection)
    pairs (p, 2), the inadmissible ones left out: one call where numpy took five."""
    out = np.empty((chosen.shape[0], 2), dtype=np.int64)
    n = 0
    for q in range(chosen.shape[0]):
        i, j = chosen[q], detections[q]
        if admissible[i, j]:
            out[n, 0], out[n, 1] = rows[i], j
            n += 1
    return out[:n]
