"""The filter banks: the Kalman algebra by hand, and the batched bank against filterpy's."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mi20.estimator.banks import BatchedBank, FilterpyBank, Shape, make_bank, rows_of
from mi20.estimator.filters import Backend, BallNoise, ProcessNoise, RobotNoise, white_acceleration
from mi20.estimator.motion import DriveModel, constant_velocity_batch

NOISE = RobotNoise()
BACKENDS = [Backend.BATCHED, Backend.FILTERPY]


def _cv(x, _inputs, dt):
    return constant_velocity_batch(x, dt)


def _bank(backend, *poses):
    bank = make_bank(backend, Shape.robot(NOISE))
    for pose in poses:
        bank.add(np.array(pose, dtype=float))
    return bank


def test_white_acceleration_by_hand():
    q = white_acceleration(0.1, (2.0,))
    assert q == pytest.approx(np.array([[0.1**4 / 4 * 4, 0.1**3 / 2 * 4],
                                        [0.1**3 / 2 * 4, 0.1**2 * 4]]))


@pytest.mark.parametrize("backend", BACKENDS)
def test_one_update_by_hand(backend):
    # x only: prior variance 0.02^2 against the measurement's 0.002^2, so the gain is
    # 0.0004 / (0.0004 + 0.000004) = 0.990099; the velocity's gain through P[x, vx] = 0
    bank = _bank(backend, (0.0, 0.0, 0.0))
    bank.update(rows_of([0]), np.array([[0.01, 0.0, 0.0]]))
    gain = 0.02**2 / (0.02**2 + 0.002**2)
    assert bank.x[0, 0] == pytest.approx(gain * 0.01)
    assert bank.x[0, 3] == pytest.approx(0.0)
    assert bank.P[0, 0, 0] == pytest.approx((1 - gain) * 0.02**2)  # = gain * R


@pytest.mark.parametrize("backend", BACKENDS)
def test_one_prediction_by_hand(backend):
    bank = _bank(backend, (0.0, 0.0, 0.0))
    dt = 0.1
    bank.predict_constant(rows_of([0]), dt)
    # P[x, x] = P0 + dt^2 P0[vx] + q, P[x, vx] = dt P0[vx] + q'
    q = white_acceleration(dt, NOISE.process_sigmas)
    assert bank.P[0, 0, 0] == pytest.approx(0.02**2 + dt**2 * 0.5**2 + q[0, 0])
    assert bank.P[0, 0, 3] == pytest.approx(dt * 0.5**2 + q[0, 3])


@pytest.mark.parametrize("backend", BACKENDS)
def test_heading_residual_is_wrapped(backend):
    # the robot points at almost +pi; vision sees almost -pi: 0.02 rad apart, not 2 pi
    bank = _bank(backend, (0.0, 0.0, math.pi - 0.01))
    bank.predict_constant(rows_of([0]), 1 / 30)
    bank.update(rows_of([0]), np.array([[0.0, 0.0, -math.pi + 0.01]]))
    assert abs(bank.x[0, 2]) > math.pi - 0.02
    assert abs(bank.x[0, 5]) < 1.0  # no phantom spin from a 2 pi residual


@pytest.mark.parametrize("backend", BACKENDS)
def test_measurements_pull_the_estimate(backend):
    bank = _bank(backend, (0.0, 0.0, 0.0), (0.5, 0.5, 0.0))
    for k in range(1, 31):
        bank.predict_constant(rows_of([0, 1]), 1 / 30)
        bank.update(rows_of([0]), np.array([[k / 30, 0.0, 0.0]]))  # 1 m/s along x
    assert bank.x[0, 3] == pytest.approx(1.0, abs=0.05)
    assert bank.x[0, 0] == pytest.approx(1.0, abs=0.005)
    assert bank.x[1, :2] == pytest.approx([0.5, 0.5])  # coasting, never measured


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_collision_makes_the_state_less_certain(backend):
    bank = _bank(backend, (0.0, 0.0, 0.0))
    before = bank.P.copy()
    bank.replace(rows_of([0]), np.array([[0.1, 0.2, 0.3, 1.0, 2.0, 3.0]]), NOISE.collision[None])
    assert bank.x[0] == pytest.approx([0.1, 0.2, 0.3, 1.0, 2.0, 3.0])
    grown = np.diag(bank.P[0] - before[0])
    assert grown == pytest.approx(np.square([0.005, 0.005, 0.05, 0.5, 0.5, 10.0]))


@pytest.mark.parametrize("backend", BACKENDS)
def test_innovation_covariance(backend):
    bank = _bank(backend, (0.0, 0.0, 0.0))
    z_hat, s_inv = bank.innovation(rows_of([0]))
    assert z_hat[0] == pytest.approx([0, 0, 0])
    expected = np.diag([NOISE.initial_position**2 + NOISE.position**2] * 2
                       + [NOISE.initial_heading**2 + NOISE.heading**2])
    assert np.linalg.inv(s_inv[0]) == pytest.approx(expected)


@pytest.mark.parametrize("backend", BACKENDS)
def test_the_ball_bank_tracks_a_rolling_ball(backend):
    ball = make_bank(backend, Shape.ball(BallNoise()))
    ball.add(np.array([0.0, 0.0]))

    def cv4(x, _inputs, dt):
        jac = np.eye(4)
        jac[0, 2] = jac[1, 3] = dt
        return x @ jac.T, np.broadcast_to(jac, (len(x), 4, 4))

    for k in range(1, 31):
        ball.predict(rows_of([0]), cv4, np.zeros((1, 0)), 1 / 30)
        ball.update(rows_of([0]), np.array([[0.5 * k / 30, 0.0]]))
    assert ball.x[0, 2] == pytest.approx(0.5, abs=0.05)
    assert math.dist(ball.x[0, :2], (0.5, 0.0)) < 0.005


@pytest.mark.parametrize("backend", BACKENDS)
def test_tracks_are_added_kept_and_reset(backend):
    bank = _bank(backend, (0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (2.0, 0.0, 0.0))
    bank.keep(rows_of([2, 0]))
    assert bank.x[:, 0] == pytest.approx([2.0, 0.0])
    bank.replace(rows_of([1]), np.array([[0.0, 0.0, 0.0, 1.0, 1.0, 1.0]]), np.zeros((1, 6, 6)))
    bank.reset(1, np.array([5.0, 5.0, 0.5]))
    assert bank.x[1] == pytest.approx([5.0, 5.0, 0.5, 0.0, 0.0, 0.0])
    assert bank.P[1] == pytest.approx(NOISE.initial)


def test_noise_must_be_positive():
    with pytest.raises(ValueError, match="position"):
        RobotNoise(position=0.0)


def test_process_noise_is_rebuilt_when_dt_changes():
    q = ProcessNoise((2.0,))
    assert q(0.1) == pytest.approx(white_acceleration(0.1, (2.0,)))
    assert q(0.1) is q(0.1)
    assert q(0.2) == pytest.approx(white_acceleration(0.2, (2.0,)))


MODEL = DriveModel()
operation = st.sampled_from(["predict", "update", "replace", "halt", "add", "keep"])


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(operation, st.integers(0, 2**31)), min_size=5, max_size=60))
def test_the_batched_bank_gives_filterpy_s_states_and_covariances(script):
    """Long random runs of every operation (drive and coast, measured and missed rows,
    corrections, halts, births, drops) leave both banks within 1e-9 of each other."""
    banks = [BatchedBank(Shape.robot(NOISE)), FilterpyBank(Shape.robot(NOISE))]
    for bank in banks:
        for k in range(3):
            bank.add(np.array([0.1 * k, -0.1 * k, 0.3 * k]))
    for name, seed in script:
        rng = np.random.default_rng(seed)
        n = len(banks[0])
        rows = rows_of(sorted(rng.choice(n, size=rng.integers(0, n + 1), replace=False))) \
            if n else rows_of([])
        dt = float(rng.choice([1 / 60, 1 / 30, 1 / 20, 0.1, 0.15]))  # dropped frames: longer
        for bank in banks:
            if name == "predict":
                driven = len(rows) // 2
                commands = np.random.default_rng(seed).uniform(-2, 2, (driven, 2))
                bank.predict_drive(rows[:driven], commands, dt, MODEL)
                bank.predict_constant(rows[driven:], dt)
            elif name == "update":
                z = np.random.default_rng(seed).normal(0, 0.5, (len(rows), 3))
                bank.update(rows, z)
            elif name == "replace":
                x = np.random.default_rng(seed).normal(0, 1, (len(rows), 6))
                bank.replace(rows, x, np.broadcast_to(NOISE.collision, (len(rows), 6, 6)))
            elif name == "halt":
                bank.halt(rows)
            elif name == "add":
                bank.add(np.random.default_rng(seed).normal(0, 1, 3))
            elif name == "keep" and n > 1:
                bank.keep(rows)
        assert len(banks[0]) == len(banks[1])
        assert np.allclose(banks[0].x, banks[1].x, rtol=0, atol=1e-9)
        assert np.allclose(banks[0].P, banks[1].P, rtol=0, atol=1e-9)
