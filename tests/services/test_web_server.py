"""The field view's server on loopback: the field first, then frames; a page's requests
carried to the feed (a live estimator's control link, or a log's playback); bad requests
answered and counted while the page's socket stays open; a taken address refused."""

import asyncio
import contextlib
import json
import socket

import aiohttp
import pytest
import zmq.asyncio
from page_socket import next_message

from mi20.estimator.settings import EstimatorConfig
from mi20.geometry import Pose, Velocity
from mi20.protocol.messages import Error, Reidentified, Reidentify
from mi20.services.links import Publisher, Responder
from mi20.services.web.address import ViewAddressError
from mi20.services.web.feeds import LiveFeed, LogFeed
from mi20.services.web.server import FieldViewServer
from mi20.world import RobotState, Visibility, WorldState


def _world(frame, poses):
    return WorldState(frame / 30, frame, tuple(
        RobotState(i, Pose(x, y, 0.0), Velocity(0, 0, 0), Visibility.SEEN, False,
                   Pose(x, y, 0.0), Pose(x, y, 0.0)) for i, (x, y) in poses.items()),
        (), None, 0, t_received=None)


def test_a_log_is_served_and_bad_requests_are_answered_without_closing_the_page():
    frames = [(_world(k, {1: (0.1 * k, 0.0), 2: (-0.5, 0.0)}), None) for k in range(10)]

    async def scenario():
        server = FieldViewServer(LogFeed(frames), EstimatorConfig(), "127.0.0.1", 0)
        url = await server.start()
        try:
            async with aiohttp.ClientSession() as session:
                async with session.get(url) as page:
                    assert page.status == 200 and "<canvas" in await page.text()
                async with session.get(url + "static/field.js") as script:
                    assert script.status == 200
                async with session.ws_connect(url + "ws") as ws:
                    field = await next_message(ws, "field")
                    assert (field["mode"], field["control"], field["frames"]) == \
                        ("log", False, 10)
                    assert (await next_message(ws, "frame"))["index"] == 0
                    await ws.send_str("{not json")
                    assert "refused: not JSON" in (await next_message(ws, "answer"))["detail"]
                    await ws.send_bytes(b"\x00")
                    assert "binary" in (await next_message(ws, "answer"))["detail"]
                    await ws.send_str(json.dumps({"type": "swap", "ids": [1, 2]}))
                    assert "recorded game" in (await next_message(ws, "answer"))["detail"]
                    await ws.send_str(json.dumps({"type": "seek", "index": 7}))
                    assert (await next_message(ws, "answer"))["ok"]
                    frame = await next_message(ws, "frame")
                    assert frame["index"] == 7
                    assert frame["own"][0]["x"] == pytest.approx(0.7)
                    assert server.refused == 2 and server.pages == 1
        finally:
            await server.close()
    asyncio.run(scenario())


def test_a_taken_address_is_refused_by_name():
    holder = socket.socket()
    holder.bind(("127.0.0.1", 0))
    holder.listen()
    port = holder.getsockname()[1]

    async def scenario():
        server = FieldViewServer(LogFeed([(_world(0, {1: (0, 0)}), None)]),
                                 EstimatorConfig(), "127.0.0.1", port)
        with pytest.raises(ViewAddressError, match=f"127.0.0.1:{port} is in use"):
            await server.start()
        await server.close()
    try:
        asyncio.run(scenario())
    finally:
        holder.close()


def test_a_live_feed_shows_world_states_against_the_truth_and_carries_re_identifications():
    async def scenario():
        context = zmq.asyncio.Context()
        world = Publisher(context, "inproc://world")
        truth = Publisher(context, "inproc://truth")
        control = Responder(context, "inproc://control")
        asked = []

        def answer(message):
            asked.append(message)
            if message.swap == (1, 9):
                return Error("unknown-robot", "robot 9 is not tracked")
            return Reidentified(41, "swapped robots 1 and 2")
        serving = asyncio.create_task(control.serve(answer))
        feed = LiveFeed(context, "inproc://world", "inproc://truth", None, "inproc://control")
        server = FieldViewServer(feed, EstimatorConfig(), "127.0.0.1", 0)
        url = await server.start()
        try:
            async with aiohttp.ClientSession() as session, session.ws_connect(url + "ws") as ws:
                assert (await next_message(ws, "field"))["control"] is True
                true = {1: (-0.5, 0.0), 2: (0.5, 0.0)}
                for k in range(200):  # until the feed has judged a frame swapped
                    await truth.send(_world(k, true))
                    await world.send(_world(k, {1: (0.5, 0.0), 2: (-0.5, 0.0)}))
                    version = feed.version
                    with contextlib.suppress(TimeoutError):  # (the first may go unheard)
                        async with feed.changed:
                            await asyncio.wait_for(feed.changed.wait_for(
                                lambda v=version: feed.version != v), 0.5)
                    if feed.watch.swaps.swaps:
                        break
                frame = await next_message(ws, "frame")
                while frame["truth"] is None:
                    frame = await next_message(ws, "frame")
                assert frame["figures"]["swaps"] == 2
                assert all(r["swapped"] for r in frame["own"])
                await ws.send_str(json.dumps({"type": "swap", "ids": [1, 2]}))
                reply = await next_message(ws, "answer")
                assert reply == {"type": "answer", "ok": True,
                                 "detail": "swapped robots 1 and 2 (as of frame 41)"}
                await ws.send_str(json.dumps({"type": "swap", "ids": [1, 9]}))
                reply = await next_message(ws, "answer")
                assert not reply["ok"] and "robot 9 is not tracked" in reply["detail"]
                await ws.send_str(json.dumps({"type": "reidentify"}))
                await next_message(ws, "answer")
                assert asked == [Reidentify(swap=(1, 2)), Reidentify(swap=(1, 9)),
                                 Reidentify(by_rule=True)]
        finally:
            await server.close()
            serving.cancel()
            for link in (world, truth, control):
                link.close()
            context.destroy(linger=0)
    asyncio.run(scenario())


