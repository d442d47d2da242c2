"""The commands sent to the own robots, kept by the time of the frame each answered, so that
a frame tracked late is predicted with the commands in force when it was taken."""

from __future__ import annotations

from collections import deque

from mi20.estimator.motion import Control


class CommandHistory:
    """The last ``size`` sets of commands, each with the timestamp (s, the camera's clock)
    of the frame it was decided on (or of when it acts: the caller's choice of clock)."""

    def __init__(self, size: int = 64) -> None:
        self._held: deque[tuple[float, dict[int, Control]]] = deque(maxlen=size)

    def record(self, decided: float, controls: dict[int, Control]) -> None:
        """Keep ``controls`` (by robot id) as in force from ``decided`` (s) on."""
        self._held.append((decided, controls))

    def at(self, timestamp: float) -> dict[int, Control]:
        """The commands in force for a frame taken at ``timestamp``: the latest decided on
        a frame no later than it; the oldest held if every one is later; none (standing
        still) before the first."""
        for decided, controls in reversed(self._held):
            if decided <= timestamp:
                return controls
        return self._held[0][1] if self._held else {}

    def between(self, start: float, end: float) -> list[tuple[float, dict[int, Control]]]:
        """The commands in force from ``start`` to ``end`` (s).

        Returns
        -------
        list of (float, dict of int to Control)
            From when, and the commands by robot id: the first from ``start`` itself (as
            ``at`` gives it), then each later change before ``end``, oldest first.
        """
        out = [(start, self.at(start))]
        out += [(t, controls) for t, controls in self._held if start < t < end]
        return out
