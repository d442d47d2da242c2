"""UDP multicast as the league's tools use it, kept on this host: the loopback interface,
TTL 0, loopback on; and the vision receiver on SSL-Vision's packets."""

import asyncio
import socket
import time

import pytest
import zmq.asyncio

from mi20.geometry import Pose
from mi20.protocol import ssl_vision
from mi20.protocol.messages import CameraReport
from mi20.runtime.cameras import CameraFault, SslCameras
from mi20.services.links import QUEUED, Subscriber
from mi20.services.multicast import Group, Receiver, Sender, sender_socket
from mi20.services.nodes.league_vision import SslVisionService
from mi20.world import VisionFrame


def test_the_default_stays_on_this_host():
    group = Group("224.5.23.2", 10006)
    assert group.interface == "127.0.0.1" and group.hops == 0
    with sender_socket(group) as sock:
        assert sock.getsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_TTL) == 0
        assert sock.getsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_LOOP) == 1
        interface = sock.getsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_IF, 4)
        assert socket.inet_ntoa(interface) == "127.0.0.1"
    # a LAN interface named in the configuration: one hop, unless told otherwise
    assert Group("224.5.23.2", 10006, "192.168.1.20").hops == 1
    assert Group("224.5.23.2", 10006, "192.168.1.20", ttl=3).hops == 3


def test_a_loopback_receiver_hears_its_own_membership_and_this_host_only():
    from mi20.services.multicast import IP_MULTICAST_ALL, _Queue, receiver_socket

    with receiver_socket(Group("224.0.0.1", 0)) as sock:  # a group every host joins
        assert sock.getsockopt(socket.IPPROTO_IP, IP_MULTICAST_ALL) == 0
    queue = _Queue(10, local_only=True)
    queue.datagram_received(b"from afar", ("192.0.2.2", 10002))
    queue.datagram_received(b"from here", ("127.0.0.1", 40000))
    assert queue.foreign == 1 and queue.queue.get_nowait()[0] == b"from here"


@pytest.mark.parametrize(("arguments", "problem"), [
    (("10.0.0.1", 10006), "not a multicast group"),
    (("224.5.23.2", 70000), "not a UDP port"),
    (("224.5.23.2", 10006, "eth0"), "not an IPv4 address"),
    (("224.5.23.2", 10006, "0.0.0.0"), "0.0.0.0 is no interface"),
])
def test_a_bad_group_is_refused_saying_why(arguments, problem):
    with pytest.raises(ValueError, match=problem):
        Group(*arguments)


@pytest.mark.asyncio
async def test_a_receiver_on_port_0_hears_a_sender_on_loopback():
    receiver = await Receiver.open(Group("224.5.23.2", 0))
    sender = Sender(Group("224.5.23.2", 1))
    try:
        assert receiver.port > 0
        sender.retarget(receiver.port)
        assert sender.send(b"hello")
        assert await asyncio.wait_for(receiver.receive(), 5.0) == b"hello"
    finally:
        receiver.close()
        sender.close()


@pytest.mark.asyncio
async def test_the_vision_receiver_merges_cameras_and_counts_bad_packets():
    context = zmq.asyncio.Context()
    service = SslVisionService(context, Group("224.5.23.2", 0), "inproc://ssl-vision-test",
                               ssl_vision.MergeConfig(own="yellow"))
    out = Subscriber(context, "inproc://ssl-vision-test", options=QUEUED)
    stop = asyncio.Event()
    async with service:
        task = asyncio.create_task(service.run(stop))
        sender = Sender(Group("224.5.23.2", service.receiver.port))
        try:
            assert service.bound()["ssl_vision"] == \
                f"udp://224.5.23.2:{service.receiver.port}"
            frames = []
            for number in range(1, 4):  # the first capture makes both cameras known
                frame = VisionFrame(100.0 + number / 60, (Pose(0.02, 0.0, 0.0),),
                                    (Pose(-0.8, 0.3, 1.0),), (), number)
                sender.send(b"\x0a\x03garbage")
                for camera in ssl_vision.split_into_cameras(frame, "yellow", 2, 0.1, 2.2,
                                                            frame.timestamp):
                    sender.send(ssl_vision.encode(camera))
                frames.append(await _next_frame(out))
            # 0.02 m: seen by both cameras, one robot; the opponent by camera 0 alone
            assert [(len(f.own), len(f.opponents)) for f in frames] == [(1, 1)] * 3
            assert [f.frame_number for f in frames] == [1, 2, 3]
            assert all(f.t_received is not None for f in frames)
            assert frames[1].own[0].x == pytest.approx(0.02)
            assert service.rejected == 3 and "not an SSL_WrapperPacket" in service.last_error
            assert "3 errors" in service.report() and "2 cameras" in service.report()
        finally:
            stop.set()
            await asyncio.wait_for(task, 5.0)
            sender.close()
            out.close()
    context.destroy(linger=0)


