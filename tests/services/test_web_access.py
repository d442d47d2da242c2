"""The field view's token: who may steer (hand cases and properties of the check), when a
token is asked for, how one set in the system file or the environment is checked, and the
server on loopback giving a page without the token the field, read-only."""

import asyncio
import json

import aiohttp
import pytest
from hypothesis import given
from hypothesis import strategies as st
from page_socket import next_message

from mi20.checks import InvalidSetting
from mi20.estimator.settings import ConfigError, EstimatorConfig
from mi20.geometry import Pose, Velocity
from mi20.services.system.config import load_system
from mi20.services.web import access as access_module
from mi20.services.web.access import (
    TOKEN_ENV,
    Access,
    Grant,
    env_token,
    is_loopback_host,
    make_token,
    token_problem,
)
from mi20.services.web.feeds import LogFeed
from mi20.services.web.server import FieldViewServer
from mi20.world import RobotState, Visibility, WorldState

TOKEN = "tok-0123456789abcdef"  # 20 characters, of the URL-safe alphabet


def test_the_right_token_steers_a_wrong_one_does_not_and_none_is_read_only():
    access = Access(TOKEN)
    assert access.check(TOKEN) is Grant.STEER
    assert access.check(TOKEN[:-1]) is Grant.WRONG  # one character short
    assert access.check(TOKEN + "x") is Grant.WRONG
    assert access.check(TOKEN.upper()) is Grant.WRONG
    assert access.check("é" * 20) is Grant.WRONG  # not ASCII: refused, no TypeError
    assert access.check(None) is Grant.NONE and access.check("") is Grant.NONE
    assert Access().check(None) is Grant.STEER and Access().check("any") is Grant.STEER


def test_tokens_are_compared_by_hmac_compare_digest(monkeypatch):
    compared = []

    def spy(a, b):
        compared.append((a, b))
        return a == b
    monkeypatch.setattr(access_module.hmac, "compare_digest", spy)
    assert Access(TOKEN).check("wrong-but-long-enough") is Grant.WRONG
    assert compared == [(b"wrong-but-long-enough", TOKEN.encode())]


@given(st.text(min_size=1), st.text(min_size=1))
def test_only_the_token_itself_steers(token, other):
    access = Access(token)
    assert access.check(token) is Grant.STEER
    assert access.check(other) is (Grant.STEER if other == token else Grant.WRONG)


@pytest.mark.parametrize(("host", "loopback"), [
    ("127.0.0.1", True), ("127.1.2.3", True), ("::1", True), ("[::1]", True),
    ("localhost", True), ("0.0.0.0", False), ("::", False), ("192.168.1.20", False),
    ("fieldpc", False), ("10.0.0.1", False)])
def test_loopback_hosts(host, loopback):
    assert is_loopback_host(host) is loopback


def test_a_token_is_asked_for_beyond_loopback_or_when_required_or_set():
    assert Access.decide("127.0.0.1").open and Access.decide("localhost").open
    made = Access.decide("0.0.0.0")
    assert made.made and len(made.token) == 43 and token_problem(made.token) is None
    assert Access.decide("0.0.0.0").token != made.token  # a new one each start
    assert Access.decide("127.0.0.1", required=True).made
    assert Access.decide("127.0.0.1", TOKEN) == Access(TOKEN, made=False)
    assert Access.decide("192.168.1.20", TOKEN) == Access(TOKEN, made=False)


def test_the_environment_sets_the_token_over_the_file_and_is_checked():
    assert Access.configured("0.0.0.0", TOKEN, environ={}).token == TOKEN
    other = "env-token-0123456789"
    assert Access.configured("0.0.0.0", TOKEN, environ={TOKEN_ENV: other}).token == other
    assert Access.configured("127.0.0.1", environ={TOKEN_ENV: other}) == Access(other)
    assert Access.configured("127.0.0.1", environ={TOKEN_ENV: ""}).open  # empty: unset
    with pytest.raises(InvalidSetting) as caught:
        env_token({TOKEN_ENV: "short"})
    assert caught.value.key == "MI20_UI_TOKEN (environment)"
    assert "at least 16 characters" in caught.value.message
    assert "short" not in str(caught.value)  # the token is never repeated


def test_token_problems():
    assert token_problem(make_token()) is None and token_problem(TOKEN) is None
    assert "at least 16" in token_problem("a" * 15)
    assert "letters, digits" in token_problem("a" * 16 + "&x=1")
    assert "letters, digits" in token_problem("a" * 16 + " ")


def test_the_start_line_gives_a_made_token_and_never_a_set_one():
    url = "http://0.0.0.0:8020/"
    made = Access("x" * 43, made=True)
    assert made.announced(url) == "http://0.0.0.0:8020/?token=" + "x" * 43
    assert TOKEN not in Access(TOKEN).announced(url)
    assert "MI20_UI_TOKEN" in Access(TOKEN).announced(url)
    assert Access().announced(url) == url


