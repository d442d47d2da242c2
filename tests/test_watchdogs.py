"""Mock-hardware integration: real processes on loopback; kill one and the robots stop."""

import asyncio
import math
import signal
import sys

import pytest
import zmq.asyncio
from test_launch import system_file  # noqa: F401 (the fixture)

from mi20.services.links import Subscriber
from mi20.services.system_config import MODULES, load_system
from mi20.world import WorldState


async def _start(path):
    return {name: await asyncio.create_subprocess_exec(
        sys.executable, "-m", "mi20.services.cli", name, "--config", str(path))
        for name in MODULES}


async def _stop_all(processes):
    for process in processes.values():
        if process.returncode is None:
            process.send_signal(signal.SIGTERM)
    for process in processes.values():
        try:
            await asyncio.wait_for(process.wait(), 5.0)
        except TimeoutError:
            process.kill()
            await process.wait()


def _fastest(truth: WorldState) -> float:
    return max(math.hypot(r.velocity.vx, r.velocity.vy) for r in truth.own)


async def _watch(truth_link, predicate, timeout):
    """Wait for a truth message that satisfies predicate; return the loop time it came."""
    loop = asyncio.get_running_loop()

    async def wait():
        while True:
            truth = await truth_link.receive()
            if isinstance(truth, WorldState) and predicate(truth):
                return loop.time()
    return await asyncio.wait_for(wait(), timeout)


@pytest.mark.timeout(120)
@pytest.mark.parametrize(("victim", "limit"), [
    # rf's watchdog stops the robots 100 ms after the last command; braking from 1.2 m/s
    # at 0.8 g takes 0.15 s more, and the truth comes at 30 frames/s
    ("decision", 0.1 + 0.15 + 0.1),
    # with rf gone the robots' own firmware stops them 250 ms after the last radio frame
    ("rf", 0.25 + 0.15 + 0.1),
])
def test_killing_a_module_stops_the_robots(system_file, victim, limit):  # noqa: F811
    path = system_file
    path.write_text(path.read_text() + '\n[decision]\npolicy = "circle"\nspeed = 1.0\n')
    system, _ = load_system(path)

    async def scenario():
        context = zmq.asyncio.Context()
        truth = Subscriber(context, system.links.truth)
        processes = await _start(path)
        try:
            await _watch(truth, lambda t: _fastest(t) > 0.9, 60.0)  # all up and driving
            loop = asyncio.get_running_loop()
            processes[victim].kill()
            killed = loop.time()
            halted = await _watch(truth, lambda t: _fastest(t) < 0.02, 10.0)
            return halted - killed
        finally:
            truth.close()
            context.destroy(linger=0)
            await _stop_all(processes)

    assert asyncio.run(scenario()) < limit
