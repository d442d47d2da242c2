"""A ball the camera did not see, held in the shadow of the robot that hides it.

A frame without the ball says something: where the camera loses the ball only near a robot,
an unseen ball lies within reach of one. Its prediction that leaves every robot's reach (a
bounce modelled harder than the real one, a push modelled as a bounce) is set back on the
edge of the nearest robot's reach, moving with that robot, as CMDragons carry a hidden ball
with the robot that occludes it; unless no such robot is plausible under the ball's own
covariance (a ball missed in open play, far from any robot, rolls on as predicted). And a
ball first seen coming out of a robot's shadow, that robot driving it, moves with it
(``emerging``). ``docs/notes/ball.md``, "The hidden ball" and "A ball first seen at a robot".
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mi20.collision.ball_contact import box_distance

#: A robot this slow (m/s) stands still: a ball held at it keeps its slide along the face
#: (``hide``); at a moving robot the contact model's slide was measured to be too often
#: wrong (a pushed ball that real friction holds at the front slid off).
STILL = 0.1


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
         gate: float, box: tuple[float, float, float, float] | None = None,
         slide: bool = False) -> Shadow | None:
    """Hold an unseen ball within ``reach`` of the robot that may hide it, in place.

    The robot is the one whose centre lies nearest the ball if the ball lies within its
    reach (the ball is left as it is); else the one whose reach is nearest under the ball's
    position covariance, if that squared Mahalanobis distance is within ``gate``: the ball
    is set on the edge of its reach, on the line from its centre, at the robot's velocity
    (its turn left out: the filter's turn rate of a still robot jitters by 1-2 rad/s with
    noisy headings, and would push a resting ball round it). With ``slide`` (the first
    time a hidden ball is so held) at a robot standing still (at most ``STILL``) it keeps,
    beside the robot's velocity, its own velocity relative to the robot along the robot's
    surface there (``slid``): a ball glancing off a still robot's face slides on along it
    as the contact model bounced it, only the bounce away is dropped. With ``box`` (half
    length, half width, margin) a robot's reach along that line is at most the distance at
    which the ball touches its box plus the margin.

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
    slide : bool
        Keep the ball's slide along a still robot's surface when it is moved.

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
    x, y, theta, vx, vy, _ = robots[best].tolist()
    scale = reaches[best] / gaps[best]
    dx, dy = offsets[best].tolist()
    px, py = x + dx * scale, y + dy * scale
    if slide:
        if box is None:
            nx, ny = dx / gaps[best], dy / gaps[best]
        else:
            _, nx, ny, _, _ = box_distance(px, py, (x, y, theta), box[0], box[1])
        if math.hypot(vx, vy) <= STILL:
            sx, sy = slid(float(ball[2]) - vx, float(ball[3]) - vy, nx, ny)
            vx, vy = vx + sx, vy + sy
    ball[:] = (px, py, vx, vy)
    return Shadow(best, True)


def slid(wx: float, wy: float, nx: float, ny: float) -> tuple[float, float]:
    """The part of a relative velocity (wx, wy) along a surface of unit normal (nx, ny):
    the velocity less its component along the normal (m/s)."""
    along = wx * nx + wy * ny
    return wx - along * nx, wy - along * ny


def emerging(x: float, y: float, robots: np.ndarray, reach: float,
             box: tuple[float, float]) -> tuple[float, float]:
    """The velocity (m/s) of a ball first seen at (x, y), a detection that starts its filter
    afresh: a ball that appears where a robot may have hidden it (within ``reach`` of the
    nearest robot's centre) while that robot drives towards it (its velocity along the
    normal from its box to the ball positive) was carried by it, and moves as the robot
    does (its centre's velocity: the body that pushed it, not the surface point the ball
    slides off); any other ball starts still (``docs/notes/ball.md``, "A ball first seen
    at a robot").

    Parameters
    ----------
    x, y : float
        The detection (m).
    robots : ndarray (n, 6)
        The robots' states (x, y, theta, vx, vy, omega).
    reach : float
        How far from a robot's centre a ball may be hidden (m, ``[ball] occlusion_distance``).
    box : (float, float)
        The robots' half length and half width (m).
    """
    if not len(robots):
        return 0.0, 0.0
    gaps = np.hypot(robots[:, 0] - x, robots[:, 1] - y)
    k = int(np.argmin(gaps))
    if not gaps[k] <= reach:
        return 0.0, 0.0
    rx, ry, theta, vx, vy, _ = robots[k].tolist()
    _, nx, ny, _, _ = box_distance(x, y, (rx, ry, theta), *box)
    return (vx, vy) if vx * nx + vy * ny > 0.0 else (0.0, 0.0)
