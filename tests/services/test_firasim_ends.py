"""mi20 against a fake FIRASim built from the same .proto files: the broadcaster's FIRASim
backend drives a team and stops it, the vision receiver takes FIRASim's frames."""

import asyncio
import statistics

import pytest
import zmq.asyncio

from mi20.geometry import Pose
from mi20.protocol import firasim
from mi20.protocol.messages import WheelsMessage
from mi20.services.links import QUEUED, Subscriber
from mi20.services.multicast import Group, Sender
from mi20.services.nodes.firasim_radio import FiraSimRadio, firasim_address
from mi20.services.nodes.league_vision import FiraSimVisionService


class FakeFiraSim(asyncio.DatagramProtocol):
    """FIRASim's command port: every packet decoded as FIRASim would take it."""

    def __init__(self) -> None:
        self.packets: asyncio.Queue = asyncio.Queue()

    def datagram_received(self, data, _address) -> None:
        self.packets.put_nowait(data)


def test_a_firasim_url_is_host_and_port():
    assert firasim_address("firasim://127.0.0.1:20011") == ("127.0.0.1", 20011)
    for bad in ("firasim://127.0.0.1", "socket://127.0.0.1:20011", "firasim://:20011"):
        with pytest.raises(ValueError, match="is not firasim://HOST:PORT"):
            firasim_address(bad)



@pytest.mark.asyncio
async def test_commands_every_period_are_each_one_packet_with_no_tick_between():
    """As the serial broadcaster (test_rf): the tick waits a period after the last packet,
    so commands a period apart are one packet each."""
    loop = asyncio.get_running_loop()
    transport, fake = await loop.create_datagram_endpoint(FakeFiraSim,
                                                          local_addr=("127.0.0.1", 0))
    period, commands = 0.1, 8
    radio = FiraSimRadio(f"firasim://127.0.0.1:{transport.get_extra_info('sockname')[1]}",
                         yellow=True, period=period, stale_after=1.0)
    go = WheelsMessage(0.0, ((1, 0.5, 0.5),))
    radio.command(go)
    stop = asyncio.Event()
    running = asyncio.create_task(radio.run(stop))
    try:
        await asyncio.wait_for(fake.packets.get(), 5.0)  # the first tick, at start
        start = loop.time()
        for k in range(commands):  # half a period out of phase with a tick on its own clock
            await asyncio.sleep(max(0.0, start + (k + 0.5) * period - loop.time()))  # pace
            radio.command(go)
            assert await radio.send_now()
        ticks = radio.frames_written - 1 - commands
    finally:
        stop.set()
        await asyncio.wait_for(running, 5.0)
        transport.close()
    assert ticks <= 2, f"{ticks} tick packets between {commands} commands a period apart"

@pytest.mark.asyncio
async def test_the_broadcaster_drives_firasim_s_yellow_team_and_stops_it():
    loop = asyncio.get_running_loop()
    transport, fake = await loop.create_datagram_endpoint(FakeFiraSim,
                                                          local_addr=("127.0.0.1", 0))
    port = transport.get_extra_info("sockname")[1]
    radio = FiraSimRadio(f"firasim://127.0.0.1:{port}", yellow=True, period=0.01,
                         stale_after=0.1, wheel_radius=0.025)
    stop = asyncio.Event()
    running = asyncio.create_task(radio.run(stop))
    try:
        radio.command(WheelsMessage(0.0, ((1, 0.5, 0.25), (2, -0.1, 0.1))))
        assert await radio.send_now()
        first = firasim.decode_commands(await asyncio.wait_for(fake.packets.get(), 5.0),
                                        yellow=True, wheel_radius=0.025)
        assert first == {1: pytest.approx((0.5, 0.25)), 2: pytest.approx((-0.1, 0.1))}
        while True:  # no new commands: the watchdog's stop within stale_after
            latest = firasim.decode_commands(
                await asyncio.wait_for(fake.packets.get(), 5.0), yellow=True,
                wheel_radius=0.025)
            if latest == {1: (0.0, 0.0), 2: (0.0, 0.0)}:
                break
    finally:
        stop.set()
        await asyncio.wait_for(running, 5.0)
    last = None
    while not fake.packets.empty():
        last = fake.packets.get_nowait()
    assert firasim.decode_commands(last, yellow=True) == {1: (0.0, 0.0), 2: (0.0, 0.0)}
    assert radio.frames_written > 2 and radio.write_errors == 0
    assert radio.state().describe().startswith(f"radio firasim://127.0.0.1:{port}: ")
    transport.close()


@pytest.mark.asyncio
async def test_a_send_that_fails_is_counted_not_fatal():
    radio = FiraSimRadio("firasim://no-such-host.invalid:20011", yellow=False)
    radio.command(WheelsMessage(0.0, ((1, 0.5, 0.5),)))
    assert not await radio.send_now()
    assert radio.write_errors == 1 and radio.last_error
    radio.socket.close()


@pytest.mark.parametrize("noise", [0.0, 0.01])
@pytest.mark.asyncio
async def test_the_vision_receiver_takes_firasim_frames_with_noise_if_asked(noise):
    context = zmq.asyncio.Context()
    service = FiraSimVisionService(context, Group("224.0.0.1", 0), "inproc://fira-vision",
                                   own="blue", noise=noise, seed=3)
    out = Subscriber(context, "inproc://fira-vision", options=QUEUED)
    stop = asyncio.Event()
    async with service:
        running = asyncio.create_task(service.run(stop))
        sender = Sender(Group("224.0.0.1", service.receiver.port))
        try:
            xs = []
            for step in range(1, 41):
                sender.send(b"\x0agarbage")
                sender.send(firasim.encode_environment(firasim.FiraFrame(
                    step, blue=((1, Pose(0.5, 0.0, 0.0)),),
                    yellow=((1, Pose(-0.5, 0.0, 3.0)),))))
                frame = await asyncio.wait_for(out.receive(), 5.0)
                assert frame.frame_number == step and len(frame.opponents) == 1
                xs.append(frame.own[0].x)
            assert service.rejected == 40
        finally:
            stop.set()
            await asyncio.wait_for(running, 5.0)
            sender.close()
            out.close()
    context.destroy(linger=0)
    if noise == 0.0:
        assert set(xs) == {0.5}
    else:
        assert 0.004 < statistics.stdev(xs) < 0.02 and abs(statistics.mean(xs) - 0.5) < 0.01


