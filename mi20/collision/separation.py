"""Static separation: push overlapping boxes apart along the minimum translation vector.

What is left overlapping after the contacts of a frame were resolved (a pile-up the budget did
not finish, vision noise at the frame's start, a robot seen inside a wall) is separated in
Gauss-Seidel passes over the candidate pairs, each pair's overlap split in inverse proportion
to mass. Bodies of infinite mass (walls) never move. Compiled (numba): both solvers call it.
"""

from __future__ import annotations

import numpy as np

from mi20.collision import _kernels as kernels
from mi20.collision._kernels import SEPARATED  # a pile within a micrometre of apart has converged
from mi20.jit import njit


@njit(cache=True)
def share(inv_a: float, inv_b: float) -> tuple[float, float]:
    """How a separation is split between two bodies: in inverse proportion to mass."""
    total = inv_a + inv_b
    if total == 0.0:
        return 0.0, 0.0
    return inv_a / total, inv_b / total


@njit(cache=True)
def separate(pose, other, keep_path, half_l, half_w, inv_m, pairs_i, pairs_j, passes, skin,
             moved, velocity, inelastic):
    """Separate the candidate pairs at ``pose``, in place, in at most ``passes`` passes.

    A robot pushed back out of a pile (``inelastic``) also stops driving into it, instead of
    keeping a velocity its new position no longer explains.

    Parameters
    ----------
    pose : numpy.ndarray, shape (n, 3)
        The poses to separate, changed in place.
    other : numpy.ndarray, shape (n, 3)
        The other end of each body's motion: with ``keep_path`` it moves along, so the path
        is kept.
    keep_path : bool
        Whether ``other`` moves with ``pose``.
    half_l, half_w, inv_m : numpy.ndarray, shape (n,)
        Half sizes (m) and inverse masses (0: never moved, a wall or a robot of infinite
        mass).
    pairs_i, pairs_j : numpy.ndarray of int64, shape (k,)
        The candidate pairs.
    passes : int
        Gauss-Seidel passes at most.
    skin : float
        Overlaps this shallow (m) are touching.
    moved : numpy.ndarray of bool, shape (n,)
        Set for every body moved.
    velocity : numpy.ndarray, shape (n, 3)
        With ``inelastic``, loses the bodies' approach along each separation's normal,
        shared as the push is.
    inelastic : bool
        Whether separations change ``velocity``.

    Returns
    -------
    separated : int
        Pairs pushed apart.
    converged : bool
        False if an overlap deeper than ``SEPARATED`` was still found in the last pass (the
        budget ran out).
    """
    pushed = np.zeros(pairs_i.shape[0], np.bool_)
    for _ in range(passes):
        deepest = 0.0
        for k in range(pairs_i.shape[0]):
            i, j = pairs_i[k], pairs_j[k]
            share_i, share_j = share(inv_m[i], inv_m[j])
            if share_i == 0.0 and share_j == 0.0:
                continue
            hit, depth, nx, ny, _ = kernels.penetration(
                half_l[i], half_w[i], pose[i, 0], pose[i, 1], pose[i, 2],
                half_l[j], half_w[j], pose[j, 0], pose[j, 1], pose[j, 2])
            if not hit or depth <= skin:
                continue
            deepest = max(deepest, depth)
            for body, d in ((i, -depth * share_i), (j, depth * share_j)):
                if d != 0.0:
                    pose[body, 0] += d * nx
                    pose[body, 1] += d * ny
                    if keep_path:
                        other[body, 0] += d * nx
                        other[body, 1] += d * ny
                    moved[body] = True
            if inelastic:
                closing = (velocity[j, 0] - velocity[i, 0]) * nx \
                    + (velocity[j, 1] - velocity[i, 1]) * ny
                if closing < 0.0:  # j comes at i along n (from i to j): stop that
                    velocity[i, 0] += share_i * closing * nx
                    velocity[i, 1] += share_i * closing * ny
                    velocity[j, 0] -= share_j * closing * nx
                    velocity[j, 1] -= share_j * closing * ny
            pushed[k] = True
        if deepest <= SEPARATED:
            return int(pushed.sum()), True
    return int(pushed.sum()), False


def close_pairs(pose: np.ndarray, radius: np.ndarray, movable: np.ndarray,
                margin: float) -> tuple[np.ndarray, np.ndarray]:
    """Pairs (i < j) whose bounding circles at ``pose`` come within ``margin`` of each other,
    leaving out pairs of which neither body can move."""
    gap = np.hypot(pose[:, None, 0] - pose[None, :, 0], pose[:, None, 1] - pose[None, :, 1])
    near = np.triu(gap < radius[:, None] + radius[None, :] + margin, k=1)
    near &= movable[:, None] | movable[None, :]
    i, j = np.nonzero(near)
    return i.astype(np.int64), j.astype(np.int64)