def test_a_bad_token_in_the_system_file_names_the_file_and_key(tmp_path):
    path = tmp_path / "system.toml"
    path.write_text('[ui]\ntoken = "hunter2"\n')
    with pytest.raises(ConfigError) as caught:
        load_system(path)
    assert str(caught.value).startswith(f"{path}: ui.token: must be")
    assert "at least 16 characters" in str(caught.value) and "hunter2" not in str(caught.value)
    path.write_text(f'[ui]\ntoken = "{TOKEN}"\nrequire_token = true\n')
    system, _ = load_system(path)
    assert (system.ui.token, system.ui.require_token) == (TOKEN, True)


def _world(frame):
    pose = Pose(0.1 * frame, 0.0, 0.0)
    return WorldState(frame / 30, frame, (
        RobotState(1, pose, Velocity(0, 0, 0), Visibility.SEEN, False, pose, pose),),
        (), None, 0, t_received=None)


def test_the_server_steers_with_the_token_only_and_shows_the_field_without():
    feed = LogFeed([(_world(k), None) for k in range(10)])

    async def scenario():
        server = FieldViewServer(feed, EstimatorConfig(), "127.0.0.1", 0,
                                 access=Access(TOKEN, made=True))
        url = await server.start()
        assert server.announced == f"{url}?token={TOKEN}" and TOKEN not in url
        try:  # (a browser keeps cookies from an IP address; aiohttp must be told to)
            async with aiohttp.ClientSession(cookie_jar=aiohttp.CookieJar(unsafe=True)) \
                    as session:
                async with session.get(url + "?token=wrong-token-0123456789") as page:
                    assert page.status == 403 and "token in this address is wrong" in \
                        await page.text()
                    assert server.cookie not in session.cookie_jar.filter_cookies(url)
                async with session.ws_connect(url + "ws") as ws:  # no token: read-only
                    field = await next_message(ws, "field")
                    assert field["read_only"].startswith("read-only: this page was opened "
                                                         "without the field view's token")
                    assert field["control"] is False
                    frame = await next_message(ws, "frame")  # the field, all the same
                    assert frame["own"][0]["id"] == 1
                    await ws.send_str(json.dumps({"type": "seek", "index": 7}))
                    refused = await next_message(ws, "answer")
                    assert not refused["ok"] and refused["detail"].startswith(
                        "refused: read-only")
                assert feed.index == 0  # the seek never reached the feed
                for wrong in ({"params": {"token": "wrong-token-0123456789"}},
                              {"headers": {"Authorization": "token wrong-0123456789"}}):
                    with pytest.raises(aiohttp.WSServerHandshakeError) as caught:
                        await session.ws_connect(url + "ws", **wrong)
                    assert caught.value.status == 403
                async with session.ws_connect(url + "ws", headers={
                        "Authorization": f"token {TOKEN}"}) as ws:
                    assert (await next_message(ws, "field"))["read_only"] is None
                    await ws.send_str(json.dumps({"type": "seek", "index": 7}))
                    assert (await next_message(ws, "answer"))["ok"]
                # the page's address with the token: a cookie, and the page without it
                async with session.get(url + f"?token={TOKEN}",
                                       allow_redirects=False) as login:
                    assert login.status == 303 and login.headers["Location"] == "/"
                    cookie = login.cookies[server.cookie]
                    assert cookie.value == TOKEN and cookie["httponly"]
                    assert cookie["samesite"] == "Strict"
                async with session.ws_connect(url + "ws") as ws:  # a second tab: the cookie
                    assert (await next_message(ws, "field"))["read_only"] is None
            async with aiohttp.ClientSession(cookies={server.cookie: "old-token-0123456789"}
                                             ) as stale, stale.ws_connect(url + "ws") as ws:
                field = await next_message(ws, "field")  # an earlier start's cookie
                assert field["read_only"].startswith("read-only: this browser's token")
            assert server.wrong_tokens == 4
        finally:
            await server.close()
    asyncio.run(scenario())


def test_on_loopback_with_no_token_every_page_steers_as_before():
    async def scenario():
        server = FieldViewServer(LogFeed([(_world(0), None)]), EstimatorConfig(),
                                 "127.0.0.1", 0)
        url = await server.start()
        try:
            assert server.announced == url
            async with aiohttp.ClientSession() as session, \
                    session.ws_connect(url + "ws", params={"token": "anything"}) as ws:
                assert (await next_message(ws, "field"))["read_only"] is None
                await ws.send_str(json.dumps({"type": "seek", "index": 0}))
                assert (await next_message(ws, "answer"))["ok"]
        finally:
            await server.close()
    asyncio.run(scenario())


@pytest.mark.parametrize("command", [["run", "--ui", "127.0.0.1:0", "--duration", "1"],
                                     ["replay", "LOG", "--ui", "127.0.0.1:0"]])
def test_a_bad_token_in_the_environment_stops_a_command_before_it_starts(command, monkeypatch,
                                                                        capsys, tmp_path):
    from mi20.services.cli import main

    log = tmp_path / "empty.log"  # readable: the token is checked before the replay
    log.write_bytes(b"")
    command = [str(log) if word == "LOG" else word for word in command]
    monkeypatch.setenv(TOKEN_ENV, "hunter2")
    assert main(command) == 2
    out = capsys.readouterr().out
    assert f"mi20 {command[0]}: MI20_UI_TOKEN (environment): must be at least 16" in out
    assert "hunter2" not in out and "Summary" not in out
