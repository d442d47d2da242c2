"""Gating: which anonymous measurement belongs to which prediction.

``nearest`` is the paper's: each prediction takes the closest measurement under its distance
threshold (closest pairs first, each measurement used once), and a prediction that finds none
has its threshold enlarged for the next frame. ``global`` is an optimal assignment
(``scipy.optimize.linear_sum_assignment``) on the squared Mahalanobis distance of the
innovation; a pair is admissible inside the chi-square gate or, as with ``nearest``, within
the track's distance threshold (a collision can push a robot further than its covariance
says, and a coasting track must be able to find its robot again).
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum

import numpy as np
from scipy.optimize import linear_sum_assignment
from scipy.stats import chi2

from mi20.checks import require


class GatingMethod(StrEnum):
    NEAREST = "nearest"
    GLOBAL = "global"


@dataclass(frozen=True, slots=True)
class GatingSettings:
    """``threshold`` (m) is the nearest gate, grown by ``growth`` up to ``max_threshold``
    while a track finds nothing; ``probability`` sets the chi-square gate of ``global``;
    ``partial`` is global gating's prior that a collision correction was only partly right
    (the robot ended between its prediction and its correction), the rest split evenly
    between the correction right and wrong (``_gating_kernels.hypothesis_gate_costs``)."""

    method: GatingMethod = GatingMethod.NEAREST
    threshold: float = 0.05
    growth: float = 1.5
    max_threshold: float = 0.30
    probability: float = 0.9999
    partial: float = 0.2

    def __post_init__(self) -> None:
        object.__setattr__(self, "method", GatingMethod(self.method))
        require(self.threshold > 0, "threshold", "must be positive")
        require(self.max_threshold >= self.threshold, "max_threshold", "must be at least threshold")
        require(self.growth >= 1.0, "growth", "must be at least 1")
        require(0.0 < self.probability < 1.0, "probability", "must lie strictly between 0 and 1")
        require(0.0 <= self.partial <= 1.0, "partial", "must lie between 0 and 1")

    def gate(self, dof: int) -> float:
        """Squared Mahalanobis distance under which a measurement may be taken."""
        return float(chi2.ppf(self.probability, dof))


Pairs = list[tuple[int, int]]


def nearest(predicted: np.ndarray, measured: np.ndarray, thresholds: np.ndarray) -> Pairs:
    """Closest-first matching of predicted (n, 2) to measured (m, 2) positions: each pair is
    taken if both are free and the distance is under the prediction's threshold (compiled:
    ``mi20.estimator._gating_kernels.nearest``)."""
    if len(predicted) == 0 or len(measured) == 0:
        return []
    from mi20.estimator import _gating_kernels as gating_kernels

    pairs = gating_kernels.nearest(np.ascontiguousarray(predicted, dtype=float),
                                 np.ascontiguousarray(measured, dtype=float),
                                 np.ascontiguousarray(thresholds, dtype=float))
    return [(int(r), int(c)) for r, c in pairs]


def gate_costs(z_hat: np.ndarray, inverse_s: np.ndarray, measured: np.ndarray,
               thresholds: np.ndarray, gate: float) -> tuple[np.ndarray, np.ndarray]:
    """Squared Mahalanobis distances (n, m) between predicted measurements (n, 3), with the
    inverses of their covariances (n, 3, 3), and measured rows (m, 3), the heading residual
    wrapped; and which pairs are admissible: inside the chi-square ``gate`` or within the
    track's distance threshold (m); inadmissible pairs cost more than any admissible
    assignment (give them to ``assign_gated``). Compiled: ``_gating_kernels.gate_costs``."""
    from mi20.estimator import _gating_kernels as gating_kernels

    return gating_kernels.gate_costs(np.ascontiguousarray(z_hat, dtype=float),
                                   np.ascontiguousarray(inverse_s, dtype=float),
                                   np.ascontiguousarray(measured, dtype=float),
                                   np.ascontiguousarray(thresholds, dtype=float), gate)


def global_assignment(costs: np.ndarray, admissible: np.ndarray) -> Pairs:
    """Optimal one-to-one assignment minimising the total cost over the admissible pairs
    (a boolean matrix like ``costs``); inadmissible pairs are never returned."""
    if costs.size == 0:
        return []
    big = float(costs.max()) * 1e3 + 1e6  # any admissible pair first, then the least cost
    return _assigned(np.where(admissible, costs, big), admissible)


def _assigned(bounded: np.ndarray, admissible: np.ndarray) -> Pairs:
    """The optimal assignment of costs that already price inadmissible pairs out."""
    rows, cols = linear_sum_assignment(bounded)
    keep = admissible[rows, cols]
    return list(zip(rows[keep].tolist(), cols[keep].tolist(), strict=True))


def assign_gated(costs: np.ndarray, admissible: np.ndarray) -> Pairs:
    """``global_assignment`` of costs from ``gate_costs``, inadmissible pairs priced out."""
    return _assigned(costs, admissible) if costs.size else []


def distances(predicted: np.ndarray, measured: np.ndarray) -> np.ndarray:
    """Euclidean distances (n, m) between predicted and measured positions."""
    return np.linalg.norm(predicted[:, None, :] - measured[None, :, :], axis=2)
