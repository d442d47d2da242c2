"""The multi-object tracking field's measures, CLEAR-MOT (MOTA, MOTP, ID switches,
fragmentations) and IDF1, computed by py-motmetrics from the truth and an estimate
(docs/evaluation.md, "The standard metrics").

A run is accumulated frame by frame in one ``MotRun`` (motmetrics' ``MOTAccumulator``), its
counts taken once at the end (``MotRun.counts``: small numbers, cheap to send from a worker),
and a cell's runs combined by motmetrics' own merge (``MotScores.of``), which sums the counts
and forms MOTA, MOTP and IDF1 from the sums, as it does for a benchmark's sequences.
motmetrics (and pandas under it) is imported on first use, not with the package.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, fields

import numpy as np

from mi20.geometry import MIROSOT_HALF_SIDE

#: A track matches a true robot within this distance of its centre (m): half a MiroSoT
#: robot's side, so an estimate still on the robot's body counts and one on its neighbour
#: (two touching robots' centres lie a side apart) does not.
THRESHOLD = MIROSOT_HALF_SIDE

#: What motmetrics computes per run: the scores and every count they are formed from.
METRICS = ("mota", "motp", "idf1", "num_switches", "num_fragmentations", "num_misses",
           "num_false_positives", "num_objects", "num_predictions", "num_detections",
           "num_matches", "idtp", "idfp", "idfn")

#: A frame: the ids and (x, y) positions (m) of the true robots or of the tracks.
Points = tuple[tuple[int, ...], np.ndarray]


def _motmetrics():
    """motmetrics, imported once it is needed (it brings pandas: 0.5 s)."""
    import motmetrics

    return motmetrics


def distances(truth: np.ndarray, tracks: np.ndarray, threshold: float = THRESHOLD) -> np.ndarray:
    """The Euclidean distances (m) between true robots (rows) and tracks (columns), NaN
    (no match allowed, motmetrics' convention) beyond ``threshold``."""
    d = np.sqrt(_motmetrics().distances.norm2squared_matrix(truth, tracks))
    d[~(d <= threshold)] = np.nan
    return d


class MotRun:
    """One run's frames, accumulated by motmetrics."""

    def __init__(self, threshold: float = THRESHOLD) -> None:
        self.accumulator = _motmetrics().MOTAccumulator(auto_id=True)
        self.threshold = threshold
        self.frames = 0

    def update(self, truth_ids: Sequence[int], truth_xy: np.ndarray, track_ids: Sequence[int],
               track_xy: np.ndarray) -> None:
        """One frame: the true robots' and the tracks' ids and (x, y) rows (m)."""
        self.accumulator.update(list(truth_ids), list(track_ids),
                                distances(np.reshape(truth_xy, (-1, 2)),
                                          np.reshape(track_xy, (-1, 2)), self.threshold))
        self.frames += 1

    def counts(self) -> dict[str, float] | None:
        """motmetrics' figures of the run (``METRICS``), None for a run without a frame."""
        if not self.frames:
            return None
        host = _motmetrics().metrics.create()
        cached = host.compute(self.accumulator, metrics=list(METRICS), return_dataframe=False,
                              return_cached=True)
        return {name: float(cached[name]) for name in METRICS}


@dataclass(frozen=True, slots=True)
class MotScores:
    """CLEAR-MOT and IDF1 over a cell's runs (motmetrics' merge of them).

    Attributes
    ----------
    mota, idf1 : float
        Shares (1 is perfect; MOTA can be negative); nan without a true robot.
    motp_mm : float
        The mean distance of a matched track from its robot (mm).
    switches, fragmentations, misses, false_positives, objects : int
        ID switches, a robot's track interrupted, true robots without a track, tracks on
        no robot, and true robots (each counted per frame but the switches and
        fragmentations).
    """

    mota: float
    motp_mm: float
    idf1: float
    switches: int
    fragmentations: int
    misses: int
    false_positives: int
    objects: int

    @classmethod
    def of(cls, runs: Iterable[dict[str, float] | None]) -> MotScores | None:
        """The scores of the runs' counts (``MotRun.counts``) merged; None if none has any."""
        partials = [r for r in runs if r is not None]
        if not partials:
            return None
        host = _motmetrics().metrics.create()
        merged = host.compute_overall(partials, metrics=list(METRICS), return_dataframe=False)
        return cls(float(merged["mota"]), 1000.0 * float(merged["motp"]),
                   float(merged["idf1"]), int(merged["num_switches"]),
                   int(merged["num_fragmentations"]), int(merged["num_misses"]),
                   int(merged["num_false_positives"]), int(merged["num_objects"]))

    def as_dict(self) -> dict[str, float | int | None]:
        """As results.json has them: floats to 4 decimals, None for nan."""
        out: dict[str, float | int | None] = {}
        for f in fields(self):
            value = getattr(self, f.name)
            out[f.name] = (None if math.isnan(value) else round(value, 4)) if isinstance(
                value, float) else value
        return out
