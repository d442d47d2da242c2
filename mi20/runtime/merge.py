"""Several cameras, one frame: each camera's detection frame in, one vision frame per capture
out, a robot two cameras see in their overlap fused into one detection; each camera's
health measured on the way (``mi20.runtime.camera_health``), its clock offset taken off its
times before merging and a camera off its calibration weighted down. Pure: the receipt
time is passed in. SSL-Vision's packets become these frames in ``mi20.protocol.ssl_vision``.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field

from mi20.geometry import Pose
from mi20.runtime.camera_health import CameraHealth, HealthConfig
from mi20.world import BallDetection, VisionFrame

TEAMS = ("blue", "yellow")
#: Seconds of capture time between two measurements of the cameras' health.
UPDATE_EVERY = 0.1


@dataclass(frozen=True, slots=True)
class Detection:
    """One robot as one camera saw it: metres and radians, with SSL-Vision's confidence
    and the robot id in the packet (None if it carried none)."""

    x: float
    y: float
    theta: float
    confidence: float
    robot_id: int | None = None


@dataclass(frozen=True, slots=True)
class CameraFrame:
    """One camera's detection frame, in metres and radians; times in seconds (Unix)."""

    camera_id: int
    frame_number: int
    t_capture: float
    t_sent: float
    blue: tuple[Detection, ...] = ()
    yellow: tuple[Detection, ...] = ()
    balls: tuple[tuple[float, float, float], ...] = ()  # (x, y, confidence)
    #: robots dropped because the packet gave them no orientation
    without_orientation: int = 0


def group(detections: Sequence[tuple[int, Detection]], radius: float,
          by_id: bool) -> list[list[tuple[int, Detection]]]:
    """(camera, detection) pairs grouped by robot: detections from different cameras within
    ``radius`` (m) of the group's likeliest (or, ``by_id``, with its robot id) are the same
    robot. Two detections of one camera are two robots."""
    groups: list[tuple[set[int], list[tuple[int, Detection]]]] = []
    for camera, detection in sorted(detections, key=lambda cd: -cd[1].confidence):
        for cameras, members in groups:
            head = members[0][1]
            if camera in cameras:
                continue
            same = (detection.robot_id == head.robot_id if by_id and head.robot_id is not None
                    else math.dist((detection.x, detection.y), (head.x, head.y)) <= radius)
            if same:
                members.append((camera, detection))
                cameras.add(camera)
                break
        else:
            groups.append(({camera}, [(camera, detection)]))
    return [members for _, members in groups]


def fuse(detections: Sequence[tuple[int, Detection]], radius: float, by_id: bool,
         weights: Mapping[int, float] | None = None) -> list[Detection]:
    """One detection per robot from (camera, detection) pairs (grouped as ``group`` does),
    averaged with their confidences (times the camera's weight, default 1) as weights (the
    heading as a mean of unit vectors)."""
    return [average(members, weights) for members in group(detections, radius, by_id)]


def average(members: Sequence[tuple[int, Detection]],
            weights: Mapping[int, float] | None = None) -> Detection:
    """One detection for a robot several cameras saw: confidence-weighted, each camera's
    confidence times its weight (``weights``, default 1)."""
    if len(members) == 1:
        return members[0][1]
    group = [d for _, d in members]
    w = [max(d.confidence, 1e-6) for d in group]
    if weights:
        w = [wk * weights.get(camera, 1.0) for wk, (camera, _) in zip(w, members, strict=True)]
    total = sum(w)
    x = sum(wk * d.x for wk, d in zip(w, group, strict=True)) / total
    y = sum(wk * d.y for wk, d in zip(w, group, strict=True)) / total
    theta = math.atan2(sum(wk * math.sin(d.theta) for wk, d in zip(w, group, strict=True)),
                       sum(wk * math.cos(d.theta) for wk, d in zip(w, group, strict=True)))
    return Detection(x, y, theta, max(d.confidence for d in group), group[0].robot_id)


@dataclass(slots=True)
class _Window:
    """The cameras' frames of one capture, as they come."""

    start: float
    frames: dict[int, CameraFrame] = field(default_factory=dict)


