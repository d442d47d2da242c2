"""One module as its own process, until SIGINT or SIGTERM or until its supervisor is gone."""

from __future__ import annotations

import asyncio
import contextlib
import logging
import os
from pathlib import Path

import zmq.asyncio

from mi20.estimator.settings import EstimatorConfig
from mi20.services.nodes import Node
from mi20.services.recorder import Recorder
from mi20.services.security import BINDERS, readdress, secure_links
from mi20.services.system.config import SystemConfig
from mi20.services.system.handshake import (
    HandshakeError,
    any_port,
    bound_line,
    read_addresses,
)
from mi20.services.system.signals import stop_on_signals

log = logging.getLogger(__name__)

#: The environment variable that names a module's supervisor (``mi20 launch``): the module
#: runs in its own session, out of reach of the terminal's Ctrl-C, and stops by itself
#: when its supervisor is gone.
SUPERVISOR_ENV = "MI20_SUPERVISOR_PID"


async def serve(module: str, system: SystemConfig, estimator: EstimatorConfig,
                report_every: float | None = None, handshake: bool = False,
                record: Path | None = None) -> str | None:
    """Run one module until a signal asks it to stop; what went wrong for the whole run, if
    anything (a radio port that never opened), or None. With ``report_every`` (s; ``-v``)
    it prints a line of what it did that often, so a module started by hand or in a
    container can be watched. With ``handshake`` it prints what it bound and reads its
    peers' addresses from standard input before connecting (``handshake``). The
    estimator logs its run to ``record`` if given."""
    context = zmq.asyncio.Context()
    stop = asyncio.Event()
    stop_on_signals(stop)
    watchers = [asyncio.create_task(_until_orphaned(stop))]
    authenticator = secure_links(context, system.security.keys, module, system.links.by_key())
    try:
        from mi20.services.system.assembly import build  # here: it loads every node

        node = build(module, context, system, estimator,
                     recorder=Recorder(record) if record is not None else None)
        try:
            await node.start()
            if handshake:
                addresses = await _exchange(node, stop)
                if addresses is None:
                    return None  # stopped while waiting for its peers: nothing ran
                if system.security.keys:  # the links' server keys, at their real addresses
                    readdress(context, system.security.keys, module,
                              {**system.links.by_key(), **addresses})
            else:
                addresses = {}
                _check_peers_known(node, system)
                if any(any_port(url) for url in node.bound().values()) or any(
                        any_port(url) for url in _configured_binds(module, system)):
                    print(bound_line(module, node.bound()), flush=True)  # where to find it
            node.connect(addresses)
            log.info("%s running", module)
            if report_every:
                watchers.append(asyncio.create_task(_report(node, report_every, stop)))
            await node.run(stop)
        finally:
            await node.close()
    finally:
        for task in watchers:
            task.cancel()
        await asyncio.gather(*watchers, return_exceptions=True)
        if authenticator is not None:
            authenticator.stop()
        context.destroy(linger=0)
    return node.failure()


async def _exchange(node: Node, stop: asyncio.Event) -> dict[str, str] | None:
    """Tell the supervisor what the node bound and wait for its peers' addresses (None if
    stopped first)."""
    print(bound_line(node.name, node.bound()), flush=True)
    reading = asyncio.create_task(read_addresses())
    stopped = asyncio.create_task(stop.wait())
    await asyncio.wait({reading, stopped}, return_when=asyncio.FIRST_COMPLETED)
    for task in (reading, stopped):
        task.cancel()
    await asyncio.gather(reading, stopped, return_exceptions=True)
    if reading.cancelled():
        return None
    return reading.result()


def _configured_binds(module: str, system: SystemConfig) -> list[str]:
    """The URLs the system file has this module bind (its ``[links]`` and the dongle)."""
    links = system.links.by_key()
    urls = [url for key, url in links.items() if BINDERS.get(key) == module]
    if module == "sim":
        urls.append(f"socket://{system.radio.dongle_host}:{system.radio.dongle_port}")
    return urls


def _check_peers_known(node: Node, system: SystemConfig) -> None:
    """HandshakeError naming the key if a peer's address is 'any free port': only a
    supervisor that asked the peer can tell which port that is."""
    unknown = [(f"links.{key}", url) for key, (_, url) in node.peers.items() if any_port(url)]
    if node.name == "rf" and any_port(system.radio.port):
        unknown.append(("radio.port", system.radio.port))
    vision = system.vision
    if node.name == "sim" and vision.source != "mi20":  # its camera sends to the receiver
        key, port = (("vision.port", vision.port) if vision.source == "ssl-vision"
                     else ("vision.firasim_port", vision.firasim_port))
        if port == 0:
            unknown.append((key, "0"))
    if unknown:
        key, url = unknown[0]
        raise HandshakeError(f"{key}: {url} is any free port, which only mi20 launch can "
                             "resolve (it asks the module that binds it); started by hand, "
                             "give the peer's real port")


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
