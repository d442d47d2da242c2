"""The SSL tracker protocol: mi20's world state as a TrackerWrapperPacket, checked against
the public field numbers with a wire reader of our own."""

import pytest
from wire_format import fields

from mi20.geometry import Pose, Velocity
from mi20.protocol import ssl_tracker
from mi20.protocol.messages import ProtocolError
from mi20.protocol.ssl_tracker import TrackerSource
from mi20.world import BallState, RobotState, Visibility, WorldState


def _robot(robot_id, x, visibility=Visibility.SEEN):
    pose = Pose(x, 0.25, 0.5)
    return RobotState(robot_id, pose, Velocity(1.0, -0.5, 2.0), visibility, False, pose, pose)


WORLD = WorldState(10.0, 42, (_robot(1, 0.5), _robot(2, -0.5, Visibility.COASTING)),
                   (_robot(7, 0.75, Visibility.LOST),), BallState(0.125, 0.0, 1.5, 0.0), 0)


def test_the_packet_carries_the_public_field_numbers_in_metres():
    source = TrackerSource("a-uuid", own="yellow", clock_offset=1000.0)
    packet = fields(ssl_tracker.encode(WORLD, source))
    assert packet[1] == [b"a-uuid"] and packet[2] == [b"mi20"]  # uuid, source_name
    frame = fields(packet[3][0])
    assert frame[1] == [42] and frame[2] == [1010.0]  # frame_number, timestamp (+ offset)
    robots = [fields(r) for r in frame[4]]
    ids = [fields(r[1][0]) for r in robots]  # robot_id: id (1), team_color (2)
    assert [(i[1][0], i[2][0]) for i in ids] == [(1, 1), (2, 1), (7, 2)]  # ours: yellow (1)
    first = robots[0]
    assert fields(first[2][0]) == {1: [0.5], 2: [0.25]}  # pos, m
    assert first[3] == [0.5] and first[5] == [2.0]  # orientation, vel_angular
    assert fields(first[4][0]) == {1: [1.0], 2: [-0.5]}  # vel
    assert [r[6][0] for r in robots] == [1.0, 0.5, 0.0]  # visibility: seen, coasting, lost
    ball = fields(frame[3][0])
    assert fields(ball[1][0]) == {1: [0.125], 2: [0.0], 3: [0.0]} and ball[3] == [1.0]


def test_a_packet_reads_back_with_the_same_proto_files():
    packet = ssl_tracker.decode(ssl_tracker.encode(WORLD, TrackerSource.new("blue")))
    assert packet.source_name == "mi20" and len(packet.uuid) == 36
    assert [r.robot_id.id for r in packet.tracked_frame.robots] == [1, 2, 7]
    assert packet.tracked_frame.robots[0].robot_id.team_color == 2  # TEAM_COLOR_BLUE


def test_a_source_keeps_its_uuid_and_two_sources_differ():
    assert TrackerSource.new().uuid != TrackerSource.new().uuid
    with pytest.raises(ValueError, match="own must be one of"):
        TrackerSource.new("green")


def test_bytes_that_are_not_a_tracker_packet_are_refused():
    with pytest.raises(ProtocolError, match="not a TrackerWrapperPacket"):
        ssl_tracker.decode(b"\xff\xff\xff")
    with pytest.raises(ProtocolError, match="uuid missing"):
        ssl_tracker.decode(b"\x12\x04mi20")  # a source name, no uuid


def test_a_capture_time_given_stamps_the_frame():
    packet = fields(ssl_tracker.encode(WORLD, TrackerSource("u", clock_offset=5.0), 1.7e9))
    assert fields(packet[3][0])[2] == [1.7e9]


def test_a_kick_rolling_is_the_packet_s_kicked_ball_on_its_clock_in_its_kicker_s_colour():
    from mi20.protocol.pb.ssl_vision_detection_tracked_pb2 import (
        CAPABILITY_DETECT_KICKED_BALLS,
        TEAM_COLOR_BLUE,
        TEAM_COLOR_YELLOW,
    )
    from mi20.world import Kick, RobotRef

    kick = Kick(RobotRef("opponent", 7), 9.5, 0.25, -0.5, 2.0, 1.0, 12.0, 1.0, 0.125)
    packet = ssl_tracker.decode(ssl_tracker.encode(WORLD, TrackerSource("u", "yellow"),
                                                   1000.0, kick))
    frame = packet.tracked_frame
    assert list(frame.capabilities) == [CAPABILITY_DETECT_KICKED_BALLS]
    kicked = frame.kicked_ball
    assert (kicked.pos.x, kicked.pos.y) == (0.25, -0.5)
    assert (kicked.vel.x, kicked.vel.y, kicked.vel.z) == (2.0, 1.0, 0.0)
    # the frame's 10 s are stamped 1000 s: the kick's times move with it
    assert (kicked.start_timestamp, kicked.stop_timestamp) == (999.5, 1002.0)
    assert (kicked.stop_pos.x, kicked.stop_pos.y) == (1.0, 0.125)
    assert (kicked.robot_id.id, kicked.robot_id.team_color) == (7, TEAM_COLOR_BLUE)
    own = Kick(RobotRef("own", 2), 9.5, 0.0, 0.0, 1.0, 0.0, 11.0, 1.0, 0.0)
    frame = ssl_tracker.decode(ssl_tracker.encode(WORLD, TrackerSource("u", "yellow"), None,
                                                  own)).tracked_frame
    assert frame.kicked_ball.robot_id.team_color == TEAM_COLOR_YELLOW
    assert frame.kicked_ball.start_timestamp == 9.5  # no offset: the frame's own clock
    nobody = Kick(None, 9.5, 0.0, 0.0, 1.0, 0.0, 11.0, 1.0, 0.0)
    frame = ssl_tracker.decode(ssl_tracker.encode(WORLD, TrackerSource.new(), None,
                                                  nobody)).tracked_frame
    assert frame.HasField("kicked_ball") and not frame.kicked_ball.HasField("robot_id")
    frame = ssl_tracker.decode(ssl_tracker.encode(WORLD, TrackerSource.new())).tracked_frame
    assert not frame.HasField("kicked_ball")
    assert list(frame.capabilities) == [CAPABILITY_DETECT_KICKED_BALLS]


def test_the_ball_s_visibility_is_1_seen_half_predicted_and_0_lost():
    import dataclasses

    from mi20.world import BallVisibility

    seen = {}
    for visibility in BallVisibility:
        world = dataclasses.replace(WORLD, ball=BallState(0.0, 0.0, 0.0, 0.0, visibility))
        frame = ssl_tracker.decode(ssl_tracker.encode(world, TrackerSource.new())).tracked_frame
        seen[visibility.value] = frame.balls[0].visibility
    assert seen == {"seen": 1.0, "occluded": 0.5, "coasting": 0.5, "lost": 0.0}
