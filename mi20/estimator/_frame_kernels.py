"""Compiled stages of ``mi20.estimator.loop``: each stage's work on every bank in one call.

A frame of a few robots is made of many small steps; each call of a compiled kernel from
Python costs its dispatch (every argument unboxed, every array returned boxed: about 1 us an
array), so the batched banks' steps of one stage are made here in one call that writes into
arrays it is given (``docs/notes/estimator.md``, "Speed: one call a stage"). The steps are
the banks' own kernels, called in the same order on the same rows: the numbers are theirs.
"""

from __future__ import annotations

import numpy as np

from mi20.collision import islands
from mi20.estimator import _bank_kernels as bank_kernels
from mi20.estimator import _gating_kernels as gating_kernels
from mi20.estimator import _track_kernels as track_kernels
from mi20.estimator import _trust_kernels as trust_kernels
from mi20.jit import njit


@njit(cache=True)
def predict_frame(own_x, own_p, trust, driven, commands, coasting, trusting, dt, drive, rates,
                  q_robot, r_robot, opp_x, opp_p, ball_x, ball_p, ball, lines, q_ball,
                  last, predicted, models):
    """The time update of every bank, in place: ``Estimator.predict``'s kernels in one call.

    Parameters
    ----------
    own_x, own_p, opp_x, opp_p, ball_x, ball_p : numpy.ndarray
        The banks' states and covariances.
    trust : numpy.ndarray, shape (n,)
        The own tracks' trust.
    driven : numpy.ndarray of int64, shape (k,)
        The own rows driven by a command; ``commands`` (k, 2) their (c_v, c_omega).
    coasting : numpy.ndarray of int64
        The own rows at constant velocity.
    trusting : bool
        Mix the driven rows' two models by their trust (``full`` mode), else drive them.
    dt : float
    drive : tuple of float
        ``DriveModel.parameters``.
    rates : tuple of float
        ``TrustConfig``'s lose and regain rates (1/s).
    q_robot, r_robot, q_ball : numpy.ndarray
        The robots' process and measurement noise, the ball's process noise.
    ball, lines : tuple
        ``BallModel``'s deceleration, radius and wall restitution; ``WallLines``' arrays.
    last, predicted : numpy.ndarray, shape (n_own + n_opp, 3)
        Receive the robots' poses before and after, own rows first.
    models : tuple of numpy.ndarray
        Receive, when ``trusting``, the driven rows' prior, each model's predicted
        measurement and innovation covariance (``trust.Models``).
    """
    tau, max_acc, max_ang_acc, lateral = drive
    _poses_into(own_x, opp_x, last)
    if driven.shape[0]:
        if trusting:
            prior, drive_z, drive_s, constant_z, constant_s = models
            prior[:] = trust_kernels.drift(trust, driven, rates[0], rates[1], dt)
            dz, ds, cz, cs = trust_kernels.predict_mixed(
                own_x, own_p, driven, commands, prior, dt, tau, max_acc, max_ang_acc, lateral,
                q_robot, r_robot)
            drive_z[:] = dz
            drive_s[:] = ds
            constant_z[:] = cz
            constant_s[:] = cs
        else:
            bank_kernels.predict_drive(own_x, own_p, driven, commands, dt, tau, max_acc,
                                       max_ang_acc, lateral, q_robot)
    if coasting.shape[0]:
        bank_kernels.predict_constant(own_x, own_p, coasting, dt, q_robot, 2)
    if opp_x.shape[0]:
        bank_kernels.predict_constant(opp_x, opp_p, np.arange(opp_x.shape[0]), dt, q_robot, 2)
    if ball_x.shape[0]:
        bank_kernels.predict_ball(ball_x, ball_p, dt, ball[0], ball[1], ball[2], lines[0],
                                  lines[1], lines[2], lines[3], q_ball)
    _poses_into(own_x, opp_x, predicted)


