"""A second kick-off from the same start poses, fed over SSL-Vision (loopback multicast,
TTL 0) to a running vision receiver and estimator: every robot was lost after the first
(a goal: the robots taken off and put back), and the lost tracks, left where robots 1 and
2 had crossed, would take each other's robots. The frame that shows them back on their
spots meets the start rule, which gives the ids again: no world state of the second
kick-off has a swap."""

import asyncio
import itertools
import math
import time

import pytest
import zmq.asyncio

from mi20.estimator.settings import EstimatorConfig
from mi20.geometry import Pose
from mi20.protocol import ssl_vision
from mi20.services.links import QUEUED, Publisher, Subscriber
from mi20.services.multicast import Group, Sender
from mi20.services.nodes.estimator import EstimatorService
from mi20.services.nodes.league_vision import SslVisionService
from mi20.world import Visibility, WorldState

#: A kick-off line-up: the four robots' ids and spots (m, rad).
KICK_OFF = {1: Pose(-0.6, -0.3, 0.0), 2: Pose(-0.6, 0.3, 0.0), 3: Pose(-0.2, -0.3, 0.0),
            4: Pose(-0.2, 0.3, 0.0)}
STEP = 1 / 60  # s between captures


def _path(waypoints, speed=0.6):
    """Each capture's own robots (id -> pose) driving straight from waypoint to waypoint at
    ``speed`` m/s, then a quarter of a second still."""
    out = [waypoints[0]]
    for a, b in itertools.pairwise(waypoints):
        far = max(math.dist((a[i].x, a[i].y), (b[i].x, b[i].y)) for i in a)
        steps = max(1, math.ceil(far / (speed * STEP)))
        out += [{i: Pose(a[i].x + k / steps * (b[i].x - a[i].x),
                         a[i].y + k / steps * (b[i].y - a[i].y), 0.0) for i in a}
                for k in range(1, steps + 1)]
    return out + [waypoints[-1]] * 15


def _game():
    """The first kick-off, robots 1 and 2 driving round each other to each other's side,
    a second and more with no own robot in view, and the same kick-off again."""
    crossed = {1: Pose(-0.6, 0.25, 0.0), 2: Pose(-0.6, -0.25, 0.0), 3: KICK_OFF[3],
               4: KICK_OFF[4]}
    first = _path([KICK_OFF,
                   {**KICK_OFF, 1: Pose(-0.9, -0.3, 0.0), 2: Pose(-0.4, 0.3, 0.0)},
                   {**KICK_OFF, 1: Pose(-0.9, 0.25, 0.0), 2: Pose(-0.4, -0.25, 0.0)},
                   crossed])
    gone = [{}] * 75  # 1.25 s: every robot lost (after 0.5 s)
    return first, gone, [KICK_OFF] * 60


@pytest.mark.timeout(120)
def test_a_second_kick_off_over_ssl_vision_comes_out_without_a_swap(caplog):
    first, gone, second = _game()

    async def scenario():
        context = zmq.asyncio.Context()
        # the wheels link bound, if silent: an inproc peer never bound can abort libzmq's
        # context at its end
        wheels = Publisher(context, "inproc://kick-wheels")
        vision = SslVisionService(context, Group("224.5.23.2", 0), "inproc://kick-vision",
                                  ssl_vision.MergeConfig(own="blue"))
        estimator = EstimatorService(context, "inproc://kick-vision", "inproc://kick-wheels",
                                     "inproc://kick-world", EstimatorConfig(), dict(KICK_OFF))
        world = Subscriber(context, "inproc://kick-world", options=QUEUED)
        stop = asyncio.Event()
        states: list[WorldState] = []
        async with estimator, vision:
            running = [asyncio.create_task(node.run(stop)) for node in (estimator, vision)]
            sender = Sender(Group("224.5.23.2", vision.receiver.port))  # TTL 0, loopback
            try:
                start = time.time()
                for number, own in enumerate(first + gone + second, start=1):
                    t = start + number * STEP
                    blue = tuple(ssl_vision.Detection(p.x, p.y, p.theta, 0.9)
                                 for p in own.values())
                    sender.send(ssl_vision.encode(ssl_vision.CameraFrame(0, number, t, t,
                                                                         blue)))
                    while not states or states[-1].frame_number < number:  # its answer
                        states.append(await asyncio.wait_for(world.receive(), 10.0))
                report = estimator.report()
            finally:
                stop.set()
                await asyncio.gather(*running, return_exceptions=True)
                sender.close()
                world.close()
                wheels.close()
        context.destroy(linger=0)
        return states, report

    with caplog.at_level("WARNING", logger="mi20.runtime.session"):
        states, report = asyncio.run(scenario())
    by_frame = {w.frame_number: w for w in states}
    end_of_first = by_frame[len(first)]
    assert {r.id: round(r.pose.y, 2) for r in end_of_first.own if r.id < 3} == \
        {1: 0.25, 2: -0.25}  # 1 and 2 crossed, ids kept
    lost = by_frame[len(first) + len(gone)]
    assert all(r.visibility is Visibility.LOST for r in lost.own)
    again = [by_frame[len(first) + len(gone) + k] for k in range(1, len(second) + 1)]
    for state in again:  # every world state of the second kick-off: each id on its spot
        for robot in state.own:
            spot = KICK_OFF[robot.id]
            assert math.dist((robot.pose.x, robot.pose.y), (spot.x, spot.y)) < 0.03, \
                (state.frame_number, robot.id, robot.pose)
        assert state.in_doubt == ()
    assert f"every own robot was lost; frame {len(first) + len(gone) + 1} meets the start " \
           "rule: robots 1, 2, 3, 4 identified by it again" in caplog.text
    assert "ids given by the start rule again 1 times after all robots were lost" in report
