"""The field view's web server (aiohttp): the page and its script, and one WebSocket per
page that is sent the field once, then the latest frame at up to 60 a second, and that
carries the page's requests to the feed. A bad request is answered, counted and logged; it
never closes the page's socket. Where the view has a token (``access``), a page steers only
with it (``?token=`` once, then a cookie); without, it is read-only."""

from __future__ import annotations

import asyncio
import contextlib
import errno
import ipaddress
import json
import logging
from pathlib import Path
from urllib.parse import urlsplit

from aiohttp import WSMsgType, web

from mi20.estimator.settings import EstimatorConfig
from mi20.log_rate import worth_logging
from mi20.services.web.access import Access, Grant
from mi20.services.web.address import ViewAddressError
from mi20.services.web.commands import MAX_REQUEST, BadCommand, parse
from mi20.services.web.feeds import LiveFeed, LogFeed, answer
from mi20.services.web.view import field_message

log = logging.getLogger(__name__)

STATIC = Path(__file__).parent / "static"
#: The most frames a page is sent a second (the camera's rate is at most this).
MAX_RATE = 60.0
#: Seconds a closing view waits for every page to be sent the last frame.
LAST_FRAME_TIMEOUT = 1.0


#: Host names a browser may use for the page besides IP literals (which no other site's
#: name can be rebound to): this PC's own.
LOCAL_NAMES = frozenset({"localhost", "localhost.localdomain"})


def foreign(request: web.Request, listening: str) -> str | None:
    """Why a WebSocket request must be refused, or None: a page of another site (its
    ``Origin`` not this server), or a host name that is not this server's (another site's
    name rebound to this address: DNS rebinding). Clients other than browsers send no
    ``Origin`` and are let in."""
    host = request.host or ""
    name = urlsplit(f"//{host}").hostname or ""
    if not (_literal(name) or name in LOCAL_NAMES or name == listening.strip("[]")):
        return f"the page's host {host!r} is not this server's name"
    origin = request.headers.get("Origin")
    if origin is not None and urlsplit(origin).netloc != host:
        return f"a page from {origin} may not steer this field"
    return None


#: Why a page without the token may not steer: shown on its banner and in each refusal.
READ_ONLY = {
    Grant.NONE: "read-only: this page was opened without the field view's token (open the "
                "address with ?token= that mi20 printed at start)",
    Grant.WRONG: "read-only: this browser's token is not this field view's (was it "
                 "restarted?): open the address with ?token= that mi20 printed at start",
}
WRONG_TOKEN_PAGE = """<!doctype html><meta charset="utf-8"><title>mi20: wrong token</title>
<p>mi20 field view: the token in this address is wrong. Open the address with
<code>?token=</code> that mi20 printed at start, or <a href="/">the field without a token,
read-only</a>.</p>
"""


def presented(request: web.Request, cookie: str) -> tuple[str | None, str]:
    """The token a request gives and how: ``?token=``, an ``Authorization: token T`` (or
    ``Bearer T``) header, or the page's cookie; (None, "") for none."""
    if "token" in request.query:
        return request.query["token"], "address"
    scheme, _, value = request.headers.get("Authorization", "").partition(" ")
    if scheme.lower() in ("token", "bearer") and value.strip():
        return value.strip(), "header"
    if cookie in request.cookies:
        return request.cookies[cookie], "cookie"
    return None, ""


def _literal(name: str) -> bool:
    try:
        ipaddress.ip_address(name)
    except ValueError:
        return False
    return True