@njit(cache=True)
def _poses_into(own_x, opp_x, out):
    """Every robot's pose (x, y, theta) into ``out``, own rows first, then the opponents'."""
    n = own_x.shape[0]
    for r in range(n):
        for i in range(3):
            out[r, i] = own_x[r, i]
    for r in range(opp_x.shape[0]):
        for i in range(3):
            out[n + r, i] = opp_x[r, i]


@njit(cache=True)
def correct_frame(own_x, own_p, own_rows, opp_x, opp_p, last, predicted, bodies, walls, dt,
                  model, limits, noise, corrected, collided, moved, records):
    """The islands solver on the frame's robots and its answer into the banks, in place:
    ``Estimator.correct``'s kernels in one call.

    Parameters
    ----------
    own_x, own_p, opp_x, opp_p : numpy.ndarray
        The robot banks' states and covariances.
    own_rows : numpy.ndarray of int64
        The own rows taking part (the active ones), before every opponent.
    last, predicted : numpy.ndarray, shape (n_own + n_opp, 3)
        ``predict_frame``'s poses, every own row first.
    bodies : tuple of numpy.ndarray
        The taking part's half sizes, inverse masses and inertias (``FrameBodies``).
    walls : tuple of numpy.ndarray
        ``WallBodies.arrays``.
    dt, model, limits
        As ``islands.solve_frame`` takes them.
    noise : numpy.ndarray, shape (6, 6)
        What a corrected collision adds to the covariance.
    corrected : numpy.ndarray, shape (n_own + n_opp, 3)
        Receives the corrected poses (the predicted ones where nothing changed).
    collided : numpy.ndarray of bool, shape (n_own + n_opp,)
        Receives which rows a contact changed.
    moved : numpy.ndarray, shape (n_own + n_opp, 3)
        Receives how far the correction moved each row, its heading not yet wrapped.
    records : numpy.ndarray, shape (max_contacts, 7)
        Receives the contact records.

    Returns
    -------
    resolved : int
    budget_hit : bool
    any_collided : bool
    kept : int
        The contact records written.
    """
    n_own, n_act, n_opp = own_x.shape[0], own_rows.shape[0], opp_x.shape[0]
    total = n_act + n_opp
    frame_last, frame_pred, velocity = (np.empty((total, 3)), np.empty((total, 3)),
                                        np.empty((total, 3)))
    for k in range(total):
        r = own_rows[k] if k < n_act else n_own + k - n_act
        for i in range(3):
            frame_last[k, i] = last[r, i]
            frame_pred[k, i] = predicted[r, i]
            velocity[k, i] = own_x[r, 3 + i] if k < n_act else opp_x[r - n_own, 3 + i]
    pose, new_velocity, hit, found, resolved, budget_hit = islands.solve_frame(
        (bodies[0], bodies[1], bodies[2], bodies[3], frame_last, frame_pred, velocity), walls,
        dt, model, limits)
    if not hit.any():
        return resolved, budget_hit, False, 0
    corrected[:] = predicted
    collided[:] = False
    moved[:] = 0.0
    _take_correction(own_x, own_p, own_rows, 0, 0, pose, new_velocity, hit, noise, corrected,
                     collided, moved)
    _take_correction(opp_x, opp_p, np.arange(n_opp), n_act, n_own, pose, new_velocity, hit,
                     noise, corrected, collided, moved)
    kept = found.shape[0]
    records[:kept] = found
    return resolved, budget_hit, True, kept


