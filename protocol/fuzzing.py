"""Fuzzing the decoders: mutated and random inputs, and what each decoder made of them.

Sans-I/O like the rest of ``mi20.protocol``: inputs come from a seeded generator, the
decoders are called directly, and the caller times the run. A decoder may accept an input
or reject it with its own error (``ProtocolError``, or a radio receiver's counted garbage);
anything else it raises is a crash, kept with its input so that it can be replayed.
"""

from __future__ import annotations

import random
import traceback
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field

import msgpack

from mi20.geometry import Pose, Velocity
from mi20.protocol import messages, radio, ssl_vision
from mi20.world import BallDetection, BallState, RobotState, Visibility, VisionFrame, WorldState

#: Crashes kept per run (the count goes on).
KEPT_CRASHES = 10


@dataclass
class FuzzReport:
    """What one decoder made of ``inputs`` inputs."""

    target: str
    inputs: int = 0
    accepted: int = 0
    rejected: int = 0
    crashes: int = 0
    examples: list[tuple[bytes, str]] = field(default_factory=list)  # input, traceback

    def crashed(self, data: bytes) -> None:
        self.crashes += 1
        if len(self.examples) < KEPT_CRASHES:
            self.examples.append((data, traceback.format_exc()))


def seed_messages() -> list[bytes]:
    """One valid wire message of every type, the corpus the mutations start from."""
    pose = Pose(0.1, -0.2, 0.3)
    robot = RobotState(1, pose, Velocity(0.5, 0.0, 1.0), Visibility.SEEN, True, pose,
                       Pose(0.11, -0.2, 0.3))
    corpus = [
        messages.Hello("vision", "fuzz"),
        messages.Heartbeat(12.5),
        messages.Error("bad-frame", "a detail"),
        messages.WheelsMessage(1.0, ((1, 0.5, -0.5), (2, 1.0, 1.0)), 0.9),
        VisionFrame(2.0, (pose, Pose(-0.3, 0.2, -1.0)), (Pose(0.4, 0.4, 3.0),),
                    (BallDetection(0.0, 0.1),), 7, 1.5),
        WorldState(2.0, 7, (robot,), (robot,), BallState(0.0, 0.1, 0.2, 0.0), 3, 1,
                   1.5, True),
        messages.Reidentify(swap=(2, 3)),
        messages.Reidentify(poses=((2, pose), (3, Pose(0.5, 0.5, 0.0)))),
        messages.Reidentified(7, "swapped robots 2 and 3"),
    ]
    return [messages.encode(m) for m in corpus]


def seed_radio_frames() -> list[bytes]:
    """Valid radio frames: empty, one robot, and the most a frame carries."""
    frames = [radio.RadioFrame(0, ()), radio.RadioFrame(1, (radio.WheelCommand(1, 0.5, -0.5),)),
              radio.RadioFrame(255, tuple(radio.WheelCommand(i, 1.0, -1.0)
                                          for i in range(1, radio.MAX_ROBOTS + 1)))]
    return [radio.encode(f) for f in frames]


def seed_ssl_vision_packets() -> list[bytes]:
    """SSL-Vision packets: two cameras' frames (robots of both teams, a ball, one robot
    without an id) and a geometry packet."""
    frame = VisionFrame(1.7e9, (Pose(0.1, -0.2, 0.3), Pose(-0.3, 0.2, -1.0)),
                        (Pose(0.4, 0.4, 3.0),), (BallDetection(0.0, 0.1),), 7)
    cameras = ssl_vision.split_into_cameras(frame, "blue", 2, 0.2, 2.2, 1.7e9 + 0.01,
                                            ids=(1, None))
    return [*(ssl_vision.encode(c) for c in cameras),
            ssl_vision.encode_geometry(ssl_vision.FieldSize(2.2, 1.8, 0.4, 0.15, 0.05))]


def mutations(corpus: list[bytes], rng: random.Random,
              msgpack_corpus: bool = True) -> Iterator[bytes]:
    """An endless stream of inputs: each a seed mutated one to four times, a splice of two
    seeds, random bytes, or (for a corpus of msgpack messages) random msgpack, well-formed
    but of any shape."""
    while True:
        kind = rng.random()
        if kind < 0.1:
            yield rng.randbytes(rng.randrange(0, 300))
        elif kind < 0.2 and msgpack_corpus:
            yield _random_msgpack(rng, corpus)
        elif kind < 0.3:
            a, b = rng.choice(corpus), rng.choice(corpus)
            yield a[:rng.randrange(len(a) + 1)] + b[rng.randrange(len(b) + 1):]
        else:
            data = bytearray(rng.choice(corpus))
            for _ in range(rng.randint(1, 4)):
                _mutate(data, rng)
            yield bytes(data)


def _mutate(data: bytearray, rng: random.Random) -> None:
    """One change in place: a bit flipped, a byte set (often to a boundary value), bytes
    inserted, deleted or repeated, or the tail cut off."""
    how = rng.randrange(6)
    at = rng.randrange(len(data) + 1)
    if how == 0 and data:
        data[at % len(data)] ^= 1 << rng.randrange(8)
    elif how == 1 and data:
        data[at % len(data)] = rng.choice((0x00, 0x7F, 0x80, 0xC0, 0xC1, 0xFF,
                                           rng.randrange(256)))
    elif how == 2:
        data[at:at] = rng.randbytes(rng.randint(1, 8))
    elif how == 3:
        del data[at:at + rng.randint(1, 8)]
    elif how == 4 and data:
        end = min(len(data), at + rng.randint(1, 16))
        data[at:at] = data[at:end] * rng.randint(1, 4)
    else:
        del data[at:]


