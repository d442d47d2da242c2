"""filterpy's EKF as the reference bank's filter (``banks.FilterpyBank``), in a module of its
own so that only the reference backend imports filterpy (about a second: a command that runs
the batched banks, ``mi20 eval`` in every worker included, never waits for it)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from filterpy.kalman import ExtendedKalmanFilter

if TYPE_CHECKING:
    from mi20.estimator.banks import Transition


class ReferenceEKF(ExtendedKalmanFilter):
    """filterpy's EKF with a nonlinear time update: ``predict_x`` sets x and F from the
    bank's transition, for this one filter."""

    def __init__(self, dim_x: int, dim_z: int) -> None:
        super().__init__(dim_x, dim_z)
        self.transition: Transition | None = None
        self.inputs = np.zeros((1, 0))
        self.dt = 0.0

    def predict_x(self, u=0) -> None:
        x, F = self.transition(self.x.T, self.inputs, self.dt)
        self.x, self.F = x.T.copy(), F[0].copy()
