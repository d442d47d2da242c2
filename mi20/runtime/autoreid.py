"""Automatic re-identification by commanded motion: two labels are swapped when each track
moves as the other robot was told to (design: ``docs/notes/runtime.md``). Pure: the caller
passes the world states and the commands."""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from mi20.checks import require
from mi20.estimator.motion import Control
from mi20.geometry import Pose
from mi20.world import Visibility, WorldState


@dataclass(frozen=True, slots=True)
class AutoReidConfig:
    """The swap detector's settings: the ``[autoreid]`` table of a system file.

    Attributes
    ----------
    enabled : bool
        Whether the system runs the detector (the session takes None for off).
    window : float
        Motion compared (s).
    lag, max_lag : float
        The least and the most time (s) from a command to the motion it causes, tried in
        steps of ``LAG_STEP``.
    ratio : float
        A swap is declared when the crossed labels explain the motion at least
        ``1 / ratio`` times better than the labels as they are (each at its best lag).
    min_samples : int
        Frames, at least, in which the two robots' commands differ by ``min_difference``.
    min_difference : float
        How much two commands must differ to count (squared distance in the scaled units).
    speed_scale, turn_scale : float
        The units (m/s, rad/s) speeds and turn rates are compared in.
    """

    enabled: bool = False
    window: float = 1.0
    lag: float = 0.06
    ratio: float = 0.2
    max_lag: float = 0.18
    min_samples: int = 10
    min_difference: float = 1.0
    speed_scale: float = 0.1
    turn_scale: float = 1.0

    def __post_init__(self) -> None:
        require(self.window > 0, "window", "must be positive")
        require(self.lag >= 0, "lag", "cannot be negative")
        require(self.lag <= self.max_lag <= 1.0, "max_lag", "must lie between lag and 1 s")
        require(0 < self.ratio < 1, "ratio", "must lie in (0, 1)")
        require(self.min_samples >= 2, "min_samples", "must be 2 or more")
        require(self.min_difference > 0, "min_difference", "must be positive")
        require(self.speed_scale > 0, "speed_scale", "must be positive")
        require(self.turn_scale > 0, "turn_scale", "must be positive")


    @property
    def lags(self) -> tuple[float, ...]:
        """The lags (s) the commands are compared at: ``lag`` to ``max_lag``."""
        steps = round((self.max_lag - self.lag) / LAG_STEP)
        return tuple(self.lag + k * (self.max_lag - self.lag) / steps if steps else self.lag
                     for k in range(steps + 1))


#: The spacing (s) of the lags tried between ``lag`` and ``max_lag`` (about a frame).
LAG_STEP = 0.03
#: The most robot ids the detector follows at once (a team's, and then some).
COLUMNS = 32


@dataclass(frozen=True, slots=True)
class Suspicion:
    """Two labels found crossed (``first``, ``second``) and how sure: ``confidence`` is
    1 - crossed / kept residual."""

    first: int
    second: int
    confidence: float


def _motion(before: Pose, after: Pose, dt: float) -> tuple[float, float]:
    """The motion that took a robot from one pose to the next, ``dt`` s later.

    Returns
    -------
    tuple of float
        The speed along the heading (m/s) and the turn rate (rad/s): from the poses, not
        the filter's velocity, which leans towards its label's command.
    """
    heading = (before.theta + after.theta) / 2 if abs(after.theta - before.theta) < math.pi \
        else after.theta
    dx, dy = after.x - before.x, after.y - before.y
    turn = math.remainder(after.theta - before.theta, math.tau)
    return (dx * math.cos(heading) + dy * math.sin(heading)) / dt, turn / dt


