"""Extended Kalman filters for all robots of a kind at once, and filterpy's as the reference.

A bank holds n filters of one kind: states x (n, d) and covariances P (n, d, d), measured in
their first m components (H = [I 0]), the heading residual wrapped where there is one
(``docs/design/estimator.md``, section 1).
``FilterBank`` is what the estimator asks of a bank; two backends give it the same numbers:

- ``BatchedBank``: every predict and update is one compiled call on the whole bank
  (``mi20.estimator._bank_kernels``), whatever n is;
- ``FilterpyBank``: one ``filterpy.kalman.ExtendedKalmanFilter`` per robot, stepped one by
  one: the reference the batched one is tested against (to 1e-9).

Both drive own robots with the drive model of ``motion`` and move the others at constant
velocity; a bank also takes any ``Transition``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

import numpy as np

from mi20.estimator import _bank_kernels as bank_kernels
from mi20.estimator import _trust_kernels as trust_kernels
from mi20.estimator.filters import Backend, BallNoise, ProcessNoise, RobotNoise
from mi20.estimator.gating import gate_costs
from mi20.estimator.motion import BallModel, DriveModel, WallLines, drive_batch, roll
from mi20.geometry import wrap_angle

#: (states (k, d), inputs (k, p), dt) -> (new states (k, d), Jacobians (k, d, d)).
if TYPE_CHECKING:
    from mi20.estimator.reference_ekf import ReferenceEKF

Transition = Callable[[np.ndarray, np.ndarray, float], tuple[np.ndarray, np.ndarray]]


@dataclass(frozen=True, slots=True)
class Shape:
    """What a bank's filters are: state and measurement sizes, which measured component is
    an angle (its residual wrapped), and the noise."""

    dim_x: int
    dim_z: int
    angle: int | None
    measurement: np.ndarray  # R (m, m)
    initial: np.ndarray  # P0 (d, d)
    sigmas: tuple[float, ...]  # white acceleration per position component

    @classmethod
    def robot(cls, noise: RobotNoise) -> Shape:
        """A robot's filter: (x, y, theta, vx, vy, omega), measured in (x, y, theta)."""
        return cls(6, 3, 2, noise.measurement, noise.initial, noise.process_sigmas)

    @classmethod
    def ball(cls, noise: BallNoise) -> Shape:
        """The ball's filter: (x, y, vx, vy), measured in (x, y)."""
        return cls(4, 2, None, noise.measurement, noise.initial, noise.process_sigmas)


