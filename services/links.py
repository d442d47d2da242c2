"""Links between the mi20 modules: msgpack messages over ZeroMQ publish/subscribe.

A link is chosen by URL: ``tcp://host:port`` between processes, ``inproc://name`` inside
the all-in-one process; the code is the same. ZeroMQ does the framing, reconnection (with
backoff), heartbeats (a dead peer is noticed within half a second), high-water marks and
the size limit, and across a LAN encryption and authentication (CURVE, ``secure``); a
subscriber keeps only the latest message (``ZMQ_CONFLATE``), so a slow one
never builds a queue. A well-framed message whose content fails the checks is dropped,
logged and counted, and the link goes on.
"""

from __future__ import annotations

import logging
import weakref
from collections.abc import Callable
from dataclasses import dataclass

import zmq
import zmq.asyncio

from mi20.log_rate import worth_logging
from mi20.protocol.messages import MAX_MESSAGE, Error, Message, ProtocolError, decode, encode
from mi20.services.security import Keyring

log = logging.getLogger(__name__)

#: How a link's warning of a message it dropped begins (``mi20 fuzz`` holds them back).
REJECTION = "dropped a bad message"


@dataclass(frozen=True, slots=True)
class LinkOptions:
    """Socket settings shared by both ends (milliseconds, bytes, messages). A peer that
    stops answering is dropped at most ``heartbeat_interval + heartbeat_timeout`` after it
    last sent anything: 0.4 s, inside the half second the system promises."""

    heartbeat_interval: int = 100
    heartbeat_timeout: int = 300
    reconnect_interval: int = 50
    reconnect_interval_max: int = 1000
    max_message: int = MAX_MESSAGE
    high_water_mark: int = 10
    conflate: bool = True


#: A link that carries every message: a deep queue (1,000 messages, seconds of frames), so
#: that a stall of the receiver is caught up. It must not fill: libzmq 4.3.5 can abort
#: when a TCP subscriber's full queue meets a heartbeat or its timeout (``_common``).
QUEUED = LinkOptions(conflate=False, high_water_mark=1000)


def _common(sock: zmq.Socket, options: LinkOptions, heartbeats: bool) -> None:
    """Settings of both ends. Heartbeats (a ping every interval, a peer silent past the
    timeout dropped) on every publisher and on every subscriber that keeps only the latest
    message. A subscriber that queues every message pings no one: libzmq 4.3.5 aborts when
    a pinging subscriber's queue fills (``Assertion failed: _input_stopped``,
    stream_engine_base.cpp:396, found by mi20 soak and reproduced with two plain sockets),
    and a full queue whose publisher's TTL runs out aborts it too (``!_io_error``, line
    310). Such links use ``QUEUED``, a queue deep enough not to fill, and the estimator's
    vision link over TCP keeps only the latest frame."""
    sock.setsockopt(zmq.LINGER, 0)
    if heartbeats:
        sock.setsockopt(zmq.HEARTBEAT_IVL, options.heartbeat_interval)
        sock.setsockopt(zmq.HEARTBEAT_TIMEOUT, options.heartbeat_timeout)
        # how long the peer may go without hearing from us (ZeroMQ counts it in tenths of
        # a second; a ping goes out every interval, so one late ping is no reason to drop us)
        sock.setsockopt(zmq.HEARTBEAT_TTL,
                        options.heartbeat_interval + options.heartbeat_timeout)
    sock.setsockopt(zmq.RECONNECT_IVL, options.reconnect_interval)
    sock.setsockopt(zmq.RECONNECT_IVL_MAX, options.reconnect_interval_max)


#: The keys of each secured context (``secure``): every tcp:// link made with it uses CURVE.
_KEYRINGS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def secure(context: zmq.Context, keyring: Keyring) -> None:
    """Every tcp:// link made with ``context`` from now on is encrypted and authenticated
    with ``keyring`` (the context also needs an authenticator if it binds any)."""
    _KEYRINGS[context] = keyring


def _attach(sock: zmq.Socket, context: zmq.Context, url: str, bind: bool) -> None:
    keyring = _KEYRINGS.get(context)
    if keyring is not None:
        keyring.apply(sock, url, bind)
    if bind:
        sock.bind(url)
    else:
        sock.connect(url)


class _Link:
    """What both ends share: the socket, where it is attached, and closing it."""

    socket: zmq.Socket
    context: zmq.Context

    def connect(self, url: str) -> None:
        """Connect to a peer at ``url``: a link made with no URL is attached here, once its
        peer's address is known (a peer bound to port 0 says which port it got)."""
        _attach(self.socket, self.context, url, bind=False)

    @property
    def endpoint(self) -> str:
        """The address last bound or connected (``tcp://127.0.0.1:0`` bound becomes a real
        port)."""
        return self.socket.getsockopt_string(zmq.LAST_ENDPOINT)

    def close(self) -> None:
        self.socket.close(linger=0)