@dataclass(frozen=True, slots=True)
class MergeConfig:
    """``own``: the team colour that is ours; ``window`` (s): frames of different cameras
    captured within it are one capture; ``fuse_radius`` (m): two cameras' detections
    closer than it are one robot; ``by_id``: robots are told apart by the ids in the
    packets (identity ``vision``), else by place alone (``anonymous``). ``health``: what a
    healthy camera is; ``heed_health``: take each camera's clock offset off its times, weigh
    a camera off its calibration down and wait for a lagging one (False: measure and flag
    only)."""

    own: str = "blue"
    window: float = 0.008
    fuse_radius: float = 0.05
    by_id: bool = False
    min_confidence: float = 0.1
    forget_after: float = 0.5  # s: a camera silent this long is no longer waited for
    health: HealthConfig = field(default_factory=HealthConfig)
    heed_health: bool = True


class CameraMerger:
    """Per-camera frames in, one mi20 vision frame per capture out (``add``).

    A capture is complete once every camera seen so far has sent its frame of it, or when
    a frame of a later capture arrives (a camera that went quiet delays nothing for
    long), unless a camera the health found lagging has yet to send its frame: then when
    its lag has passed (``heed_health``). Frames of a capture already emitted come too
    late and are counted, not used.
    The merged frame's time is the capture's, its number the cameras' where they agree
    (always rising). ``health`` measures every camera as its frames come.
    """

    def __init__(self, settings: MergeConfig | None = None) -> None:
        self.settings = settings or MergeConfig()
        if self.settings.own not in TEAMS:
            raise ValueError(f"own must be one of {TEAMS}, not {self.settings.own!r}")
        self.health = CameraHealth(self.settings.health)
        self._measured = -math.inf  # the capture time health was last measured at
        self._heard: dict[int, float] = {}  # camera -> its latest capture time
        self.latest = -math.inf  # the latest capture time heard from any camera
        self._open: list[_Window] = []  # the captures not yet emitted, oldest first
        self._last_emitted = -math.inf
        self._number = -1  # the last merged frame's number
        self.late = 0  # camera frames that came after their capture was emitted
        self.without_orientation = 0
        self.restarts = 0  # times the cameras' clock went back (or a bogus time came)

    def add(self, frame: CameraFrame, now: float | None = None) -> list[VisionFrame]:
        """Take one camera's frame, received at ``now`` (this PC's clock; None: unknown,
        and the cameras' clocks go unmeasured); the captures it completes, oldest first. A
        frame more than ``forget_after`` older than the last capture emitted means the
        cameras' clock went back (SSL-Vision restarted, or a packet carried a bogus time
        before): the merger starts afresh, rather than calling every later frame late."""
        self.health.frame(frame.camera_id, frame.frame_number, frame.t_capture,
                          frame.t_sent, now)
        if abs(frame.t_capture - self._measured) >= UPDATE_EVERY:
            self.health.update()
            self._measured = frame.t_capture
        shift = self.health.clock_offset(frame.camera_id) if self.settings.heed_health else 0.0
        if shift:
            frame = dataclasses.replace(frame, t_capture=frame.t_capture - shift)
        if frame.t_capture < self._last_emitted - self.settings.forget_after:
            self._open, self._last_emitted, self._heard = [], -math.inf, {}
            self.latest = -math.inf
            self.restarts += 1
        waited_for = frame.camera_id in self.cameras(frame.t_capture)
        self._heard[frame.camera_id] = max(frame.t_capture,
                                           self._heard.get(frame.camera_id, -math.inf))
        self.latest = max(self.latest, frame.t_capture)
        self.without_orientation += frame.without_orientation
        if frame.t_capture <= self._last_emitted + self.settings.window / 2:
            self.late += 1
            if waited_for:  # a camera's first frame is late by birth, not by fault
                self.health.late(frame.camera_id, frame.t_capture)
            return []
        window = next((w for w in self._open if frame.camera_id not in w.frames and (
            abs(frame.t_capture - w.start) <= self.settings.window
            or (w is self._open[-1] and frame.t_capture - w.start <= self.settings.window))),
                      None)
        if window is None:  # a later capture began
            window = _Window(frame.t_capture)
            self._open.append(window)
        window.frames[frame.camera_id] = frame
        return self._ready(self.cameras(frame.t_capture))

    def _ready(self, cameras: set[int]) -> list[VisionFrame]:
        """The open captures that are over, oldest first: those every camera waited for
        has sent, and those a later capture has begun after, unless a camera known to lag
        (heeding the health) may still send its frame."""
        out = []
        while self._open:
            window = self._open[0]
            missing = cameras - set(window.frames)
            if missing and len(self._open) == 1:
                break
            hold = max((self.health.lag(c) for c in missing), default=0.0) \
                if self.settings.heed_health else 0.0
            if missing and hold and self.latest - window.start <= hold + self.settings.window:
                break  # a lagging camera's frame of this capture is still on its way
            out.append(self._emit(window))
        return out

    def cameras(self, now: float) -> set[int]:
        """The cameras waited for at capture time ``now``: those heard lately."""
        return {camera for camera, heard in self._heard.items()
                if now - heard <= self.settings.forget_after}

    def flush(self) -> list[VisionFrame]:
        """The captures still open, if any (at the end of a stream)."""
        return [self._emit(window) for window in list(self._open)]

    def _emit(self, window: _Window) -> VisionFrame:
        self._open.remove(window)
        frames = list(window.frames.values())
        t_capture = max(f.t_capture for f in frames)
        self._last_emitted = t_capture
        s = self.settings
        other = "yellow" if s.own == "blue" else "blue"
        weights = ({f.camera_id: self.health.weight(f.camera_id) for f in frames}
                   if s.heed_health else None)

        def team(name: str) -> list[Detection]:
            seen = [(f.camera_id, d) for f in frames for d in getattr(f, name)
                    if d.confidence >= s.min_confidence]
            robots = group(seen, s.fuse_radius, s.by_id)
            for members in robots:
                if len(members) > 1:
                    self.health.overlap([(c, d.x, d.y) for c, d in members])
            return [average(members, weights) for members in robots]

        balls = [(f.camera_id, Detection(x, y, 0.0, c)) for f in frames for x, y, c in f.balls
                 if c >= s.min_confidence]
        fused_balls = fuse(balls, s.fuse_radius, by_id=False, weights=weights)
        # the cameras' own number where they agree (the simulated field's do), kept rising
        self._number = max(self._number + 1, max(f.frame_number for f in frames))
        ours = team(s.own)
        ids = tuple(d.robot_id for d in ours) if s.by_id else ()
        return VisionFrame(t_capture, tuple(Pose(d.x, d.y, d.theta) for d in ours),
                           tuple(Pose(d.x, d.y, d.theta) for d in team(other)),
                           tuple(BallDetection(b.x, b.y) for b in fused_balls), self._number,
                           own_ids=ids if any(i is not None for i in ids) else ())


