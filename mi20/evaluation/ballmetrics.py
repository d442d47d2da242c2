"""The ball evaluation's measures, each a plain function of the truth and the estimate:
errors' RMSE and 95th percentile, the window after a ball-robot contact, the true possessor,
and kicks matched to the truth (``docs/evaluation.md``, "The ball suite")."""

from __future__ import annotations

import bisect
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from mi20.geometry import Pose

#: The window after a ball-robot contact whose errors the table and criterion take (s).
CONTACT_WINDOW = 0.3
#: A ball not detected within this distance of a robot's centre is occluded (m: the
#: estimator's default ``[ball] occlusion_distance``).
OCCLUDED_NEAR = 0.09
#: A robot's front holds the ball while the ball's centre lies at most this far beyond the
#: ball's resting place against it (m), within the front's width.
HOLD_REACH = 0.015
#: A detected kick is matched to a true one reported this many camera frames after it at
#: most (the first frame taken at or after the kick is frame 0 of the delay).
KICK_MATCH_FRAMES = 8


def rmse(values: Sequence[float]) -> float:
    """The root mean square, nan for none."""
    a = np.asarray(values, dtype=float)
    return float(np.sqrt(np.mean(a * a))) if a.size else math.nan


def p95(values: Sequence[float]) -> float:
    """The 95th percentile (numpy's linear interpolation), nan for none."""
    a = np.asarray(values, dtype=float)
    return float(np.percentile(a, 95.0)) if a.size else math.nan


def after_contact(times: Sequence[float], touches: Sequence[float],
                  window: float = CONTACT_WINDOW) -> list[bool]:
    """For each frame time, whether a ball-robot contact was under way in the ``window``
    seconds before it (a contact at ``t`` covers frames in ``[t, t + window]``).

    Parameters
    ----------
    times : sequence of float
        The frames' times (s).
    touches : sequence of float
        When the ball touched a robot (s), sorted.
    window : float
        How long after a contact a frame counts (s).
    """
    out = []
    for t in times:
        k = bisect.bisect_right(touches, t + 1e-9)  # the last touch at or before t
        out.append(k > 0 and t - touches[k - 1] <= window + 1e-9)
    return out


def holder(ball: tuple[float, float], robots: Iterable[tuple[object, Pose, float, float]],
           radius: float) -> object | None:
    """The robot whose front holds the ball, geometrically: the ball's centre lies between
    its resting place against the robot's front and ``HOLD_REACH`` beyond, within the
    front's width; the nearest such robot, None if none.

    Parameters
    ----------
    ball : tuple of float
        The ball's centre (m).
    robots : iterable of (key, Pose, length, width)
        Each robot, its pose and its box (m).
    radius : float
        The ball's (m).
    """
    best, best_distance = None, math.inf
    for key, pose, length, width in robots:
        dx, dy = ball[0] - pose.x, ball[1] - pose.y
        c, s = math.cos(pose.theta), math.sin(pose.theta)
        ahead = c * dx + s * dy - length / 2 - radius
        across = -s * dx + c * dy
        if -0.002 <= ahead <= HOLD_REACH and abs(across) <= width / 2:
            distance = math.hypot(dx, dy)
            if distance < best_distance:
                best, best_distance = key, distance
    return best


@dataclass(frozen=True, slots=True)
class KickMatch:
    """True kicks against detected ones: each true kick's delay in camera frames (None:
    missed), and each detection's match (the index of its true kick, None: false)."""

    delays: tuple[int | None, ...]
    matched: tuple[int | None, ...]


def first_frame_after(t: float, rate: float) -> int:
    """The number of the first camera frame taken at or after ``t`` (frame k at k / rate)."""
    return math.ceil(t * rate - 1e-6)


def match_kicks(true_frames: Sequence[int], reported: Sequence[int],
                window: int = KICK_MATCH_FRAMES) -> KickMatch:
    """Detected kicks matched to true ones, in time order: each true kick takes the first
    unmatched detection reported from its first frame to ``window`` frames after.

    Parameters
    ----------
    true_frames : sequence of int
        Per true kick, the first camera frame taken at or after it (``first_frame_after``).
    reported : sequence of int
        Per detection, the camera frame it was reported on.
    window : int
        The latest delay (frames) that still matches.
    """
    taken: list[int | None] = [None] * len(reported)
    out: list[int | None] = [None] * len(true_frames)
    for k in sorted(range(len(true_frames)), key=lambda k: true_frames[k]):
        for j in sorted(range(len(reported)), key=lambda j: reported[j]):
            delay = reported[j] - true_frames[k]
            if taken[j] is None and 0 <= delay <= window:
                taken[j], out[k] = k, delay
                break
    return KickMatch(tuple(out), tuple(taken))
