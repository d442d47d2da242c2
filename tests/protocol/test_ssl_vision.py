"""SSL-Vision's packets: the public wire format (checked against bytes put together by
hand), millimetres to metres at the edge, bad packets refused, several cameras merged."""

import contextlib
import math
import struct

import pytest
from hypothesis import given
from hypothesis import strategies as st
from wire_format import fields

from mi20.geometry import Pose
from mi20.protocol import ssl_vision
from mi20.protocol.messages import ProtocolError
from mi20.protocol.ssl_vision import CameraFrame, CameraMerger, Detection, MergeConfig
from mi20.world import BallDetection, VisionFrame


def _float(tag: int, value: float) -> bytes:
    return bytes([tag]) + struct.pack("<f", value)


def _double(tag: int, value: float) -> bytes:
    return bytes([tag]) + struct.pack("<d", value)


# SSL_DetectionRobot: confidence (1, float), x (3), y (4), orientation (5), pixel_x (6),
# pixel_y (7): each a fixed32 field, key = number << 3 | 5
ROBOT = (_float(0x0D, 1.0) + _float(0x1D, 1500.0) + _float(0x25, -250.0)
         + _float(0x2D, 0.5) + _float(0x35, 0.0) + _float(0x3D, 0.0))
# SSL_DetectionFrame: frame_number (1, varint) = 5, t_capture (2, double) = 100.0,
# t_sent (3, double) = 100.25, camera_id (4, varint) = 1, robots_blue (7, message)
FRAME = (b"\x08\x05" + _double(0x11, 100.0) + _double(0x19, 100.25) + b"\x20\x01"
         + b"\x3a" + bytes([len(ROBOT)]) + ROBOT)
# SSL_WrapperPacket: detection (1, message)
PACKET = b"\x0a" + bytes([len(FRAME)]) + FRAME


def test_a_packet_put_together_by_hand_decodes_in_metres():
    frame, size = ssl_vision.decode(PACKET)
    assert size is None
    assert (frame.camera_id, frame.frame_number, frame.t_capture, frame.t_sent) == (
        1, 5, 100.0, 100.25)
    assert frame.yellow == () and frame.balls == ()
    assert frame.blue == (Detection(1.5, -0.25, 0.5, 1.0, None),)  # 1500 mm -> 1.5 m


def test_what_we_encode_carries_the_public_field_numbers():
    camera = CameraFrame(2, 9, 10.0, 10.5, yellow=(Detection(0.25, 0.5, -1.0, 0.75, 3),),
                         balls=((-0.125, 0.0, 0.5),))
    packet = fields(ssl_vision.encode(camera))
    assert packet[3] == [1]  # source: SSL_SOURCE_OTHER
    detection = fields(packet[1][0])
    assert detection[1] == [9] and detection[4] == [2]  # frame_number, camera_id
    assert detection[2] == [10.0] and detection[3] == [10.5]  # t_capture, t_sent
    assert 7 not in detection  # no blue robots
    yellow = fields(detection[6][0])
    assert yellow[2] == [3] and yellow[3] == [250.0] and yellow[4] == [500.0]  # id, mm
    assert yellow[5] == [-1.0] and yellow[1] == [0.75]  # orientation, confidence
    ball = fields(detection[5][0])
    assert ball[3] == [-125.0] and ball[4] == [0.0] and ball[1] == [0.5]


def test_the_geometry_packet_gives_the_field_size():
    size = ssl_vision.FieldSize(2.2, 1.8, 0.4, 0.15, 0.05)
    packet = fields(ssl_vision.encode_geometry(size))
    field_size = fields(fields(packet[2][0])[1][0])  # geometry (2) -> field (1)
    assert field_size[1] == [2200] and field_size[2] == [1800]  # length, width in mm
    assert ssl_vision.decode(ssl_vision.encode_geometry(size)) == (None, size)


@pytest.mark.parametrize(("data", "problem"), [
    (b"\xc1\xc1 garbage", "not an SSL_WrapperPacket"),
    (PACKET[:-3], "not an SSL_WrapperPacket"),  # cut short
    (b"\x0a\x02\x08\x05", "detection.t_capture, detection.t_sent, detection.camera_id "
                        "missing"),  # required fields left out
    (b"\x00" * 70_000, "more than a UDP datagram"),
])
def test_a_bad_packet_is_refused_saying_why(data, problem):
    with pytest.raises(ProtocolError, match=problem):
        ssl_vision.decode(data)


