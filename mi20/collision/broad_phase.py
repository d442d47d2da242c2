"""The broad phase: which pairs of bodies may touch during a frame, by their swept boxes.

Both contact solvers (``islands`` and the event-ordered ``events``) start from it, so only
the pairs it names are ever tested exactly. Compiled (numba).
"""

from __future__ import annotations

import math

import numpy as np

from mi20.jit import njit


@njit(cache=True)
def broad_phase(half_l, half_w, last, pred, movable, margin):
    """Candidate pairs whose swept boxes come within ``margin`` of each other.

    A movable body (a robot) sweeps a circle around its box along its path from ``last`` to
    ``pred``; a wall keeps its own box. A pair of walls is never a candidate.

    Parameters
    ----------
    half_l, half_w : numpy.ndarray, shape (n,)
        Half-length and half-width (m) of each body's box.
    last, pred : numpy.ndarray, shape (n, 3)
        Each body's pose (x, y, theta) at the frame's start and end.
    movable : numpy.ndarray of bool, shape (n,)
        True for robots, False for walls.
    margin : float
        How far (m) beyond touching two swept boxes still make a candidate.

    Returns
    -------
    pi, pj : numpy.ndarray of int64, shape (k,)
        The candidate pairs (pi[p], pj[p]), each once: the robot first, and of two robots
        the lower index first.
    """
    n = last.shape[0]
    lo = np.empty((n, 2))
    hi = np.empty((n, 2))
    for k in range(n):
        if movable[k]:
            r = math.hypot(half_l[k], half_w[k]) + margin
            ex, ey = r, r
        else:  # a wall: its own box
            c, s = abs(math.cos(last[k, 2])), abs(math.sin(last[k, 2]))
            ex, ey = c * half_l[k] + s * half_w[k], s * half_l[k] + c * half_w[k]
        for d, e in ((0, ex), (1, ey)):
            lo[k, d] = min(last[k, d], pred[k, d]) - e
            hi[k, d] = max(last[k, d], pred[k, d]) + e
    count = 0
    pi = np.empty(n * (n - 1) // 2, np.int64)
    pj = np.empty(n * (n - 1) // 2, np.int64)
    for i in range(n):
        if not movable[i]:
            continue
        for j in range(n):
            if j == i or (j < i and movable[j]):  # each pair once, the robot first
                continue
            if lo[i, 0] > hi[j, 0] or lo[j, 0] > hi[i, 0]:
                continue
            if lo[i, 1] > hi[j, 1] or lo[j, 1] > hi[i, 1]:
                continue
            pi[count], pj[count] = i, j
            count += 1
    return pi[:count], pj[:count]
