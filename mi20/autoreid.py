"""Automatic re-identification by commanded motion: all own robots look alike, but each
is told how to move. When the track labelled ``a`` keeps moving as robot ``b`` was told
to, and the track labelled ``b`` as ``a`` was, the labels are swapped. The detector keeps
a short window of each seen robot's observed motion (speed along its heading, turn rate)
beside every robot's command in force a moment earlier (the motors' lag), and compares the
labels as they are with the labels crossed, pair by pair. Only commands that tell the two
robots apart count, and robots in a collision (pushed, not driven) are left out. Pure:
the caller passes the world states and the commands."""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

from mi20.checks import require
from mi20.geometry import Pose
from mi20.motion import Control
from mi20.world import Visibility, WorldState


@dataclass(frozen=True, slots=True)
class AutoReidSettings:
    """``window`` (s) of motion compared; ``lag`` (s) from a command to the motion it
    causes; a swap is declared when the crossed labels explain the motion at least
    ``1 / ratio`` times better than the labels as they are, over at least ``min_samples``
    frames in which the two robots' commands differed by ``min_difference`` (in units of
    ``speed_scale`` m/s and ``turn_scale`` rad/s)."""

    window: float = 1.0
    lag: float = 0.06
    ratio: float = 0.2
    min_samples: int = 10
    min_difference: float = 1.0
    speed_scale: float = 0.1
    turn_scale: float = 1.0

    def __post_init__(self) -> None:
        require(self.window > 0, "window", "must be positive")
        require(self.lag >= 0, "lag", "cannot be negative")
        require(0 < self.ratio < 1, "ratio", "must lie in (0, 1)")
        require(self.min_samples >= 2, "min_samples", "must be 2 or more")
        require(self.min_difference > 0, "min_difference", "must be positive")
        require(self.speed_scale > 0 and self.turn_scale > 0, "speed_scale",
                "the scales must be positive")


@dataclass(frozen=True, slots=True)
class Suspicion:
    """Two labels found crossed, and how sure: 1 - crossed / kept residual."""

    first: int
    second: int
    confidence: float


def _motion(before: Pose, after: Pose, dt: float) -> tuple[float, float]:
    """The speed along the heading (m/s) and the turn rate (rad/s) that took a robot from
    one pose to the next: from the poses, which the measurements pin down, not from the
    filter's velocity, which leans towards the command of the label it carries."""
    heading = (before.theta + after.theta) / 2 if abs(after.theta - before.theta) < math.pi \
        else after.theta
    dx, dy = after.x - before.x, after.y - before.y
    turn = math.remainder(after.theta - before.theta, math.tau)
    return (dx * math.cos(heading) + dy * math.sin(heading)) / dt, turn / dt


class SwapDetector:
    """Watches command and response; ``observe`` says when two labels look crossed."""

    def __init__(self, settings: AutoReidSettings | None = None) -> None:
        self.settings = settings or AutoReidSettings()
        # (time, observed motion by label, commanded motion by id)
        self._samples: deque[tuple[float, dict[int, tuple[float, float]],
                                   dict[int, tuple[float, float]]]] = deque()
        self._last: tuple[float, dict[int, Pose]] | None = None  # the previous frame's poses

    def _distance(self, a: tuple[float, float], b: tuple[float, float]) -> float:
        s = self.settings
        return ((a[0] - b[0]) / s.speed_scale) ** 2 + ((a[1] - b[1]) / s.turn_scale) ** 2

    def observe(self, world: WorldState, commands: dict[int, Control]) -> Suspicion | None:
        """Take one frame's world state and the commands in force ``lag`` before it; the
        pair of labels most clearly crossed, if any is."""
        poses = {r.id: r.pose for r in world.own
                 if r.visibility is Visibility.SEEN and not r.collided}
        previous, self._last = self._last, (world.timestamp, poses)
        if previous is None or not world.timestamp > previous[0]:
            return None
        dt = world.timestamp - previous[0]
        seen = {i: _motion(previous[1][i], pose, dt) for i, pose in poses.items()
                if i in previous[1]}
        told = {i: (c.v, c.omega) for i, c in commands.items()}
        self._samples.append((world.timestamp, seen, told))
        while self._samples and world.timestamp - self._samples[0][0] > self.settings.window:
            self._samples.popleft()
        best: Suspicion | None = None
        ids = sorted(set(seen) & set(told))
        for k, a in enumerate(ids):
            for b in ids[k + 1:]:
                found = self._crossed(a, b)
                if found is not None and (best is None or found.confidence > best.confidence):
                    best = found
        return best

    def distinct(self, first: Control, second: Control) -> bool:
        """Whether two commands differ enough for the motion to tell their robots apart."""
        return self._distance((first.v, first.omega),
                              (second.v, second.omega)) >= self.settings.min_difference

    def _crossed(self, a: int, b: int) -> Suspicion | None:
        s = self.settings
        kept = crossed = 0.0
        informative = 0
        for _, seen, told in self._samples:
            if not (a in seen and b in seen and a in told and b in told):
                continue
            if self._distance(told[a], told[b]) < s.min_difference:
                continue  # told the same: their motion cannot tell them apart
            informative += 1
            kept += self._distance(seen[a], told[a]) + self._distance(seen[b], told[b])
            crossed += self._distance(seen[a], told[b]) + self._distance(seen[b], told[a])
        if informative < s.min_samples or kept <= 0 or crossed >= s.ratio * kept:
            return None
        return Suspicion(a, b, 1.0 - crossed / kept)

    def forget(self) -> None:
        """Start afresh (after a re-identification: the old labels' motion misleads)."""
        self._samples.clear()
        self._last = None
