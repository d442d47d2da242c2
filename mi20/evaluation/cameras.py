"""Camera faults on the simulated field's SSL-Vision cameras: each fault injected into one
camera of four, how soon the cameras' health flags it, and how far the merged detections
lie from the truth with the health heeded (clock offsets taken off, the camera off its
calibration weighted down) and ignored (``mi20 cameras``)."""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

import numpy as np

from mi20.field import Field
from mi20.runtime.cameras import CameraFault, SslCameras
from mi20.runtime.merge import CameraMerger, MergeConfig
from mi20.sim.camera import Camera, CameraConfig
from mi20.sim.game import kick_off
from mi20.sim.physics import SimField, Team
from mi20.team.control import DriveController
from mi20.world import VisionFrame

#: The faults of issue 22 (and a clock merely off), each in camera 1 of four (0 to 3
#: along x).
FAULTS = {
    "none": None,
    "shifted 3 cm": CameraFault(1, shift_x=0.03),
    "20 ms late": CameraFault(1, lag=0.02),
    "half its rate": CameraFault(1, every=2),
    "clock drifting 5 ms/s": CameraFault(1, clock_drift=0.005),
    "clock 20 ms ahead": CameraFault(1, clock_offset=0.02),
}
#: What the health should flag each fault as.
EXPECTED = {"shifted 3 cm": "offset", "20 ms late": "lag", "half its rate": "rate",
            "clock drifting 5 ms/s": "drift", "clock 20 ms ahead": "clock"}
CAMERAS, OVERLAP, FAULTY = 4, 0.2, 1
PROCESSING = 0.004  # s from capture to send, every camera
NETWORK = 0.0005  # s: the most a packet's way to the receiver varies
EPOCH = 1.8e9  # s: Unix time at the field's start


@dataclass(frozen=True, slots=True)
class Truth:
    """The true robots of one capture: (team, x, y) each."""

    t: float  # field time
    robots: tuple[tuple[str, float, float], ...]


@dataclass(frozen=True, slots=True)
class FaultResult:
    """One fault's run: when it was flagged, and the merged detections' error (m) from the
    truth with the health ignored and heeded, over all detections and those near seams."""

    fault: str
    flagged_after: float | None  # s of field time; None: never
    problems: tuple[str, ...]  # the faulty camera's problems at the end
    others_flagged: tuple[int, ...]  # healthy cameras flagged at the end
    ignored: tuple[float, float]  # p50, p95 over all detections
    heeded: tuple[float, float]
    seams_ignored: tuple[float, float]  # p50, p95 of robots in an overlap
    seams_heeded: tuple[float, float]
    frames_per_capture: tuple[float, float]  # ignored, heeded
    seen: tuple[float, float]  # detections merged per true robot and capture, likewise
    delay: tuple[float, float]  # s, median from a capture to its merged frame, likewise


def record(seconds: float, seed: int, rate: float = 60.0,
           field_: Field | None = None) -> tuple[list[tuple[VisionFrame, tuple[int, ...]]],
                                                  list[Truth]]:
    """A game-like run of 5 robots a side driving to random spots: each capture's frame
    (with the own robots' ids) and its truth."""
    field_ = field_ or Field.named("5x5")
    rng = np.random.default_rng(seed)
    hx, hy = field_.length / 2 - 0.15, field_.width / 2 - 0.15
    sim = SimField(field_, kick_off(5, field_, -1.0), kick_off(5, field_, 1.0))
    camera = Camera(CameraConfig(rate=rate), rng)
    controller = DriveController(wheel_base=sim.config.robot.wheel_base)
    targets = {}
    frames, truths = [], []
    while sim.time < seconds:
        sim.advance(camera.period)
        robots = sim.robots()
        shot = camera.capture(sim, robots)
        if shot is not None:
            frames.append((shot.frame, shot.own_ids))
            truths.append(Truth(sim.time, tuple(
                ("own" if r.team is Team.OWN else "opponent", r.pose.x, r.pose.y)
                for r in robots)))
        for r in robots:
            key = (r.team, r.id)
            if key not in targets or math.dist((r.pose.x, r.pose.y), targets[key]) < 0.05:
                targets[key] = (rng.uniform(-hx, hx), rng.uniform(-hy, hy))
            command = controller.towards(r.pose, *targets[key], 1.5)
            sim.command(r.team, r.id, command.left, command.right)
    return frames, truths


def packets(frames, fault: CameraFault | None, length: float, seed: int):
    """Every camera's packets of the run, in the order they reach the receiver: (receipt
    time, camera frame), Unix time."""
    cameras = SslCameras(CAMERAS, OVERLAP, length, faults=[fault] if fault else [],
                         epoch=EPOCH)
    rng = np.random.default_rng(seed)
    out = []
    for frame, ids in frames:
        for packet in cameras.capture(frame, EPOCH + frame.timestamp + PROCESSING, ids):
            arrives = (EPOCH + frame.timestamp + PROCESSING + packet.delay
                       + rng.uniform(0.0, NETWORK))
            out.append((arrives, packet.frame))
    out.sort(key=lambda p: p[0])
    return out


