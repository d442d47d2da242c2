"""Mock-hardware integration: real processes on loopback; kill one and the robots stop,
start it again and they go on."""

import asyncio
import contextlib
import math
import signal

import pytest
import zmq.asyncio
from processes import TARGETS, fastest, start_all, start_module, stop_all, watch

from mi20.services.links import Subscriber
from mi20.services.system.config import load_system

#: The robots circling on a field of their own (no opponents nor ball: nothing else moves).
CIRCLE = '\n[decision]\npolicy = "circle"\nspeed = 1.0\n[sim]\nopponents = 0\nball = false\n'


@contextlib.asynccontextmanager
async def _circling(path):
    """The five modules driving the robots in circles, and the truth link to watch them,
    once every robot is up to speed; everything stopped at the end."""
    path.write_text(path.read_text() + CIRCLE)
    processes, system = await start_all(path)
    context = zmq.asyncio.Context()
    truth = Subscriber(context, system.links.truth)
    try:
        await watch(truth, lambda t: fastest(t) > 0.9, 60.0)  # all up and driving
        yield truth, processes
    finally:
        truth.close()
        context.destroy(linger=0)
        await stop_all(processes)


#: How soon (s) the robots must stop once each module is killed. rf's watchdog stops them
#: 100 ms after the last command; braking from 1.2 m/s at 0.8 g takes 0.15 s more, and the
#: truth comes at 30 frames/s. Without vision or the estimator no world state comes, so no
#: command either: the same watchdog. With rf gone the robots' own firmware stops them 250
#: ms after the last radio frame. A loaded 2-core machine adds up to 0.1 s (seen: 0.36 s).
STOPPED_WITHIN = {"decision": 0.1 + 0.15 + 0.1 + 0.1, "vision": 0.1 + 0.15 + 0.1 + 0.1,
                  "estimator": 0.1 + 0.15 + 0.1 + 0.1, "rf": 0.25 + 0.15 + 0.1}


@pytest.mark.timeout(240)
def test_each_module_killed_and_started_again_in_turn_the_system_resumes(system_file):
    """One system, each module killed in turn (SIGKILL: no chance to say goodbye): the
    robots stop in time, and once it is started again they drive again. Last the simulator
    itself: the field restarts, the peers reconnect (the broadcaster to the new dongle, the
    vision receiver to the new camera) and the robots drive."""
    async def scenario():
        halted_after = {}
        async with _circling(system_file) as (truth, processes):
            loop = asyncio.get_running_loop()
            for victim in (*STOPPED_WITHIN, "sim"):
                processes[victim].kill()
                killed = loop.time()
                if victim != "sim":  # (with the simulator gone there is no truth to watch)
                    halted, _ = await watch(truth, lambda t: fastest(t) < 0.02, 10.0)
                    halted_after[victim] = halted - killed
                await processes[victim].wait()
                # at the address it had (bound.toml): its peers keep reconnecting there
                processes[victim] = await start_module(victim,
                                                       system_file.with_name("bound.toml"))
                await watch(truth, lambda t: fastest(t) > 0.9, 60.0)  # driving again
            alive = {name: p.returncode for name, p in processes.items()}
        return halted_after, alive

    halted_after, alive = asyncio.run(scenario())
    assert set(alive.values()) == {None}  # none of the others died meanwhile
    late = {name: round(seconds, 3) for name, seconds in halted_after.items()
            if seconds >= STOPPED_WITHIN[name]}
    assert not late, f"robots stopped too late after killing: {late}"
    assert set(halted_after) == set(STOPPED_WITHIN)


