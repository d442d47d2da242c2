"""The simulated field as hardware: pymunk robots in real time, their camera, and a mock
radio dongle on TCP that a broadcaster reaches through pyserial's ``socket://``."""

from __future__ import annotations

import asyncio
import dataclasses
import json
import math
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import zmq.asyncio

from mi20.field import Field
from mi20.geometry import Pose
from mi20.protocol import firasim, ssl_log, ssl_vision
from mi20.protocol.messages import ProtocolError, encode
from mi20.protocol.radio import RadioReceiver
from mi20.runtime.cameras import CameraFault, SslCameras
from mi20.services.links import QUEUED, Publisher
from mi20.services.multicast import Group, Sender
from mi20.services.nodes.base import Counters, Node, activity
from mi20.sim.camera import Camera, CameraConfig
from mi20.sim.match import Match
from mi20.sim.physics import SimField, Team
from mi20.team.decision import PROBE_ID, PROBE_MODULUS
from mi20.world import BallState, RobotState, Visibility, VisionFrame, WorldState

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
                arrived = loop.time()  # when the bytes came, before the dongle decodes them
                for frame in receiver.feed(data):
                    self.commands.update({c.id: (c.left, c.right) for c in frame.commands})
                    self.heard_at = arrived
                    self.frames_heard += 1
                    self._time_probe(frame)
        except ConnectionError:
            pass  # the broadcaster went away: it may connect again
        finally:
            self._connections.pop(writer, None)
            self.receiver.errors += receiver.errors
            writer.close()

    @property
    def errors(self) -> int:
        """Radio bytes that made no frame."""
        return self.receiver.errors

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


class FiraSimPort:
    """The simulated field's radio end when it plays FIRASim: FIRASim command packets on
    UDP (``firasim://HOST:PORT``), our team's wheel speeds taken as the mock dongle takes
    radio frames. A packet that is not one is counted."""

    scheme = "firasim"

    def __init__(self, yellow: bool, wheel_radius: float = firasim.WHEEL_RADIUS) -> None:
        self.yellow, self.wheel_radius = yellow, wheel_radius
        self.commands: dict[int, tuple[float, float]] = {}
        self.heard_at = -math.inf
        self.frames_heard = 0
        self.errors = 0
        self.sent_at: dict[int, float] = {}  # (probes are timed by the mock dongle only)
        self.latencies: list[float] = []
        self.port: int | None = None
        self._transport: asyncio.DatagramTransport | None = None

    async def start(self, host: str = "127.0.0.1", port: int = 0) -> int:
        loop = asyncio.get_running_loop()
        port_end = self

        class Listener(asyncio.DatagramProtocol):
            def datagram_received(self, data: bytes, _address) -> None:
                port_end.take(data, loop.time())

        self._transport, _ = await loop.create_datagram_endpoint(
            Listener, local_addr=(host, port))
        self.port = self._transport.get_extra_info("sockname")[1]
        return self.port

    def take(self, data: bytes, now: float) -> None:
        try:
            commands = firasim.decode_commands(data, self.yellow, self.wheel_radius)
        except ProtocolError:
            self.errors += 1
            return
        self.commands.update(commands)
        self.heard_at = now
        self.frames_heard += 1

    async def close(self) -> None:
        if self._transport is not None:
            self._transport.close()


class FiraSimCamera:
    """The simulated field's camera as FIRASim: each frame as an ``Environment`` packet to
    FIRASim's group, every robot with its id and true pose (FIRASim's frames are exact;
    the vision receiver adds noise if asked, and drops our robots' ids)."""

    def __init__(self, group: Group, own: str = "blue") -> None:
        self.sender = Sender(group)
        self.own = own

    def send(self, frame: VisionFrame, robots) -> None:
        other = "yellow" if self.own == "blue" else "blue"
        teams = {self.own: [], other: []}
        for robot in robots:
            # FIRASim numbers from 0: own robot n is FIRASim's n - 1; opponents likewise
            teams[self.own if robot.team is Team.OWN else other].append(
                (robot.id - firasim.ID_OFFSET, robot.pose))
        ball = (frame.balls[0].x, frame.balls[0].y) if frame.balls else None
        self.sender.send(firasim.encode_environment(firasim.FiraFrame(
            frame.frame_number, tuple(teams["blue"]), tuple(teams["yellow"]), ball)))


