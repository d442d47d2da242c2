"""The state estimator's node: vision frames and wheel commands in, world state out."""

from __future__ import annotations

import asyncio
import dataclasses
import logging
import time
from dataclasses import dataclass

import zmq.asyncio

from mi20.command_history import CommandHistory
from mi20.compensation import MAX_HORIZON, ahead
from mi20.config import EstimatorConfig
from mi20.estimator import Estimator
from mi20.geometry import Pose
from mi20.motion import Control
from mi20.protocol import ssl_tracker
from mi20.protocol.messages import Error, Reidentified, Reidentify, WheelsMessage
from mi20.protocol.ssl_tracker import TrackerSource
from mi20.services.latency import StageLatency
from mi20.services.links import (
    QUEUED,
    LinkOptions,
    Publisher,
    Responder,
    Subscriber,
    worth_logging,
)
from mi20.services.multicast import Group, Sender
from mi20.services.nodes.base import Counters, Node, activity
from mi20.start import labelled, line_up
from mi20.world import Ahead, VisionFrame, WorldState

log = logging.getLogger(__name__)

#: Commands kept for frames tracked late: more than the vision link's queue can hold.
COMMAND_HISTORY = 64
#: A frame this much older (s) than the last tracked one: the source's clock went back (a
#: camera system restarted): tracking starts again from the robots' last poses.
RESTART_AFTER = 1.0
#: A timestamp later than this (s) is Unix time (2001 on): the source's clock is a wall one.
UNIX_2001 = 978307200.0


@dataclass(frozen=True, slots=True)
class Compensation:
    """Latency compensation's delays (s): ``camera``, capture to the vision receiver (or,
    ``camera_from_clock``, receipt minus capture, measured per frame); ``command``, a
    command sent to it acting on the robot."""

    camera: float = 0.0
    command: float = 0.0
    camera_from_clock: bool = False


