"""The radio codec: the golden frame, the CRC, and a receiver fed byte by byte and garbage."""

import random
from pathlib import Path

import pytest
from golden_messages import RADIO
from hypothesis import given
from hypothesis import strategies as st

from mi20.protocol.radio import (
    RadioError,
    RadioFrame,
    RadioReceiver,
    WheelCommand,
    crc16,
    encode,
    encode_commands,
    stop_all,
)

GOLDEN = Path(__file__).resolve().parents[2] / "protocol" / "golden" / "radio.bin"


def test_crc16_ccitt_false_check_value():
    assert crc16(b"123456789") == 0x29B1  # the published check value of CRC-16/CCITT-FALSE


@given(st.binary(max_size=200))
def test_crc16_is_the_bit_by_bit_definition(data):
    crc = 0xFFFF  # polynomial 0x1021 shifted in from the top, no reflection, no final xor
    for byte in data:
        crc ^= byte << 8
        for _ in range(8):
            crc = (((crc << 1) ^ 0x1021) if crc & 0x8000 else crc << 1) & 0xFFFF
    assert crc16(data) == crc


def test_golden_frame():
    data = GOLDEN.read_bytes()
    assert encode(RADIO) == data
    assert data[:3] == bytes([0xA5, 3, 200])
    assert RadioReceiver().feed(data) == [RADIO]


def test_fixed_point_is_millimetres_per_second():
    data = encode(RadioFrame(0, (WheelCommand(9, 1.234, -0.001),)))
    assert data[3:8] == bytes([9]) + (1234).to_bytes(2, "little", signed=True) + (-1).to_bytes(
        2, "little", signed=True)


def test_byte_by_byte_with_garbage_in_between():
    frames = [RadioFrame(k, (WheelCommand(1, 0.1 * k, -0.1 * k), WheelCommand(2, 1.0, 1.0)))
              for k in range(5)]
    stream = b"\x00\xa5\xff" + b"".join(encode(f) + b"\x13\xa5" for f in frames)
    receiver = RadioReceiver()
    got = []
    for byte in stream:
        got += receiver.feed(bytes([byte]))
    assert [f.sequence for f in got] == [0, 1, 2, 3, 4]
    assert got[3].commands[0] == WheelCommand(1, pytest.approx(0.3), pytest.approx(-0.3))


def test_a_corrupted_frame_is_dropped_and_the_next_one_found():
    good = [encode(RadioFrame(k, (WheelCommand(1, 0.5, 0.5),))) for k in range(3)]
    bad = bytearray(good[1])
    bad[5] ^= 0x40  # one flipped bit
    receiver = RadioReceiver()
    got = receiver.feed(good[0] + bytes(bad) + good[2])
    assert [f.sequence for f in got] == [0, 2]
    assert receiver.errors >= 1 and receiver.frames_ok == 2


@given(st.binary(max_size=200), st.integers(0, 255))
def test_a_frame_after_any_garbage_is_found(garbage, sequence):
    frame = RadioFrame(sequence, (WheelCommand(4, -1.5, 2.0),))
    receiver = RadioReceiver()
    got = receiver.feed(garbage + encode(frame) + encode(frame))
    assert frame in got  # whatever the garbage was, and with nothing sent after it


@given(st.lists(st.tuples(st.integers(0, 255), st.floats(-3, 3), st.floats(-3, 3)),
                max_size=16, unique_by=lambda c: c[0]), st.integers(0, 255),
       st.integers(1, 7))
def test_round_trip_in_random_pieces(commands, sequence, piece):
    frame = RadioFrame(sequence, tuple(WheelCommand(*c) for c in commands))
    data = encode(frame)
    receiver, got = RadioReceiver(), []
    for k in range(0, len(data), piece):
        got += receiver.feed(data[k:k + piece])
    [back] = got
    assert back.sequence == sequence
    for sent, came in zip(frame.commands, back.commands, strict=True):
        assert came.id == sent.id
        # half a millimetre per second: fixed point rounds to the nearest mm/s
        assert came.left == pytest.approx(sent.left, abs=5.01e-4)
        assert came.right == pytest.approx(sent.right, abs=5.01e-4)


@pytest.mark.parametrize(("frame", "message"), [
    (RadioFrame(256, ()), "sequence"),
    (RadioFrame(0, (WheelCommand(1, float("nan"), 0.0),)), "not finite"),
    (RadioFrame(0, (WheelCommand(1, 40.0, 0.0),)), "beyond"),
    (RadioFrame(0, (WheelCommand(1, 0, 0), WheelCommand(1, 0, 0))), "twice"),
    (RadioFrame(0, tuple(WheelCommand(k, 0, 0) for k in range(17))), "at most 16"),
])
def test_frames_that_cannot_be_sent_are_refused(frame, message):
    with pytest.raises(RadioError, match=message):
        encode(frame)
    with pytest.raises(RadioError, match=message):  # the broadcaster's way, the same checks
        encode_commands(frame.sequence, [(c.id, c.left, c.right) for c in frame.commands])


def test_the_broadcaster_s_commands_encode_as_their_frame_does():
    commands = [(1, 0.25, -0.5), (2, 0.0, 0.0), (250, 1.234, 0.0)]
    frame = RadioFrame(7, tuple(WheelCommand(*c) for c in commands))
    assert encode_commands(7, commands) == encode(frame)
    assert RadioReceiver().feed(encode_commands(7, commands)) == [frame]


def test_stop_all():
    [frame] = RadioReceiver().feed(stop_all([3, 1], sequence=9))
    assert frame == RadioFrame(9, (WheelCommand(3, 0.0, 0.0), WheelCommand(1, 0.0, 0.0)))


def test_random_noise_never_crashes_the_receiver():
    rng = random.Random(4)
    receiver = RadioReceiver()
    for _ in range(200):
        receiver.feed(bytes(rng.randrange(256) for _ in range(rng.randrange(50))))
    assert receiver.bytes_skipped > 0


def test_a_stray_start_byte_does_not_hold_back_the_frames_behind_it():
    frame = RadioFrame(0, (WheelCommand(4, -1.5, 2.0),))
    receiver = RadioReceiver()
    assert receiver.feed(b"\xa5\x04" + encode(frame)) == [frame]  # 0x04 claimed 25 bytes
