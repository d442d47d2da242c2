"""One module as its own process, until SIGINT or SIGTERM or until its supervisor is gone."""

from __future__ import annotations

import asyncio
import contextlib
import logging
import os
import signal

import zmq.asyncio

from mi20.config import EstimatorConfig
from mi20.services.nodes import Node
from mi20.services.security import secure_links
from mi20.services.system.assembly import build
from mi20.services.system.config import SystemConfig

log = logging.getLogger(__name__)

#: The environment variable that names a module's supervisor (``mi20 launch``): the module
#: runs in its own session, out of reach of the terminal's Ctrl-C, and stops by itself
#: when its supervisor is gone.
SUPERVISOR_ENV = "MI20_SUPERVISOR_PID"


def stop_on_signals(stop: asyncio.Event) -> None:
    """SIGINT and SIGTERM set ``stop`` (a clean shutdown) instead of killing the process."""
    loop = asyncio.get_running_loop()
    for sig in (signal.SIGINT, signal.SIGTERM):
        with contextlib.suppress(NotImplementedError, RuntimeError):
            loop.add_signal_handler(sig, stop.set)


async def serve(module: str, system: SystemConfig, estimator: EstimatorConfig,
                report_every: float | None = None) -> str | None:
    """Run one module until a signal asks it to stop; what went wrong for the whole run, if
    anything (a radio port that never opened), or None. With ``report_every`` (s; ``-v``)
    it prints a line of what it did that often, so a module started by hand or in a
    container can be watched."""
    context = zmq.asyncio.Context()
    stop = asyncio.Event()
    stop_on_signals(stop)
    watchers = [asyncio.create_task(_until_orphaned(stop))]
    authenticator = secure_links(context, system.security.keys, module, system.links.by_key())
    try:
        node = build(module, context, system, estimator)
        async with node:
            log.info("%s running", module)
            if report_every:
                watchers.append(asyncio.create_task(_report(node, report_every, stop)))
            await node.run(stop)
    finally:
        for task in watchers:
            task.cancel()
        await asyncio.gather(*watchers, return_exceptions=True)
        if authenticator is not None:
            authenticator.stop()
        context.destroy(linger=0)
    return node.failure()


async def _report(node: Node, every: float, stop: asyncio.Event) -> None:
    """A line of the node's activity every ``every`` seconds, until stopped."""
    while not stop.is_set():
        with contextlib.suppress(TimeoutError):
            await asyncio.wait_for(stop.wait(), every)
        print(f"mi20 {node.name}: {node.report()}", flush=True)


async def _until_orphaned(stop: asyncio.Event, every: float = 0.25) -> None:
    """Under a supervisor (``mi20 launch`` names itself in the environment), stop when it
    is gone: the module runs in its own session, so no Ctrl-C or hang-up would reach it."""
    supervisor = os.environ.get(SUPERVISOR_ENV)
    if not supervisor:
        return
    while os.getppid() == int(supervisor):
        await asyncio.sleep(every)
    log.warning("its supervisor (pid %s) is gone: stopping", supervisor)
    stop.set()
