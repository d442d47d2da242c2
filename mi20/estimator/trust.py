"""How far an own robot does what it was told: two motion models and the odds between them.

Each own robot with a command is predicted by the drive model and at constant velocity, the
two mixed by its trust (the probability that it follows its commands), which each measurement
updates and which drifts between frames: the interacting-multiple-model idea, collapsed to
one filter (``docs/notes/estimator.md``, "Trust"). Compiled in ``_trust_kernels``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mi20.checks import require


@dataclass(frozen=True, slots=True)
class TrustConfig:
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
        step (``_trust_kernels.drift``).

        Parameters
        ----------
        trust : numpy.ndarray, shape (n,)
            The own tracks' trust.
        rows : numpy.ndarray of int64, shape (k,)
            The rows to step.
        dt : float
            The time since the last frame (s).

        Returns
        -------
        numpy.ndarray, shape (k,)
            The prior of the next measurement.
        """
        import mi20.estimator._trust_kernels as trust_kernels  # compiled on first use

        return trust_kernels.drift(trust, rows, self.lose_rate, self.regain_rate, dt)

    def posterior(self, trust: np.ndarray, models: Models, measured_rows: np.ndarray,
                  measured: np.ndarray) -> None:
        """The trust of the robots predicted by both models, in place: Bayes on each model's
        likelihood of the measurement where one was taken, else the prior
        (``_trust_kernels.trust_posterior``).

        Parameters
        ----------
        trust : numpy.ndarray, shape (n,)
            The own tracks' trust.
        models : Models
            This frame's two predictions of the robots with a command.
        measured_rows : numpy.ndarray of int64, shape (j,)
            The rows measured this frame, sorted.
        measured : numpy.ndarray, shape (j, 3)
            Their measurements.
        """
        import mi20.estimator._trust_kernels as trust_kernels

        trust_kernels.trust_posterior(trust, models.rows, models.prior, models.drive,
                                      models.drive_s, models.constant, models.constant_s,
                                      measured_rows, measured, self.floor, self.ceiling)


@dataclass(frozen=True, slots=True)
class Models:
    """The own robots driven by a command this frame, predicted twice.

    Attributes
    ----------
    rows : numpy.ndarray of int64, shape (k,)
        Their rows in the own bank.
    prior : numpy.ndarray, shape (k,)
        Their trust before the measurement.
    drive, constant : numpy.ndarray, shape (k, 3)
        Each model's predicted measurement.
    drive_s, constant_s : numpy.ndarray, shape (k, 3, 3)
        The covariance of each model's innovation.
    """

    rows: np.ndarray
    prior: np.ndarray
    drive: np.ndarray
    drive_s: np.ndarray
    constant: np.ndarray
    constant_s: np.ndarray
