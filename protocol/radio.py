"""The radio packet codec (RADIO.md): one broadcast frame per control tick, no I/O.

    0xA5 | count | sequence | count x (id, left, right) | CRC-16
    1 B    1 B     1 B        1 B + int16 LE + int16 LE   2 B, big-endian

Wheel velocities travel in mm/s as signed 16-bit integers. The CRC is CRC-16/CCITT-FALSE
(polynomial 0x1021, initial value 0xFFFF) over everything after the start byte. A receiver
fed any byte stream finds the frames in it: after garbage or a corrupted frame it moves on to
the next start byte and tries again, and a stray start byte that claims a longer frame than
has arrived does not hold back a complete frame behind it.
"""

from __future__ import annotations

import binascii
import math
import struct
from dataclasses import dataclass

START = 0xA5
MAX_ROBOTS = 16
#: Largest wheel velocity a frame can carry (m/s).
MAX_SPEED = 32.767
_HEADER = 3
_PER_ROBOT = 5
_CRC = 2


class RadioError(ValueError):
    """A frame that cannot be encoded."""


@dataclass(frozen=True, slots=True)
class WheelCommand:
    """One robot's wheel velocities (m/s)."""

    id: int
    left: float
    right: float


@dataclass(frozen=True, slots=True)
class RadioFrame:
    """Everything one broadcast carries: a sequence number (0-255) and the commands."""

    sequence: int
    commands: tuple[WheelCommand, ...]


def crc16(data: bytes) -> int:
    """CRC-16/CCITT-FALSE: polynomial 0x1021, initial 0xFFFF, no reflection, no final xor
    (the standard library's ``binascii.crc_hqx`` from that initial value; a bit-by-bit loop
    in Python cost 0.1 ms a frame)."""
    return binascii.crc_hqx(data, 0xFFFF)


def _to_fixed(speed: float, robot_id: int, wheel: str) -> int:
    if not math.isfinite(speed):
        raise RadioError(f"robot {robot_id}: {wheel} wheel velocity is not finite")
    if abs(speed) > MAX_SPEED:
        raise RadioError(f"robot {robot_id}: {wheel} wheel velocity {speed} m/s is beyond "
                         f"+-{MAX_SPEED} m/s")
    return round(speed * 1000.0)


def encode(frame: RadioFrame) -> bytes:
    """The bytes of one broadcast frame."""
    return encode_commands(frame.sequence, [(c.id, c.left, c.right) for c in frame.commands])


def encode_commands(sequence: int, commands: list[tuple[int, float, float]]) -> bytes:
    """The bytes of one broadcast frame of ``commands`` (id, left, right in m/s), without
    building its ``RadioFrame``: the broadcaster's, on every frame's way to the robots."""
    if not 0 <= sequence <= 255:
        raise RadioError(f"sequence {sequence} is not a byte")
    count = len(commands)
    if count > MAX_ROBOTS:
        raise RadioError(f"{count} robots: a frame carries at most {MAX_ROBOTS}")
    fields, seen = [count, sequence], set()
    for robot_id, left, right in commands:
        if not 0 <= robot_id <= 255:
            raise RadioError(f"robot id {robot_id} is not a byte")
        if robot_id in seen:
            raise RadioError(f"robot {robot_id} appears twice in one frame")
        seen.add(robot_id)
        fields += (robot_id, _to_fixed(left, robot_id, "left"),
                   _to_fixed(right, robot_id, "right"))
    body = _BODIES[count].pack(*fields)  # one pack for the whole body
    return _START + body + crc16(body).to_bytes(2, "big")


_START = bytes([START])
#: The packing of a frame's body by its robot count: count, sequence, (id, left, right)s.
_BODIES = [struct.Struct("<BB" + "Bhh" * n) for n in range(MAX_ROBOTS + 1)]


def stop_all(ids: list[int], sequence: int) -> bytes:
    """A frame that stops the given robots."""
    return encode(RadioFrame(sequence, tuple(WheelCommand(i, 0.0, 0.0) for i in ids)))


class RadioReceiver:
    """Finds radio frames in a byte stream fed in pieces of any size (a dongle's view).

    ``frames_ok`` and ``bytes_skipped`` count what it found and what it had to throw away;
    ``errors`` counts frames dropped for a bad CRC or length.
    """

    def __init__(self) -> None:
        self._buffer = bytearray()
        self.frames_ok = 0
        self.errors = 0
        self.bytes_skipped = 0

    def feed(self, data: bytes) -> list[RadioFrame]:
        """Take more bytes; return every complete, valid frame now available."""
        self._buffer += data
        out = []
        while True:
            start = self._buffer.find(START)
            if start < 0:
                self.bytes_skipped += len(self._buffer)
                self._buffer.clear()
                return out
            if start:
                self.bytes_skipped += start
                del self._buffer[:start]
            if len(self._buffer) < 2:
                return out
            count = self._buffer[1]
            if count > MAX_ROBOTS:
                self._resync()
                continue
            size = _HEADER + _PER_ROBOT * count + _CRC
            if len(self._buffer) < size:
                # A stray start byte may claim a frame longer than what has come; a complete,
                # valid frame starting later in the buffer proves it was garbage.
                later = self._complete_frame_after_start()
                if later is None:
                    return out
                self.errors += 1
                self.bytes_skipped += later
                del self._buffer[:later]
                continue
            raw = bytes(self._buffer[:size])
            frame = _parse(raw)
            if frame is None:
                self._resync()
                continue
            del self._buffer[:size]
            self.frames_ok += 1
            out.append(frame)

    def _complete_frame_after_start(self) -> int | None:
        """Offset of the first later start byte that begins a complete, valid frame."""
        at = self._buffer.find(START, 1)
        while at >= 0:
            if len(self._buffer) - at >= 2:
                count = self._buffer[at + 1]
                size = _HEADER + _PER_ROBOT * count + _CRC
                if count <= MAX_ROBOTS and len(self._buffer) - at >= size and _parse(
                        bytes(self._buffer[at:at + size])) is not None:
                    return at
            at = self._buffer.find(START, at + 1)
        return None

    def _resync(self) -> None:
        """Drop this start byte: the real frame, if any, begins at a later one."""
        self.errors += 1
        self.bytes_skipped += 1
        del self._buffer[:1]


def _parse(raw: bytes) -> RadioFrame | None:
    body, (crc,) = raw[1:-_CRC], struct.unpack(">H", raw[-_CRC:])
    if crc16(body) != crc:
        return None
    count, sequence = body[0], body[1]
    commands = []
    for k in range(count):
        robot_id, left, right = struct.unpack_from("<Bhh", body, 2 + _PER_ROBOT * k)
        commands.append(WheelCommand(robot_id, left / 1000.0, right / 1000.0))
    if len({c.id for c in commands}) != count:
        return None
    return RadioFrame(sequence, tuple(commands))
