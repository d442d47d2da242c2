"""The whole system with protobuf on every outside edge, as real processes: the simulated
field's two cameras send SSL-Vision packets, the vision receiver merges them, the
estimator publishes SSL tracker packets, and a client of our own decodes them with the
same .proto files. The robots push head on, and the tracker's ids stay on their robots."""

import asyncio
import math

import pytest
import zmq.asyncio

from mi20.protocol import ssl_tracker
from mi20.protocol.pb.ssl_vision_detection_tracked_pb2 import TEAM_COLOR_BLUE
from mi20.services.links import QUEUED, Subscriber
from mi20.services.multicast import Group, Receiver
from mi20.services.system.config import load_system
from mi20.services.system.supervisor import launch
from mi20.world import WorldState


@pytest.mark.timeout(180)
def test_sim_to_ssl_vision_to_tracker_packets_keeps_the_ids_through_a_push(system_file):
    async def scenario():
        client = await Receiver.open(Group("224.5.23.2", 0))  # the tracker's client
        system_file.write_text(system_file.read_text() + f"""
[vision]
source = "ssl-vision"
port = 0
[sim]
cameras = 2
overlap = 0.2
opponents = 0
ball = false
[decision]
policy = "collide"
[tracker]
publish = true
port = {client.port}
""")
        system, _ = load_system(system_file)
        context = zmq.asyncio.Context()
        truths: dict[int, WorldState] = {}
        packets = []
        linked = asyncio.Event()
        addresses = {}

        def on_linked(links):
            addresses.update(links)
            linked.set()

        async def follow_truth():
            await linked.wait()
            truth = Subscriber(context, addresses["truth"], options=QUEUED)
            try:
                while True:
                    message = await truth.receive()
                    truths[message.frame_number] = message
            finally:
                truth.close()

        async def follow_tracker():
            while True:
                packets.append(ssl_tracker.decode(await client.receive()))

        followers = [asyncio.create_task(follow_truth()), asyncio.create_task(follow_tracker())]
        try:
            result = await launch(system_file, system, duration=6.0, startup_timeout=120.0,
                                  linked=on_linked)
        finally:
            for task in followers:
                task.cancel()
            await asyncio.gather(*followers, return_exceptions=True)
            client.close()
            context.destroy(linger=0)
        return result, packets, truths

    result, packets, truths = asyncio.run(scenario())
    assert result["clean"] == 5 and result["frames"] > 100, result
    assert result["corrected"] > 5  # the pairs met and pushed
    assert result["swaps"] == 0
    assert len(packets) >= result["frames"] * 0.9  # a tracker packet per world state
    assert len({p.uuid for p in packets}) == 1 and packets[0].source_name == "mi20"
    numbers = [p.tracked_frame.frame_number for p in packets]
    assert numbers == sorted(numbers)
    compared, worst = 0, 0.0
    for packet in packets:
        truth = truths.get(packet.tracked_frame.frame_number)
        if truth is None:
            continue
        robots = packet.tracked_frame.robots
        assert {(r.robot_id.id, r.robot_id.team_color) for r in robots} == {
            (i, TEAM_COLOR_BLUE) for i in (1, 2, 3, 4)}
        true = {r.id: (r.pose.x, r.pose.y) for r in truth.own}
        for robot in robots:
            here = (robot.pos.x, robot.pos.y)
            nearest = min(true, key=lambda i, here=here: math.dist(here, true[i]))
            assert nearest == robot.robot_id.id  # each id on its own robot, in metres
            if robot.visibility == 1.0:  # seen this frame (not coasting through a stall)
                worst = max(worst, math.dist(here, true[robot.robot_id.id]))
        compared += 1
    assert compared > 100
    assert worst < 0.03  # the camera's noise and the filter's lag


@pytest.mark.timeout(180)
def test_the_whole_loop_drives_a_team_in_firasim(system_file):
    """The simulated field plays FIRASim (its frames on a multicast group, its command port
    on UDP): the vision receiver takes the frames, the broadcaster's FIRASim backend sends
    the commands, and the yellow pairs drive into each other, ids kept."""
    text = system_file.read_text().replace('port = "socket://127.0.0.1:0"',
                                           'port = "firasim://127.0.0.1:0"')
    system_file.write_text(text + '[vision]\nsource = "firasim"\nfirasim_port = 0\n'
                                  'own = "yellow"\nnoise = 0.001\n'
                                  '[decision]\npolicy = "collide"\n')
    system, _ = load_system(system_file)
    result = asyncio.run(launch(system_file, system, duration=5.0, startup_timeout=120.0))
    assert result["clean"] == 5 and result["frames"] > 100, result
    assert result["corrected"] > 5  # the commands reached the robots: they met and pushed
    assert result["swaps"] == 0
    assert "radio firasim://127.0.0.1:" in result["reports"]["rf"]
    assert "FIRASim udp://224.0.0.1:" in result["reports"]["vision"]
