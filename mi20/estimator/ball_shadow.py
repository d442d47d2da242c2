"""A ball the camera did not see, held in the shadow of the robot that hides it.

A frame without the ball says something: where the camera loses the ball only near a robot,
an unseen ball lies within reach of one. Its prediction that leaves every robot's reach (a
bounce modelled harder than the real one, a push modelled as a bounce) is set back on the
edge of the nearest robot's reach, moving with that robot, as CMDragons carry a hidden ball
with the robot that occludes it; unless no such robot is plausible under the ball's own
covariance (a ball missed in open play, far from any robot, rolls on as predicted).
``docs/notes/ball.md``, "The hidden ball".
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, slots=True)
class Shadow:
    """Where an unseen ball was put: the row of the robot hiding it in the robots given,
    and whether the ball was moved onto that robot's reach (False: it lay within it)."""

    robot: int
    moved: bool


def surface_distance(ux: float, uy: float, half_length: float, half_width: float,
                     radius: float) -> float:
    """How far from a box's centre, along the unit direction (ux, uy) in the box's frame, a
    ball of ``radius`` touches the box (m): the box grown by the radius, its corners
    rounded."""
    ax, ay = abs(ux), abs(uy)
    t = min((half_length + radius) / ax if ax > 0.0 else math.inf,
            (half_width + radius) / ay if ay > 0.0 else math.inf)
    if t * ax <= half_length or t * ay <= half_width:
        return t  # on a face
    along = ax * half_length + ay * half_width  # on a corner's rounding
    return along + math.sqrt(along * along - half_length * half_length
                             - half_width * half_width + radius * radius)


def hide(ball: np.ndarray, covariance: np.ndarray, robots: np.ndarray, reach: float,
         gate: float, box: tuple[float, float, float, float] | None = None) -> Shadow | None:
    """Hold an unseen ball within ``reach`` of the robot that may hide it, in place.

    The robot is the one whose centre lies nearest the ball if the ball lies within its
    reach (the ball is left as it is); else the one whose reach is nearest under the ball's
    position covariance, if that squared Mahalanobis distance is within ``gate``: the ball
    is set on the edge of its reach, on the line from its centre, at the robot's velocity
    (its turn left out: the filter's turn rate of a still robot jitters by 1-2 rad/s with
    noisy headings, and would push a resting ball round it). With ``box``
    (half length, half width, margin) a robot's reach along that line is at most the
    distance at which the ball touches its box plus the margin.

    Parameters
    ----------
    ball : ndarray (4,)
        The ball's state (x, y, vx, vy; m, m/s), changed in place when moved.
    covariance : ndarray (4, 4)
        Its covariance; the position block weighs how plausible each robot is.
    robots : ndarray (n, 6)
        The robots' states (x, y, theta, vx, vy, omega).
    reach : float
        How far from a robot's centre a ball may be hidden (m, ``[ball] occlusion_distance``).
    gate : float
        The squared Mahalanobis distance past which no robot is taken.
    box : (float, float, float, float), optional
        The robots' half length and half width, the ball's radius and the margin beyond
        touching (m; ``surface_distance``, ``[ball] occlusion_margin``).

    Returns
    -------
    Shadow or None
        The hiding robot and whether the ball moved; None when no robot may hide it.
    """
    if not len(robots) or reach <= 0.0:
        return None
    offsets = ball[:2] - robots[:, :2]
    gaps = np.hypot(offsets[:, 0], offsets[:, 1])
    reaches = np.full(len(robots), reach)
    if box is not None:
        half_length, half_width, radius, margin = box
        for k, ((dx, dy), gap, theta) in enumerate(zip(offsets.tolist(), gaps.tolist(),
                                                       robots[:, 2].tolist(), strict=True)):
            if gap > 0.0:
                c, s = math.cos(theta), math.sin(theta)
                touch = surface_distance((c * dx + s * dy) / gap, (c * dy - s * dx) / gap,
                                         half_length, half_width, radius)
                reaches[k] = min(reach, touch + margin)
    inside = gaps <= reaches
    if inside.any():
        return Shadow(int(np.argmin(np.where(inside, gaps, np.inf))), False)
    # the nearest point of each robot's reach, and how far the ball is from it
    shortfall = offsets * ((gaps - reaches) / gaps)[:, None]
    inverse = np.linalg.inv(covariance[:2, :2])
    distances = np.einsum("ki,ij,kj->k", shortfall, inverse, shortfall)
    best = int(np.argmin(distances))
    if not distances[best] <= gate:
        return None
    x, y, _, vx, vy, _ = robots[best].tolist()
    scale = reaches[best] / gaps[best]
    dx, dy = offsets[best].tolist()
    ball[:] = (x + dx * scale, y + dy * scale, vx, vy)
    return Shadow(best, True)
