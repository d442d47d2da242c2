"""Where the field view's frames come from: a running system's links (``LiveFeed``), or a
replayed log held in memory and played, paused and sought (``LogFeed``). Each keeps the
latest frame message and a version the page's pushers wait on."""

from __future__ import annotations

import asyncio
import bisect
import logging
import time
from collections import deque
from collections.abc import Callable, Sequence

import zmq
import zmq.asyncio

from mi20.estimator.settings import EstimatorConfig
from mi20.evaluation.swaps import SwapCounter
from mi20.field import Field
from mi20.protocol.messages import (
    CameraReport,
    Error,
    ProtocolError,
    Reidentified,
    Reidentify,
    WheelsMessage,
)
from mi20.services.latency import StageLatency
from mi20.services.links import QUEUED, Subscriber, request
from mi20.services.system.observer import Watch
from mi20.services.web.commands import Playback
from mi20.services.web.view import Figures, KickPaths, cameras_message, frame_message
from mi20.team.play import Score
from mi20.world import WorldState

log = logging.getLogger(__name__)

#: Seconds to wait for the estimator's answer to a re-identification.
CONTROL_TIMEOUT = 2.0
#: The frame rate shown is counted over this many seconds.
RATE_WINDOW = 2.0


class _Versioned:
    """The latest frame message and its version, for the pushers to wait on."""

    def __init__(self) -> None:
        self.version = 0
        self.changed = asyncio.Condition()
        self._message: dict | None = None
        self._built = -1

    async def bump(self) -> None:
        self.version += 1
        async with self.changed:
            self.changed.notify_all()

    def latest(self) -> dict | None:
        """The frame message of the current version (built once for every page)."""
        if self._built != self.version:
            self._message, self._built = self._build(), self.version
        return self._message

    def _build(self) -> dict | None:
        raise NotImplementedError


def answer(ok: bool, detail: str) -> dict:
    """The page's answer to a request."""
    return {"type": "answer", "ok": ok, "detail": detail}


