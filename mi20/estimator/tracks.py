"""Tracks: robots of one kind followed from frame to frame, row k being filter k of a bank.

Each track has an identity (an own robot's radio id, an opponent's track number), a nearest
gate radius (m) that grows while it finds no detection, when it was last seen (s), whether
it is seen, coasting or lost (as codes, so a whole kind is tested at once), and (own robots)
how far it follows its commands (``mi20.estimator.trust``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from mi20.world import Visibility

SEEN, COASTING, LOST = 0, 1, 2
#: A state code's visibility.
VISIBILITY = (Visibility.SEEN, Visibility.COASTING, Visibility.LOST)


def _empty(dtype: type = float) -> np.ndarray:
    return np.zeros(0, dtype=dtype)


@dataclass(slots=True)
class Tracks:
    """The bookkeeping of a bank's filters, one entry per row."""

    ids: list[int] = field(default_factory=list)
    threshold: np.ndarray = field(default_factory=_empty)
    last_seen: np.ndarray = field(default_factory=_empty)
    state: np.ndarray = field(default_factory=lambda: _empty(np.int8))
    trust: np.ndarray = field(default_factory=_empty)

    def __len__(self) -> int:
        return len(self.ids)

    def add(self, track_id: int, threshold: float, last_seen: float = math.nan,
            trust: float = 0.0) -> None:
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
        return [VISIBILITY[code] for code in self.state]

    @property
    def never_seen(self) -> bool:
        """No track has taken a detection yet: the first frame assigns them all."""
        return bool(len(self)) and bool(np.isnan(self.last_seen).all())

    def row_of(self, track_id: int) -> int:
        return self.ids.index(track_id)