@njit(cache=True)
def _take_correction(x, p, rows, first, offset, pose, velocity, hit, noise, corrected, collided,
                     moved):
    """One bank's robots the solver changed (its answers from ``first`` on, for ``rows``)
    into the bank (``apply_correction``), and into ``correct_frame``'s answers from row
    ``offset`` on."""
    count = rows.shape[0]
    changed, at = np.empty(count, np.int64), np.empty(count, np.int64)
    k = 0
    for j in range(count):
        if hit[first + j]:
            changed[k], at[k] = rows[j], first + j
            k += 1
    if k == 0:
        return
    changed, at = changed[:k], at[:k]
    before = np.empty((k, 3))
    for j in range(k):
        before[j] = x[changed[j], :3]
    bank_kernels.apply_correction(x, p, changed, pose[at], velocity[at], noise)
    for j in range(k):
        r = changed[j]
        for i in range(3):
            corrected[offset + r, i] = x[r, i]
            moved[offset + r, i] = x[r, i] - before[j, i]
        collided[offset + r] = True


@njit(cache=True)
def update_frame(own_x, own_p, own_pairs, own_z, r_robot, own_tracks, lost_after, trust,
                 models, model_rows, trust_bounds, opp_x, opp_p, opp_pairs, opp_z, opp_tracks,
                 opp_timeout, ball_x, ball_p, ball_z, r_ball, now, gate, kept):
    """The measurement update and bookkeeping of every bank, in place:
    ``Estimator.update``'s kernels in one call (a ball not yet tracked is added by the
    caller).

    Parameters
    ----------
    own_x, own_p, opp_x, opp_p, ball_x, ball_p : numpy.ndarray
        The banks' states and covariances.
    own_pairs, opp_pairs : numpy.ndarray of int64, shape (k, 2)
        (row, detection) pairs, sorted by row; ``own_z``, ``opp_z`` (j, 3) the detections.
    r_robot, r_ball : numpy.ndarray
        The measurement noise.
    own_tracks, opp_tracks : tuple of numpy.ndarray
        ``Tracks``' state, last_seen and threshold, updated in place.
    lost_after, opp_timeout : float
        How long (s) a track may go unseen.
    trust : numpy.ndarray, shape (n,)
        The own tracks' trust; with ``model_rows`` not empty, ``models`` (prior, drive_z,
        drive_s, constant_z, constant_s) are its two models (``trust.Models``), and
        ``trust_bounds`` its floor and ceiling.
    ball_z : numpy.ndarray, shape (k, 2)
        The ball's detection (k = 1), or none (k = 0).
    now : float
    gate : tuple of float
        ``GatingConfig``'s threshold, growth and max_threshold.
    kept : numpy.ndarray of int64, shape (n_opp,)
        Receives the opponent rows to keep.

    Returns
    -------
    int
        How many opponent rows are kept.
    """
    rows = own_pairs[:, 0].copy()
    measured = np.empty((rows.shape[0], 3))
    for k in range(rows.shape[0]):
        measured[k] = own_z[own_pairs[k, 1]]
    bank_kernels.update(own_x, own_p, rows, measured, r_robot, 2)
    if model_rows.shape[0]:
        trust_kernels.trust_posterior(trust, model_rows, models[0], models[1], models[2],
                                      models[3], models[4], rows, measured, trust_bounds[0],
                                      trust_bounds[1])
    newly_lost, _ = track_kernels.bookkeep(own_tracks[0], own_tracks[1], own_tracks[2], rows,
                                           now, gate[0], gate[1], gate[2], lost_after, False)
    for r in newly_lost:
        own_x[r, 3:] = 0.0
    rows = opp_pairs[:, 0].copy()
    measured = np.empty((rows.shape[0], 3))
    for k in range(rows.shape[0]):
        measured[k] = opp_z[opp_pairs[k, 1]]
    bank_kernels.update(opp_x, opp_p, rows, measured, r_robot, 2)
    _, keep = track_kernels.bookkeep(opp_tracks[0], opp_tracks[1], opp_tracks[2], rows, now,
                                     gate[0], gate[1], gate[2], opp_timeout, True)
    kept[:keep.shape[0]] = keep
    if ball_z.shape[0]:
        bank_kernels.update(ball_x, ball_p, np.zeros(1, np.int64), ball_z, r_ball, -1)
    return keep.shape[0]