class SslVisionCamera:
    """The simulated field's camera as SSL-Vision: each frame as ``cameras`` packets (one
    per camera, strips along x that overlap by ``overlap`` m, each with its ``faults``:
    ``mi20.runtime.cameras``), and the field's geometry once a second, sent to a multicast
    group. Times are Unix time, as SSL-Vision's: the field's clock plus ``epoch``, the Unix
    time its clock started (by default, reckoned at its first frame, so that ``t_capture``
    and ``t_sent`` are on one clock however long the system took to start)."""

    GEOMETRY_EVERY = 1.0  # s of field time between geometry packets

    def __init__(self, group: Group, cameras: int = 1, overlap: float = 0.2,
                 own: str = "blue", epoch: float | None = None,
                 faults: tuple[CameraFault, ...] = ()) -> None:
        self.sender = Sender(group)
        self.cameras, self.overlap, self.own, self.faults = cameras, overlap, own, faults
        self.epoch = epoch
        self._geometry_at = -math.inf
        self._split: SslCameras | None = None

    def send(self, frame: VisionFrame, field_: Field, ids: tuple[int, ...] = ()) -> None:
        """One capture's packets; ``ids``, the own robots' true ids, go in the packets as a
        vision system's pattern ids would (the receiver uses them only if told to). A
        camera given a lag sends that much later."""
        if frame.timestamp - self._geometry_at >= self.GEOMETRY_EVERY:
            self._geometry_at = frame.timestamp
            self.sender.send(ssl_vision.encode_geometry(ssl_vision.FieldSize(
                field_.length, field_.width, field_.goal_width, field_.goal_depth, 0.0)))
        if self._split is None:
            if self.epoch is None:
                self.epoch = time.time() - frame.timestamp
            self._split = SslCameras(self.cameras, self.overlap, field_.length, self.own,
                                     self.faults, self.epoch)
        for packet in self._split.capture(frame, time.time(), ids or None):
            data = ssl_vision.encode(packet.frame)
            if packet.delay > 0:
                asyncio.get_running_loop().call_later(packet.delay, self.sender.send, data)
            else:
                self.sender.send(data)