async def _next_frame(link: Subscriber) -> VisionFrame:
    """The next vision frame on the link (the cameras' health reports between them
    skipped)."""
    while True:
        message = await asyncio.wait_for(link.receive(), 5.0)
        if isinstance(message, VisionFrame):
            return message


@pytest.mark.asyncio
async def test_the_vision_receiver_reports_a_shifted_camera_and_logs_it_once(caplog):
    """Four cameras, camera 1's calibration 3 cm off: the report on the vision link flags
    it (and no other), the status line names it, the log warns of it once."""
    context = zmq.asyncio.Context()
    service = SslVisionService(context, Group("224.5.23.2", 0), "inproc://ssl-health-test",
                               ssl_vision.MergeConfig())
    service.REPORT_EVERY = 0.0  # a report with every merged frame
    out = Subscriber(context, "inproc://ssl-health-test", options=QUEUED)
    cameras = SslCameras(4, 0.2, 2.2, faults=[CameraFault(1, shift_x=0.03)],
                         epoch=1.8e9)
    robots = tuple(Pose(x, 0.1 * k, 0.0) for k, x in enumerate((-0.55, 0.0, -0.6, 0.05)))
    stop = asyncio.Event()
    reports = []
    async with service:
        task = asyncio.create_task(service.run(stop))
        sender = Sender(Group("224.5.23.2", service.receiver.port))
        try:
            for number in range(30):  # 4 robots on camera 1's seams, 12 samples a pair
                frame = VisionFrame(number / 60, robots, (), (), number)
                for packet in cameras.capture(frame, time.time()):
                    sender.send(ssl_vision.encode(packet.frame))
                while True:
                    message = await asyncio.wait_for(out.receive(), 5.0)
                    if isinstance(message, CameraReport):
                        reports.append(message)
                    else:
                        break
        finally:
            stop.set()
            await asyncio.wait_for(task, 5.0)
            sender.close()
            out.close()
    context.destroy(linger=0)
    flagged = {c.camera: c.problems for c in reports[-1].cameras if c.flagged}
    assert flagged == {1: ("offset",)}
    assert "flagged 1 (offset)" in service.report()
    warned = [r.getMessage() for r in caplog.records if "camera 1" in r.getMessage()]
    assert len(warned) == 1 and "calibration offset 3.0 cm" in warned[0]


def test_the_simulated_field_s_cameras_stamp_capture_and_send_on_one_clock():
    """However late the field's first frame comes after the camera was made, its packets'
    t_capture and t_sent agree (to the time between them), and faults are applied."""
    from mi20.field import Field
    from mi20.services.nodes.sim import SslVisionCamera

    camera = SslVisionCamera(Group("224.5.23.2", 1), cameras=2,
                             faults=(CameraFault(1, clock_offset=0.25),))
    sent = []
    camera.sender.send = sent.append
    try:
        frame = VisionFrame(40.0, (Pose(0.0, 0.0, 0.0),), (), (), 1200)  # 40 s in
        camera.send(frame, Field.named("5x5"))
        frames = [ssl_vision.decode(data)[0] for data in sent]
        frames = [f for f in frames if f is not None]  # the geometry packet carries none
        assert [f.camera_id for f in frames] == [0, 1]
        assert abs(frames[0].t_sent - frames[0].t_capture) < 0.05
        assert frames[1].t_capture - frames[0].t_capture == pytest.approx(0.25)
    finally:
        camera.sender.close()
