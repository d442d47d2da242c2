"""The simulated field as hardware: pymunk robots in real time, their camera, and a mock
radio dongle on TCP that a broadcaster reaches through pyserial's ``socket://``."""

from __future__ import annotations

import asyncio
import dataclasses
import json
import math
import time
from pathlib import Path

import numpy as np
import zmq.asyncio

from mi20.decision import PROBE_ID, PROBE_MODULUS
from mi20.field import Field
from mi20.geometry import Pose
from mi20.protocol import ssl_vision
from mi20.protocol.radio import RadioReceiver
from mi20.services.links import QUEUED, Publisher
from mi20.services.multicast import Group, Sender
from mi20.services.nodes.base import Counters, Node, activity
from mi20.sim.camera import Camera, CameraConfig
from mi20.sim.physics import SimField, Team
from mi20.world import RobotState, Visibility, VisionFrame, WorldState

#: Robots stop by themselves when no valid radio frame came for this long (s), as firmware does.
FIRMWARE_TIMEOUT = 0.25


class MockDongle:
    """The simulator's end of the radio: a TCP server that decodes real radio frames."""

    def __init__(self) -> None:
        self.receiver = RadioReceiver()
        self.commands: dict[int, tuple[float, float]] = {}
        self.heard_at = -math.inf
        self.frames_heard = 0
        # probe frame numbers -> when the camera sent them (keys wrap at PROBE_MODULUS, so
        # the table stays bounded when no probe answers)
        self.sent_at: dict[int, float] = {}
        self.latencies: list[float] = []  # camera frame sent -> its radio frame heard (s)
        self.server: asyncio.Server | None = None
        self.port: int | None = None  # the port it listens on, once started
        self._connections: dict[asyncio.StreamWriter, asyncio.Task] = {}

    async def start(self, host: str = "127.0.0.1", port: int = 0) -> int:
        self.server = await asyncio.start_server(self._serve, host, port)
        self.port = self.server.sockets[0].getsockname()[1]
        return self.port

    async def _serve(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        loop = asyncio.get_running_loop()
        receiver = RadioReceiver()  # one per connection: a new dongle starts clean
        self._connections[writer] = asyncio.current_task()
        try:
            while data := await reader.read(1024):
                for frame in receiver.feed(data):
                    self.commands.update({c.id: (c.left, c.right) for c in frame.commands})
                    self.heard_at = loop.time()
                    self.frames_heard += 1
                    self._time_probe(frame)
        except ConnectionError:
            pass  # the broadcaster went away: it may connect again
        finally:
            self._connections.pop(writer, None)
            self.receiver.errors += receiver.errors
            writer.close()

    def _time_probe(self, frame) -> None:
        for command in frame.commands:
            if command.id == PROBE_ID:
                sent = self.sent_at.pop(round(command.left * 1000), None)
                if sent is not None:  # the first radio frame that answers this camera frame
                    self.latencies.append(self.heard_at - sent)

    async def close(self) -> None:
        """Stop listening and hang up on the broadcasters, letting each reader finish."""
        if self.server is not None:
            self.server.close()
            readers = list(self._connections.values())
            for writer in list(self._connections):
                writer.close()  # each reader sees the end of its stream and returns
            if readers:  # (Python 3.11 logs an error for a reader still running at exit)
                await asyncio.wait(readers, timeout=1.0)
            await self.server.wait_closed()


class SslVisionCamera:
    """The simulated field's camera as SSL-Vision: each frame as ``cameras`` packets (one
    per camera, strips along x that overlap by ``overlap`` m), and the field's geometry
    once a second, sent to a multicast group. Times are Unix time, as SSL-Vision's: the
    field's clock plus ``epoch``, the Unix time its clock started."""

    GEOMETRY_EVERY = 1.0  # s of field time between geometry packets

    def __init__(self, group: Group, cameras: int = 1, overlap: float = 0.2,
                 own: str = "blue", epoch: float | None = None) -> None:
        self.sender = Sender(group)
        self.cameras, self.overlap, self.own = cameras, overlap, own
        self.epoch = time.time() if epoch is None else epoch
        self._geometry_at = -math.inf

    def send(self, frame: VisionFrame, field_: Field) -> None:
        """One capture's packets."""
        if frame.timestamp - self._geometry_at >= self.GEOMETRY_EVERY:
            self._geometry_at = frame.timestamp
            self.sender.send(ssl_vision.encode_geometry(ssl_vision.FieldSize(
                field_.length, field_.width, field_.goal_width, field_.goal_depth, 0.0)))
        captured = dataclasses.replace(frame, timestamp=self.epoch + frame.timestamp)
        for camera in ssl_vision.split_into_cameras(captured, self.own, self.cameras,
                                                    self.overlap, field_.length, time.time()):
            self.sender.send(ssl_vision.encode(camera))


class SimService(Node):
    """The simulated field in real time: steps the physics, publishes camera frames, and
    drives the robots with what the mock dongle hears (stopping them when it hears nothing)."""

    name = "sim"

    def __init__(self, context: zmq.asyncio.Context, camera_url: str, field_: Field,
                 own: dict[int, Pose], opponents: dict[int, Pose] | None = None,
                 camera: CameraConfig | None = None, seed: int = 0,
                 truth_url: str | None = None, dongle: tuple[str, int] = ("127.0.0.1", 0),
                 latency_log: str | None = None,
                 ssl_vision_camera: SslVisionCamera | None = None) -> None:
        super().__init__()
        self.sim = SimField(field_, own, opponents or {})
        self.camera = Camera(camera or CameraConfig(), np.random.default_rng(seed))
        # a camera connects to vision, and sends every frame (none replaced while in flight)
        self.field = field_
        self.truth_out = Publisher(context, truth_url) if truth_url else None
        self.binds = {"truth": self.truth_out} if self.truth_out else {}
        self.links = [self.truth_out] if self.truth_out else []
        # the camera speaks SSL-Vision on a multicast group, or mi20's frames on its link
        self.ssl_vision = ssl_vision_camera
        self.out: Publisher | None = None
        if ssl_vision_camera is None:
            self.out = Publisher(context, None, options=QUEUED)
            self.links.append(self.out)
            self.peers = {"camera": (self.out, camera_url)}
        self.dongle = MockDongle()
        self.dongle_address = dongle  # (host, port); port 0: any free one
        self.latency_log = latency_log  # where close() writes the probes' latencies
        self.counters = Counters()
        self.truth: dict[int, Pose] = dict(own)

    async def start(self) -> None:
        """Listen for the broadcaster: it must find the dongle when it starts."""
        await self.dongle.start(*self.dongle_address)

    def bound(self) -> dict[str, str]:
        """The truth link, and the mock dongle as the URL a broadcaster opens (``dongle``)."""
        return {**super().bound(),
                "dongle": f"socket://{self.dongle_address[0]}:{self.dongle.port}"}

    async def serve(self) -> None:
        loop = asyncio.get_running_loop()
        start = loop.time()
        while True:
            fresh = loop.time() - self.dongle.heard_at <= FIRMWARE_TIMEOUT
            for robot_id in self.truth:
                left, right = self.dongle.commands.get(robot_id, (0.0, 0.0)) if fresh \
                    else (0.0, 0.0)
                self.sim.command(Team.OWN, robot_id, left, right)
            self.sim.advance(self.camera.period)
            robots = self.sim.robots()  # once a frame: the camera and the truth share it
            shot = self.camera.capture(self.sim, robots)
            self.truth = {r.id: r.pose for r in robots if r.team is Team.OWN}
            if shot is not None:
                number = shot.frame.frame_number % PROBE_MODULUS
                self.dongle.sent_at[number] = loop.time()
                if self.ssl_vision is not None:
                    self.ssl_vision.send(shot.frame, self.field)
                else:
                    await self.out.send(shot.frame)
                self.counters.frames += 1
                if self.truth_out is not None:
                    await self.truth_out.send(self._truth_state(shot.frame, robots))
            await asyncio.sleep(max(0.0, start + self.sim.time - loop.time()))  # real time

    def connect(self, addresses=None) -> None:
        """Connect the camera link, or send SSL-Vision's packets to the port the vision
        receiver listens on (``ssl_vision``, when it bound port 0)."""
        super().connect(addresses)
        if self.ssl_vision is not None and addresses and "ssl_vision" in addresses:
            self.ssl_vision.sender.retarget(int(addresses["ssl_vision"].rpartition(":")[2]))

    async def close(self) -> None:
        """Close the links, then the dongle (after the broadcaster's last frames), and write
        the latency log if one is asked for."""
        await super().close()
        if self.ssl_vision is not None:
            self.ssl_vision.sender.close()
        await self.dongle.close()
        if self.latency_log:
            Path(self.latency_log).write_text(json.dumps(self.dongle.latencies))

    def report(self) -> str:
        """Radio frames heard in, camera frames out, radio bytes that made no frame."""
        return activity(self.dongle.frames_heard, self.counters.frames,
                        self.dongle.receiver.errors)

    def _truth_state(self, frame: VisionFrame, robots) -> WorldState:
        """The simulator's truth as a world state, for status and evaluation tools."""
        own = tuple(RobotState(r.id, r.pose, r.velocity, Visibility.SEEN, False, r.pose, r.pose)
                    for r in robots if r.team is Team.OWN)
        return WorldState(frame.timestamp, frame.frame_number, own, (), None, 0)

