"""The state estimator's node: vision frames and wheel commands in, world state out."""

from __future__ import annotations

import asyncio
import logging
import time
from collections.abc import Callable

import zmq.asyncio

from mi20.estimator.settings import EstimatorConfig
from mi20.geometry import Pose
from mi20.protocol import ssl_log, ssl_tracker
from mi20.protocol.messages import Error, Reidentified, Reidentify, WheelsMessage, encode
from mi20.protocol.ssl_tracker import TrackerSource
from mi20.runtime.autoreid import AutoReidConfig
from mi20.runtime.session import (
    LatencyConfig,
    NotTracking,
    OffField,
    RuleNotMet,
    Session,
    UnknownRobot,
)
from mi20.services.latency import StageLatency
from mi20.services.links import QUEUED, LinkOptions, Publisher, Responder, Subscriber
from mi20.services.multicast import Group, Sender
from mi20.services.nodes.base import Counters, Node, activity, ball_line
from mi20.services.recorder import Recorder, meta
from mi20.world import VisionFrame, WorldState

log = logging.getLogger(__name__)


class EstimatorService(Node):
    """Steps the estimator on each vision frame with the latest wheel commands."""

    name = "estimator"

    def __init__(self, context: zmq.asyncio.Context, vision_url: str, wheels_url: str,
                 world_url: str, config: EstimatorConfig, own: dict[int, Pose] | None,
                 tracker: tuple[Group, TrackerSource] | None = None,
                 control_url: str | None = None, line_up: int = 0,
                 compensation: LatencyConfig | None = None, from_ids: bool = False,
                 recorder: Recorder | None = None,
                 autoreid: AutoReidConfig | None = None) -> None:
        """``own``: the own robots' ids and start poses, or None to take them from the
        first frame that shows ``line_up`` own robots (ids by x, left to right; or, with
        ``from_ids``, the ids the vision system labelled them with).
        ``compensation``: publish the own robots predicted to when the next command acts.
        ``recorder``: log every frame and command taken in, every world state and control
        request, with the times they came, so that ``mi20 replay`` runs it again."""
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
        # the estimator's run: start rule, commands, clock, compensation (mi20.runtime.session)
        self.session = Session(config, own, line_up, from_ids, compensation, autoreid)
        self.recorder = recorder
        if recorder is not None:
            recorder.write(ssl_log.MI20_META, meta(self.session, own))
        self.commands_applied = asyncio.Event()  # set whenever new commands take effect
        self.counters = Counters()
        self.latency = StageLatency()
        # called with every world state published, in one process (mi20 run's counts)
        self.on_world: Callable[[WorldState], None] | None = None

    @property
    def estimator(self):
        """The estimator (None while the start rule waits)."""
        return self.session.estimator

    @property
    def last(self) -> WorldState | None:
        """The latest world state published."""
        return self.session.last

    async def _follow_wheels(self) -> None:
        while True:
            message = await self.wheels.receive()
            if isinstance(message, WheelsMessage):
                now = time.time_ns()
                self.session.command(message.timestamp, message.commands, now / 1e9)
                self._record(ssl_log.MI20_WHEELS, message, now)
                self.commands_applied.set()

    async def _estimate(self) -> None:
        while True:
            frame = await self.vision.receive()
            if not isinstance(frame, VisionFrame):
                continue
            now = time.time_ns()
            self._record(ssl_log.MI20_VISION, frame, now)
            if self.session.track(frame, now / 1e9) is None:
                continue
            await self.out.send(self.last)
            self._record(ssl_log.MI20_WORLD, self.last, now)
            if self.tracker is not None:
                estimator = self.session.estimator
                packet = ssl_tracker.encode(self.last, self.tracker_source,
                                            self.session.captured(frame, now / 1e9),
                                            estimator.ball_events.kicks.rolling)
                self.tracker.send(packet)
                if self.recorder is not None:
                    self.recorder.write(ssl_log.SSL_VISION_TRACKER_2020, packet, now)
            self.latency.mark(frame.t_received)
            self.counters.frames += 1
            if self.on_world is not None:
                self.on_world(self.last)

    def answer(self, message: object) -> Reidentified | Error:
        """A control request carried out between two frames: what was done, or why not."""
        if not isinstance(message, Reidentify):
            return Error("bad-request", f"the control link takes reidentify messages, not "
                                        f"{type(message).__name__}")
        try:
            detail = self.session.reidentify(message.swap, message.poses, message.by_rule)
            self._record(ssl_log.MI20_CONTROL, message, time.time_ns())
        except NotTracking as exc:
            return Error("not-started", str(exc))
        except UnknownRobot as exc:
            return Error("unknown-robot", str(exc))
        except RuleNotMet as exc:
            return Error("rule-not-met", str(exc))
        except OffField as exc:
            return Error("off-field", str(exc))
        return Reidentified(self.last.frame_number if self.last else 0, detail)

    def _record(self, kind: int, message, received_ns: int) -> None:
        """Log a message if recording."""
        if self.recorder is not None:
            self.recorder.write(kind, encode(message), received_ns)

    async def serve(self) -> None:
        work = [self._follow_wheels(), self._estimate()]
        if self.control is not None:
            work.append(self.control.serve(self.answer))
        await asyncio.gather(*work)

    async def close(self) -> None:
        await super().close()
        if self.tracker is not None:
            self.tracker.close()
        if self.recorder is not None:
            self.recorder.close()

    def report(self) -> str:
        """Vision frames and wheel commands in, world states out (and tracker packets)."""
        session, notes = self.session, []
        if session.estimator is None:
            notes.append(f"waiting for {session.waiting} ({session.waited} frames so far)")
        if session.estimator is not None:
            notes.append(ball_line(self.last, session.estimator.ball_events.kicks.kicks))
        if self.tracker is not None:
            notes.append(f"tracker {self.tracker.group.url}: {self.tracker.sent} sent, "
                         f"{self.tracker.errors} refused")
        if session.compensation is not None and self.last is not None and self.last.ahead:
            notes.append(f"predicting {self.last.ahead.horizon * 1000:.0f} ms ahead"
                         + (f" ({session.horizons_clamped} out of range)"
                            if session.horizons_clamped else ""))
        if session.auto_swaps:
            notes.append(f"{session.auto_swaps} swaps repaired by commanded motion")
        if session.in_doubt:
            notes.append(f"ids of robots {', '.join(map(str, sorted(session.in_doubt)))} in "
                         "doubt (all were lost and came back off the start rule: mi20 assign)")
        if session.rule_reapplied:
            notes.append(f"ids given by the start rule again {session.rule_reapplied} times "
                         "after all robots were lost")
        if session.restarts:
            notes.append(f"{session.restarts} restarts (the source's clock went back)")
        if session.estimator is not None and session.estimator.extra_ball_detections:
            notes.append(f"{session.estimator.extra_ball_detections} ball detections not "
                         "taken (a second ball, a hand)")
        if self.control is not None and self.control.answered:
            notes.append(f"{self.control.answered} control requests")
        extra = "; ".join(notes)
        return activity(self.vision.received + self.wheels.received, self.counters.frames,
                        session.dropped + self.vision.rejected + self.wheels.rejected,
                        self.latency, extra)
