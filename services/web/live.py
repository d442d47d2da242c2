"""The field view of a running system, beside whatever else the process does: a feed on
the system's links (CURVE-secured as an observer where the system has keys) and its server,
started together and closed together."""

from __future__ import annotations

import contextlib
from collections.abc import AsyncIterator, Callable

import zmq.asyncio

from mi20.estimator.settings import EstimatorConfig
from mi20.services.latency import StageLatency
from mi20.services.security import OBSERVER, secure_links
from mi20.services.system.config import SystemConfig
from mi20.services.system.observer import Watch
from mi20.services.web.access import Access
from mi20.services.web.feeds import LiveFeed
from mi20.services.web.server import FieldViewServer


@contextlib.asynccontextmanager
async def field_view(system: SystemConfig, estimator: EstimatorConfig, host: str, port: int,
                     context: zmq.asyncio.Context | None = None,
                     stages: Callable[[], dict[str, StageLatency]] | None = None,
                     watch: Watch | None = None) -> AsyncIterator[FieldViewServer]:
    """The field view of ``system`` (its links as they are bound) served on
    ``host``:``port`` while the block runs, asking for a token as ``[ui]`` and
    ``MI20_UI_TOKEN`` say (``Access.configured``); ``context``: the process's own (in-process
    links), else one of its own, secured as the system says; ``watch``: the counts of the
    process's summary, which the page then shows (``LiveFeed``). ViewAddressError if the
    address cannot be listened on."""
    access = Access.configured(host, system.ui.token, system.ui.require_token)
    own = context is None
    context = context or zmq.asyncio.Context()
    authenticator = (secure_links(context, system.security.keys, OBSERVER,
                                  system.links.by_key()) if own else None)
    links = system.links
    feed = LiveFeed(context, links.world, links.truth or None, links.wheels,
                    links.control or None, stages, watch, estimator,
                    vision=links.vision if system.vision.source == "ssl-vision" else None)
    if watch is None:  # its own counts: the score too, on this field
        feed.watch.plays_on(estimator.field.build(), estimator.ball.radius)
    server = FieldViewServer(feed, estimator, host, port, control=bool(links.control),
                             access=access)
    try:
        await server.start()
        yield server
    finally:
        await server.close()
        if authenticator is not None:
            authenticator.stop()
        if own:
            context.destroy(linger=0)
