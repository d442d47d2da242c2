"""Compiled bookkeeping of ``mi20.estimator.tracks``: seen, coasting, lost or dropped."""

from __future__ import annotations

import math

import numpy as np

from mi20.jit import njit


@njit(cache=True)
def bookkeep(state, last_seen, threshold, matched, now, first, growth, most, timeout, drop):
    """A kind's tracks after the measurement update, in place.

    The matched rows are seen, at the first threshold again; the others coast with a
    growing threshold, and after ``timeout`` unseen are lost (own robots) or, with
    ``drop``, dropped (opponents).

    Parameters
    ----------
    state : numpy.ndarray of int8, shape (n,)
        ``tracks.SEEN``, ``COASTING`` or ``LOST``.
    last_seen : numpy.ndarray, shape (n,)
        When each track last took a detection (s; NaN: never).
    threshold : numpy.ndarray, shape (n,)
        Each track's nearest gate radius (m).
    matched : numpy.ndarray of int64, shape (k,)
        The rows that took a detection, sorted.
    now : float
        The frame's time (s).
    first, growth, most : float
        ``GatingConfig``: threshold (m), growth and max_threshold (m).
    timeout : float
        Unseen this long (s), a track is lost or dropped.
    drop : bool
        Drop such tracks instead of marking them lost.

    Returns
    -------
    newly_lost : numpy.ndarray of int64
        The rows lost just now.
    kept : numpy.ndarray of int64
        The rows to keep.
    """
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