class LiveFeed(_Versioned):
    """A running system followed over its links: every world state (and the truth of its
    frame, from the simulated field), the decision's commands for its latency, and the
    estimator's control link for the page's re-identifications. Or, beside a summary,
    that summary's own counts (``watch``), so that the page and the summary agree."""

    mode = "live"

    def __init__(self, context: zmq.asyncio.Context, world: str, truth: str | None = None,
                 wheels: str | None = None, control: str | None = None,
                 stages: Callable[[], dict[str, StageLatency]] | None = None,
                 watch: Watch | None = None, config: EstimatorConfig | None = None,
                 vision: str | None = None) -> None:
        """``stages``: each stage's latency as the nodes measure it (all in one process);
        without it, the latencies are the world state's and the commands' arrival here.
        ``watch``: the counts the process's summary comes from, fed by whoever runs the
        system; the page shows them, and follows neither the world nor the truth link.
        ``config``: the estimator's, whose field and ball a kick's path is drawn on
        (default: a 5x5 game). ``vision``: the vision link, for the SSL-Vision cameras'
        health reports (unless ``watch`` is given)."""
        super().__init__()
        self.paths = KickPaths(config or EstimatorConfig())
        self.context = context
        self.control = control
        self.fed = watch is not None
        self.watch = watch if watch is not None else Watch()
        self.decision = StageLatency()
        self.stages = stages
        self.arrivals: deque[tuple[float, int]] = deque()  # (s, world states so far)
        self.links: dict[str, Subscriber] = {}
        if not self.fed:  # every message counts toward the swaps (a deep queue that never
            # pings, links.QUEUED)
            self.links["world"] = Subscriber(context, world, options=QUEUED)
            if truth:
                self.links["truth"] = Subscriber(context, truth, options=QUEUED)
            if vision:
                self.links["vision"] = Subscriber(context, vision, options=QUEUED)
        if wheels:
            self.links["wheels"] = Subscriber(context, wheels)

    async def run(self) -> None:
        """Follow the links (and the counts, if fed) until cancelled."""
        work = [self._follow(name, link) for name, link in self.links.items()]
        if self.fed:
            work.append(self._follow_watch())
        await asyncio.gather(*work)

    async def _follow_watch(self) -> None:
        """A new frame message whenever the counts took a world state."""
        while True:
            await self.watch.changed.wait()
            await self.catch_up()

    async def catch_up(self) -> None:
        """A new frame message if the counts took a world state since the last one (the
        page's last frame, before it closes, shows the summary's figures)."""
        if self.fed and self.watch.changed.is_set():
            self.watch.changed.clear()
            await self._arrived()

    async def _arrived(self) -> None:
        """Note when the counts grew (for the rate shown), and tell the pages."""
        now = time.monotonic()
        self.arrivals.append((now, self.watch.frames))
        while self.arrivals and self.arrivals[0][0] < now - RATE_WINDOW:
            self.arrivals.popleft()
        await self.bump()

    async def _follow(self, name: str, link: Subscriber) -> None:
        while True:
            message = await link.receive()
            if name == "wheels" and isinstance(message, WheelsMessage):
                self.decision.mark(message.t_received)
            elif name == "truth" and isinstance(message, WorldState):
                self.watch.take_truth(message)
            elif name == "world" and isinstance(message, WorldState):
                self.watch.take_world(message)
                await self._arrived()
            elif name == "vision" and isinstance(message, CameraReport):
                self.watch.take_cameras(message)

    def _rate(self) -> float:
        """World states a second over the last ``RATE_WINDOW`` seconds."""
        if len(self.arrivals) < 2:
            return 0.0
        (first, before), (last, now) = self.arrivals[0], self.arrivals[-1]
        return (now - before) / (last - first) if last > first else 0.0

    def _build(self) -> dict | None:
        watch = self.watch
        if watch.world is None:
            return None
        if self.stages is not None:
            latency = {name: stage.percentiles() for name, stage in self.stages().items()}
        else:
            latency = {"estimator": watch.latency.percentiles(),
                       "decision": self.decision.percentiles()}
        truth = watch.truths.get(watch.world.frame_number)
        playing = watch.field is not None and truth is not None and truth.ball is not None
        figures = Figures(self._rate(), latency,
                          watch.swaps.swaps, frozenset(watch.swaps.swapped), watch.frames,
                          watch.corrected, watch.kicks, watch.kick,
                          str(watch.score) if playing else None)
        message = frame_message(watch.world, truth, figures, paths=self.paths)
        message["cameras"] = cameras_message(watch.cameras)
        return message

    async def handle(self, command: Reidentify | Playback) -> dict:
        """Carry a page's re-identification to the estimator; its answer for the page."""
        if isinstance(command, Playback):
            return answer(False, "this is a live system: there is nothing to play or seek")
        if not self.control:
            return answer(False, "this system has no control link (links.control): the "
                                 "estimator cannot be re-identified from here")
        try:
            reply = await request(self.context, self.control, command, CONTROL_TIMEOUT)
        except TimeoutError:
            return answer(False, f"the estimator did not answer at {self.control} within "
                                 f"{CONTROL_TIMEOUT:g} s")
        except (ProtocolError, zmq.ZMQError) as exc:
            return answer(False, f"{self.control}: {exc}")
        if isinstance(reply, Reidentified):
            return answer(True, f"{reply.detail} (as of frame {reply.frame_number})")
        if isinstance(reply, Error):
            return answer(False, f"the estimator refused: {reply.detail}")
        return answer(False, f"the estimator answered {type(reply).__name__}")

    def close(self) -> None:
        for link in self.links.values():
            link.close()