class SwapDetector:
    """Watches command and response; ``observe`` says when two labels look crossed.

    Parameters
    ----------
    settings : AutoReidConfig, optional
        The defaults if not given.
    """

    def __init__(self, settings: AutoReidConfig | None = None) -> None:
        self.settings = settings or AutoReidConfig()
        self._scale = np.array([self.settings.speed_scale, self.settings.turn_scale])
        # each robot id's column in the arrays below, in the order first seen
        self._columns: dict[int, int] = {}
        # (time, observed motion by column (COLUMNS, 2), commanded motion at each lag by
        # column (lags, COLUMNS, 2)), scaled; nan where a robot was not seen or told
        self._samples: deque[tuple[float, np.ndarray, np.ndarray]] = deque()
        self._last: tuple[float, dict[int, Pose]] | None = None  # the previous frame's poses

    def _distance(self, a: tuple[float, float], b: tuple[float, float]) -> float:
        s = self.settings
        return ((a[0] - b[0]) / s.speed_scale) ** 2 + ((a[1] - b[1]) / s.turn_scale) ** 2

    def _make_columns(self, ids: list[int]) -> None:
        """Give these ids columns; with more ids than a team has, start afresh with these
        (the old samples' columns would mean other robots)."""
        new = [i for i in ids if i not in self._columns]
        if len(self._columns) + len(new) > COLUMNS:
            self._samples.clear()
            self._columns = {}
            new = ids
        for robot_id in new:
            self._columns[robot_id] = len(self._columns)

    def observe(self, world: WorldState,
                commands: Mapping[int, Control] | Sequence[Mapping[int, Control]],
                ) -> Suspicion | None:
        """Take one frame's world state and the commands that led to it.

        Parameters
        ----------
        world : WorldState
            The frame's estimate; only own robots seen and not in a collision count.
        commands : mapping of int to Control, or sequence of them
            The commands in force each of ``settings.lags`` before the frame, by robot id;
            one mapping: the same at every lag.

        Returns
        -------
        Suspicion or None
            The pair of labels most clearly crossed, if any is.
        """
        lags = len(self.settings.lags)
        if isinstance(commands, Mapping):
            commands = [commands] * lags
        poses = {r.id: r.pose for r in world.own
                 if r.visibility is Visibility.SEEN and not r.collided}
        previous, self._last = self._last, (world.timestamp, poses)
        if previous is None or not world.timestamp > previous[0]:
            return None
        dt = world.timestamp - previous[0]
        seen = {i: _motion(previous[1][i], pose, dt) for i, pose in poses.items()
                if i in previous[1]}
        ids = sorted(set(seen) & set(commands[0]))[:COLUMNS]
        self._make_columns(ids)
        observed = np.full((COLUMNS, 2), np.nan)
        for robot_id, motion in seen.items():
            if robot_id in self._columns:
                observed[self._columns[robot_id]] = motion
        told = np.full((lags, COLUMNS, 2), np.nan)
        for j, at in enumerate(commands):
            for robot_id, c in at.items():
                if robot_id in self._columns:
                    told[j, self._columns[robot_id]] = (c.v, c.omega)
        self._samples.append((world.timestamp, observed / self._scale, told / self._scale))
        while self._samples and world.timestamp - self._samples[0][0] > self.settings.window:
            self._samples.popleft()
        if len(ids) < 2:
            return None
        return self._most_crossed(ids)

    def _most_crossed(self, ids: list[int]) -> Suspicion | None:
        """The pair of ``ids`` whose crossed labels fit ``1 / ratio`` better than its kept
        ones by the widest margin, each labelling at the lag that fits it best (the mean
        residual over the frames whose commands tell the two apart); None if none does."""
        s = self.settings
        cols = [self._columns[i] for i in ids]
        seen = np.stack([o for _, o, _ in self._samples])[:, cols]  # (T, n, 2)
        told = np.stack([c for _, _, c in self._samples])[:, :, cols]  # (T, L, n, 2)
        apart = ((told[:, :, :, None] - told[:, :, None]) ** 2).sum(-1)  # (T, L, n, n)
        own = ((seen[:, None] - told) ** 2).sum(-1)  # (T, L, n): label a against a's command
        other = ((seen[:, None, :, None] - told[:, :, None]) ** 2).sum(-1)  # a against b's
        kept = own[..., :, None] + own[..., None, :]
        crossed = other + other.transpose(0, 1, 3, 2)
        # told apart (nan, for a robot unseen or untold, compares false), both sides known
        counted = (apart >= s.min_difference) & np.isfinite(kept) & np.isfinite(crossed)
        frames = counted.sum(0)  # (L, n, n)
        enough = frames >= s.min_samples
        with np.errstate(invalid="ignore", divide="ignore"):
            kept_fit = np.where(enough, np.where(counted, kept, 0.0).sum(0) / frames, np.inf)
            crossed_fit = np.where(enough, np.where(counted, crossed, 0.0).sum(0) / frames,
                                   np.inf)
        kept_best, crossed_best = kept_fit.min(0), crossed_fit.min(0)  # (n, n)
        best: Suspicion | None = None
        for a, b in zip(*np.triu_indices(len(ids), 1), strict=True):
            k, c = float(kept_best[a, b]), float(crossed_best[a, b])
            if not math.isfinite(k) or k <= 0 or c >= s.ratio * k:
                continue
            found = Suspicion(ids[a], ids[b], 1.0 - c / k)
            if best is None or found.confidence > best.confidence:
                best = found
        return best

    def distinct(self, first: Control, second: Control) -> bool:
        """Whether two commands differ enough for the motion to tell their robots apart."""
        return self._distance((first.v, first.omega),
                              (second.v, second.omega)) >= self.settings.min_difference

    def forget(self) -> None:
        """Start afresh (after a re-identification: the old labels' motion misleads)."""
        self._samples.clear()
        self._last = None
