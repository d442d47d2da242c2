"""The mi20 modules as asyncio services, each a thin shell around the pure core.

sim (mock hardware: the simulated field in real time, its camera, a mock radio dongle on TCP
usable as ``socket://``) -> vision receiver -> estimator -> decision -> RF broadcaster ->
serial port -> mock dongle -> sim. Links are ZeroMQ URLs, so the same services run in one
process (``inproc://``) or apart (``tcp://``).
"""

from __future__ import annotations

import asyncio
import contextlib
import dataclasses
import logging
import math
import time
from dataclasses import dataclass

import numpy as np
import zmq.asyncio

from mi20.config import EstimatorConfig
from mi20.decision import PROBE_ID, PROBE_MODULUS, Decision, DecisionConfig
from mi20.estimator import Estimator
from mi20.field import Field
from mi20.geometry import Pose
from mi20.motion import Control
from mi20.protocol.messages import WheelsMessage
from mi20.protocol.radio import RadioError, RadioReceiver
from mi20.services.latency import StageLatency, in_ms
from mi20.services.links import LinkOptions, Publisher, Subscriber
from mi20.services.rf import RfService
from mi20.sim.camera import Camera, CameraConfig
from mi20.sim.physics import SimField, Team
from mi20.world import RobotState, Visibility, VisionFrame, WorldState

log = logging.getLogger(__name__)

#: Robots stop by themselves when no valid radio frame came for this long (s), as firmware does.
FIRMWARE_TIMEOUT = 0.25


@dataclass(slots=True)
class Counters:
    """What a service has done, for the status line."""

    frames: int = 0
    errors: int = 0


def activity(inputs: int, outputs: int, errors: int, latency: StageLatency | None = None,
             extra: str = "") -> str:
    """A module's one-line report: messages in and out, errors, its latency since vision
    receipt (p50/p99, ms)."""
    line = f"{inputs} in, {outputs} out, {errors} errors"
    if latency is not None:
        line += f", latency {in_ms(latency.percentiles())} ms"
    return line + (f"; {extra}" if extra else "")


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
        self._connections: dict[asyncio.StreamWriter, asyncio.Task] = {}

    async def start(self, host: str = "127.0.0.1", port: int = 0) -> int:
        self.server = await asyncio.start_server(self._serve, host, port)
        return self.server.sockets[0].getsockname()[1]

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


class SimService:
    """The simulated field in real time: steps the physics, publishes camera frames, and
    drives the robots with what the mock dongle hears (stopping them when it hears nothing)."""

    def __init__(self, context: zmq.asyncio.Context, camera_url: str, field_: Field,
                 own: dict[int, Pose], opponents: dict[int, Pose] | None = None,
                 camera: CameraConfig | None = None, seed: int = 0,
                 truth_url: str | None = None) -> None:
        self.sim = SimField(field_, own, opponents or {})
        self.camera = Camera(camera or CameraConfig(), np.random.default_rng(seed))
        self.out = Publisher(context, camera_url, bind=False)  # a camera connects to vision
        self.truth_out = Publisher(context, truth_url) if truth_url else None
        self.dongle = MockDongle()
        self.counters = Counters()
        self.truth: dict[int, Pose] = dict(own)

    async def run(self, stop: asyncio.Event) -> None:
        loop = asyncio.get_running_loop()
        start = loop.time()
        try:
            while not stop.is_set():
                fresh = loop.time() - self.dongle.heard_at <= FIRMWARE_TIMEOUT
                for robot_id in self.truth:
                    left, right = self.dongle.commands.get(robot_id, (0.0, 0.0)) if fresh \
                        else (0.0, 0.0)
                    self.sim.command(Team.OWN, robot_id, left, right)
                self.sim.advance(self.camera.period)
                shot = self.camera.capture(self.sim)
                self.truth = {r.id: r.pose for r in self.sim.robots() if r.team is Team.OWN}
                if shot is not None:
                    number = shot.frame.frame_number % PROBE_MODULUS
                    self.dongle.sent_at[number] = loop.time()
                    await self.out.send(shot.frame)
                    self.counters.frames += 1
                    if self.truth_out is not None:
                        await self.truth_out.send(self._truth_state(shot.frame))
                wait = start + self.sim.time - loop.time()  # keep to real time
                with contextlib.suppress(TimeoutError):
                    await asyncio.wait_for(stop.wait(), max(0.0, wait))
        finally:
            self.out.close()
            if self.truth_out is not None:
                self.truth_out.close()

    def report(self) -> str:
        """Radio frames heard in, camera frames out, radio bytes that made no frame."""
        return activity(self.dongle.frames_heard, self.counters.frames,
                        self.dongle.receiver.errors)

    def _truth_state(self, frame: VisionFrame) -> WorldState:
        """The simulator's truth as a world state, for status and evaluation tools."""
        own = tuple(RobotState(r.id, r.pose, r.velocity, Visibility.SEEN, False, r.pose, r.pose)
                    for r in self.sim.robots() if r.team is Team.OWN)
        return WorldState(frame.timestamp, frame.frame_number, own, (), None, 0)


