"""Gating: which anonymous measurement belongs to which prediction.

``nearest`` is the paper's (``docs/design/estimator.md``, section 2): each prediction takes the
closest measurement under its distance threshold, closest pairs first, and a prediction that
finds none has its threshold enlarged for the next frame. ``global`` is an optimal assignment
on the squared Mahalanobis distance of the innovation, a pair admissible inside the chi-square
gate or within the track's distance threshold (``docs/notes/estimator.md``, "Gating"). The
estimator picks the method once, by ``gating_for``.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum
from typing import TYPE_CHECKING, Protocol

import numpy as np

from mi20.checks import require

try:  # numpy.linalg.inv's own gufunc (see ``inverses``)
    from numpy.linalg._umath_linalg import inv as _inverse_gufunc
except ImportError:  # pragma: no cover - a numpy without it: its public inverse
    def _inverse_gufunc(matrices: np.ndarray, signature: str) -> np.ndarray:
        return np.linalg.inv(matrices)

if TYPE_CHECKING:
    from mi20.estimator.banks import FilterBank


class GatingMethod(StrEnum):
    """How detections are matched with predictions."""

    NEAREST = "nearest"
    GLOBAL = "global"


@dataclass(frozen=True, slots=True)
class GatingConfig:
    """``threshold`` (m) is the nearest gate, grown by ``growth`` up to ``max_threshold``
    while a track finds nothing; ``probability`` sets the chi-square gate of ``global``;
    ``partial`` is global gating's prior that a collision correction was only partly right
    (the robot ended between its prediction and its correction), the rest split evenly
    between the correction right and wrong (``_gating_kernels.hypothesis_gate_costs``)."""

    method: GatingMethod = GatingMethod.GLOBAL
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
        from scipy.stats import chi2  # here: loading scipy costs a settings reader 0.5-1 s

        return float(chi2.ppf(self.probability, dof))


Pairs = list[tuple[int, int]]


class Gating(Protocol):
    """One gating method: which of a bank's rows takes which detection."""

    def __call__(self, bank: FilterBank, rows: np.ndarray, detections: np.ndarray,
                 thresholds: np.ndarray, moved: np.ndarray | None) -> Pairs:
        """Match the given tracks with the detections.

        Parameters
        ----------
        bank : FilterBank
            The tracks' filters.
        rows : numpy.ndarray of int, shape (k,)
            The tracks to match, rows of ``bank``; not empty.
        detections : numpy.ndarray, shape (j, 3)
            The detections (x, y, theta); not empty.
        thresholds : numpy.ndarray, shape (k,)
            Each track's distance threshold (m).
        moved : numpy.ndarray, shape (n, 3), or None
            Per bank row, how far this frame's collision correction moved it.

        Returns
        -------
        Pairs
            (index into ``rows``, detection index) pairs.
        """
        ...


class NearestGating:
    """The paper's rule: closest pairs first, each under the track's distance threshold."""

    def __call__(self, bank: FilterBank, rows: np.ndarray, detections: np.ndarray,
                 thresholds: np.ndarray, moved: np.ndarray | None) -> Pairs:
        return nearest(bank.x[rows, :2], detections[:, :2], thresholds)