class FieldViewServer:
    """Serves the page for ``feed`` on ``host``:``port`` (0: any free port); ``access``:
    the token a page needs to steer (default: none, anyone steers)."""

    def __init__(self, feed: LiveFeed | LogFeed, config: EstimatorConfig,
                 host: str = "127.0.0.1", port: int = 8020, control: bool = True,
                 access: Access | None = None) -> None:
        self.feed = feed
        self.host, self.port = host, port
        self.access = access or Access()
        self.field = field_message(config, feed.mode, control and feed.mode == "live",
                                   len(getattr(feed, "frames", ())))
        self.pages = 0  # pages connected now
        self.refused = 0  # requests that were not commands, and sockets refused
        self.wrong_tokens = 0  # pages and sockets that gave a wrong token
        self.failed = 0  # frames that could not be built
        self.runner: web.AppRunner | None = None
        self._feeding: asyncio.Task | None = None
        self._sockets: set[web.WebSocketResponse] = set()
        self._shown: dict[web.WebSocketResponse, int] = {}  # the version each page has
        self._pushed = asyncio.Condition()  # notified as a page is sent a frame

    def app(self) -> web.Application:
        app = web.Application()
        app.router.add_get("/", self._index)
        app.router.add_get("/ws", self._socket)
        app.router.add_static("/static/", STATIC)
        return app

    async def start(self) -> str:
        """Listen, and start following the feed; the page's URL (ViewAddressError if the
        address cannot be had)."""
        self.runner = web.AppRunner(self.app(), access_log=None, handle_signals=False)
        await self.runner.setup()
        site = web.TCPSite(self.runner, self.host, self.port)
        try:
            await site.start()
        except OSError as exc:
            await self.runner.cleanup()
            self.runner = None
            why = ("is in use: is another mi20 ui or field view running?"
                   if exc.errno == errno.EADDRINUSE else f"cannot be listened on: {exc}")
            raise ViewAddressError(f"the field view's address {self.host}:{self.port} "
                                   f"{why}") from None
        port = site._server.sockets[0].getsockname()[1]  # the real one, for port 0
        self.port = port
        self._feeding = asyncio.create_task(self.feed.run())
        return self.url

    @property
    def url(self) -> str:
        """The page's address (never with the token)."""
        host = f"[{self.host}]" if ":" in self.host else self.host
        return f"http://{host}:{self.port}/"

    @property
    def announced(self) -> str:
        """The address for the one start line: with the token, where it was made at start."""
        return self.access.announced(self.url)

    @property
    def cookie(self) -> str:
        """The cookie that holds a page's token (by port: cookies are not kept apart by
        port, and two views may share a host)."""
        return f"mi20-token-{self.port}"

    async def close(self) -> None:
        """Show every page the feed's last frame (a summary's counts, beside one), then
        close."""
        with contextlib.suppress(TimeoutError):
            await asyncio.wait_for(self._last_frame_shown(), LAST_FRAME_TIMEOUT)
        if self._feeding is not None:
            self._feeding.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await self._feeding
            if not self._feeding.cancelled() and self._feeding.exception() is not None:
                log.error("the field view's feed failed: %s", self._feeding.exception())
        for ws in list(self._sockets):
            await ws.close()
        if self.runner is not None:
            await self.runner.cleanup()
        self.feed.close()

    async def _last_frame_shown(self) -> None:
        """Until every page open has been sent the feed's latest frame."""
        if self._feeding is None or self._feeding.done():
            return
        catch_up = getattr(self.feed, "catch_up", None)
        if catch_up is not None:
            await catch_up()
        async with self._pushed:
            await self._pushed.wait_for(lambda: all(
                self._shown.get(ws) == self.feed.version for ws in self._sockets
                if not ws.closed and ws in self._shown))

    async def _index(self, request: web.Request) -> web.StreamResponse:
        """The page; given ``?token=``, the right one is kept in a cookie and the page
        reloaded without it (out of the address bar, the history and a shared screen), a
        wrong one refused (403) with what to do."""
        if "token" not in request.query or self.access.open:
            return web.FileResponse(STATIC / "index.html")
        grant = self.access.check(request.query["token"])
        if grant is Grant.NONE:  # an empty ?token=
            return web.FileResponse(STATIC / "index.html")
        if grant is Grant.WRONG:
            self._wrong_token("a page's address")
            return web.Response(status=403, text=WRONG_TOKEN_PAGE, content_type="text/html")
        page = web.HTTPSeeOther("/")
        page.set_cookie(self.cookie, self.access.token, path="/", httponly=True,
                        samesite="Strict")
        raise page

    def _wrong_token(self, where: str) -> None:
        self.wrong_tokens += 1
        if worth_logging(self.wrong_tokens):  # (never the token itself)
            log.warning("field view: a wrong token refused in %s (%d so far)", where,
                        self.wrong_tokens)

    def _grant(self, request: web.Request) -> Grant | None:
        """What a socket's request may do (None: refuse it, a wrong token given outright;
        a wrong cookie, left from an earlier start, gives a read-only page that says so)."""
        given, how = presented(request, self.cookie)
        grant = self.access.check(given)
        if grant is Grant.WRONG:
            self._wrong_token(f"a WebSocket's {how}")
            if how != "cookie":
                return None
        return grant

    async def _socket(self, request: web.Request) -> web.StreamResponse:
        refusal = foreign(request, self.host)
        if refusal is not None:  # another site's page, or a name rebound to this host
            self.refused += 1
            log.warning("field view: a WebSocket refused: %s", refusal)
            raise web.HTTPForbidden(text=f"mi20 field view: {refusal}\n")
        grant = self._grant(request)
        if grant is None:
            self.refused += 1
            raise web.HTTPForbidden(text="mi20 field view: wrong token: give the one mi20 "
                                         "printed at start\n")
        read_only = READ_ONLY.get(grant)
        ws = web.WebSocketResponse(heartbeat=5.0, max_msg_size=MAX_REQUEST)
        await ws.prepare(request)
        self._sockets.add(ws)
        self.pages += 1
        pushing: asyncio.Task | None = None
        try:
            await ws.send_str(json.dumps({**self.field, "read_only": read_only,
                                          "control": self.field["control"] and not read_only}))
            pushing = asyncio.create_task(self._push(ws))
            async for message in ws:
                if message.type == WSMsgType.TEXT:
                    await ws.send_str(json.dumps(self._refuse(read_only) if read_only
                                                 else await self._answer(message.data)))
                elif message.type == WSMsgType.BINARY:
                    await ws.send_str(json.dumps(self._refuse("a binary message: the page "
                                                              "sends JSON text")))
        except ConnectionError:
            pass  # the page went away mid-send: nothing to tell it
        finally:
            if pushing is not None:
                pushing.cancel()
                with contextlib.suppress(asyncio.CancelledError, ConnectionError):
                    await pushing
            self._sockets.discard(ws)
            self._shown.pop(ws, None)
            self.pages -= 1
        return ws

    async def _answer(self, text: str) -> dict:
        try:
            command = parse(text)
        except BadCommand as exc:
            return self._refuse(str(exc))
        return await self.feed.handle(command)

    def _refuse(self, why: str) -> dict:
        self.refused += 1
        if worth_logging(self.refused):
            log.warning("field view: a page's request refused: %s (%d so far)", why,
                        self.refused)
        return answer(False, f"refused: {why}")

    async def _push(self, ws: web.WebSocketResponse) -> None:
        """The latest frame whenever there is a new one, at most ``MAX_RATE`` a second."""
        loop = asyncio.get_running_loop()
        seen, changed = -1, self.feed.changed
        while not ws.closed:
            async with changed:
                await changed.wait_for(lambda last=seen: self.feed.version != last)
            seen = self.feed.version
            try:
                message = self.feed.latest()
            except Exception:  # a frame that cannot be shown: said, and the next one tried
                self.failed += 1
                if worth_logging(self.failed):
                    log.exception("field view: frame %d could not be built (%d so far)",
                                  seen, self.failed)
                message = None
            if message is not None:
                sent = loop.time()
                await ws.send_str(json.dumps(message))
            async with self._pushed:  # this page is as up to date as the feed can make it
                self._shown[ws] = seen
                self._pushed.notify_all()
            if message is not None:
                # a frame rate cap, not a wait for an event: later frames replace this one
                await asyncio.sleep(max(0.0, 1.0 / MAX_RATE - (loop.time() - sent)))