class VisionService:
    """The vision receiver: camera frames in (from the simulator or any camera client),
    checked, stamped with the receiver's clock, out as vision frames."""

    def __init__(self, context: zmq.asyncio.Context, camera_url: str, vision_url: str):
        # cameras connect here; every frame is checked and counted, so none is conflated away
        # (the queue is still bounded by the high-water mark)
        self.source = Subscriber(context, camera_url, bind=True,
                                 options=LinkOptions(conflate=False))
        self.out = Publisher(context, vision_url)
        self.counters = Counters()
        self.latency = StageLatency()

    async def run(self, stop: asyncio.Event) -> None:
        try:
            while not stop.is_set():
                message = await self.source.receive()
                if isinstance(message, VisionFrame):
                    frame = dataclasses.replace(message, t_received=time.time())
                    await self.out.send(frame)
                    self.latency.mark(frame.t_received)
                    self.counters.frames += 1
                self.counters.errors = self.source.rejected
        finally:
            self.source.close()
            self.out.close()

    def report(self) -> str:
        return activity(self.source.received + self.source.rejected, self.counters.frames,
                        self.source.rejected, self.latency)


class EstimatorService:
    """The state estimator: vision frames and wheel commands in, world state out."""

    def __init__(self, context: zmq.asyncio.Context, vision_url: str, wheels_url: str,
                 world_url: str, config: EstimatorConfig, own: dict[int, Pose]) -> None:
        self.vision = Subscriber(context, vision_url)
        self.wheels = Subscriber(context, wheels_url)
        self.out = Publisher(context, world_url)
        self.estimator = Estimator(config, own)
        self.controls: dict[int, Control] = {}
        self.commands_applied = asyncio.Event()  # set whenever new commands take effect
        self.wheel_base = config.robot.wheel_base
        self.counters = Counters()
        self.latency = StageLatency()
        self.last: WorldState | None = None

    async def _follow_wheels(self) -> None:
        while True:
            message = await self.wheels.receive()
            if isinstance(message, WheelsMessage):
                self.controls = {i: Control.from_wheels(left, right, self.wheel_base)
                                 for i, left, right in message.commands}
                self.commands_applied.set()

    async def run(self, stop: asyncio.Event) -> None:
        follower = asyncio.create_task(self._follow_wheels())
        try:
            while not stop.is_set():
                frame = await self.vision.receive()
                if not isinstance(frame, VisionFrame):
                    continue
                try:
                    world = self.estimator.step(frame, self.controls)
                except ValueError as exc:  # a frame out of order: counted, not fatal
                    self.counters.errors += 1
                    log.warning("frame %d dropped: %s", frame.frame_number, exc)
                    continue
                self.last = dataclasses.replace(world, t_received=frame.t_received)
                await self.out.send(self.last)
                self.latency.mark(frame.t_received)
                self.counters.frames += 1
        finally:
            follower.cancel()
            self.vision.close()
            self.wheels.close()
            self.out.close()

    def report(self) -> str:
        """Vision frames and wheel commands in, world states out."""
        return activity(self.vision.received + self.wheels.received, self.counters.frames,
                        self.counters.errors + self.vision.rejected + self.wheels.rejected,
                        self.latency)


