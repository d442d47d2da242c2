"""UDP multicast as the league's tools use it (SSL-Vision, the SSL tracker protocol,
FIRASim): a receiver that joins a group on one interface, a sender that sends on one.

By default both stay on this host: the loopback interface (127.0.0.1), TTL 0, loopback on.
A LAN interface is used only when the configuration names it (its address), and only then
does a packet leave the host (TTL 1 unless told otherwise).
"""

from __future__ import annotations

import asyncio
import contextlib
import ipaddress
import socket
import time
from dataclasses import dataclass

#: The interface used unless the configuration names another: this host only.
LOOPBACK = "127.0.0.1"


def is_ipv4(address: str) -> bool:
    """Whether ``address`` is an IPv4 address (dotted, no host name)."""
    try:
        ipaddress.IPv4Address(address)
    except ValueError:
        return False
    return True


def is_local_interface(address: str) -> bool:
    """Whether ``address`` is the address of an interface of this host (a socket can be
    bound to it)."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        try:
            probe.bind((address, 0))
        except OSError:
            return False
    return True


def is_multicast(address: str) -> bool:
    """Whether ``address`` is an IPv4 multicast group (224.0.0.0/4)."""
    return is_ipv4(address) and ipaddress.IPv4Address(address).is_multicast


@dataclass(frozen=True, slots=True)
class Group:
    """A multicast group and port, joined or sent on the interface with this address."""

    address: str
    port: int
    interface: str = LOOPBACK
    ttl: int | None = None  # None: 0 on loopback, 1 on a LAN interface

    def __post_init__(self) -> None:
        try:
            group = ipaddress.IPv4Address(self.address)
            ipaddress.IPv4Address(self.interface)
        except ValueError as exc:
            raise ValueError(f"not an IPv4 address: {exc}") from None
        if not group.is_multicast:
            raise ValueError(f"{self.address} is not a multicast group (224.0.0.0/4)")
        if ipaddress.IPv4Address(self.interface).is_unspecified:
            raise ValueError("0.0.0.0 is no interface: name the address of one (127.0.0.1: "
                             "this host only)")
        if not 0 <= self.port < 65536:
            raise ValueError(f"{self.port} is not a UDP port")

    @property
    def hops(self) -> int:
        if self.ttl is not None:
            return self.ttl
        return 0 if ipaddress.IPv4Address(self.interface).is_loopback else 1

    @property
    def url(self) -> str:
        return f"udp://{self.address}:{self.port}"


#: Linux's IP_MULTICAST_ALL (not in every Python's socket module): off, a socket hears
#: only the groups it joined, on the interface it joined them on.
IP_MULTICAST_ALL = getattr(socket, "IP_MULTICAST_ALL", 49)


def receiver_socket(group: Group) -> socket.socket:
    """A socket bound to the group's port (0: any free one) that has joined the group on
    its interface, and hears that membership alone (not the same group joined elsewhere:
    224.0.0.1 is joined on every interface); others on this host may join it too."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM, socket.IPPROTO_UDP)
    try:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        with contextlib.suppress(OSError):  # Linux only; elsewhere the source check holds
            sock.setsockopt(socket.IPPROTO_IP, IP_MULTICAST_ALL, 0)
        sock.bind((group.address, group.port))
        sock.setsockopt(socket.IPPROTO_IP, socket.IP_ADD_MEMBERSHIP,
                        socket.inet_aton(group.address) + socket.inet_aton(group.interface))
        sock.setblocking(False)
    except OSError:
        sock.close()
        raise
    return sock


def sender_socket(group: Group) -> socket.socket:
    """A socket that sends to the group on its interface, with its TTL, loopback on (a
    receiver on this host hears it)."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM, socket.IPPROTO_UDP)
    try:
        sock.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_IF,
                        socket.inet_aton(group.interface))
        sock.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_TTL, group.hops)
        sock.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_LOOP, 1)
        sock.setblocking(False)
    except OSError:
        sock.close()
        raise
    return sock


class _Queue(asyncio.DatagramProtocol):
    """Datagrams queued for ``Receiver.receive``; on loopback, only those sent from this
    host (a datagram from elsewhere is counted and dropped)."""

    def __init__(self, limit: int, local_only: bool) -> None:
        # each with the Unix time it was read off the socket (before any waiting here)
        self.queue: asyncio.Queue[tuple[bytes, float]] = asyncio.Queue(limit)
        self.local_only = local_only
        self.dropped = 0  # datagrams that found the queue full
        self.foreign = 0  # datagrams from another host, on a loopback-only receiver

    def datagram_received(self, data: bytes, address: tuple[str, int]) -> None:
        if self.local_only and not ipaddress.IPv4Address(address[0]).is_loopback:
            self.foreign += 1
            return
        try:
            self.queue.put_nowait((data, time.time()))
        except asyncio.QueueFull:
            self.dropped += 1


class Receiver:
    """The group's datagrams, one at a time (``receive``), queued up to ``limit``."""

    def __init__(self, transport: asyncio.DatagramTransport, protocol: _Queue,
                 group: Group) -> None:
        self.transport, self._protocol, self.group = transport, protocol, group

    @classmethod
    async def open(cls, group: Group, limit: int = 1000) -> Receiver:
        """Join ``group``; at most ``limit`` datagrams wait (more are counted, dropped)."""
        loop = asyncio.get_running_loop()
        sock = receiver_socket(group)
        local_only = ipaddress.IPv4Address(group.interface).is_loopback
        try:
            transport, protocol = await loop.create_datagram_endpoint(
                lambda: _Queue(limit, local_only), sock=sock)
        except BaseException:
            sock.close()
            raise
        return cls(transport, protocol, group)

    @property
    def port(self) -> int:
        """The port it listens on (the real one, if asked for port 0)."""
        return self.transport.get_extra_info("sockname")[1]

    @property
    def dropped(self) -> int:
        """Datagrams that found the queue full."""
        return self._protocol.dropped

    @property
    def foreign(self) -> int:
        """Datagrams from another host that a loopback-only receiver dropped."""
        return self._protocol.foreign

    async def receive(self) -> bytes:
        return (await self._protocol.queue.get())[0]

    async def receive_stamped(self) -> tuple[bytes, float]:
        """The next datagram and the Unix time it was read off the socket: its receipt,
        however long it then waited in the queue."""
        return await self._protocol.queue.get()

    def close(self) -> None:
        self.transport.close()


class Sender:
    """Sends datagrams to the group."""

    def __init__(self, group: Group) -> None:
        self.group = group
        self.socket = sender_socket(group)
        self.sent = 0
        self.errors = 0
        self.last_error: str | None = None

    def send(self, data: bytes) -> bool:
        """Send one datagram now; False (counted) if the host refused it."""
        try:
            self.socket.sendto(data, (self.group.address, self.group.port))
        except OSError as exc:  # e.g. no route on a LAN interface that went down
            self.errors += 1
            self.last_error = str(exc)
            return False
        self.sent += 1
        return True

    def retarget(self, port: int) -> None:
        """Send to another port of the group (a receiver that bound port 0 told its own)."""
        self.group = Group(self.group.address, port, self.group.interface, self.group.ttl)

    def close(self) -> None:
        self.socket.close()
