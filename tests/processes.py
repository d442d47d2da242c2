"""Helpers for the mock-hardware tests: the five modules as real processes, and waiting on
the simulator's truth link (never a fixed sleep)."""

import asyncio
import math
import re
import signal
import sys
from pathlib import Path

from mi20.services.system.config import MODULES, load_system
from mi20.services.system.handshake import (
    addresses_line,
    parse_bound,
    resolve,
    resolved_system,
)
from mi20.team.decision import Target
from mi20.world import WorldState

#: goto targets for the four robots of the default start, each behind its robot so that it
#: must turn round first (the all-in-one and the networked tests send them to the same points)
TARGETS = (Target(1, -0.7, -0.6), Target(2, 0.7, -0.6), Target(3, -0.7, 0.6),
           Target(4, 0.2, 0.55))


async def start_module(name, path, *args, **pipes):
    """One module as its own process, ``mi20 <name> --config path``."""
    return await asyncio.create_subprocess_exec(
        sys.executable, "-m", "mi20.services.cli", name, "--config", str(path), *args,
        **pipes)


async def start_all(path, timeout: float = 120.0):
    """The five modules, each bound where ``path`` says (port 0: any free port), linked as
    ``mi20 launch`` links them (each says what it bound, each is told its peers'); the
    processes and the system as bound, also written to ``bound.toml`` beside ``path`` (for
    a module started again by hand, at the same addresses)."""
    pipes = {"stdin": asyncio.subprocess.PIPE, "stdout": asyncio.subprocess.PIPE}
    processes = {name: await start_module(name, path, "--handshake", **pipes)
                 for name in MODULES}
    try:
        bound = {}
        for name, process in processes.items():
            line = await asyncio.wait_for(process.stdout.readline(), timeout)
            bound[name] = parse_bound(name, line.decode().strip())
            assert bound[name] is not None, f"{name} said {line!r}, not what it bound"
        system, _ = load_system(path)
        addresses = resolve(system, bound)
        system = resolved_system(system, addresses)
        write_bound(path, system)  # before any module links up: a test may read it then
        for process in processes.values():
            process.stdin.write(addresses_line(addresses))
            await process.stdin.drain()
    except BaseException:
        await stop_all(processes)
        raise
    return processes, system


def write_bound(path: Path, system) -> Path:
    """``path`` with its links and radio port where ``system`` has them: ``bound.toml``."""
    values = {**system.links.by_key(), "port": system.radio.port}
    text = re.sub(r'^(camera|vision|world|wheels|truth|control|port) = "[^"]*"$',
                  lambda m: f'{m[1]} = "{values[m[1]]}"', path.read_text(), flags=re.M)
    text = re.sub(r"^dongle_port = \d+$", f"dongle_port = {system.radio.dongle_port}", text,
                  flags=re.M)
    bound = path.with_name("bound.toml")
    bound.write_text(text)
    return bound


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
