"""Tracks: robots of one kind followed from frame to frame, row k being filter k of a bank.

Each track has an identity (an own robot's radio id, an opponent's track number) and its
gate, last sighting, state and trust, as columns: states are codes, so that a whole kind is
tested at once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from mi20.world import Visibility

if TYPE_CHECKING:
    from mi20.estimator.gating import GatingConfig

SEEN, COASTING, LOST = 0, 1, 2
#: A state code's visibility.
VISIBILITY = (Visibility.SEEN, Visibility.COASTING, Visibility.LOST)


def _empty(dtype: type = float) -> np.ndarray:
    """An empty column of a track attribute."""
    return np.zeros(0, dtype=dtype)


@dataclass(slots=True)
class Tracks:
    """The bookkeeping of a bank's filters, one entry per row.

    Attributes
    ----------
    ids : list of int
        Each track's identity.
    threshold : numpy.ndarray, shape (n,)
        The nearest gate's radius (m).
    last_seen : numpy.ndarray, shape (n,)
        When the track last took a detection (s; NaN: never).
    state : numpy.ndarray of int8, shape (n,)
        ``SEEN``, ``COASTING`` or ``LOST``.
    trust : numpy.ndarray, shape (n,)
        How far an own robot follows its commands (``mi20.estimator.trust``).
    """

    ids: list[int] = field(default_factory=list)
    threshold: np.ndarray = field(default_factory=_empty)
    last_seen: np.ndarray = field(default_factory=_empty)
    state: np.ndarray = field(default_factory=lambda: _empty(np.int8))
    trust: np.ndarray = field(default_factory=_empty)

    def __len__(self) -> int:
        return len(self.ids)

    def add(self, track_id: int, threshold: float, last_seen: float = math.nan,
            trust: float = 0.0) -> None:
        """A new track, seen, at the end."""
        self.ids.append(track_id)
        self.threshold = np.append(self.threshold, threshold)
        self.last_seen = np.append(self.last_seen, last_seen)
        self.state = np.append(self.state, np.int8(SEEN))
        self.trust = np.append(self.trust, trust)

    def keep(self, rows: np.ndarray) -> None:
        """Keep only these tracks (indices, in order), as ``FilterBank.keep`` does."""
        self.ids = [self.ids[k] for k in rows]
        self.threshold = self.threshold[rows]
        self.last_seen = self.last_seen[rows]
        self.state = self.state[rows]
        self.trust = self.trust[rows]

    @property
    def active(self) -> np.ndarray:
        """Seen or coasting: its prediction is trusted enough to correct and gate."""
        return self.state != LOST

    @property
    def visibility(self) -> list[Visibility]:
        """Each track's state as the world state reports it."""
        return [VISIBILITY[code] for code in self.state]

    @property
    def never_seen(self) -> bool:
        """No track has taken a detection yet: the first frame assigns them all."""
        return bool(self.ids) and all(map(math.isnan, self.last_seen.tolist()))

    def row_of(self, track_id: int) -> int:
        """The row of the track with this identity (ValueError if there is none)."""
        return self.ids.index(track_id)

    def bookkeep(self, matched: np.ndarray, now: float, gating: GatingConfig,
                 timeout: float, drop: bool) -> tuple[np.ndarray, np.ndarray]:
        """After the measurement update, in place: the matched rows are seen, the others
        coast with a growing threshold and, ``timeout`` s unseen, are lost or (``drop``)
        to be dropped (``_track_kernels.bookkeep``).

        Parameters
        ----------
        matched : numpy.ndarray of int64, shape (k,)
            The rows that took a detection, sorted.
        now : float
            The frame's time (s).
        gating : GatingConfig
            The threshold, its growth and its largest value.
        timeout : float
            How long (s) a track may go unseen.
        drop : bool
            Whether such a track is dropped (opponents) rather than lost (own robots).

        Returns
        -------
        newly_lost : numpy.ndarray of int64
            The rows lost just now.
        kept : numpy.ndarray of int64
            The rows to keep (``keep`` them when some were dropped).
        """
        import mi20.estimator._track_kernels as track_kernels  # compiled on first use

        return track_kernels.bookkeep(self.state, self.last_seen, self.threshold, matched, now,
                                      gating.threshold, gating.growth, gating.max_threshold,
                                      timeout, drop)
