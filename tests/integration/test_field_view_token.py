"""The field view asking for its token, on loopback (``[ui] require_token``: the tests stay
on 127.0.0.1) in front of the whole system in one process: a wrong token is refused (403)
on the page's address and on its WebSocket, a page without a token is shown the field but
its swap is refused, and only the swap sent with the token reaches the estimator (the
recording holds that one request alone)."""

import asyncio
import json
import signal

import aiohttp
import pytest
from page_socket import next_message

from mi20.estimator.settings import EstimatorConfig
from mi20.services.system.all_in_one import run_all_in_one
from mi20.services.system.config import SimServiceConfig, SystemConfig, UiConfig
from mi20.services.system.replay import read_log, replay
from mi20.team.decision import DecisionConfig

WRONG = "wrong-token-0123456789"


@pytest.mark.asyncio
@pytest.mark.timeout(180)
async def test_commands_without_the_token_or_with_a_wrong_one_never_reach_the_estimator(
        tmp_path):
    system = SystemConfig(decision=DecisionConfig(policy="hold"),
                          sim=SimServiceConfig(opponents=0, ball=False),
                          ui=UiConfig(require_token=True))
    announced: asyncio.Future = asyncio.get_running_loop().create_future()

    async def page() -> dict:
        url, _, token = (await announced).partition("?token=")
        assert url.startswith("http://127.0.0.1:") and len(token) == 43
        seen = {}
        async with aiohttp.ClientSession() as session:
            async with session.get(url, params={"token": WRONG}) as wrong_page:
                seen["page"] = wrong_page.status, await wrong_page.text()
            async with session.ws_connect(url + "ws") as ws:  # no token: the field, read-only
                seen["field"] = await next_message(ws, "field", 60.0)
                seen["frame"] = await next_message(ws, "frame", 60.0)
                await ws.send_str(json.dumps({"type": "swap", "ids": [1, 2]}))
                seen["refused"] = await next_message(ws, "answer", 30.0)
            try:
                await session.ws_connect(url + "ws", params={"token": WRONG})
            except aiohttp.WSServerHandshakeError as exc:
                seen["wrong"] = exc.status
            async with session.ws_connect(url + "ws", params={"token": token}) as ws:
                assert (await next_message(ws, "field", 30.0))["control"] is True
                await ws.send_str(json.dumps({"type": "swap", "ids": [1, 2]}))
                seen["swapped"] = await next_message(ws, "answer", 30.0)
        return seen

    async def then_stop() -> dict:
        try:
            return await page()
        finally:
            signal.raise_signal(signal.SIGINT)  # as Ctrl-C: the run ends, its log closed
    watching = asyncio.create_task(then_stop())
    log = tmp_path / "run.log"
    await run_all_in_one(EstimatorConfig(), 120.0, system=system, record=log,
                         ui=("127.0.0.1", 0), announce=announced.set_result)
    seen = await asyncio.wait_for(watching, 10.0)
    status, text = seen["page"]
    assert status == 403 and "the token in this address is wrong" in text
    assert seen["field"]["control"] is False
    assert seen["field"]["read_only"].startswith("read-only: this page was opened without")
    assert sorted(r["id"] for r in seen["frame"]["own"]) == [1, 2, 3, 4]  # it sees the field
    assert not seen["refused"]["ok"], seen["refused"]
    assert seen["refused"]["detail"].startswith("refused: read-only"), seen["refused"]
    assert seen["wrong"] == 403
    assert seen["swapped"]["ok"], seen["swapped"]
    assert seen["swapped"]["detail"].startswith("swapped robots 1 and 2"), seen["swapped"]
    result = replay(read_log(log), keep=False)
    assert result.all_identical and result.controls == 1  # the token's swap alone
