"""The SSL log file container: the header and messages as ssl-go-tools writes them
(big-endian), read back in order; a bad or cut log named by its byte offset."""

import struct

import pytest

from mi20.protocol import ssl_log
from mi20.protocol.ssl_log import LogError, Record

# put together by hand: "SSL_LOG_FILE", version 1, then a tracker message (type 5) of 3
# bytes received at 1.5 s (1_500_000_000 ns)
BY_HAND = (b"SSL_LOG_FILE" + b"\x00\x00\x00\x01"
           + struct.pack(">q", 1_500_000_000) + b"\x00\x00\x00\x05" + b"\x00\x00\x00\x03"
           + b"abc")


def test_a_log_put_together_by_hand_reads_back():
    [record] = ssl_log.read(BY_HAND)
    assert record == Record(1_500_000_000, ssl_log.SSL_VISION_TRACKER_2020, b"abc", 16)


def test_what_we_write_is_what_the_league_s_tools_read():
    data = ssl_log.HEADER + ssl_log.encode(Record(1_500_000_000, 5, b"abc"))
    assert data == BY_HAND
    assert ssl_log.SSL_VISION_2014 == 4 and ssl_log.SSL_INDEX_2021 == 6


@pytest.mark.parametrize(("data", "offset", "problem"), [
    (b"SSL_LOG", 0, "too short for the SSL log header"),
    (b"NOT_A_LOG_AT_ALL", 0, "not an SSL log file"),
    (b"SSL_LOG_FILE\x00\x00\x00\x02", 12, "format version 2, not 1"),
    (BY_HAND[:-1], 16, "cut short: a tracker message of 3 bytes has only 2"),
    (BY_HAND + b"\x00\x00", 35, "cut short: 2 bytes where a message's 16-byte head"),
    (BY_HAND + struct.pack(">qii", 0, 4, -1), 35, "a message of -1 bytes"),
])
def test_a_bad_log_is_named_by_its_offset_after_everything_before_it(data, offset, problem):
    reader = ssl_log.read(data)
    before = []
    with pytest.raises(LogError) as caught:
        before.extend(reader)
    assert caught.value.offset == offset and problem in str(caught.value)
    assert str(caught.value).startswith(f"at byte {offset}: ")
    assert len(before) == (1 if offset > 16 else 0)  # the good message came first
