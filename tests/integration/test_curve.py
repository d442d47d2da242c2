"""The five modules with CURVE keys, as real processes on loopback: peers with the system's
keys see the world state; a subscriber without keys, or with keys of its own, sees nothing;
the field view, with the observer's keys, sees the field and swaps ids."""

import asyncio
import json

import aiohttp
import pytest
import zmq
import zmq.asyncio
import zmq.auth
from page_socket import next_message
from processes import fastest, start_all, stop_all, watch

from mi20.estimator.settings import EstimatorConfig
from mi20.services.links import Subscriber, secure
from mi20.services.security import OBSERVER, Keyring, create_keys
from mi20.services.web.live import field_view
from mi20.world import WorldState


def _stranger(context, url, keys=None, server=None):
    """A plain SUB socket on ``url``: without CURVE, or with a key pair not in the folder."""
    sock = context.socket(zmq.SUB)
    sock.setsockopt(zmq.LINGER, 0)
    sock.setsockopt(zmq.SUBSCRIBE, b"")
    if keys is not None:
        sock.curve_publickey, sock.curve_secretkey = keys
        sock.curve_serverkey = server
    sock.connect(url)
    return sock


@pytest.mark.timeout(120)
def test_only_peers_holding_the_system_s_keys_are_let_in(system_file, tmp_path):
    create_keys(tmp_path / "keys")
    system_file.write_text(system_file.read_text() + '\n[security]\nkeys = "keys"\n'
                           + '[decision]\npolicy = "circle"\nspeed = 1.0\n')
    estimator_key = zmq.auth.load_certificate(tmp_path / "keys" / "estimator.key")[0]

    async def scenario():
        processes, system = await start_all(system_file)  # each told where its peers bound
        trusted_context, stranger_context = zmq.asyncio.Context(), zmq.asyncio.Context()
        secure(trusted_context, Keyring.load(tmp_path / "keys", OBSERVER,
                                             system.links.by_key()))
        truth = Subscriber(trusted_context, system.links.truth)
        world = Subscriber(trusted_context, system.links.world)
        strangers = [_stranger(stranger_context, system.links.world),
                     _stranger(stranger_context, system.links.world, zmq.curve_keypair(),
                               estimator_key)]
        try:
            await watch(truth, lambda t: fastest(t) > 0.9, 60.0)  # the modules linked up
            state = await asyncio.wait_for(world.receive(), 5.0)
            # a second of world states went by; neither stranger got one of them
            heard = [await s.poll(1000) for s in strangers]
            # the field view holds the observer's keys: it sees and steers
            async with field_view(system, EstimatorConfig(), "127.0.0.1", 0) as view, \
                    aiohttp.ClientSession() as session, \
                    session.ws_connect(view.url + "ws") as ws:
                # the truth link may connect after the world link: the first frames
                # can come before their truth
                frame = await next_message(ws, "frame", 30.0,
                                           where=lambda f: f["truth"] is not None)
                await ws.send_str(json.dumps({"type": "swap", "ids": [1, 2]}))
                answer = await next_message(ws, "answer", 30.0)
            return state, heard, frame, answer
        finally:
            for link in (truth, world):
                link.close()
            for sock in strangers:
                sock.close()
            trusted_context.destroy(linger=0)
            stranger_context.destroy(linger=0)
            await stop_all(processes)

    state, heard, frame, answer = asyncio.run(scenario())
    assert isinstance(state, WorldState) and len(state.own) == 4
    assert heard == [0, 0]
    assert len(frame["own"]) == 4 and frame["truth"] is not None
    assert answer["ok"] and answer["detail"].startswith("swapped robots 1 and 2"), answer