@njit(cache=True)
def hypothesis_covariances(own_p, own_rows, own_moved, opp_p, opp_moved, r, out):
    """The innovation covariances the robots had before the correction grew them by its
    move, ``gating.GlobalGating``'s hypotheses' (P - step step' + R), for the own rows
    given, then every opponent row; and whether each kind has a robot the correction moved.

    Parameters
    ----------
    own_p, opp_p : numpy.ndarray, shape (n, 6, 6)
        The robot banks' covariances.
    own_rows : numpy.ndarray of int64
        The own rows to gate.
    own_moved, opp_moved : numpy.ndarray, shape (n, 3)
        How far the correction moved each row.
    r : numpy.ndarray, shape (3, 3)
        The measurement noise.
    out : numpy.ndarray, shape (k_own + n_opp, 3, 3)
        Receives the covariances.

    Returns
    -------
    own_moved_any, opp_moved_any : bool
    """
    k = own_rows.shape[0]
    any_moved = np.zeros(2, np.bool_)
    for q in range(k + opp_p.shape[0]):
        kind = 0 if q < k else 1
        row = own_rows[q] if q < k else q - k
        p, step = (own_p[row], own_moved[row]) if q < k else (opp_p[row], opp_moved[row])
        for i in range(3):
            if step[i] != 0.0:
                any_moved[kind] = True
            for j in range(3):
                out[q, i, j] = p[i, j] - step[i] * step[j] + r[i, j]
    return any_moved[0], any_moved[1]


@njit(cache=True)
def gate_kind(x, p, rows, r, detections, thresholds, chi2, moved, s_inv, hypotheses, partial):
    """``gating.GlobalGating``'s costs for the given rows of one bank: the costs, the
    inadmissible pairs priced out, and which pairs are admissible, for
    ``gating.assign_gated`` (scipy's assignment) to take.

    ``hypotheses`` says the correction moved one of these robots: the costs are then
    ``hypothesis_gate_costs`` on ``moved`` and ``s_inv`` (the inverses of
    ``hypothesis_covariances``, one per row given), else ``gate_rows``.
    """
    k, m = rows.shape[0], detections.shape[0]
    if k == 0 or m == 0:
        return np.zeros((k, m)), np.zeros((k, m), dtype=np.bool_)
    threshold = np.empty(k)
    for i in range(k):
        threshold[i] = thresholds[rows[i]]
    if hypotheses:
        z_hat, step = np.empty((k, 3)), np.empty((k, 3))
        for i in range(k):
            for j in range(3):
                z_hat[i, j] = x[rows[i], j]
                step[i, j] = moved[rows[i], j]
        return gating_kernels.hypothesis_gate_costs(
            z_hat, step, s_inv, detections, threshold, chi2, partial)
    return bank_kernels.gate_rows(x, p, rows, r, detections, threshold, chi2)


@njit(cache=True)
def associate_frame(own_x, own_p, own_rows, own_thresholds, own_z, own_moved, opp_x, opp_p,
                    opp_thresholds, opp_z, opp_moved, hypotheses, s_inv, r, chi2, partial):
    """``gate_kind`` for the own rows given, then for every opponent row: the own robots'
    costs and admissible pairs, then the opponents'.

    ``hypotheses`` (two bools) and ``s_inv`` (k_own + n_opp, 3, 3) are those of
    ``hypothesis_covariances``, the inverses taken.
    """
    k = own_rows.shape[0]
    own_costs, own_admissible = gate_kind(own_x, own_p, own_rows, r, own_z, own_thresholds,
                                          chi2, own_moved, s_inv[:k], hypotheses[0], partial)
    opp_costs, opp_admissible = gate_kind(opp_x, opp_p, np.arange(opp_x.shape[0]), r, opp_z,
                                          opp_thresholds, chi2, opp_moved, s_inv[k:],
                                          hypotheses[1], partial)
    return own_costs, own_admissible, opp_costs, opp_admissible
