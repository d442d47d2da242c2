"""FIRASim's packets: the public wire format (bytes put together by hand), wheel speeds in
rad/s on the wire and m/s in mi20, robots from 0 there and from 1 in mi20, one team's
commands picked out, bad packets refused."""

import math
import struct

import pytest
from wire_format import fields

from mi20.geometry import Pose
from mi20.protocol import firasim
from mi20.protocol.messages import ProtocolError


def _double(tag: int, value: float) -> bytes:
    return bytes([tag]) + struct.pack("<d", value)


# fira_message.Robot: robot_id (1, varint) = 3, x (2, double), y (3), orientation (4)
ROBOT = b"\x08\x03" + _double(0x11, 0.5) + _double(0x19, -0.25) + _double(0x21, 1.5)
BALL = _double(0x09, 0.125) + _double(0x11, 0.0)  # Ball: x (1), y (2)
# Frame: ball (1), robots_yellow (2), robots_blue (3)
FRAME = b"\x0a" + bytes([len(BALL)]) + BALL + b"\x12" + bytes([len(ROBOT)]) + ROBOT
# Environment: step (1) = 42, frame (2)
ENVIRONMENT = b"\x08\x2a" + b"\x12" + bytes([len(FRAME)]) + FRAME


def test_an_environment_put_together_by_hand_decodes():
    frame = firasim.decode_environment(ENVIRONMENT)
    assert frame.step == 42 and frame.blue == ()
    assert frame.yellow == ((3, Pose(0.5, -0.25, 1.5)),) and frame.ball == (0.125, 0.0)


def test_our_colour_is_anonymous_and_theirs_are_opponents():
    frame = firasim.decode_environment(ENVIRONMENT)
    ours = firasim.to_vision(frame, "yellow", 100.0)
    assert ours.own == (Pose(0.5, -0.25, 1.5),) and ours.opponents == ()
    assert ours.frame_number == 42 and ours.timestamp == 100.0
    theirs = firasim.to_vision(frame, "blue", 100.0)
    assert theirs.own == () and theirs.opponents == (Pose(0.5, -0.25, 1.5),)


def test_an_environment_we_encode_reads_back():
    frame = firasim.FiraFrame(7, blue=((1, Pose(0.1, 0.2, 0.3)),),
                              yellow=((2, Pose(-0.1, 0.0, 3.0)),), ball=(0.0, 0.5))
    assert firasim.decode_environment(firasim.encode_environment(frame)) == frame


def test_commands_go_out_as_wheel_angular_speeds_with_the_public_field_numbers():
    data = firasim.encode_commands({2: (0.52, -0.26)}, yellow=True, wheel_radius=0.026)
    commands = fields(fields(data)[1][0])  # Packet.cmd (1) -> Commands.robot_commands (1)
    command = fields(commands[1][0])
    assert command[1] == [1] and command[2] == [1]  # id (mi20's 2 is FIRASim's 1), yellow
    assert command[6][0] == pytest.approx(20.0) and command[7][0] == pytest.approx(-10.0)


def test_commands_read_back_in_m_per_s_for_one_team_only():
    data = firasim.encode_commands({1: (0.5, 0.5), 4: (-0.2, 0.3)}, yellow=False)
    assert firasim.decode_commands(data, yellow=False) == {
        1: pytest.approx((0.5, 0.5)), 4: pytest.approx((-0.2, 0.3))}
    assert firasim.decode_commands(data, yellow=True) == {}


@pytest.mark.parametrize(("data", "problem"), [
    (b"\xff\xff", "not a FIRASim Environment"),
    (b"\x08\x2a", "frame: missing"),
    (ENVIRONMENT.replace(_double(0x11, 0.5), _double(0x11, math.inf)),
     r"frame.robots_yellow\[0\]: not a finite number"),
])
def test_a_bad_environment_is_refused_saying_why(data, problem):
    with pytest.raises(ProtocolError, match=problem):
        firasim.decode_environment(data)


def test_firasim_s_robot_0_is_mi20_s_robot_1():
    packet = fields(fields(fields(firasim.encode_commands({1: (0.1, 0.1)}, False))[1][0])[1][0])
    assert 1 not in packet  # id 0: proto3 leaves a zero out
    assert firasim.decode_commands(firasim.encode_commands({1: (0.1, 0.1)}, False),
                                   False) == {1: pytest.approx((0.1, 0.1))}
    with pytest.raises(ValueError, match="robot 0 has no FIRASim robot"):
        firasim.encode_commands({0: (0.1, 0.1)}, False)


def test_an_absurd_wheel_speed_is_refused():
    data = firasim.encode_commands({1: (25.0, 0.0)}, yellow=False)
    with pytest.raises(ProtocolError, match="a wheel speed over"):
        firasim.decode_commands(data, yellow=False)


def test_with_ids_our_robots_keep_the_ids_firasim_gives_counted_from_1():
    frame = firasim.decode_environment(ENVIRONMENT)
    assert firasim.to_vision(frame, "yellow", 1.0, with_ids=True).own_ids == (4,)
    assert firasim.to_vision(frame, "yellow", 1.0).own_ids == ()