class SimService(Node):
    """The simulated field in real time: steps the physics, publishes camera frames, and
    drives the robots with what the mock dongle hears (stopping them when it hears nothing).
    With the ball (``ball``), a game: the ball on the centre spot, the opponents playing it
    at our goal, goals counted and the ball put back (``mi20.sim.match``)."""

    name = "sim"

    def __init__(self, context: zmq.asyncio.Context, camera_url: str, field_: Field,
                 own: dict[int, Pose], opponents: dict[int, Pose] | None = None,
                 camera: CameraConfig | None = None, seed: int = 0,
                 truth_url: str | None = None, dongle: tuple[str, int] = ("127.0.0.1", 0),
                 latency_log: str | None = None,
                 ssl_vision_camera: SslVisionCamera | None = None,
                 firasim_ends: tuple[FiraSimCamera, FiraSimPort] | None = None,
                 ball: bool = False, opponents_speed: float = 1.5) -> None:
        """The camera speaks mi20's frames on ``camera_url``, or SSL-Vision
        (``ssl_vision_camera``), or FIRASim (``firasim_ends``: its camera, and its command port
        in place of the mock dongle). ``ball``: a ball on the centre spot, and the
        opponents play it at ``opponents_speed`` (m/s); without it they stand still."""
        super().__init__()
        self.sim = SimField(field_, own, opponents or {}, ball=(0.0, 0.0) if ball else None)
        self.match = Match(self.sim, opponents_speed) if ball else None
        self.touched_frames = 0  # frames in which a robot touched the ball
        self.ball_travel = 0.0  # how far the ball rolled (m; its kick-offs not counted)
        self._ball_at: tuple[float, float] | None = (0.0, 0.0)
        self.camera = Camera(camera or CameraConfig(), np.random.default_rng(seed))
        # a camera connects to vision, and sends every frame (none replaced while in flight)
        self.field = field_
        self.truth_out = Publisher(context, truth_url) if truth_url else None
        self.binds = {"truth": self.truth_out} if self.truth_out else {}
        self.links = [self.truth_out] if self.truth_out else []
        # the camera speaks SSL-Vision on a multicast group, or mi20's frames on its link
        self.ssl_vision = ssl_vision_camera
        self.firasim_camera = firasim_ends[0] if firasim_ends else None
        self.out: Publisher | None = None
        if ssl_vision_camera is None and firasim_ends is None:
            self.out = Publisher(context, None, options=QUEUED)
            self.links.append(self.out)
            self.peers = {"camera": (self.out, camera_url)}
        self.dongle = firasim_ends[1] if firasim_ends else MockDongle()  # the radio's end
        self.dongle_address = dongle  # (host, port); port 0: any free one
        self.latency_log = latency_log  # where close() writes the probes' latencies
        self.counters = Counters()
        self.truth: dict[int, Pose] = dict(own)
        self.recorder = None  # a Recorder the truth is logged to, in one process
        # called with each camera frame's truth, in one process (mi20 run's swap check)
        self.on_truth: Callable[[WorldState], None] | None = None

    async def start(self) -> None:
        """Listen for the broadcaster: it must find the dongle when it starts."""
        await self.dongle.start(*self.dongle_address)

    def bound(self) -> dict[str, str]:
        """The truth link, and the radio's far end as the URL a broadcaster opens
        (``dongle``: the mock dongle's socket://, or FIRASim's command port)."""
        scheme = getattr(self.dongle, "scheme", "socket")
        return {**super().bound(),
                "dongle": f"{scheme}://{self.dongle_address[0]}:{self.dongle.port}"}

    async def serve(self) -> None:
        loop = asyncio.get_running_loop()
        start = loop.time()
        robots = self.sim.robots()
        while True:
            fresh = loop.time() - self.dongle.heard_at <= FIRMWARE_TIMEOUT
            for robot_id in self.truth:
                left, right = self.dongle.commands.get(robot_id, (0.0, 0.0)) if fresh \
                    else (0.0, 0.0)
                self.sim.command(Team.OWN, robot_id, left, right)
            if self.match is not None:  # the other team, on the last frame's truth
                self.match.step(robots)
            self.sim.advance(self.camera.period)
            robots = self.sim.robots()  # once a frame: the camera and the truth share it
            shot = self.camera.capture(self.sim, robots)
            self.truth = {r.id: r.pose for r in robots if r.team is Team.OWN}
            if self.match is not None:
                self._follow_ball()
            if shot is not None and self.match is not None and not self.match.in_play:
                shot = dataclasses.replace(shot, frame=dataclasses.replace(shot.frame, balls=()))
            if shot is not None:
                await self._tell_truth(self._truth_state(shot.frame, robots))
                if self.match is not None:
                    self.match.referee(robots)  # a goal, once its frame's truth was told
                number = shot.frame.frame_number % PROBE_MODULUS
                self.dongle.sent_at[number] = loop.time()
                if self.ssl_vision is not None:
                    self.ssl_vision.send(shot.frame, self.field, shot.own_ids)
                elif self.firasim_camera is not None:
                    self.firasim_camera.send(shot.frame, robots)
                else:
                    await self.out.send(shot.frame)
                self.counters.frames += 1
            await asyncio.sleep(max(0.0, start + self.sim.time - loop.time()))  # real time

    def _follow_ball(self) -> None:
        """Count a frame in which a robot touches the ball, and the way it rolled (on the
        field: not its way off it and back after a goal)."""
        self.touched_frames += bool(self.sim.ball_touches())
        ball = self.sim.ball()
        if self.match.in_play and self._ball_at is not None:
            self.ball_travel += math.dist(self._ball_at, (ball.x, ball.y))
        self._ball_at = (ball.x, ball.y) if self.match.in_play else None

    async def _tell_truth(self, truth: WorldState) -> None:
        """A frame's truth to whoever watches (the counts in one process, the truth link,
        the recorded run), before its camera frame goes out: none of it is the camera's
        work, and told after it, it took the CPU from the frame's way to the radio (the
        truth's encoding here, its decoding in the observer), on the probe's clock."""
        if self.on_truth is not None:
            self.on_truth(truth)
        if self.truth_out is not None:
            await self.truth_out.send(truth)
        if self.recorder is not None:  # the truth beside the recorded run
            self.recorder.write(ssl_log.MI20_TRUTH, encode(truth))

    def connect(self, addresses=None) -> None:
        """Connect the camera link, or send SSL-Vision's packets to the port the vision
        receiver listens on (``ssl_vision``, when it bound port 0)."""
        super().connect(addresses)
        addresses = addresses or {}
        for camera, key in ((self.ssl_vision, "ssl_vision"), (self.firasim_camera, "firasim")):
            if camera is not None and key in addresses:
                camera.sender.retarget(int(addresses[key].rpartition(":")[2]))

    async def close(self) -> None:
        """Close the links, then the dongle (after the broadcaster's last frames), and write
        the latency log if one is asked for."""
        await super().close()
        for camera in (self.ssl_vision, self.firasim_camera):
            if camera is not None:
                camera.sender.close()
        await self.dongle.close()
        if self.latency_log:
            Path(self.latency_log).write_text(json.dumps(self.dongle.latencies))

    def report(self) -> str:
        """Radio frames heard in, camera frames out, radio bytes that made no frame; with
        the ball, the score (own:opponents)."""
        return activity(self.dongle.frames_heard, self.counters.frames, self.dongle.errors,
                        extra=f"score {self.match.score}" if self.match is not None else "")

    def _truth_state(self, frame: VisionFrame, robots) -> WorldState:
        """The simulator's truth as a world state, for status and evaluation tools: the own
        robots, and the ball where there is one."""
        own = tuple(RobotState(r.id, r.pose, r.velocity, Visibility.SEEN, False, r.pose, r.pose)
                    for r in robots if r.team is Team.OWN)
        ball = self.sim.ball() if self.match is None or self.match.in_play else None
        return WorldState(frame.timestamp, frame.frame_number, own, (),
                          None if ball is None else BallState(ball.x, ball.y, ball.vx, ball.vy),
                          0)