class DecisionService:
    """The decision stub: world state in, wheel commands out."""

    def __init__(self, context: zmq.asyncio.Context, world_url: str, wheels_url: str,
                 config: DecisionConfig) -> None:
        self.world = Subscriber(context, world_url)
        self.out = Publisher(context, wheels_url)
        self.decision = Decision(config)
        self.counters = Counters()
        self.latency = StageLatency()

    async def run(self, stop: asyncio.Event) -> None:
        try:
            while not stop.is_set():
                world = await self.world.receive()
                if not isinstance(world, WorldState):
                    continue
                wheels = self.decision.wheels(world)
                await self.out.send(WheelsMessage(world.timestamp, tuple(
                    (i, w.left, w.right) for i, w in sorted(wheels.items())), world.t_received))
                self.latency.mark(world.t_received)
                self.counters.frames += 1
        finally:
            self.world.close()
            self.out.close()

    def report(self) -> str:
        return activity(self.world.received, self.counters.frames, self.world.rejected,
                        self.latency)


class RadioService:
    """The RF broadcaster's shell: wheel commands from the link into ``RfService``."""

    def __init__(self, context: zmq.asyncio.Context, wheels_url: str, port_url: str,
                 period: float = 1 / 60, stale_after: float = 0.1, baudrate: int = 115200):
        self.rf = RfService(port_url, period=period, stale_after=stale_after,
                            baudrate=baudrate)
        self.wheels = Subscriber(context, wheels_url)
        self.latency = StageLatency()  # until the radio frame is written to the port
        self.rejected = 0  # wheels messages that could not be broadcast

    def report(self) -> str:
        """Wheel commands in, radio frames out, and the port's state."""
        return activity(self.wheels.received, self.rf.frames_written,
                        self.wheels.rejected + self.rejected + self.rf.write_errors,
                        self.latency, self.rf.state().describe())

    def failure(self) -> str | None:
        """Why this run's radio never worked (its port never opened), or None."""
        state = self.rf.state()
        if state.ever_opened:
            return None
        return (f"the radio port {state.port} never opened: "
                f"{state.last_error or 'stopped before the first try'}")

    async def _follow(self) -> None:
        while True:
            message = await self.wheels.receive()
            if not isinstance(message, WheelsMessage):
                continue
            try:
                self.rf.command(message)
            except RadioError as exc:  # well-formed but not broadcastable: counted
                self.rejected += 1
                log.warning("wheel commands dropped (%d so far): %s", self.rejected, exc)
                continue
            if await self.rf.send_now():
                self.latency.mark(message.t_received)

    async def run(self, stop: asyncio.Event) -> None:
        # one long-lived receiving task (not new tasks per message: they cost ~0.1 ms);
        # stop ends it, and the broadcaster then sends stop to every robot
        writer = asyncio.create_task(self.rf.run(stop))
        follower = asyncio.create_task(self._follow())
        stopped = asyncio.create_task(stop.wait())
        try:
            await asyncio.wait({follower, writer, stopped}, return_when=asyncio.FIRST_COMPLETED)
        finally:
            stop.set()  # whichever ended first, the rest shut down and the robots stop
            follower.cancel()
            stopped.cancel()
            await asyncio.gather(follower, stopped, return_exceptions=True)
            await writer
            self.wheels.close()
        if not follower.cancelled() and follower.exception() is not None:
            raise follower.exception()  # the broadcaster died: say why, not exit quietly