class FilterBank(Protocol):
    """What the estimator asks of a bank of n filters, so that either backend runs it.

    Each operation works on the rows it is given: indices into the bank (``rows_of``), k
    below being how many.

    Attributes
    ----------
    shape : Shape
        The filters' sizes and noise.
    x : numpy.ndarray, shape (n, d)
        The states, row k the state of filter k.
    P : numpy.ndarray, shape (n, d, d)
        The covariances.
    """

    shape: Shape

    @property
    def x(self) -> np.ndarray: ...

    @property
    def P(self) -> np.ndarray: ...

    def __len__(self) -> int: ...

    def add(self, z: np.ndarray) -> None:
        """Append a filter at the measurement ``z`` (m,), its other components 0, P0."""

    def keep(self, rows: np.ndarray) -> None:
        """Keep only these filters (a boolean mask or indices), in their order."""

    def reset(self, row: int, z: np.ndarray) -> None:
        """Start one filter afresh at the measurement ``z`` (m,), as a new one would."""

    def predict_drive(self, rows: np.ndarray, commands: np.ndarray, dt: float,
                      model: DriveModel) -> None:
        """Time update of the given robots over ``dt`` (s), each driven by its command.

        Parameters
        ----------
        rows : numpy.ndarray of int, shape (k,)
        commands : numpy.ndarray, shape (k, 2)
            Each robot's (c_v, c_omega).
        dt : float
        model : DriveModel
        """

    def predict_mixed(self, rows: np.ndarray, commands: np.ndarray, trust: np.ndarray,
                      dt: float, model: DriveModel) -> tuple[np.ndarray, ...]:
        """Time update of the given robots by the drive model and at constant velocity,
        mixed by their trust (``mi20.estimator.trust``).

        Parameters
        ----------
        rows : numpy.ndarray of int, shape (k,)
        commands : numpy.ndarray, shape (k, 2)
        trust : numpy.ndarray, shape (k,)
            Each robot's trust before the measurement.
        dt : float
        model : DriveModel

        Returns
        -------
        drive_z : numpy.ndarray, shape (k, 3)
            The drive model's predicted measurements.
        drive_s : numpy.ndarray, shape (k, 3, 3)
            Their innovation covariances.
        constant_z, constant_s
            The same at constant velocity.
        """

    def predict_constant(self, rows: np.ndarray, dt: float) -> None:
        """Time update of the given rows (k,) over ``dt`` (s) at constant velocity."""

    def predict_ball(self, dt: float, model: BallModel, lines: WallLines) -> None:
        """Time update of every row of a ball bank: rolling, bouncing off the walls."""

    def update(self, rows: np.ndarray, z: np.ndarray) -> None:
        """Measurement update of the given rows (k,), one measurement each (``z`` (k, m))."""

    def halt(self, rows: np.ndarray) -> None:
        """Forget the velocity of the given rows (a lost robot is not taken to drive on)."""

    def apply_correction(self, rows: np.ndarray, pose: np.ndarray, velocity: np.ndarray,
                         noise: np.ndarray) -> None:
        """Corrected robots take their corrected poses and velocities, their covariances
        grown by ``noise`` and by the square of how far the correction moved them.

        Parameters
        ----------
        rows : numpy.ndarray of int, shape (k,)
        pose, velocity : numpy.ndarray, shape (k, 3)
        noise : numpy.ndarray, shape (6, 6)
        """

    def gate(self, rows: np.ndarray, measured: np.ndarray, thresholds: np.ndarray,
             gate: float) -> tuple[np.ndarray, np.ndarray]:
        """Mahalanobis costs of the given rows against the measured rows, and which pairs
        are admissible (``mi20.estimator.gating.gate_costs``).

        Parameters
        ----------
        rows : numpy.ndarray of int, shape (k,)
        measured : numpy.ndarray, shape (j, 3)
        thresholds : numpy.ndarray, shape (k,)
            Each row's distance threshold (m).
        gate : float
            The chi-square gate.

        Returns
        -------
        costs : numpy.ndarray, shape (k, j)
        admissible : numpy.ndarray of bool, shape (k, j)
        """