def _random_msgpack(rng: random.Random, corpus: list[bytes]) -> bytes:
    """A well-formed msgpack map of random keys and values, often with a real message's
    type and version so that the parsers behind them are reached."""
    real = msgpack.unpackb(rng.choice(corpus), raw=False)
    value = {k: _random_value(rng, 2) if rng.random() < 0.5 else v for k, v in real.items()}
    for _ in range(rng.randrange(3)):
        value[rng.choice(("x", "own", "ball", "type", "robots", "t", "commands"))] = \
            _random_value(rng, 2)
    if rng.random() < 0.2:
        value = _random_value(rng, 3)
    return msgpack.packb(value, use_bin_type=True)


def _random_value(rng: random.Random, depth: int):
    choice = rng.randrange(9 if depth > 0 else 7)
    if choice == 0:
        return None
    if choice == 1:
        return rng.choice((True, False))
    if choice == 2:
        return rng.choice((0, -1, 1, 2**31, -2**63, 2**64 - 1, rng.randrange(-1000, 1000)))
    if choice == 3:
        return rng.choice((0.0, -0.0, 1e308, -1e-308, float("nan"), float("inf"),
                           rng.uniform(-10.0, 10.0)))
    if choice == 4:
        return rng.choice(("", "vision", "world", "x" * 300, "\u00e9"))
    if choice == 5:
        return rng.randbytes(rng.randrange(8))
    if choice == 6:
        return rng.randrange(-128, 128)
    if choice == 7:
        return [_random_value(rng, depth - 1) for _ in range(rng.randrange(4))]
    return {rng.choice(("x", "y", "theta", "id", "type", 1)): _random_value(rng, depth - 1)
            for _ in range(rng.randrange(4))}


def fuzz_messages(inputs: int, seed: int = 0,
                  decode: Callable[[bytes], object] = messages.decode,
                  progress: Callable[[int], None] | None = None) -> FuzzReport:
    """``inputs`` mutated and random inputs through the wire-message decoder: each is a
    message or a ``ProtocolError``."""
    stream = mutations(seed_messages(), random.Random(seed))
    return _through("wire messages", stream, inputs, decode, progress)


def _through(target: str, stream: Iterator[bytes], inputs: int,
             decode: Callable[[bytes], object],
             progress: Callable[[int], None] | None) -> FuzzReport:
    """``inputs`` of ``stream`` through ``decode``: each must return or raise a
    ``ProtocolError`` (rejected); anything else is a crash, kept with its input."""
    report = FuzzReport(target)
    for k in range(inputs):
        data = next(stream)
        report.inputs += 1
        try:
            decode(data)
        except messages.ProtocolError:
            report.rejected += 1
        except Exception:  # any other error is what fuzzing looks for
            report.crashed(data)
        else:
            report.accepted += 1
        if progress and (k + 1) % 10_000 == 0:
            progress(10_000)
    return report


def fuzz_radio(inputs: int, seed: int = 0,
               progress: Callable[[int], None] | None = None) -> FuzzReport:
    """``inputs`` mutated and random chunks fed, as one stream, to a radio receiver (a
    dongle's view: frames split and run together at any byte). The receiver must never
    raise; ``accepted`` counts the frames it found, ``rejected`` the frames it dropped."""
    report = FuzzReport("radio frames")
    stream = mutations(seed_radio_frames(), random.Random(seed), msgpack_corpus=False)
    receiver = radio.RadioReceiver()
    for k in range(inputs):
        data = next(stream)
        report.inputs += 1
        try:
            receiver.feed(data)
        except Exception:  # a receiver must never raise
            report.crashed(data)
            report.accepted, report.rejected = _counted(report, receiver)
            receiver = radio.RadioReceiver()  # a crashed one may hold a broken buffer
        if progress and (k + 1) % 10_000 == 0:
            progress(10_000)
    report.accepted, report.rejected = _counted(report, receiver)
    return report


def fuzz_ssl_vision(inputs: int, seed: int = 0,
                    progress: Callable[[int], None] | None = None) -> FuzzReport:
    """``inputs`` mutated and random inputs through the SSL-Vision decoder, each frame it
    accepts merged as the vision receiver merges them: each input is a packet or a
    ``ProtocolError``, and the merger never raises (a crashed one starts afresh)."""
    stream = mutations(seed_ssl_vision_packets(), random.Random(seed), msgpack_corpus=False)
    mergers = [ssl_vision.CameraMerger()]

    def decode(data: bytes) -> None:
        frame, _ = ssl_vision.decode(data)
        if frame is not None:
            try:
                mergers[0].add(frame)
            except Exception:
                mergers[0] = ssl_vision.CameraMerger()  # it may hold a broken capture
                raise

    return _through("SSL-Vision packets", stream, inputs, decode, progress)


def _counted(report: FuzzReport, receiver: radio.RadioReceiver) -> tuple[int, int]:
    """The report's frames found and dropped with those of this receiver added."""
    return report.accepted + receiver.frames_ok, report.rejected + receiver.errors