def split_into_cameras(frame: VisionFrame, own: str, cameras: int, overlap: float,
                       length: float, t_sent: float, confidence: float = 0.9,
                       ids: Iterable[int | None] | None = None) -> list[CameraFrame]:
    """A whole-field frame as ``cameras`` cameras side by side along x would see it, each
    covering its strip plus ``overlap`` (m) into its neighbours' (so a robot near a seam is
    seen twice): how the simulated field speaks SSL-Vision."""
    if own not in TEAMS:
        raise ValueError(f"own must be one of {TEAMS}, not {own!r}")
    other = "yellow" if own == "blue" else "blue"
    strip = length / cameras
    ids = list(ids) if ids is not None else [None] * len(frame.own)
    out = []
    for camera in range(cameras):
        low = -length / 2 + camera * strip - (overlap if camera > 0 else math.inf)
        high = -length / 2 + (camera + 1) * strip + (overlap if camera < cameras - 1
                                                     else math.inf)

        def inside(x: float, low: float = low, high: float = high) -> bool:
            return low <= x < high

        teams = {
            own: tuple(Detection(p.x, p.y, p.theta, confidence, i)
                       for p, i in zip(frame.own, ids, strict=True) if inside(p.x)),
            other: tuple(Detection(p.x, p.y, p.theta, confidence) for p in frame.opponents
                         if inside(p.x)),
        }
        out.append(CameraFrame(camera, frame.frame_number, frame.timestamp, t_sent,
                               teams["blue"], teams["yellow"],
                               tuple((b.x, b.y, confidence) for b in frame.balls
                                     if inside(b.x))))
    return out