def test_a_page_fed_a_summarys_counts_is_shown_the_last_of_them_before_the_view_closes():
    """Beside a summary (mi20 run, mi20 launch) the page shows the summary's own counts;
    world states taken just before the end are still on the page when the view closes,
    so the page's last figures are the summary's."""
    from mi20.services.system.observer import Watch

    async def scenario():
        context = zmq.asyncio.Context()
        watch = Watch()
        feed = LiveFeed(context, "inproc://world", watch=watch)
        assert "world" not in feed.links  # the counts are fed: nothing is counted twice
        server = FieldViewServer(feed, EstimatorConfig(), "127.0.0.1", 0)
        url = await server.start()
        frames: list[dict] = []
        try:
            async with aiohttp.ClientSession() as session, session.ws_connect(url + "ws") as ws:
                await next_message(ws, "field")
                watch.take_world(_world(1, {1: (0.0, 0.0)}))
                assert (await next_message(ws, "frame"))["figures"]["frames"] == 1
                for k in range(2, 6):  # the last world states, with no pause for the page
                    watch.take_world(_world(k, {1: (0.1 * k, 0.0)}))
                await server.close()
                async for message in ws:
                    if message.type == aiohttp.WSMsgType.TEXT:
                        frames.append(json.loads(message.data))
        finally:
            await server.close()
            context.destroy(linger=0)
        assert frames and frames[-1]["figures"]["frames"] == 5
        assert frames[-1]["frame_number"] == 5
    asyncio.run(scenario())


@pytest.mark.parametrize(("headers", "allowed"), [
    ({}, True),  # not a browser: no Origin
    ({"Origin": "http://{host}"}, True),  # the page itself
    ({"Origin": "http://evil.example"}, False),  # another site's page
    ({"Host": "evil.example:{port}", "Origin": "http://evil.example:{port}"}, False),  # rebound
    ({"Host": "localhost:{port}", "Origin": "http://localhost:{port}"}, True),
])
def test_another_site_s_page_may_not_open_the_socket(headers, allowed):
    async def scenario():
        server = FieldViewServer(LogFeed([(_world(0, {1: (0, 0)}), None)]),
                                 EstimatorConfig(), "127.0.0.1", 0)
        url = await server.start()
        host = url.removeprefix("http://").rstrip("/")
        filled = {k: v.format(host=host, port=server.port) for k, v in headers.items()}
        try:
            async with aiohttp.ClientSession() as session:
                if allowed:
                    async with session.ws_connect(url + "ws", headers=filled) as ws:
                        assert (await next_message(ws, "field"))["mode"] == "log"
                else:
                    with pytest.raises(aiohttp.WSServerHandshakeError) as refused:
                        await session.ws_connect(url + "ws", headers=filled)
                    assert refused.value.status == 403 and server.refused == 1
        finally:
            await server.close()
    asyncio.run(scenario())


def test_a_request_nested_too_deep_is_refused_and_the_page_stays():
    async def scenario():
        server = FieldViewServer(LogFeed([(_world(k, {1: (0, 0)}), None) for k in range(3)]),
                                 EstimatorConfig(), "127.0.0.1", 0)
        url = await server.start()
        try:
            async with aiohttp.ClientSession() as session, \
                    session.ws_connect(url + "ws") as ws:
                await ws.send_str("[" * 3000)
                assert "nested too deep" in (await next_message(ws, "answer"))["detail"]
                await ws.send_str(json.dumps({"type": "seek", "index": 2}))
                assert (await next_message(ws, "answer"))["ok"]
        finally:
            await server.close()
    asyncio.run(scenario())
