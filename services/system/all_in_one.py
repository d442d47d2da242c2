"""Every node in one process on in-process links, the simulated field as hardware: the
supervisor behind ``mi20 run`` and the all-in-one pipeline bench."""

from __future__ import annotations

import asyncio
import contextlib
import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import zmq
import zmq.asyncio

from mi20.estimator.settings import EstimatorConfig
from mi20.geometry import Pose
from mi20.services.latency import StageLatency
from mi20.services.nodes import (
    DecisionService,
    EstimatorService,
    RadioService,
    SimService,
    VisionService,
)
from mi20.services.recorder import Recorder
from mi20.services.system.assembly import build
from mi20.services.system.config import LinksConfig, SystemConfig
from mi20.services.system.observer import Watch
from mi20.services.system.single import stop_on_signals
from mi20.team.play import Score

#: The all-in-one process's links: the same nodes as the networked mode, in-process.
#: No truth link: the simulator hands each frame's truth to the counts (``AllInOne.watch``),
#: which the status and the field view show.
INPROC = LinksConfig(camera="inproc://camera", vision="inproc://vision", world="inproc://world",
               wheels="inproc://wheels", truth="", control="inproc://control")


@dataclass(slots=True)
class AllInOne:
    """The running system, as the status shows it a few times a second; ``watch`` counts
    every world state the estimator publishes, against the truth of its frame."""

    sim: SimService
    vision: VisionService
    estimator: EstimatorService
    decision: DecisionService
    radio: RadioService
    elapsed: float = 0.0
    watch: Watch = dataclasses.field(default_factory=Watch)

    @property
    def stages(self) -> dict[str, StageLatency]:
        return {"vision": self.vision.latency, "estimator": self.estimator.latency,
                "decision": self.decision.latency, "rf": self.radio.latency}


@dataclass(slots=True)
class Summary:
    seconds: float
    frames: int
    corrected_frames: int  # world states with a corrected collision
    swaps: int  # ID swaps against the truth, ...
    checked_frames: int  # ... judged on this many world states (each with its frame's truth)
    rf_frames: int
    radio: str  # the radio's state at the end (RadioState.describe)
    radio_failure: str | None  # why the radio never worked, if it did not
    robots_stopped: bool  # the last radio frame the dongle heard stopped every robot
    latencies: list[float]  # camera frame sent -> first radio frame answering it (s)
    stages: dict[str, StageLatency]  # per stage, since the vision receiver took a frame in
    truth: dict[int, Pose]  # where the simulator's own robots ended
    # the game, with a ball on the field (``[sim] ball``), else None and zeros
    score: Score | None = None  # the simulated field's goals, own:opponents
    ball_touched: int = 0  # frames in which a robot touched the true ball
    ball_moved: float = 0.0  # how far the true ball travelled (m)
    ball_seen: int = 0  # world states whose ball a detection updated
    ball_error: tuple[float, float] | None = None  # estimate vs truth, p50 and p95 (m)