class BatchedBank:
    """n filters of one shape as arrays; each operation is one compiled call on its rows."""

    def __init__(self, shape: Shape) -> None:
        self.shape = shape
        self.x = np.zeros((0, shape.dim_x))
        self.P = np.zeros((0, shape.dim_x, shape.dim_x))
        self._process = ProcessNoise(shape.sigmas)

    def __len__(self) -> int:
        return self.x.shape[0]

    def add(self, z: np.ndarray) -> None:
        """A new filter at the measurement z (its other components 0), P0 as configured."""
        x = np.zeros((1, self.shape.dim_x))
        x[0, :self.shape.dim_z] = z
        self.x = np.concatenate((self.x, x))
        self.P = np.concatenate((self.P, self.shape.initial[None]))

    def keep(self, rows: np.ndarray) -> None:
        """Keep only these filters (a boolean mask or indices), in their order."""
        self.x, self.P = self.x[rows], self.P[rows]

    def get(self, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Copies of the given rows' states (k, d) and covariances (k, d, d)."""
        return self.x[rows], self.P[rows]

    def set(self, rows: np.ndarray, x: np.ndarray, P: np.ndarray) -> None:
        """Set the given rows' states (k, d) and covariances (k, d, d)."""
        self.x[rows], self.P[rows] = x, P

    def predict(self, rows: np.ndarray, transition: Transition, inputs: np.ndarray,
                dt: float) -> None:
        """Time update of the given rows over dt with any transition and its inputs (k, p):
        x = f(x, u), P = F P F' + Q."""
        if len(rows) == 0:
            return
        x, F = transition(self.x[rows], inputs, dt)
        self.x[rows] = x
        self.P[rows] = np.matmul(np.matmul(F, self.P[rows]), np.swapaxes(F, 1, 2)) \
            + self._process(dt)
        self._wrap(rows)

    def predict_drive(self, rows: np.ndarray, commands: np.ndarray, dt: float,
                      model: DriveModel) -> None:
        """Time update of the given robots, each driven by its command (k, 2)."""
        if len(rows):
            bank_kernels.predict_drive(self.x, self.P, rows, commands, dt, *model.parameters,
                                       self._process(dt))

    def predict_mixed(self, rows: np.ndarray, commands: np.ndarray, trust: np.ndarray,
                      dt: float, model: DriveModel) -> tuple[np.ndarray, ...]:
        """``FilterBank.predict_mixed``, compiled (``_trust_kernels.predict_mixed``)."""
        return trust_kernels.predict_mixed(self.x, self.P, rows, commands, trust, dt,
                                           *model.parameters, self._process(dt),
                                           self.shape.measurement)

    def predict_constant(self, rows: np.ndarray, dt: float) -> None:
        """Time update of the given rows at constant velocity."""
        if len(rows):
            bank_kernels.predict_constant(self.x, self.P, rows, dt, self._process(dt),
                                          -1 if self.shape.angle is None else self.shape.angle)

    def predict_ball(self, dt: float, model: BallModel, lines: WallLines) -> None:
        """Time update of a ball bank: rolling, bouncing off the walls."""
        bank_kernels.predict_ball(self.x, self.P, dt, model.rolling_deceleration,
                                  model.radius, model.wall_restitution, lines.start,
                                  lines.inward, lines.direction, lines.length,
                                  self._process(dt))

    def update(self, rows: np.ndarray, z: np.ndarray) -> None:
        """Measurement update of the given rows, one measurement (k, m) each, in filterpy's
        Joseph form."""
        if len(rows):
            bank_kernels.update(self.x, self.P, rows, np.ascontiguousarray(z, dtype=float),
                                self.shape.measurement,
                                -1 if self.shape.angle is None else self.shape.angle)

    def innovation(self, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Predicted measurements (k, m) and the inverses of their covariances S = HPH' + R
        (k, m, m)."""
        return bank_kernels.innovation(self.x, self.P, rows, self.shape.measurement)

    def replace(self, rows: np.ndarray, x: np.ndarray, added: np.ndarray) -> None:
        """Take corrected states (k, d) for the given rows, their covariances grown by
        ``added`` (k, d, d)."""
        if len(rows) == 0:
            return
        self.x[rows] = x
        self.P[rows] = self.P[rows] + added
        self._wrap(rows)

    def halt(self, rows: np.ndarray) -> None:
        """Forget the velocity of the given rows (a lost robot is not taken to drive on)."""
        self.x[rows, self.shape.dim_z:] = 0.0

    def reset(self, row: int, z: np.ndarray) -> None:
        """Start one filter afresh at the measurement z, as a new one would."""
        self.x[row] = 0.0
        self.x[row, :self.shape.dim_z] = z
        self.P[row] = self.shape.initial

    def apply_correction(self, rows: np.ndarray, pose: np.ndarray, velocity: np.ndarray,
                         noise: np.ndarray) -> None:
        """``FilterBank.apply_correction``, compiled (``_bank_kernels.apply_correction``)."""
        bank_kernels.apply_correction(self.x, self.P, rows, pose, velocity, noise)

    def gate(self, rows: np.ndarray, measured: np.ndarray, thresholds: np.ndarray,
             gate: float) -> tuple[np.ndarray, np.ndarray]:
        """``FilterBank.gate``: innovation and costs in one compiled call."""
        return bank_kernels.gate_rows(self.x, self.P, rows, self.shape.measurement, measured,
                                      thresholds, gate)

    def _wrap(self, rows: np.ndarray) -> None:
        if self.shape.angle is not None:
            bank_kernels.wrap_rows(self.x, np.asarray(rows, dtype=np.int64), self.shape.angle)


class FilterpyBank:
    """The same bank as ``BatchedBank``, one filterpy ``ExtendedKalmanFilter`` per row,
    stepped with filterpy's own predict and update: the reference implementation."""

    def __init__(self, shape: Shape) -> None:
        self.shape = shape
        self.filters: list[ReferenceEKF] = []
        self._process = ProcessNoise(shape.sigmas)
        self._h = np.hstack([np.eye(shape.dim_z),
                             np.zeros((shape.dim_z, shape.dim_x - shape.dim_z))])

    def __len__(self) -> int:
        return len(self.filters)

    @property
    def x(self) -> np.ndarray:
        """The filters' states (n, d), a copy."""
        return np.array([f.x[:, 0] for f in self.filters]).reshape(-1, self.shape.dim_x)

    @property
    def P(self) -> np.ndarray:
        """The filters' covariances (n, d, d), a copy."""
        d = self.shape.dim_x
        return np.array([f.P for f in self.filters]).reshape(-1, d, d)

    def add(self, z: np.ndarray) -> None:
        from mi20.estimator.reference_ekf import ReferenceEKF  # here: filterpy takes ~1 s

        f = ReferenceEKF(self.shape.dim_x, self.shape.dim_z)
        f.x = np.zeros((self.shape.dim_x, 1))
        f.x[:self.shape.dim_z, 0] = z
        f.P = self.shape.initial.copy()
        f.R = self.shape.measurement.copy()
        self.filters.append(f)

    def keep(self, rows: np.ndarray) -> None:
        rows = np.arange(len(self.filters))[rows]
        self.filters = [self.filters[k] for k in rows]

    def get(self, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        d = self.shape.dim_x
        return (np.array([self.filters[r].x[:, 0] for r in rows]).reshape(-1, d),
                np.array([self.filters[r].P for r in rows]).reshape(-1, d, d))

    def set(self, rows: np.ndarray, x: np.ndarray, P: np.ndarray) -> None:
        for k, row in enumerate(rows):
            self.filters[row].x = x[k].reshape(-1, 1).copy()
            self.filters[row].P = P[k].copy()

    def predict(self, rows: np.ndarray, transition: Transition, inputs: np.ndarray,
                dt: float) -> None:
        """filterpy's predict on each given row, with the transition as its ``predict_x``."""
        for k, row in enumerate(rows):
            f = self.filters[row]
            f.transition, f.inputs, f.dt = transition, inputs[k:k + 1], dt
            f.Q = self._process(dt)
            f.predict()
            self._wrap(f)

    def predict_drive(self, rows: np.ndarray, commands: np.ndarray, dt: float,
                      model: DriveModel) -> None:
        self.predict(rows, lambda x, u, dt: drive_batch(x, u, dt, model), commands, dt)

    def predict_constant(self, rows: np.ndarray, dt: float) -> None:
        self.predict(rows, _constant, np.zeros((len(rows), 0)), dt)

    def predict_ball(self, dt: float, model: BallModel, lines: WallLines) -> None:
        def transition(x, _inputs, dt):
            new, jac = roll(x.reshape(4, 1), dt, model, lines)
            return new.reshape(1, 4), jac[None]

        self.predict(np.arange(len(self.filters)), transition,
                     np.zeros((len(self.filters), 0)), dt)

    def predict_mixed(self, rows: np.ndarray, commands: np.ndarray, trust: np.ndarray,
                      dt: float, model: DriveModel) -> tuple[np.ndarray, ...]:
        """Both predictions by filterpy's own predict, mixed as the batched bank mixes."""
        start_x, start_p = self.get(rows)
        self.predict_drive(rows, commands, dt, model)
        drive_x, drive_p = self.get(rows)
        self.set(rows, start_x, start_p)
        self.predict_constant(rows, dt)
        constant_x, constant_p = self.get(rows)
        self.set(rows, *trust_kernels.mix(drive_x, drive_p, constant_x, constant_p, trust,
                                          self.shape.angle))
        r = self.shape.measurement
        return (drive_x[:, :3], drive_p[:, :3, :3] + r, constant_x[:, :3],
                constant_p[:, :3, :3] + r)

    def update(self, rows: np.ndarray, z: np.ndarray) -> None:
        """filterpy's update on each given row, the heading residual wrapped."""
        for k, row in enumerate(rows):
            f = self.filters[row]
            f.update(z[k].reshape(-1, 1), self._jacobian, self._measure,
                     residual=self._residual)
            self._wrap(f)

    def innovation(self, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        m = self.shape.dim_z
        predicted = np.array([self.filters[r].x[:m, 0] for r in rows]).reshape(-1, m)
        inverse = np.array([np.linalg.inv(self.filters[r].P[:m, :m] + self.filters[r].R)
                            for r in rows]).reshape(-1, m, m)
        return predicted, inverse

    def replace(self, rows: np.ndarray, x: np.ndarray, added: np.ndarray) -> None:
        for k, row in enumerate(rows):
            f = self.filters[row]
            f.x = x[k].reshape(-1, 1).copy()
            f.P = f.P + added[k]
            self._wrap(f)

    def halt(self, rows: np.ndarray) -> None:
        for row in rows:
            self.filters[row].x[self.shape.dim_z:, 0] = 0.0

    def apply_correction(self, rows: np.ndarray, pose: np.ndarray, velocity: np.ndarray,
                         noise: np.ndarray) -> None:
        """``FilterBank.apply_correction`` in numpy, through ``replace``."""
        moved = pose - self.get(rows)[0][:, :3]
        moved[:, 2] = [wrap_angle(a) for a in moved[:, 2]]
        added = np.broadcast_to(noise, (len(rows), 6, 6)).copy()
        added[:, :3, :3] += moved[:, :, None] * moved[:, None, :]
        self.replace(rows, np.hstack((pose, velocity)), added)

    def gate(self, rows: np.ndarray, measured: np.ndarray, thresholds: np.ndarray,
             gate: float) -> tuple[np.ndarray, np.ndarray]:
        """``FilterBank.gate`` from numpy's inverses of the innovation covariances."""
        z_hat, s_inv = self.innovation(rows)
        return gate_costs(z_hat, s_inv, measured, thresholds, gate)

    def reset(self, row: int, z: np.ndarray) -> None:
        f = self.filters[row]
        f.x = np.zeros((self.shape.dim_x, 1))
        f.x[:self.shape.dim_z, 0] = z
        f.P = self.shape.initial.copy()

    def _wrap(self, f: ReferenceEKF) -> None:
        if self.shape.angle is not None:
            f.x[self.shape.angle, 0] = wrap_angle(f.x[self.shape.angle, 0])

    def _jacobian(self, _x: np.ndarray) -> np.ndarray:
        return self._h

    def _measure(self, x: np.ndarray) -> np.ndarray:
        return x[:self.shape.dim_z]

    def _residual(self, z: np.ndarray, hx: np.ndarray) -> np.ndarray:
        y = z - hx
        if self.shape.angle is not None:
            y[self.shape.angle, 0] = wrap_angle(y[self.shape.angle, 0])
        return y


def _constant(x: np.ndarray, _inputs: np.ndarray, dt: float):
    """Constant velocity for states of d = 2 m: m positions, then their velocities."""
    m = x.shape[1] // 2
    jac = np.eye(x.shape[1])
    jac[np.arange(m), np.arange(m) + m] = dt
    new = x.copy()
    new[:, :m] += dt * x[:, m:]
    return new, np.broadcast_to(jac, (x.shape[0], *jac.shape))


def make_bank(backend: Backend, shape: Shape) -> FilterBank:
    """An empty bank of the chosen backend: the one place that picks it."""
    return FilterpyBank(shape) if Backend(backend) is Backend.FILTERPY else BatchedBank(shape)


def rows_of(indices: Sequence[int]) -> np.ndarray:
    """Row indices as the banks take them (int64)."""
    return np.asarray(indices, dtype=np.int64)
