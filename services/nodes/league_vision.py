"""The vision receiver on the league's cameras: SSL-Vision's packets (one per camera per
capture, merged into one frame per capture) or FIRASim's frames, in from a multicast group,
out as mi20 vision frames. A packet that is not one is counted and logged, and the receiver
goes on."""

from __future__ import annotations

import dataclasses
import logging
import math
import time
from collections.abc import Callable

import numpy as np
import zmq.asyncio

from mi20.geometry import Pose
from mi20.protocol import firasim, ssl_log, ssl_vision
from mi20.protocol.messages import CameraReport, ProtocolError
from mi20.runtime.camera_health import summary
from mi20.services.latency import StageLatency
from mi20.services.links import QUEUED, Publisher, worth_logging
from mi20.services.multicast import Group, Receiver
from mi20.services.nodes.base import Counters, Node, activity
from mi20.world import VisionFrame

log = logging.getLogger(__name__)


class MulticastVisionService(Node):
    """Joins a group, turns each datagram into vision frames (``frames``), stamps and
    publishes them. Subclasses say what a datagram is."""

    name = "vision"
    source = "camera"  # the source's name, for the report and the bound address's key

    def __init__(self, context: zmq.asyncio.Context, group: Group, vision_url: str) -> None:
        super().__init__()
        self.group = group
        self.out = Publisher(context, vision_url, options=QUEUED)
        self.links = [self.out]
        self.binds = {"vision": self.out}
        self.receiver: Receiver | None = None
        self.packets = 0
        self.rejected = 0
        self.last_error: str | None = None
        self.counters = Counters()
        self.latency = StageLatency()
        self.received_at = 0.0  # Unix time the datagram being decoded was read off the socket
        self.recorder = None  # a Recorder the packets are logged to as they came
        self.record_as = ssl_log.UNKNOWN  # their type in the log

    def frames(self, data: bytes) -> list[VisionFrame]:
        """The vision frames one datagram completes (ProtocolError if it is not one)."""
        raise NotImplementedError

    async def start(self) -> None:
        """Join the group: cameras may send from now on."""
        self.receiver = await Receiver.open(self.group)

    def bound(self) -> dict[str, str]:
        """The vision link, and the group with the port it listens on."""
        return {**super().bound(),
                self.source: f"udp://{self.group.address}:{self.receiver.port}"}

    async def serve(self) -> None:
        while True:
            data, self.received_at = await self.receiver.receive_stamped()
            self.packets += 1
            if self.recorder is not None:
                self.recorder.write(self.record_as, data)
            try:
                frames = self.frames(data)
            except ProtocolError as exc:
                self.rejected += 1
                self.last_error = str(exc)
                if worth_logging(self.rejected):
                    log.warning("dropped a bad %s packet (%d so far): %s", self.source,
                                self.rejected, exc)
                continue
            # the cameras' health before the frames: a subscriber that keeps only the
            # latest message (the estimator's, over TCP) then loses a report, not a frame
            report = self.cameras_report(time.time()) if frames else None
            if report is not None:
                await self.out.send(report)
            for frame in frames:
                frame = dataclasses.replace(frame, t_received=time.time())
                await self.out.send(frame)
                self.latency.mark(frame.t_received)
                self.counters.frames += 1

    def cameras_report(self, now: float) -> CameraReport | None:
        """The cameras' health to publish now, if it is time (none here)."""
        return None

    async def close(self) -> None:
        await super().close()
        if self.receiver is not None:
            self.receiver.close()

    def describe(self) -> str:
        return f"{self.source} udp://{self.group.address}:{self.receiver.port}"

    def report(self) -> str:
        """Packets in, frames out, bad packets; what the source adds."""
        return activity(self.packets, self.counters.frames, self.rejected, self.latency,
                        self.describe())


