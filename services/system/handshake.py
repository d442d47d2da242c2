"""Start-up in two phases, for modules bound to port 0 (any free port): each module binds,
prints what it got as one line (``mi20 NAME bound: {...}``), and reads its peers'
addresses as one JSON line on its standard input before it connects. ``mi20 launch``
collects every module's line and answers each with the whole set, so no port is picked
by binding and closing a socket first (which another program may take in between)."""

from __future__ import annotations

import asyncio
import dataclasses
import json
import sys

from mi20.services.system.config import LINK_KEYS, SystemConfig

#: What follows ``mi20 NAME`` on the line that tells the addresses a module bound.
BOUND = "bound: "


class HandshakeError(RuntimeError):
    """The addresses could not be exchanged (the supervisor went away, or said nonsense)."""


def any_port(url: str) -> bool:
    """Whether ``url`` asks for any free port (``:0`` or ZeroMQ's ``:*``)."""
    return (url.startswith(("tcp://", "socket://", "firasim://", "udp://"))
            and url.rpartition(":")[2] in ("0", "*"))


def bound_line(module: str, endpoints: dict[str, str]) -> str:
    """The line a module prints with what it bound (``parse_bound`` reads it back)."""
    return f"mi20 {module} {BOUND}{json.dumps(endpoints, sort_keys=True)}"


def addresses_line(addresses: dict[str, str]) -> bytes:
    """The supervisor's answer: every module's peers' addresses, one JSON line."""
    return json.dumps(addresses, sort_keys=True).encode() + b"\n"


def parse_bound(module: str, line: str) -> dict[str, str] | None:
    """The endpoints a ``bound_line`` of ``module`` carries, or None if it is not one."""
    prefix = f"mi20 {module} {BOUND}"
    if not line.startswith(prefix):
        return None
    endpoints = json.loads(line.removeprefix(prefix))
    if not isinstance(endpoints, dict) or not all(
            isinstance(k, str) and isinstance(v, str) for k, v in endpoints.items()):
        raise HandshakeError(f"{module} sent a bound line that is not a table of URLs")
    return endpoints


def resolve(system: SystemConfig, bound: dict[str, dict[str, str]]) -> dict[str, str]:
    """Every module's peers' addresses from what each module bound (module -> ``[links]``
    key -> URL): each link at its binder's real address, ``dongle`` where the mock dongle
    listens, and ``radio``, the port the broadcaster opens, there too if the system's radio
    port is that dongle."""
    addresses: dict[str, str] = {}
    for endpoints in bound.values():
        addresses.update(endpoints)
    radio = system.radio
    far_end = f"{radio.dongle_host}:{radio.dongle_port}"
    if "dongle" in addresses and radio.port in (f"socket://{far_end}",
                                                f"firasim://{far_end}"):
        addresses["radio"] = addresses["dongle"]
    return addresses


def resolved_system(system: SystemConfig, addresses: dict[str, str]) -> SystemConfig:
    """The system with its links, radio port and dongle where the modules really are."""
    links = {key: url for key, url in addresses.items() if key in LINK_KEYS}
    radio = system.radio
    if "radio" in addresses:
        radio = dataclasses.replace(radio, port=addresses["radio"])
    if "dongle" in addresses:
        radio = dataclasses.replace(radio,
                                    dongle_port=int(addresses["dongle"].rpartition(":")[2]))
    return dataclasses.replace(system, links=dataclasses.replace(system.links, **links),
                               radio=radio)


async def read_addresses() -> dict[str, str]:
    """The peers' addresses, one JSON line on standard input (HandshakeError if it ends
    first or is not a table of URLs)."""
    loop = asyncio.get_running_loop()
    stream = asyncio.StreamReader()
    transport, _ = await loop.connect_read_pipe(
        lambda: asyncio.StreamReaderProtocol(stream), sys.stdin)
    try:
        line = await stream.readline()
    finally:
        transport.close()
    return parse_addresses(line)


def parse_addresses(line: bytes) -> dict[str, str]:
    """The peers' addresses from the line the supervisor sent (HandshakeError if there
    was none, or it is not a table of URLs)."""
    if not line:
        raise HandshakeError("its supervisor closed standard input before sending the "
                             "peers' addresses")
    try:
        addresses = json.loads(line)
    except ValueError:
        addresses = None
    if not isinstance(addresses, dict) or not all(
            isinstance(k, str) and isinstance(v, str) for k, v in addresses.items()):
        raise HandshakeError(f"the peers' addresses are not a JSON table of URLs: "
                             f"{line[:80]!r}")
    return addresses
