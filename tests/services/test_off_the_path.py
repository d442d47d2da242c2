"""Work that is not a frame's way to the radio waits until that way is done: the counts of
one process, and the simulator's truth (``docs/notes/runtime.md``, where a frame's time
goes)."""

import asyncio
import dataclasses
from types import SimpleNamespace

import pytest
import zmq.asyncio

from mi20.estimator.settings import EstimatorConfig
from mi20.geometry import Pose, Velocity
from mi20.services.system.all_in_one import INPROC, _count_off_the_path
from mi20.services.system.assembly import build
from mi20.services.system.config import SystemConfig
from mi20.services.system.observer import Watch
from mi20.team.decision import PROBE_MODULUS
from mi20.world import RobotState, Visibility, WorldState


def _world(frame: int, x: float) -> WorldState:
    pose = Pose(x, 0.0, 0.0)
    robot = RobotState(1, pose, Velocity(0.0, 0.0, 0.0), Visibility.SEEN, False, pose, pose)
    return WorldState(frame / 60, frame, (robot,), (), None, 0)


def test_queued_world_states_are_counted_in_order_when_taken():
    watch = Watch()
    watch.take_truth(_world(1, 0.0))
    watch.take_truth(_world(2, 0.1))
    watch.queue_world(_world(1, 0.0))
    watch.queue_world(_world(2, 0.1))
    assert (watch.frames, watch.checked, watch.world) == (0, 0, None)
    watch.take_queued()
    assert (watch.frames, watch.checked) == (2, 2)
    assert watch.world.frame_number == 2 and not watch.queued


def test_in_one_process_a_world_state_is_counted_at_the_simulator_s_next_frame():
    """The estimator only queues its world state; the counts take it against its frame's
    truth just before the next camera frame, whose truth then goes in."""
    watch = Watch()
    state = SimpleNamespace(watch=watch, sim=SimpleNamespace(on_truth=None),
                            estimator=SimpleNamespace(on_world=None))
    _count_off_the_path(state)
    state.sim.on_truth(_world(1, 0.0))
    state.estimator.on_world(_world(1, 0.0))
    assert watch.frames == 0  # not yet: its frame may still be on its way to the radio
    state.sim.on_truth(_world(2, 0.1))
    assert (watch.frames, watch.checked, watch.world.frame_number) == (1, 1, 1)
    assert 2 in watch.truths


@pytest.mark.asyncio
async def test_the_simulator_tells_a_frame_s_truth_before_its_camera_frame_is_stamped():
    """The truth (published, recorded, or handed to the counts) is not the camera's work: it
    goes out before the probe's clock starts for its frame."""
    context = zmq.asyncio.Context()
    links = dataclasses.replace(INPROC, truth="inproc://truth-first")
    sim = build("sim", context, SystemConfig(links=links), EstimatorConfig(), 0)
    told: list[tuple[int, bool]] = []  # (frame, whether its stamp was already taken)
    sent = asyncio.Event()

    async def send(truth):
        told.append((truth.frame_number,
                     truth.frame_number % PROBE_MODULUS in sim.dongle.sent_at))
        if len(told) >= 3:
            sent.set()

    try:
        await sim.start()
        sim.connect()
        sim.truth_out.send = send
        serving = asyncio.create_task(sim.serve())
        await asyncio.wait_for(sent.wait(), 10.0)
        serving.cancel()
        await asyncio.gather(serving, return_exceptions=True)
    finally:
        await sim.close()
        context.destroy(linger=0)
    assert len(told) >= 3 and not any(stamped for _, stamped in told)