class LogFeed(_Versioned):
    """A replayed log's world states (with the truth where the log has it), played at
    their recorded pace, paused, or shown frame by frame from the page's slider."""

    mode = "log"

    def __init__(self, frames: Sequence[tuple[WorldState, WorldState | None]],
                 speed: float = 1.0, config: EstimatorConfig | None = None,
                 field_: Field | None = None, ball_radius: float | None = None) -> None:
        """``config``: the estimator's, whose field and ball a kick's path is drawn on
        (default: a 5x5 game). ``field_``: the field played on, for the score of a log
        whose truth has a ball (of ``ball_radius``, m); both default to ``config``'s when
        it is given."""
        super().__init__()
        self.paths = KickPaths(config or EstimatorConfig())
        if config is not None and field_ is None:
            field_ = config.field.build()
        if ball_radius is None:
            ball_radius = config.ball.radius if config is not None else 0.0
        self.field, self.ball_radius = field_, ball_radius
        if not frames:
            raise ValueError("the log has no world state to show")
        self.frames = list(frames)
        self.speed = speed
        self.index = 0
        self.moves = 0  # seeks so far
        self.playing = False
        self.resumed = asyncio.Event()
        self.times = [world.timestamp for world, _ in self.frames]
        self.figures = self._figures()

    def _figures(self) -> list[Figures]:
        """Each frame's panel: swaps against the truth, collisions and the rate so far."""
        swaps, corrected, out, score = SwapCounter(), 0, [], Score()
        kicks, kick = 0, None
        for k, (world, truth) in enumerate(self.frames):
            corrected += any(r.collided for r in world.own)
            if world.kicks:
                kicks, kick = kicks + len(world.kicks), world.kicks[-1]
            playing = self.field is not None and truth is not None and truth.ball is not None
            if truth is not None:
                swaps.update({r.id: r.pose for r in truth.own},
                             {r.id: r.pose for r in world.own})
            if playing:
                score.take(self.field, truth.ball.x, truth.ball.y, self.ball_radius)
            first = bisect.bisect_left(self.times, self.times[k] - RATE_WINDOW, 0, k)
            span = self.times[k] - self.times[first]
            rate = (k - first) / span if span > 0 else 0.0
            # the latencies of a live run are not in the world states: none are shown
            out.append(Figures(rate, {}, swaps.swaps, frozenset(swaps.swapped), k + 1,
                               corrected, kicks, kick, str(score) if playing else None))
        return out

    def _build(self) -> dict:
        world, truth = self.frames[self.index]
        return frame_message(world, truth, self.figures[self.index], self.index,
                             self.playing, self.paths)

    async def run(self) -> None:
        """Play while playing, at the recorded pace (times ``speed``), until cancelled."""
        while True:
            if not self.playing:
                self.resumed.clear()
                await self.resumed.wait()
                continue
            if self.index + 1 >= len(self.frames):
                self.playing = False  # the end: stays on the last frame
                await self.bump()
                continue
            shown, moves = self.index, self.moves
            wait = (self.times[shown + 1] - self.times[shown]) / self.speed
            await asyncio.sleep(max(0.0, wait))  # the recorded pace between two frames
            if self.playing and self.moves == moves:  # not sought meanwhile: on to the next
                self.index = shown + 1
                await self.bump()

    async def handle(self, command: Reidentify | Playback) -> dict:
        if isinstance(command, Reidentify):
            return answer(False, "this is a recorded game: replay it with other settings "
                                 "(mi20 replay --config) rather than re-identify it")
        if command.action == "play":
            if self.index + 1 >= len(self.frames):
                self.index = 0  # played to the end: from the start again
            self.playing = True
            self.resumed.set()
        elif command.action == "pause":
            self.playing = False
        else:
            if command.index >= len(self.frames):
                return answer(False, f"{command.index + 1} is past the log's end (it has "
                                     f"{len(self.frames)} world states)")
            self.index = command.index
            self.moves += 1  # a frame being waited for is not the next one any more
        await self.bump()
        return answer(True, f"{command.action} at {self.index + 1} of {len(self.frames)}")

    def close(self) -> None:
        pass
