"""Helpers for the mock-hardware tests: the five modules as real processes, and waiting on
the simulator's truth link (never a fixed sleep)."""

import asyncio
import math
import signal
import sys

from mi20.services.system.config import MODULES, Target
from mi20.world import WorldState

#: goto targets for the four robots of the default start, each behind its robot so that it
#: must turn round first (the all-in-one and the networked tests send them to the same points)
TARGETS = (Target(1, -0.7, -0.6), Target(2, 0.7, -0.6), Target(3, -0.7, 0.6),
           Target(4, 0.2, 0.55))


async def start_module(name, path):
    """One module as its own process, ``mi20 <name> --config path``."""
    return await asyncio.create_subprocess_exec(
        sys.executable, "-m", "mi20.services.cli", name, "--config", str(path))


async def start_all(path):
    return {name: await start_module(name, path) for name in MODULES}


async def stop_all(processes):
    for process in processes.values():
        if process.returncode is None:
            process.send_signal(signal.SIGTERM)
    for process in processes.values():
        try:
            await asyncio.wait_for(process.wait(), 5.0)
        except TimeoutError:
            process.kill()
            await process.wait()


def fastest(truth: WorldState) -> float:
    """The speed (m/s) of the fastest own robot."""
    return max(math.hypot(r.velocity.vx, r.velocity.vy) for r in truth.own)


async def watch(truth_link, predicate, timeout):
    """Wait for a truth message that satisfies predicate; return the loop time it came
    and the message."""
    loop = asyncio.get_running_loop()

    async def wait():
        while True:
            truth = await truth_link.receive()
            if isinstance(truth, WorldState) and predicate(truth):
                return loop.time(), truth
    return await asyncio.wait_for(wait(), timeout)
