"""The filters' settings: which backend, the noise of robot and ball filters, process noise.

The filters themselves are in ``mi20.estimator.banks``; this module is what the configuration needs,
without the compiled code.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum

import numpy as np

from mi20.checks import require_positive


class Backend(StrEnum):
    """Which implementation of the filters the estimator runs."""

    BATCHED = "batched"
    FILTERPY = "filterpy"


@dataclass(frozen=True, slots=True)
class FilterConfig:
    """``backend``: ``batched`` (compiled, all robots of a kind at once) or ``filterpy`` (the
    reference, one filterpy EKF per robot)."""

    backend: Backend = Backend.BATCHED

    def __post_init__(self) -> None:
        object.__setattr__(self, "backend", Backend(self.backend))


@dataclass(frozen=True, slots=True)
class RobotNoise:
    """Noise of a robot's filter (standard deviations, SI units).

    ``position``/``heading``: vision's measurement noise; ``acceleration``/``angular_
    acceleration``: process noise (white acceleration); ``initial_*``: the first covariance;
    ``collision_*``: what a corrected collision adds to the covariance (it is less certain).
    """

    position: float = 0.002
    heading: float = 0.02
    acceleration: float = 4.0
    angular_acceleration: float = 40.0
    initial_position: float = 0.02
    initial_heading: float = 0.2
    initial_speed: float = 0.5
    initial_turn_rate: float = 2.0
    collision_position: float = 0.005
    collision_heading: float = 0.05
    collision_speed: float = 0.5
    collision_turn_rate: float = 10.0

    def __post_init__(self) -> None:
        require_positive(self)

    @property
    def initial(self) -> np.ndarray:
        """The covariance a new robot filter starts with."""
        return np.diag(np.square([self.initial_position, self.initial_position,
                                  self.initial_heading, self.initial_speed,
                                  self.initial_speed, self.initial_turn_rate]))

    @property
    def measurement(self) -> np.ndarray:
        """R (3, 3) of a detection (x, y, theta)."""
        return np.diag(np.square([self.position, self.position, self.heading]))

    @property
    def collision(self) -> np.ndarray:
        """What a corrected collision adds to a robot's covariance."""
        return np.diag(np.square([self.collision_position, self.collision_position,
                                  self.collision_heading, self.collision_speed,
                                  self.collision_speed, self.collision_turn_rate]))

    @property
    def process_sigmas(self) -> tuple[float, ...]:
        """White acceleration of x, y (m/s^2) and theta (rad/s^2)."""
        return (self.acceleration, self.acceleration, self.angular_acceleration)


@dataclass(frozen=True, slots=True)
class BallNoise:
    """Noise of the ball's filter (standard deviations, SI units)."""

    position: float = 0.002
    acceleration: float = 6.0
    initial_position: float = 0.02
    initial_speed: float = 1.0

    def __post_init__(self) -> None:
        require_positive(self)

    @property
    def initial(self) -> np.ndarray:
        """The covariance (4, 4) a ball filter starts with."""
        return np.diag(np.square([self.initial_position] * 2 + [self.initial_speed] * 2))

    @property
    def measurement(self) -> np.ndarray:
        """R (2, 2) of a ball detection (x, y)."""
        return np.eye(2) * self.position**2

    @property
    def process_sigmas(self) -> tuple[float, ...]:
        """White acceleration of x and y (m/s^2)."""
        return (self.acceleration, self.acceleration)


def white_acceleration(dt: float, sigmas: tuple[float, ...]) -> np.ndarray:
    """Process noise Q of a state (position..., velocity...) driven by white acceleration.

    Parameters
    ----------
    dt : float
        The step (s).
    sigmas : tuple of float
        The acceleration's standard deviation of each position component.

    Returns
    -------
    numpy.ndarray, shape (2 p, 2 p)
        Q, for p = ``len(sigmas)``.
    """
    n = len(sigmas)
    q = np.zeros((2 * n, 2 * n))
    for k, sigma in enumerate(sigmas):
        var = sigma * sigma
        q[k, k] = dt**4 / 4 * var
        q[k, k + n] = q[k + n, k] = dt**3 / 2 * var
        q[k + n, k + n] = dt**2 * var
    return q


class ProcessNoise:
    """``white_acceleration`` for a filter's sigmas, kept for the last dt: at a steady frame
    rate every step has the same dt (``docs/notes/estimator.md``, "Process noise")."""

    def __init__(self, sigmas: tuple[float, ...]) -> None:
        self.sigmas = sigmas
        self._dt = math.nan
        self._q = np.zeros((2 * len(sigmas), 2 * len(sigmas)))

    def __call__(self, dt: float) -> np.ndarray:
        """Q over dt (s), the one kept if dt is the last one's."""
        if dt != self._dt:
            self._dt, self._q = dt, white_acceleration(dt, self.sigmas)
        return self._q
