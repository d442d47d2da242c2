"""The five modules with CURVE keys, as real processes on loopback: peers with the system's
keys see the world state; a subscriber without keys, or with keys of its own, sees nothing."""

import asyncio

import pytest
import zmq
import zmq.asyncio
import zmq.auth
from processes import fastest, start_all, stop_all, watch

from mi20.services.links import Subscriber, secure
from mi20.services.security import OBSERVER, Keyring, create_keys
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
            return state, heard
        finally:
            for link in (truth, world):
                link.close()
            for sock in strangers:
                sock.close()
            trusted_context.destroy(linger=0)
            stranger_context.destroy(linger=0)
            await stop_all(processes)

    state, heard = asyncio.run(scenario())
    assert isinstance(state, WorldState) and len(state.own) == 4
    assert heard == [0, 0]