class EstimatorService(Node):
    """Steps the estimator on each vision frame with the latest wheel commands."""

    name = "estimator"

    def __init__(self, context: zmq.asyncio.Context, vision_url: str, wheels_url: str,
                 world_url: str, config: EstimatorConfig, own: dict[int, Pose] | None,
                 tracker: tuple[Group, TrackerSource] | None = None,
                 control_url: str | None = None, line_up: int = 0,
                 compensation: Compensation | None = None, from_ids: bool = False) -> None:
        """``own``: the own robots' ids and start poses, or None to take them from the
        first frame that shows ``line_up`` own robots (ids by x, left to right; or, with
        ``from_ids``, the ids the vision system labelled them with).
        ``compensation``: publish the own robots predicted to when the next command acts."""
        super().__init__()
        # in one process every frame is tracked, in order: a stall is caught up, not
        # skipped (the decision module's link keeps only the latest world state, so it
        # never acts on a backlog). Over TCP the link keeps the latest frame: a queue that
        # fills there can abort libzmq 4.3.5 (links.QUEUED), and kernels loading on the
        # first frame stall the estimator for a second or more.
        queued = vision_url.startswith("inproc://")
        self.vision = Subscriber(context, None, options=QUEUED if queued else LinkOptions())
        self.wheels = Subscriber(context, None)
        self.out = Publisher(context, world_url)
        self.links = [self.vision, self.wheels, self.out]
        # the estimate as the SSL tracker protocol too, for AIs and tools written for it
        self.tracker = Sender(tracker[0]) if tracker else None
        self.tracker_source = tracker[1] if tracker else None
        self.binds = {"world": self.out}
        # where re-identification requests are answered (mi20 assign)
        self.control = Responder(context, control_url) if control_url else None
        if self.control is not None:
            self.links.append(self.control)
            self.binds["control"] = self.control
        self.peers = {"vision": (self.vision, vision_url), "wheels": (self.wheels, wheels_url)}
        self.config = config
        self.estimator = Estimator(config, own) if own is not None else None
        self.line_up = line_up
        self.from_ids = from_ids
        self.waited = 0  # frames that did not show the line-up the start rule waits for
        self.restarts = 0  # times the source's clock went back and tracking began again
        self.controls: dict[int, Control] = {}  # the latest commands
        # recent commands by the time of the frame they answered: a frame tracked late (a
        # backlog after a stall) is predicted with the commands in force then, not now
        self.history = CommandHistory(COMMAND_HISTORY)
        self.commands_applied = asyncio.Event()  # set whenever new commands take effect
        self.wheel_base = config.robot.wheel_base
        self.counters = Counters()
        self.latency = StageLatency()
        self.last: WorldState | None = None
        self.compensation = compensation
        # commands by the time they act on the robots (the frame clock), for compensation
        self.acting = CommandHistory(COMMAND_HISTORY)
        self.clock_offset: float | None = None  # this PC's clock minus the frame clock
        self.horizons_clamped = 0  # predictions that would have gone too far (or back)

    async def _follow_wheels(self) -> None:
        while True:
            message = await self.wheels.receive()
            if isinstance(message, WheelsMessage):
                self.controls = {i: Control.from_wheels(left, right, self.wheel_base)
                                 for i, left, right in message.commands}
                self.history.record(message.timestamp, self.controls)
                if self.compensation is not None and self.clock_offset is not None:
                    acts = time.time() + self.compensation.command - self.clock_offset
                    self.acting.record(acts, self.controls)
                self.commands_applied.set()

    async def _estimate(self) -> None:
        while True:
            frame = await self.vision.receive()
            if not isinstance(frame, VisionFrame) or self.track(frame) is None:
                continue
            await self.out.send(self.last)
            if self.tracker is not None:
                self.tracker.send(ssl_tracker.encode(self.last, self.tracker_source,
                                                     self._captured(frame)))
            self.latency.mark(frame.t_received)
            self.counters.frames += 1

    def _captured(self, frame: VisionFrame) -> float:
        """The frame's capture in Unix time, as the tracker protocol stamps it: its own
        timestamp where the source stamps Unix time (SSL-Vision), else the time it came in
        less the camera's latency (the simulated field's clock starts at 0)."""
        if frame.timestamp > UNIX_2001:
            return frame.timestamp
        received = frame.t_received if frame.t_received is not None else time.time()
        return received - (self.compensation.camera if self.compensation else 0.0)

    def track(self, frame: VisionFrame) -> WorldState | None:
        """Track one frame (``last`` becomes its world state); None if it starts nothing
        yet (the start rule waits) or is refused (out of order: counted and logged)."""
        if self.estimator is None and not self._start_from(frame):
            return None
        if self.estimator.time is not None and \
                frame.timestamp < self.estimator.time - RESTART_AFTER:
            self._restart(frame)
        try:
            world = self.estimator.step(frame, self.history.at(frame.timestamp))
        except ValueError as exc:  # a frame out of order: counted, not fatal
            self.counters.errors += 1
            log.warning("frame %d dropped: %s", frame.frame_number, exc)
            return None
        if self.compensation is not None:
            world = self._ahead(world, frame)
        self.last = dataclasses.replace(world, t_received=frame.t_received)
        return self.last

    def _ahead(self, world: WorldState, frame: VisionFrame) -> WorldState:
        """The world state with its own robots predicted from the frame's capture to when
        the next command will act: now, plus the command's delay, in the frame's clock."""
        settings = self.compensation
        received = frame.t_received if frame.t_received is not None else time.time()
        camera = (received - frame.timestamp if settings.camera_from_clock
                  else settings.camera)
        self.clock_offset = received - camera - frame.timestamp
        horizon = time.time() + settings.command - self.clock_offset - frame.timestamp
        if not 0.0 <= horizon <= MAX_HORIZON:  # a clock or a latency set wrong: said, and
            self.horizons_clamped += 1  # the estimate is passed on as it is (no prediction)
            if worth_logging(self.horizons_clamped):
                log.warning("latency compensation: %.3f s ahead is outside [0, %g] s (a "
                            "clock not synchronised, or a latency set wrong?): not predicted "
                            "(%d times so far)", horizon, MAX_HORIZON, self.horizons_clamped)
            horizon = 0.0
        acts = frame.timestamp + horizon
        own = tuple(ahead(r, self.acting, frame.timestamp, acts, self.config.drive)
                    for r in world.own)
        return dataclasses.replace(world, ahead=Ahead(horizon, own))

    def _restart(self, frame: VisionFrame) -> None:
        """Track afresh from this frame, every own robot from its last pose: the source's
        clock went back, so the filters' time would refuse every frame from now on."""
        last = self.last.own if self.last is not None else ()
        poses = ({r.id: r.pose for r in last} if last
                 else {i: p for i, p in zip(self.estimator.own.ids,
                                           (Pose(*x[:3]) for x in self.estimator.own_bank.x),
                                           strict=True)})
        self.restarts += 1
        log.warning("frame %d is %.3f s older than the last one tracked: the source's clock "
                    "went back; tracking again from the robots' last poses (%d restarts)",
                    frame.frame_number, self.estimator.time - frame.timestamp, self.restarts)
        self.estimator = Estimator(self.config, poses)
        self.acting = CommandHistory(COMMAND_HISTORY)
        self.history = CommandHistory(COMMAND_HISTORY)

    def _start_from(self, frame: VisionFrame) -> bool:
        """Start tracking from this frame if it shows the line-up (ids by x), or, from
        vision's ids, labels every robot."""
        if self.from_ids:
            poses = (labelled(frame.own, frame.own_ids, self.line_up) if frame.own_ids
                     else None)
        else:
            poses = line_up(frame.own, self.line_up)
        if poses is None:
            self.waited += 1
            return False
        self.estimator = Estimator(self.config, poses)
        log.info("robots %s identified %s in frame %d", ", ".join(map(str, sorted(poses))),
                 "by vision's ids" if self.from_ids else "left to right", frame.frame_number)
        return True

    def answer(self, message) -> Reidentified | Error:
        """Carry out a re-identification request between two frames; what was done, or
        why not."""
        if not isinstance(message, Reidentify):
            return Error("bad-request", f"the control link takes reidentify messages, not "
                                        f"{type(message).__name__}")
        if self.estimator is None:
            return Error("not-started", f"no robot is tracked yet: waiting for a frame with "
                                        f"{self.line_up} own robots "
                                        f"{'labelled by vision' if self.from_ids else 'in a row'}")
        tracked = self.estimator.own.ids
        asked = message.swap if message.swap is not None else [i for i, _ in message.poses]
        unknown = [i for i in asked if i not in tracked]
        if unknown:
            return Error("unknown-robot", f"robot {unknown[0]} is not tracked (tracked: "
                                          f"{', '.join(map(str, sorted(tracked)))})")
        if message.swap is not None:
            self.estimator.swap(*message.swap)
            detail = f"swapped robots {message.swap[0]} and {message.swap[1]}"
        else:
            self.estimator.reidentify(dict(message.poses))
            detail = "set " + ", ".join(f"robot {i} to ({p.x:.3f}, {p.y:.3f}, {p.theta:.3f})"
                                        for i, p in message.poses)
        log.warning("re-identified: %s", detail)
        return Reidentified(self.last.frame_number if self.last else 0, detail)

    async def serve(self) -> None:
        work = [self._follow_wheels(), self._estimate()]
        if self.control is not None:
            work.append(self.control.serve(self.answer))
        await asyncio.gather(*work)

    async def close(self) -> None:
        await super().close()
        if self.tracker is not None:
            self.tracker.close()

    def report(self) -> str:
        """Vision frames and wheel commands in, world states out (and tracker packets)."""
        notes = []
        if self.estimator is None:
            notes.append(f"waiting for {self.line_up} own robots "
                         f"{'labelled by vision' if self.from_ids else 'in a row'} "
                         f"({self.waited} frames so far)")
        if self.tracker is not None:
            notes.append(f"tracker {self.tracker.group.url}: {self.tracker.sent} sent, "
                         f"{self.tracker.errors} refused")
        if self.compensation is not None and self.last is not None and self.last.ahead:
            notes.append(f"predicting {self.last.ahead.horizon * 1000:.0f} ms ahead"
                         + (f" ({self.horizons_clamped} out of range)"
                            if self.horizons_clamped else ""))
        if self.restarts:
            notes.append(f"{self.restarts} restarts (the source's clock went back)")
        if self.control is not None and self.control.answered:
            notes.append(f"{self.control.answered} control requests")
        extra = "; ".join(notes)
        return activity(self.vision.received + self.wheels.received, self.counters.frames,
                        self.counters.errors + self.vision.rejected + self.wheels.rejected,
                        self.latency, extra)