@pytest.mark.timeout(120)
def test_the_radio_link_closed_under_the_broadcaster_and_reopened(system_file):
    """The broadcaster's port (here a TCP link to the dongle, through a relay the test
    holds) goes away for a second: the robots stop by their firmware's timeout, the
    broadcaster keeps trying, and when the port is back it reopens it and they drive."""
    system, _ = load_system(system_file)
    connections: list[asyncio.StreamWriter] = []

    async def pipe(reader, writer):
        with contextlib.suppress(ConnectionError):
            while data := await reader.read(4096):
                writer.write(data)
                await writer.drain()
        writer.close()

    async def relay(reader, writer):
        connections.append(writer)
        # the dongle's port, once the simulator has bound it (before any module links up)
        dongle_port = load_system(system_file.with_name("bound.toml"))[0].radio.dongle_port
        dongle_reader, dongle_writer = await asyncio.open_connection("127.0.0.1", dongle_port)
        connections.append(dongle_writer)
        await asyncio.gather(pipe(reader, dongle_writer), pipe(dongle_reader, writer))

    async def scenario():
        server = await asyncio.start_server(relay, "127.0.0.1", 0)  # the relay's port: any
        relay_port = server.sockets[0].getsockname()[1]
        system_file.write_text(system_file.read_text().replace(
            f'port = "{system.radio.port}"', f'port = "socket://127.0.0.1:{relay_port}"'))
        try:
            async with _circling(system_file) as (truth, processes):
                loop = asyncio.get_running_loop()
                server.close()  # the port goes away: no new connection is taken...
                await server.wait_closed()
                for writer in connections:  # ...and the open one is cut
                    writer.transport.abort()
                cut = loop.time()
                halted, _ = await watch(truth, lambda t: fastest(t) < 0.02, 10.0)
                await asyncio.sleep(max(0.0, cut + 1.0 - loop.time()))  # gone for 1 s
                back = await asyncio.start_server(relay, "127.0.0.1", relay_port)
                try:
                    reopened = loop.time()
                    driving, _ = await watch(truth, lambda t: fastest(t) > 0.5, 10.0)
                finally:
                    back.close()
                    for writer in connections:
                        writer.transport.abort()
                    await back.wait_closed()
                assert processes["rf"].returncode is None  # it lived through it
                return halted - cut, driving - reopened
        finally:
            server.close()

    halted_after, driving_after = asyncio.run(scenario())
    assert halted_after < 0.25 + 0.15 + 0.1  # the firmware's timeout, then braking
    assert driving_after < 2.0  # a retry every 0.25 s, then up to speed


@pytest.mark.timeout(120)
def test_a_module_frozen_by_sigstop_stops_the_robots_and_sigcont_resumes_them(system_file):
    """The decision module frozen for 2 s (SIGSTOP: a hung process, not a dead one): rf's
    watchdog stops the robots within half a second, and within a second of SIGCONT the
    frozen module picks up the latest world state and the robots drive again."""
    async def scenario():
        async with _circling(system_file) as (truth, processes):
            loop = asyncio.get_running_loop()
            processes["decision"].send_signal(signal.SIGSTOP)
            frozen = loop.time()
            try:
                halted, _ = await watch(truth, lambda t: fastest(t) < 0.02, 10.0)
                await asyncio.sleep(max(0.0, frozen + 2.0 - loop.time()))  # frozen for 2 s
            finally:
                with contextlib.suppress(ProcessLookupError):
                    processes["decision"].send_signal(signal.SIGCONT)
            thawed = loop.time()
            driving, _ = await watch(truth, lambda t: fastest(t) > 0.5, 10.0)
            return halted - frozen, driving - thawed

    halted_after, driving_after = asyncio.run(scenario())
    assert halted_after < 0.5
    assert driving_after < 1.0


@pytest.mark.timeout(120)
def test_robots_reach_the_targets_of_the_config_over_tcp(system_file):
    path = system_file
    targets = "".join(f"[[decision.targets]]\nid = {t.id}\nx = {t.x}\ny = {t.y}\n"
                      for t in TARGETS)
    points = {t.id: (t.x, t.y) for t in TARGETS}
    path.write_text(path.read_text() + '\n[sim]\nopponents = 0\nball = false\n'
                    '[decision]\npolicy = "goto"\nspeed = 1.0\n' + targets)
    last = []

    def arrived(truth):
        last[:] = [(r.id, round(r.pose.x, 3), round(r.pose.y, 3),
                    round(math.hypot(r.velocity.vx, r.velocity.vy), 3)) for r in truth.own]
        return all(math.dist((r.pose.x, r.pose.y), points[r.id]) < 0.02
                   and math.hypot(r.velocity.vx, r.velocity.vy) < 0.01 for r in truth.own)

    async def scenario():
        processes, system = await start_all(path)
        context = zmq.asyncio.Context()
        truth = Subscriber(context, system.links.truth)
        try:
            try:  # the processes' start-up included: each robot starts 0.35 m or more away
                _, there = await watch(truth, arrived, 60.0)
            except TimeoutError:
                pytest.fail(f"not there after 60 s: (id, x, y, speed) {last}")
            return there
        finally:
            truth.close()
            context.destroy(linger=0)
            await stop_all(processes)

    there = asyncio.run(scenario())
    assert sorted(r.id for r in there.own) == [1, 2, 3, 4]