async def run_all_in_one(config: EstimatorConfig, duration: float,
                         show: Callable[[AllInOne], None] | None = None,
                         system: SystemConfig | None = None,
                         control: str | None = None, record: Path | None = None,
                         ui: tuple[str, int] | None = None,
                         announce: Callable[[str], None] | None = None,
                         status: dict[str, str] | None = None,
                         status_bound: Callable[[dict[str, str], dict[str, str]], None]
                         | None = None,
                         ) -> Summary:
    """Run the whole system for ``duration`` seconds (or until SIGINT or SIGTERM), calling
    ``show`` after each look at it (ten a second, when a new world state came). Every
    world state is counted and checked against its frame's truth, a frame after it went
    on to the radio (``_count_off_the_path``), and the field view shows those counts.

    ``system`` places the robots and sets the decision policy, camera and radio as in the
    networked mode; its links are replaced by in-process ones, and the mock dongle listens
    on any free port. ``control``, a TCP address, is where the estimator answers
    ``mi20 assign`` (None: only inside this process). ``record``: a log file of the run
    (the estimator's inputs and world states, and the truth) for ``mi20 replay``. ``ui``:
    serve the field view there (host, port), ``announce`` told its URL (ViewAddressError
    if it cannot listen there). ``status``: TCP addresses by key, ``world`` and ``truth``,
    where the estimator and the simulator also publish, as in the networked mode, so that
    ``mi20 status`` can watch this process; ``status_bound`` is told where they bound (a
    port 0 gets a real one) and why any could not (this process runs on without it)."""
    status = status or {}
    links = INPROC if control is None else dataclasses.replace(INPROC, control=control)
    if "truth" in status:  # the truth is watched by mi20 status: published
        links = dataclasses.replace(links, truth="inproc://truth")
    system = dataclasses.replace(system or SystemConfig(), links=links)
    system.check_layout(config)
    own = system.sim.own_start()
    context = zmq.asyncio.Context()
    stop = asyncio.Event()
    stop_on_signals(stop)
    loop = asyncio.get_running_loop()
    async with contextlib.AsyncExitStack() as nodes:  # closed in reverse: the dongle last
        nodes.callback(context.destroy, linger=0)  # last of all, whatever happened
        sim = build("sim", context, system, config, 0)
        nodes.push_async_callback(sim.close)
        await sim.start()
        system = dataclasses.replace(system, radio=dataclasses.replace(
            system.radio, port=sim.bound()["dongle"]))  # the mock dongle or FIRASim's port
        recorder = Recorder(record) if record is not None else None
        if recorder is not None:  # closed by the estimator, or here if it never started
            nodes.callback(recorder.close)
        sim.recorder = recorder
        # every node binds when made, and only then does any connect: a subscriber that
        # keeps the latest message and connects to an inproc:// address not yet bound
        # never hears a thing (libzmq 4.3.5; the estimator's wheels link lost every
        # command that way, since the decision module binds it and is made after)
        others = [build(name, context, system, config,
                        recorder=recorder if name == "estimator" else None)
                  for name in ("vision", "estimator", "decision", "rf")]
        if hasattr(others[0], "record_as"):  # a league camera's packets, as they came
            others[0].recorder = recorder
        sim.connect()
        state = AllInOne(sim, *[await nodes.enter_async_context(node) for node in others])
        state.watch.plays_on(sim.field, config.ball.radius)
        if hasattr(state.vision, "on_cameras"):  # SSL-Vision's cameras report their health
            state.vision.on_cameras = state.watch.take_cameras
        bound, refused = _serve_status(status, sim, state.estimator, state.vision)
        if status_bound is not None:
            status_bound(bound, refused)
        _count_off_the_path(state)
        if ui is not None:
            from mi20.services.web.live import field_view

            view = await nodes.enter_async_context(field_view(
                system, config, *ui, context=context, stages=lambda: state.stages,
                watch=state.watch))
            if announce is not None:
                announce(view.announced)
        camera = sim.ssl_vision or sim.firasim_camera
        if camera is not None:  # to the port the vision receiver joined on (0: any)
            camera.sender.retarget(state.vision.receiver.port)
        running = [asyncio.create_task(node.run(stop))
                   for node in (sim, state.vision, state.estimator, state.decision,
                                state.radio)]
        start = loop.time()
        seen_frames = -1
        while not stop.is_set() and loop.time() - start < duration:
            with contextlib.suppress(TimeoutError):
                await asyncio.wait_for(stop.wait(), 0.1)
            world = state.estimator.last
            if world is None or world.frame_number == seen_frames:
                continue
            seen_frames = world.frame_number
            state.watch.take_queued()
            state.elapsed = loop.time() - start
            if show is not None:
                show(state)
        stop.set()
        outcomes = await asyncio.gather(*running, return_exceptions=True)
        state.watch.take_queued()  # the last world states, before the field view's last frame
        await _until_heard(sim.dongle, state.radio.rf.frames_written)
    for outcome in outcomes:
        if isinstance(outcome, BaseException):
            raise outcome  # a node died: say why
    radio = state.radio
    stopped = all(left == 0.0 and right == 0.0 for robot, (left, right)
                  in sim.dongle.commands.items() if robot in own)
    watch = state.watch
    match = sim.match
    return Summary(loop.time() - start, state.estimator.counters.frames, watch.corrected,
                   watch.swaps.swaps, watch.checked, radio.rf.frames_written,
                   radio.rf.state().describe(), radio.failure(), stopped,
                   sim.dongle.latencies, state.stages, dict(sim.truth),
                   match.score if match is not None else None, sim.touched_frames,
                   sim.ball_travel, watch.ball_seen, watch.ball_error())


def _count_off_the_path(state: AllInOne) -> None:
    """Count each world state against its frame's truth after its frame went on to the
    radio, not on its way there: the estimator only queues it, and the counts take it just
    before the simulator's next camera frame (its truth then goes in as before), or at the
    status's next look. The counts and the field view follow a frame later (33 ms at the
    camera's default 30 frames/s); everything in this process shares one thread, so
    counting at once cost every frame's way to the radio the swap check and the field
    view's wake-up."""
    watch = state.watch

    def next_frame(truth) -> None:
        watch.take_queued()
        watch.take_truth(truth)

    state.sim.on_truth, state.estimator.on_world = next_frame, watch.queue_world


def _serve_status(status: dict[str, str], sim: SimService, estimator: EstimatorService,
                  vision) -> tuple[dict[str, str], dict[str, str]]:
    """Bind the world-state and truth publishers (and the vision receiver's, for SSL-Vision's
    cameras' health) also at their ``status`` addresses: the links ``mi20 status``
    subscribes to, beside the in-process ones. Where each bound, and
    why each that could not did not (taken since it was checked: the rest runs on)."""
    publishers = {"world": estimator.out, "truth": sim.truth_out, "vision": vision.out}
    bound, refused = {}, {}
    for key, url in status.items():
        socket = publishers[key].socket
        try:
            socket.bind(url)
        except zmq.ZMQError as exc:
            refused[key] = f"{url}: {exc}"
        else:
            bound[key] = socket.getsockopt_string(zmq.LAST_ENDPOINT)
    return bound, refused


async def _until_heard(dongle, frames: int, timeout: float = 2.0) -> None:
    """Give the dongle's connection the time to read the last frames written to it."""
    loop = asyncio.get_running_loop()
    deadline = loop.time() + timeout
    while dongle.frames_heard < frames and loop.time() < deadline:
        await asyncio.sleep(0)  # yield to the dongle's reader; bounded by the deadline