class GlobalGating:
    """The optimal assignment on Mahalanobis costs; a robot the correction moved costs its
    detection's likelihood under three hypotheses, the correction right, wrong or partly
    right (``_gating_kernels.hypothesis_gate_costs``)."""

    def __init__(self, settings: GatingConfig) -> None:
        self.chi2_gate = settings.gate(3)
        self.partial = settings.partial

    def __call__(self, bank: FilterBank, rows: np.ndarray, detections: np.ndarray,
                 thresholds: np.ndarray, moved: np.ndarray | None) -> Pairs:
        if moved is None or not moved[rows].any():
            return assign_gated(*bank.gate(rows, detections, thresholds, self.chi2_gate))
        return assign_gated(*self._hypotheses(bank, rows, detections, thresholds, moved))

    def _hypotheses(self, bank: FilterBank, rows: np.ndarray, detections: np.ndarray,
                    thresholds: np.ndarray,
                    moved: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The hypotheses' costs, with the covariance each robot had before the correction
        grew it by the move."""
        import mi20.estimator._gating_kernels as gating_kernels

        step = np.ascontiguousarray(moved[rows])
        covariance = bank.P[rows, :3, :3] - step[:, :, None] * step[:, None, :] \
            + bank.shape.measurement
        return gating_kernels.hypothesis_gate_costs(
            np.ascontiguousarray(bank.x[rows, :3]), step, inverses(covariance),
            np.ascontiguousarray(detections, dtype=float), thresholds, self.chi2_gate,
            self.partial)


def inverses(matrices: np.ndarray) -> np.ndarray:
    """``numpy.linalg.inv`` of a stack of positive definite matrices (k, m, m), without its
    checks and error state (half its time on a few 3 x 3): its own gufunc, so its very
    numbers (LAPACK's, which a hand inverse does not round alike)."""
    return _inverse_gufunc(matrices, signature="d->d")


def gating_for(settings: GatingConfig) -> Gating:
    """The gating method of ``settings``, chosen once for an estimator's life."""
    if settings.method is GatingMethod.NEAREST:
        return NearestGating()
    return GlobalGating(settings)


def nearest(predicted: np.ndarray, measured: np.ndarray, thresholds: np.ndarray) -> Pairs:
    """Closest-first matching of predicted to measured positions (``_gating_kernels.nearest``).

    Parameters
    ----------
    predicted : numpy.ndarray, shape (n, 2)
        Predicted positions (m).
    measured : numpy.ndarray, shape (m, 2)
        Measured positions (m).
    thresholds : numpy.ndarray, shape (n,)
        Each prediction's distance threshold (m).

    Returns
    -------
    Pairs
        (prediction, measurement) pairs, each under the prediction's threshold.
    """
    if len(predicted) == 0 or len(measured) == 0:
        return []
    import mi20.estimator._gating_kernels as gating_kernels

    pairs = gating_kernels.nearest(np.ascontiguousarray(predicted, dtype=float),
                                   np.ascontiguousarray(measured, dtype=float),
                                   np.ascontiguousarray(thresholds, dtype=float))
    return [(r, c) for r, c in pairs.tolist()]


def gate_costs(z_hat: np.ndarray, inverse_s: np.ndarray, measured: np.ndarray,
               thresholds: np.ndarray, gate: float) -> tuple[np.ndarray, np.ndarray]:
    """Mahalanobis costs and admissible pairs (``_gating_kernels.gate_costs``), to give to
    ``assign_gated``.

    Parameters
    ----------
    z_hat : numpy.ndarray, shape (n, 3)
        Predicted measurements.
    inverse_s : numpy.ndarray, shape (n, 3, 3)
        The inverses of their innovation covariances.
    measured : numpy.ndarray, shape (m, 3)
        Measurements; the heading residual is wrapped.
    thresholds : numpy.ndarray, shape (n,)
        Each track's distance threshold (m).
    gate : float
        The chi-square gate.

    Returns
    -------
    costs : numpy.ndarray, shape (n, m)
        Squared Mahalanobis distances, inadmissible pairs priced out.
    admissible : numpy.ndarray of bool, shape (n, m)
        Inside the gate, or within the threshold.
    """
    import mi20.estimator._gating_kernels as gating_kernels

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
    from scipy.optimize import linear_sum_assignment  # here: see GatingConfig.gate

    rows, cols = linear_sum_assignment(bounded)
    keep = admissible[rows, cols]
    return list(zip(rows[keep].tolist(), cols[keep].tolist(), strict=True))


def assign_gated(costs: np.ndarray, admissible: np.ndarray) -> Pairs:
    """``global_assignment`` of costs from ``gate_costs``, inadmissible pairs priced out."""
    return _assigned(costs, admissible) if costs.size else []


def assigned_rows(costs: np.ndarray, admissible: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """``assign_gated`` as an array (p, 2) of (``rows[i]``, detection) pairs, rows ascending:
    scipy's assignment of costs from the fused gating kernels, for the update kernels."""
    if not costs.size:
        return _NO_PAIRS
    from scipy.optimize import linear_sum_assignment  # here: see GatingConfig.gate

    import mi20.estimator._gating_kernels as gating_kernels

    chosen, detections = linear_sum_assignment(costs)
    return gating_kernels.kept_pairs(chosen, detections, admissible, rows)


_NO_PAIRS = np.zeros((0, 2), dtype=np.int64)


def distances(predicted: np.ndarray, measured: np.ndarray) -> np.ndarray:
    """Euclidean distances (n, m) between predicted (n, 2) and measured (m, 2) positions."""
    return np.linalg.norm(predicted[:, None, :] - measured[None, :, :], axis=2)
