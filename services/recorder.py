"""Recording a run as an SSL log file (``mi20.protocol.ssl_log``): the header, then each
message with the time it was received. A file name ending in ``.gz`` is gzip-compressed,
as ssl-go-tools' logger does."""

from __future__ import annotations

import gzip
import time
from pathlib import Path
from typing import TYPE_CHECKING

import msgpack

from mi20 import __version__
from mi20.estimator.settings import EstimatorConfig, to_mapping
from mi20.geometry import Pose
from mi20.protocol import ssl_log
from mi20.runtime.autoreid import AutoReidConfig

if TYPE_CHECKING:
    from mi20.runtime.session import LatencyConfig, Session


class Recorder:
    """Writes one log; ``close`` flushes it. Writing is buffered: a message costs a few
    microseconds in the event loop."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        # kept open for the whole run, closed by close()
        opener = gzip.open if self.path.suffix == ".gz" else open
        self._file = opener(self.path, "wb")
        self._file.write(ssl_log.HEADER)
        self.written = 0

    def write(self, kind: int, data: bytes, received_ns: int | None = None) -> None:
        """One message of type ``kind``, received at ``received_ns`` (Unix time, ns; now
        if not given)."""
        stamp = time.time_ns() if received_ns is None else received_ns
        self._file.write(ssl_log.encode(ssl_log.Record(stamp, kind, data)))
        self.written += 1

    def close(self) -> None:
        self._file.close()


def meta(session: Session, own: dict[int, Pose] | None) -> bytes:
    """The run's settings as the log's first message (msgpack): mi20's version, the
    estimator's configuration, and how it starts and compensates, so that a replay can
    start the same estimator."""
    detector = session.detector
    return meta_of(session.config, own, session.line_up, session.from_ids,
                   session.compensation,
                   autoreid=detector.settings if detector is not None else None)


def meta_of(config: EstimatorConfig, own: dict[int, Pose] | None, line_up: int = 0,
            from_ids: bool = False, compensation: LatencyConfig | None = None,
            recorded_by: str = "estimator", autoreid: AutoReidConfig | None = None) -> bytes:
    """``meta`` from the settings themselves; ``recorded_by``: ``estimator`` (its own
    inputs, in its order: a replay is bit for bit) or ``links`` (``mi20 record``)."""
    return msgpack.packb({
        "mi20": __version__,
        "recorded_by": recorded_by,
        "estimator": to_mapping(config),
        "own": None if own is None else [[i, p.x, p.y, p.theta] for i, p in sorted(own.items())],
        "line_up": line_up,
        "from_ids": from_ids,
        "compensation": None if compensation is None else _without(compensation,
                                                                     "compensate"),
        "autoreid": None if autoreid is None else _without(autoreid, "enabled"),
    }, use_bin_type=True, use_single_float=False)


def _without(settings: LatencyConfig | AutoReidConfig, switch: str) -> dict:
    """Settings as the log records them: without the system's on switch (the entry is
    there only when they were in use), so that logs read as they did before the switch
    joined the settings."""
    mapping = to_mapping(settings)
    del mapping[switch]
    return mapping
