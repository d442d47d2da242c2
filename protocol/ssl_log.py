"""The SSL log file container, without I/O: what ssl-go-tools' logger writes and its tools
read. A header (``SSL_LOG_FILE``, then the format version 1 as a big-endian int32), then
messages, each a big-endian int64 receive time (ns), int32 type and int32 size, then its
bytes. The league's types carry SSL-Vision and tracker packets; mi20's own messages use
types of their own (``MI20_*``), which the league's tools pass over as unknown.
"""

from __future__ import annotations

import struct
from collections.abc import Iterator
from dataclasses import dataclass

MAGIC = b"SSL_LOG_FILE"
VERSION = 1
HEADER = MAGIC + struct.pack(">i", VERSION)
RECORD_HEAD = struct.Struct(">qii")  # receive time (ns), type, size

# the league's message types (ssl-go-tools, persistence/message.go)
BLANK, UNKNOWN = 0, 1
SSL_VISION_2010, SSL_REFBOX_2013, SSL_VISION_2014 = 2, 3, 4
SSL_VISION_TRACKER_2020, SSL_INDEX_2021 = 5, 6
# mi20's own: msgpack messages of PROTOCOL.md, and the run's settings
MI20_META = 2000  # msgpack map: mi20's version, the estimator's configuration, start
MI20_VISION = 2001  # a vision frame as the estimator took it in
MI20_WHEELS = 2002  # wheel commands as the estimator took them in
MI20_WORLD = 2003  # a world state as the estimator published it
MI20_CONTROL = 2004  # a re-identification request as the estimator carried it out
MI20_TRUTH = 2005  # the simulated field's truth
NAMES = {BLANK: "blank", UNKNOWN: "unknown", SSL_VISION_2010: "SSL-Vision 2010",
         SSL_REFBOX_2013: "referee 2013", SSL_VISION_2014: "SSL-Vision",
         SSL_VISION_TRACKER_2020: "tracker", SSL_INDEX_2021: "index", MI20_META: "mi20 meta",
         MI20_VISION: "mi20 vision", MI20_WHEELS: "mi20 wheels", MI20_WORLD: "mi20 world",
         MI20_CONTROL: "mi20 control", MI20_TRUTH: "mi20 truth"}
#: The largest message taken (bytes): far more than any packet or world state.
MAX_RECORD = 16 * 1024 * 1024


class LogError(ValueError):
    """A log that cannot be read on: ``offset`` is where (bytes from the start of the
    uncompressed log) and the message says what is wrong there."""

    def __init__(self, offset: int, message: str) -> None:
        super().__init__(f"at byte {offset}: {message}")
        self.offset = offset


@dataclass(frozen=True, slots=True)
class Record:
    """One logged message: when it was received (ns, Unix time), its type, its bytes, and
    where it starts in the log."""

    timestamp: int
    type: int
    data: bytes
    offset: int = 0


def encode(record: Record) -> bytes:
    """One message as the log stores it."""
    return RECORD_HEAD.pack(record.timestamp, record.type, len(record.data)) + record.data


def read(data: bytes) -> Iterator[Record]:
    """The messages of a whole log, in order; LogError, naming the byte, at the first
    thing that is wrong (every message before it has been given)."""
    if len(data) < len(HEADER):
        raise LogError(0, f"{len(data)} bytes is too short for the SSL log header")
    if data[:len(MAGIC)] != MAGIC:
        raise LogError(0, f"not an SSL log file (it starts {data[:len(MAGIC)]!r})")
    (version,) = struct.unpack_from(">i", data, len(MAGIC))
    if version != VERSION:
        raise LogError(len(MAGIC), f"format version {version}, not {VERSION}")
    at = len(HEADER)
    while at < len(data):
        if len(data) - at < RECORD_HEAD.size:
            raise LogError(at, f"cut short: {len(data) - at} bytes where a message's "
                               f"{RECORD_HEAD.size}-byte head should be")
        timestamp, kind, size = RECORD_HEAD.unpack_from(data, at)
        if not 0 <= size <= MAX_RECORD:
            raise LogError(at, f"a message of {size} bytes (at most {MAX_RECORD})")
        start = at + RECORD_HEAD.size
        if len(data) - start < size:
            raise LogError(at, f"cut short: a {NAMES.get(kind, kind)} message of {size} "
                               f"bytes has only {len(data) - start}")
        yield Record(timestamp, kind, data[start:start + size], at)
        at = start + size