class Publisher(_Link):
    """Sends messages to whoever subscribes; binds (or connects) to ``url``, or, with
    ``url`` None, is connected later (``connect``)."""

    def __init__(self, context: zmq.asyncio.Context, url: str | None, bind: bool = True,
                 options: LinkOptions | None = None) -> None:
        self.options = options or LinkOptions()
        self.socket = context.socket(zmq.PUB)
        _common(self.socket, self.options, heartbeats=True)
        self.socket.setsockopt(zmq.SNDHWM, self.options.high_water_mark)
        if self.options.conflate:  # the newest message replaces one not yet sent
            self.socket.setsockopt(zmq.CONFLATE, 1)
        self.context = context
        if url is not None:
            _attach(self.socket, context, url, bind)
        self.sent = 0

    async def send(self, message: Message) -> None:
        await self.socket.send(encode(message), copy=False)
        self.sent += 1

    async def send_raw(self, data: bytes) -> None:
        """Send bytes as they are (for tests of a misbehaving peer)."""
        await self.socket.send(data, copy=False)


class Subscriber(_Link):
    """Receives messages from a publisher; keeps only the latest unless told otherwise.
    Connects (or binds) to ``url``, or, with ``url`` None, is connected later.

    ``received`` counts messages handed out, ``rejected`` those that failed the checks,
    ``last_error`` says why the latest one failed.
    """

    def __init__(self, context: zmq.asyncio.Context, url: str | None, bind: bool = False,
                 options: LinkOptions | None = None) -> None:
        self.options = options or LinkOptions()
        self.socket = context.socket(zmq.SUB)
        _common(self.socket, self.options, heartbeats=self.options.conflate)
        self.socket.setsockopt(zmq.MAXMSGSIZE, self.options.max_message)
        self.socket.setsockopt(zmq.RCVHWM, self.options.high_water_mark)
        if self.options.conflate:
            self.socket.setsockopt(zmq.CONFLATE, 1)
        self.socket.setsockopt(zmq.SUBSCRIBE, b"")
        self.context = context
        if url is not None:
            _attach(self.socket, context, url, bind)
        self.received = 0
        self.rejected = 0
        self.last_error: str | None = None

    async def receive(self) -> Message:
        """The next message that passes the checks; bad ones are logged and counted."""
        while True:
            data = await self.socket.recv(copy=True)
            try:
                message = decode(data)
            except ProtocolError as exc:
                self.rejected += 1
                self.last_error = str(exc)
                if worth_logging(self.rejected):
                    log.warning(f"{REJECTION} (%d so far): %s", self.rejected, exc)
                continue
            self.received += 1
            return message


class Responder(_Link):
    """Answers requests one by one (ZeroMQ REP), bound at ``url``: the estimator's control
    link. A request that fails the checks is answered with an ``error`` message naming
    the field, and counted."""

    def __init__(self, context: zmq.asyncio.Context, url: str | None,
                 options: LinkOptions | None = None) -> None:
        self.options = options or LinkOptions()
        self.socket = context.socket(zmq.REP)
        self.socket.setsockopt(zmq.LINGER, 0)
        self.socket.setsockopt(zmq.MAXMSGSIZE, self.options.max_message)
        self.context = context
        if url is not None:
            _attach(self.socket, context, url, bind=True)
        self.answered = 0
        self.rejected = 0

    async def serve(self, answer: Callable[[Message], Message]) -> None:
        """Answer every request with ``answer(request)``, forever. A request of several
        frames, one that fails the checks, or one ``answer`` fails on, is answered with an
        ``error`` and counted: REP must answer every request, and the link goes on."""
        while True:
            parts = await self.socket.recv_multipart(copy=True)
            try:
                if len(parts) != 1:
                    raise ProtocolError("", f"a request is one message, not {len(parts)} "
                                            "frames")
                reply = answer(decode(parts[0]))
            except ProtocolError as exc:
                self.rejected += 1
                reply = Error("bad-request", str(exc))
            except Exception as exc:  # a bug answering must not close the link
                self.rejected += 1
                log.exception("a control request failed")
                reply = Error("failed", f"{type(exc).__name__}: {exc}")
            await self.socket.send(encode(reply), copy=False)
            self.answered += 1


async def request(context: zmq.asyncio.Context, url: str, message: Message,
                  timeout: float) -> Message:
    """Send one request to a ``Responder`` at ``url`` and return its answer (TimeoutError
    if none comes within ``timeout`` seconds; ProtocolError if the answer is not one)."""
    sock = context.socket(zmq.REQ)
    try:
        sock.setsockopt(zmq.LINGER, 0)
        _attach(sock, context, url, bind=False)
        await sock.send(encode(message))
        if not await sock.poll(int(timeout * 1000)):
            raise TimeoutError(f"no answer from {url} within {timeout:g} s")
        return decode(await sock.recv(copy=True))
    finally:
        sock.close(linger=0)
