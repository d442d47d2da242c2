"""How far an own robot does what it was told: two motion models and the odds between them.

A robot that is pushed backwards, pinned to a wall, slipping on a slippery floor, or whose
radio is off does not follow its commands, and a prediction made from them lands centimetres
from where it is. So each own robot is predicted twice from the same estimate: by the drive
model with its command, and at constant velocity (what its measured motion says). The two are
mixed by ``trust``, the probability that it follows its commands, into one Gaussian whose
covariance also holds how far the two disagree: the gate widens exactly when commands and
motion part. After the measurement, the trust is updated by how well each model predicted it
(Bayes, with the likelihood of each model's innovation), between a floor and a ceiling, and
between frames it drifts at ``lose_rate`` and ``regain_rate`` (per second) the way a
two-state Markov chain does: the interacting-multiple-model idea, collapsed to one filter.
The mixing and the update are compiled (``mi20.estimator._bank_kernels.mix``, ``trust_update``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mi20.checks import require


@dataclass(frozen=True, slots=True)
class TrustSettings:
    """``initial``: the trust a robot starts with; ``lose_rate``/``regain_rate`` (1/s): how
    fast a robot may stop and start following its commands; the trust stays within
    [``floor``, ``ceiling``] so that either model can always win it back."""

    initial: float = 0.9
    lose_rate: float = 2.0
    regain_rate: float = 4.0
    floor: float = 0.02
    ceiling: float = 0.98

    def __post_init__(self) -> None:
        require(0.0 < self.floor < self.ceiling < 1.0, "floor",
                "and ceiling must satisfy 0 < floor < ceiling < 1")
        require(self.floor <= self.initial <= self.ceiling, "initial",
                "must lie between floor and ceiling")
        for name in ("lose_rate", "regain_rate"):
            require(getattr(self, name) >= 0.0, name, "cannot be negative")

    def drift(self, trust: np.ndarray, rows: np.ndarray, dt: float) -> np.ndarray:
        """The trust of the given rows after dt without a measurement: the Markov chain's
        step (``mi20.estimator._bank_kernels.drift``)."""
        from mi20.estimator import (
            _bank_kernels as bank_kernels,  # compiled: only the estimator's process loads it
        )

        return bank_kernels.drift(trust, rows, self.lose_rate, self.regain_rate, dt)