def test_a_non_finite_coordinate_is_refused_naming_it():
    robot = ROBOT.replace(_float(0x1D, 1500.0), _float(0x1D, math.nan))
    frame = FRAME.replace(ROBOT, robot)
    with pytest.raises(ProtocolError, match=r"robots_blue\[0\]: not a finite number"):
        ssl_vision.decode(b"\x0a" + bytes([len(frame)]) + frame)


def test_a_robot_without_orientation_is_counted_not_guessed():
    robot = ROBOT.replace(_float(0x2D, 0.5), b"")
    frame = FRAME.replace(b"\x3a" + bytes([len(ROBOT)]) + ROBOT,
                          b"\x3a" + bytes([len(robot)]) + robot)
    decoded, _ = ssl_vision.decode(b"\x0a" + bytes([len(frame)]) + frame)
    assert decoded.blue == () and decoded.without_orientation == 1


@given(st.binary(max_size=300))
def test_any_bytes_are_a_packet_or_a_protocol_error(data):
    with contextlib.suppress(ProtocolError):  # anything else fails the test
        ssl_vision.decode(data)


# --- several cameras ---------------------------------------------------------------------


def _camera(camera_id, t, blue=(), yellow=(), number=0):
    return CameraFrame(camera_id, number, t, t + 0.01, tuple(blue), tuple(yellow))


def test_a_robot_seen_by_two_cameras_is_one_robot_weighted_by_confidence():
    merger = CameraMerger(MergeConfig(own="blue", fuse_radius=0.05))
    merger.add(_camera(0, 0.0))  # both cameras known from the first capture on
    merger.add(_camera(1, 0.0))
    assert merger.add(_camera(0, 1 / 60, blue=[Detection(1.0, 0.0, 0.1, 0.75)])) == []
    [frame] = merger.add(_camera(1, 1 / 60, blue=[Detection(1.04, 0.0, 0.3, 0.25)]))
    [robot] = frame.own
    # x: (0.75 * 1.0 + 0.25 * 1.04) / 1.0 = 1.01; heading the weighted mean direction
    assert robot.x == pytest.approx(1.01) and robot.y == pytest.approx(0.0)
    expected = math.atan2(0.75 * math.sin(0.1) + 0.25 * math.sin(0.3),
                          0.75 * math.cos(0.1) + 0.25 * math.cos(0.3))
    assert robot.theta == pytest.approx(expected)
    assert frame.timestamp == 1 / 60


def test_two_robots_in_contact_seen_by_two_cameras_stay_two():
    merger = CameraMerger(MergeConfig(own="yellow", fuse_radius=0.05))
    pair = [Detection(-0.038, 0.0, 0.0, 0.9), Detection(0.038, 0.0, math.pi, 0.9)]
    merger.add(_camera(0, 0.0))
    merger.add(_camera(1, 0.0))
    merger.add(_camera(0, 0.1, yellow=pair))
    [frame] = merger.add(_camera(1, 0.1, yellow=pair))
    assert sorted(p.x for p in frame.own) == [-0.038, 0.038]
    assert frame.opponents == ()  # blue is theirs here


def test_a_capture_waits_for_every_camera_and_a_later_one_closes_it():
    merger = CameraMerger()
    assert len(merger.add(_camera(0, 0.0))) == 1  # only camera 0 known yet
    assert merger.add(_camera(1, 0.0)) == [] and merger.late == 1  # its capture is out
    assert merger.add(_camera(0, 0.1)) == []  # waits for camera 1
    [first] = merger.add(_camera(0, 0.2))  # camera 1 never sent 0.1: closed by 0.2
    assert first.timestamp == 0.1
    assert merger.flush()[0].timestamp == 0.2


def test_a_camera_silent_for_half_a_second_is_no_longer_waited_for():
    merger = CameraMerger(MergeConfig(forget_after=0.5))
    merger.add(_camera(0, 0.0))
    merger.add(_camera(1, 0.0))
    assert merger.add(_camera(0, 0.3)) == []  # camera 1 heard 0.3 s ago: waited for
    merger.add(_camera(0, 0.4))  # closes 0.3
    assert [f.timestamp for f in merger.add(_camera(0, 0.6))] == [0.4, 0.6]