class SslVisionService(MulticastVisionService):
    """SSL-Vision's packets, converted (millimetres to metres) and merged across cameras,
    each camera's health measured on the way (``mi20.runtime.camera_health``): published
    on the vision link every ``REPORT_EVERY`` s (``CameraReport``), handed to
    ``on_cameras`` (in one process), and each problem logged as it starts."""

    source = "ssl_vision"
    REPORT_EVERY = 0.5  # s between two reports of the cameras' health

    def __init__(self, context: zmq.asyncio.Context, group: Group, vision_url: str,
                 merge: ssl_vision.MergeConfig) -> None:
        super().__init__(context, group, vision_url)
        self.record_as = ssl_log.SSL_VISION_2014
        self.merger = ssl_vision.CameraMerger(merge)
        self.field_size: ssl_vision.FieldSize | None = None  # from the latest geometry
        self._reported = -math.inf
        self.on_cameras: Callable[[CameraReport], None] | None = None

    def frames(self, data: bytes) -> list[VisionFrame]:
        frame, size = ssl_vision.decode(data)
        if size is not None:
            self.field_size = size
        return self.merger.add(frame, self.received_at) if frame is not None else []

    def cameras_report(self, now: float) -> CameraReport | None:
        """Every ``REPORT_EVERY`` s: the cameras' health, its new problems logged."""
        if now - self._reported < self.REPORT_EVERY:
            return None
        self._reported = now
        health = self.merger.health
        for problem in health.warnings(now):
            log.warning("SSL-Vision %s", problem)
        report = CameraReport(now, health.statuses())
        if self.on_cameras is not None:
            self.on_cameras(report)
        return report

    def describe(self) -> str:
        cameras = len(self.merger.cameras(self.merger.latest))
        return (f"SSL-Vision udp://{self.group.address}:{self.receiver.port}: {cameras} "
                f"cameras, {self.merger.late} late, {self.merger.without_orientation} "
                "without orientation"
                + (f", {self.merger.restarts} clock restarts" if self.merger.restarts else "")
                + f"; health: {summary(self.merger.health.statuses())}")


class FiraSimVisionService(MulticastVisionService):
    """FIRASim's frames, our colour's robots made anonymous, stamped with the time they
    came (FIRASim's frames carry a step, not a time), with Gaussian noise if asked
    (``noise`` m on x and y, ``noise_theta`` rad), as a camera would add."""

    source = "firasim"

    def __init__(self, context: zmq.asyncio.Context, group: Group, vision_url: str,
                 own: str = "blue", noise: float = 0.0, noise_theta: float = 0.0,
                 seed: int = 0, with_ids: bool = False) -> None:
        super().__init__(context, group, vision_url)
        self.own, self.noise, self.noise_theta = own, noise, noise_theta
        self.with_ids = with_ids  # identity "vision": FIRASim's robot ids are used
        self.rng = np.random.default_rng(seed)
        self.last_step: int | None = None

    def frames(self, data: bytes) -> list[VisionFrame]:
        frame = firasim.to_vision(firasim.decode_environment(data), self.own, time.time(),
                                  self.with_ids)
        self.last_step = frame.frame_number
        if self.noise or self.noise_theta:
            frame = dataclasses.replace(frame, own=self._noisy(frame.own),
                                        opponents=self._noisy(frame.opponents))
        return [frame]

    def _noisy(self, poses: tuple[Pose, ...]) -> tuple[Pose, ...]:
        out = []
        for pose in poses:
            dx, dy = self.rng.normal(0.0, self.noise, 2) if self.noise else (0.0, 0.0)
            dt = self.rng.normal(0.0, self.noise_theta) if self.noise_theta else 0.0
            theta = math.remainder(pose.theta + dt, math.tau)
            out.append(Pose(pose.x + float(dx), pose.y + float(dy), theta))
        return tuple(out)

    def describe(self) -> str:
        return (f"FIRASim udp://{self.group.address}:{self.receiver.port}, step "
                f"{self.last_step if self.last_step is not None else '-'}")
