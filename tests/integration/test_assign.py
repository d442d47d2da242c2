"""``mi20 assign`` against a launched system: the swap is answered, and the next world
states carry it (the robot that was 2 is now 3); with latency compensation on, every world
state carries the robots predicted ahead."""

import asyncio
import math
import signal
import sys

import pytest
import zmq.asyncio
from processes import write_bound

from mi20.services.links import Subscriber
from mi20.services.system.config import load_system
from mi20.services.system.handshake import resolved_system
from mi20.services.system.replay import read_log, replay
from mi20.services.system.supervisor import launch
from mi20.world import WorldState


@pytest.mark.timeout(180)
def test_mi20_assign_swaps_two_ids_in_a_running_estimator(system_file):
    system_file.write_text(system_file.read_text() + '[decision]\npolicy = "hold"\n'
                           '[latency]\ncompensate = true\ncamera = 0.03\ncommand = 0.02\n')
    system, _ = load_system(system_file)

    async def scenario():
        linked, running = {}, asyncio.Event()
        launched = asyncio.create_task(launch(system_file, system, duration=30.0,
                                              show=lambda _: running.set(),
                                              startup_timeout=120.0, linked=linked.update))
        await asyncio.wait_for(running.wait(), 120.0)
        bound = write_bound(system_file, resolved_system(system, linked))
        context = zmq.asyncio.Context()
        world = Subscriber(context, linked["world"])
        try:
            before = await _next_world(world)
            assign = await asyncio.create_subprocess_exec(
                sys.executable, "-m", "mi20.services.cli", "assign", "--config", str(bound),
                "--swap", "2", "3", stdout=asyncio.subprocess.PIPE,
                stderr=asyncio.subprocess.PIPE)
            out, err = await asyncio.wait_for(assign.communicate(), 60.0)
            answered = int(out.decode().rsplit("frame ", 1)[1].rstrip(")\n"))
            after = await _next_world(world, after=answered)
            refused = await asyncio.create_subprocess_exec(
                sys.executable, "-m", "mi20.services.cli", "assign", "--config", str(bound),
                "--swap", "2", "9", stdout=asyncio.subprocess.PIPE,
                stderr=asyncio.subprocess.PIPE)
            _, refusal = await asyncio.wait_for(refused.communicate(), 60.0)
            # mi20 record beside it, on the links, for two seconds
            log = system_file.with_name("links.log.gz")
            recording = await asyncio.create_subprocess_exec(
                sys.executable, "-m", "mi20.services.cli", "record", str(log), "--config",
                str(bound), "--duration", "2", stdout=asyncio.subprocess.PIPE,
                stderr=asyncio.subprocess.PIPE)
            recorded, _ = await asyncio.wait_for(recording.communicate(), 60.0)
        finally:
            world.close()
            context.destroy(linger=0)
            signal.raise_signal(signal.SIGINT)  # Ctrl-C: launch stops its modules in order
            result = await asyncio.wait_for(launched, 60.0)
        assert result["clean"] == 5 and result["interrupted"]
        return (assign.returncode, out.decode(), err.decode(), before, after,
                refused.returncode, refusal.decode(), recording.returncode, recorded.decode(),
                log)

    (code, out, err, before, after, refused_code, refusal, record_code, recorded,
     log) = asyncio.run(scenario())
    assert code == 0, err
    assert out.startswith("mi20 assign: swapped robots 2 and 3 (as of frame ")
    # the robots hold still: robot 2 of the new states stands where 3 stood, and back
    two, three = before.robot(2).pose, before.robot(3).pose
    assert math.dist((after.robot(2).pose.x, after.robot(2).pose.y), (three.x, three.y)) < 0.02
    assert math.dist((after.robot(3).pose.x, after.robot(3).pose.y), (two.x, two.y)) < 0.02
    # latency compensation on: each world state carries the robots when the command acts
    assert before.ahead is not None and 0.05 <= before.ahead.horizon < 1.0
    assert [r.id for r in before.ahead.own] == [1, 2, 3, 4]
    assert refused_code == 1
    assert "the estimator refused: robot 9 is not tracked (tracked: 1, 2, 3, 4)" in refusal
    assert record_code == 0 and recorded.startswith(f"mi20 record: wrote {log}: ")
    counts = dict(item.split()[::-1] for item in recorded.split(": ", 2)[2].split(", "))
    assert all(int(counts[k]) > 20 for k in ("vision", "wheels", "world", "truth")), counts
    replayed = replay(read_log(log))
    assert replayed.error is None and replayed.recorded_by == "links"
    assert replayed.states > 20


async def _next_world(link, after: int = -1) -> WorldState:
    """The next world state of a frame after ``after``."""
    while True:
        message = await asyncio.wait_for(link.receive(), 10.0)
        if isinstance(message, WorldState) and message.frame_number > after:
            return message