def test_merged_frames_keep_the_cameras_number_and_it_only_rises():
    merger = CameraMerger()
    numbers = [merger.add(_camera(0, k / 30, number=n))[0].frame_number
               for k, n in enumerate([0, 1, 2, 2, 7, 3])]
    assert numbers == [0, 1, 2, 3, 7, 8]


def test_the_simulated_cameras_see_their_strips_and_the_overlap_twice():
    frame = VisionFrame(5.0, (Pose(-0.9, 0.0, 0.0), Pose(0.05, 0.1, 1.0)),
                        (Pose(0.9, 0.0, 3.0),), (BallDetection(-0.05, 0.0),), 4)
    left, right = ssl_vision.split_into_cameras(frame, "blue", 2, 0.1, 2.2, 5.01,
                                                ids=(1, 2))
    assert [d.robot_id for d in left.blue] == [1, 2]  # 0.05 is within 0.1 m of the seam
    assert [d.robot_id for d in right.blue] == [2]
    assert left.yellow == () and len(right.yellow) == 1
    assert len(left.balls) == 1 and len(right.balls) == 1  # -0.05 m: within the overlap
    merger = CameraMerger()
    merger.add(_camera(0, 4.9))  # a capture before: both cameras are known
    merger.add(_camera(1, 4.9))
    assert merger.add(left) == []
    [merged] = merger.add(right)
    assert len(merged.own) == 2 and len(merged.opponents) == 1 and len(merged.balls) == 1


def test_with_vision_s_ids_the_merged_frame_carries_them_and_fuses_by_id():
    merger = CameraMerger(MergeConfig(own="blue", by_id=True))
    merger.add(_camera(0, 0.0))
    merger.add(_camera(1, 0.0))
    # robot 4 seen by both cameras 8 cm apart (a calibration error): one robot by its id
    merger.add(_camera(0, 0.1, blue=[Detection(1.0, 0.0, 0.0, 0.5, 4),
                                     Detection(-1.0, 0.0, 0.0, 0.9, None)]))
    [frame] = merger.add(_camera(1, 0.1, blue=[Detection(1.08, 0.0, 0.0, 0.5, 4)]))
    assert sorted(frame.own_ids, key=str) == [4, None]
    four = frame.own[frame.own_ids.index(4)]
    assert four.x == pytest.approx(1.04)
    [plain] = CameraMerger().add(_camera(0, 0.2, blue=[Detection(1.0, 0.0, 0.0, 0.5, 4)]))
    assert plain.own_ids == ()  # anonymous: the packets' ids are not passed on


def test_a_bogus_time_or_a_clock_gone_back_restarts_the_merger_not_every_frame_late():
    merger = CameraMerger()
    assert len(merger.add(_camera(0, 100.0))) == 1
    assert len(merger.add(_camera(0, 1e12))) == 1  # a packet with a bogus time
    frames = [merger.add(_camera(0, 100.0 + k / 60)) for k in range(1, 4)]
    assert [len(f) for f in frames] == [1, 1, 1] and merger.restarts == 1
    assert merger.late == 0


@pytest.mark.parametrize(("robot", "problem"), [
    (ROBOT.replace(_float(0x1D, 1500.0), _float(0x1D, 3e35)), "is outside ±10 m"),
    (ROBOT + b"\x10\xac\x02", "300 is not a radio id"),  # robot_id (2) = 300
])
def test_what_no_field_or_radio_has_is_refused_at_the_edge(robot, problem):
    frame = FRAME.replace(b"\x3a" + bytes([len(ROBOT)]) + ROBOT,
                          b"\x3a" + bytes([len(robot)]) + robot)
    with pytest.raises(ProtocolError, match=problem):
        ssl_vision.decode(b"\x0a" + bytes([len(frame)]) + frame)


def test_only_the_four_likeliest_balls_are_kept():
    camera = CameraFrame(0, 1, 1.0, 1.0, balls=tuple((0.1 * k, 0.0, 0.1 * k)
                                                     for k in range(1, 7)))
    frame, _ = ssl_vision.decode(ssl_vision.encode(camera))
    assert [round(c, 3) for _, _, c in frame.balls] == [0.6, 0.5, 0.4, 0.3]