def _truth_at(truths: list[Truth], t: float) -> list[tuple[str, float, float]]:
    """The robots at field time ``t``, linearly between the captures around it."""
    times = [truth.t for truth in truths]
    k = min(max(bisect.bisect_left(times, t), 1), len(truths) - 1)
    a, b = truths[k - 1], truths[k]
    u = min(max((t - a.t) / (b.t - a.t), 0.0), 1.0) if b.t > a.t else 0.0
    return [(team, xa + u * (xb - xa), ya + u * (yb - ya))
            for (team, xa, ya), (_, xb, yb) in zip(a.robots, b.robots, strict=True)]


def _errors(merged: list[VisionFrame], truths: list[Truth], length: float):
    """Each detection's distance (m) from the nearest true robot of its team at its frame's
    time, and whether it lies in an overlap."""
    strip = length / CAMERAS
    seams = [-length / 2 + k * strip for k in range(1, CAMERAS)]
    out = []
    for frame in merged:
        truth = _truth_at(truths, frame.timestamp - EPOCH)
        for team, poses in (("own", frame.own), ("opponent", frame.opponents)):
            true = [(x, y) for t, x, y in truth if t == team]
            for p in poses:
                error = min(math.dist((p.x, p.y), q) for q in true)
                out.append((error, any(abs(p.x - s) <= OVERLAP for s in seams)))
    return out


def _p(values: list[float]) -> tuple[float, float]:
    return tuple(float(v) for v in np.percentile(values, (50, 95))) if values else (
        math.nan, math.nan)


def run_fault(name: str, frames, truths, length: float, seed: int = 0) -> FaultResult:
    """One fault, merged with the health ignored and heeded."""
    fault = FAULTS[name]
    stream = packets(frames, fault, length, seed)
    errors, per_capture, seen, delay, flagged_after, final = {}, {}, {}, {}, None, ()
    others: tuple[int, ...] = ()
    for heed in (False, True):
        merger = CameraMerger(MergeConfig(heed_health=heed))
        merged, delays = [], []
        for now, frame in stream:
            done = merger.add(frame, now)
            delays += [now - f.timestamp for f in done]
            merged += done
            if heed and flagged_after is None and fault is not None:
                status = {s.camera: s for s in merger.health.statuses()}.get(FAULTY)
                if status is not None and EXPECTED[name] in status.problems:
                    flagged_after = now - EPOCH - truths[0].t
        merged += merger.flush()
        merger.health.update()
        errors[heed] = _errors(merged, truths, length)
        per_capture[heed] = len(merged) / len(frames)
        seen[heed] = len(errors[heed]) / sum(len(t.robots) for t in truths)
        delay[heed] = float(np.median(delays))
        if heed:
            statuses = merger.health.statuses()
            final = next((s.problems for s in statuses if s.camera == FAULTY), ())
            others = tuple(s.camera for s in statuses
                           if s.flagged and (fault is None or s.camera != FAULTY))
    return FaultResult(
        name, flagged_after, final, others,
        _p([e for e, _ in errors[False]]), _p([e for e, _ in errors[True]]),
        _p([e for e, seam in errors[False] if seam]), _p([e for e, seam in errors[True] if seam]),
        (per_capture[False], per_capture[True]), (seen[False], seen[True]),
        (delay[False], delay[True]))


def measure(seconds: float = 10.0, seed: int = 3) -> list[FaultResult]:
    """Every fault of ``FAULTS`` on one recorded run of ``seconds``."""
    field_ = Field.named("5x5")
    frames, truths = record(seconds, seed, field_=field_)
    return [run_fault(name, frames, truths, field_.length, seed) for name in FAULTS]


def markdown(results: list[FaultResult], seconds: float, seed: int) -> str:
    """The results as a Markdown table (mm)."""

    def mm(pair: tuple[float, float]) -> str:
        return f"{1000 * pair[0]:.1f} / {1000 * pair[1]:.1f}"

    lines = [f"{CAMERAS} cameras, {OVERLAP:g} m overlaps, 5v5 driving at 1.5 m/s, "
             f"{seconds:g} s at 60 frames/s, seed {seed}; the fault in camera {FAULTY}. "
             "Errors: merged detections from the truth at their frame's time, p50 / p95, mm; "
             "delay: from a capture to its merged frame, p50.",
             "",
             "| fault | flagged after (s) | camera's problems | all, ignored | all, heeded "
             "| in overlaps, ignored | in overlaps, heeded | frames per capture, ignored / "
             "heeded | robots seen, ignored / heeded | delay (ms), ignored / heeded |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in results:
        flagged = "-" if r.flagged_after is None else f"{r.flagged_after:.2f}"
        problems = ", ".join(r.problems) or "none"
        if r.others_flagged:
            problems += f" (others flagged: {', '.join(map(str, r.others_flagged))})"
        lines.append(f"| {r.fault} | {flagged} | {problems} | {mm(r.ignored)} | "
                     f"{mm(r.heeded)} | {mm(r.seams_ignored)} | {mm(r.seams_heeded)} | "
                     f"{r.frames_per_capture[0]:.2f} / {r.frames_per_capture[1]:.2f} | "
                     f"{100 * r.seen[0]:.1f} % / {100 * r.seen[1]:.1f} % | "
                     f"{1000 * r.delay[0]:.1f} / {1000 * r.delay[1]:.1f} |")
    return "\n".join(lines)
