"""The command trust: two models of an own robot, mixed by how far it follows its commands."""

import math

import numpy as np
import pytest

from mi20.estimator import _trust_kernels as trust_kernels
from mi20.estimator.loop import Estimator
from mi20.estimator.motion import Control
from mi20.estimator.settings import ConfigError, EstimatorConfig, from_mapping
from mi20.estimator.trust import TrustConfig
from mi20.evaluation.swaps import swapped_ids
from mi20.geometry import Pose
from mi20.world import VisionFrame

FPS = 30.0


def test_the_chain_drifts_the_trust_by_hand():
    settings = TrustConfig(lose_rate=2.0, regain_rate=4.0)
    lose, regain = 1 - math.exp(-2.0 * 0.1), 1 - math.exp(-4.0 * 0.1)
    got = settings.drift(np.array([0.9, 0.2]), np.array([0, 1]), 0.1)
    assert got == pytest.approx([0.9 * (1 - lose) + 0.1 * regain, 0.2 * (1 - lose) + 0.8 * regain])


def test_two_predictions_mix_into_one_gaussian_with_their_spread():
    # one-dimensional by hand: means 1 and 0, variances 0.1 and 0.2, weight 0.25
    x, p = trust_kernels.mix(np.array([[1.0]]), np.array([[[0.1]]]), np.array([[0.0]]),
                            np.array([[[0.2]]]), np.array([0.25]), -1)
    assert x[0, 0] == pytest.approx(0.25)
    # 0.25 (0.1 + 0.75^2) + 0.75 (0.2 + 0.25^2)
    assert p[0, 0, 0] == pytest.approx(0.25 * (0.1 + 0.5625) + 0.75 * (0.2 + 0.0625))


def test_headings_mix_the_short_way_round():
    x, _ = trust_kernels.mix(np.array([[math.pi - 0.1]]), np.zeros((1, 1, 1)),
                            np.array([[-math.pi + 0.1]]), np.zeros((1, 1, 1)),
                            np.array([0.5]), 0)
    assert abs(x[0, 0]) == pytest.approx(math.pi)  # halfway through pi, not through 0


def test_the_model_that_predicted_the_measurement_gains_trust():
    s = np.array([np.eye(3) * 0.01**2])
    z = np.array([[0.0, 0.0, 0.0]])
    trust = np.zeros(1)
    trust_kernels.trust_posterior(trust, np.array([0]), np.array([0.5]), np.zeros((1, 3)), s,
                                 np.array([[0.03, 0.0, 0.0]]), s, np.array([0]), z, 0.02, 0.98)
    assert trust[0] == pytest.approx(0.98)  # the drive model was right on: the ceiling
    trust_kernels.trust_posterior(trust, np.array([0]), np.array([0.5]),
                                 np.array([[0.03, 0.0, 0.0]]), s, np.zeros((1, 3)), s,
                                 np.array([0]), z, 0.02, 0.98)
    assert trust[0] == pytest.approx(0.02)


def test_bad_trust_settings_are_refused_by_name():
    with pytest.raises(ConfigError, match=r"t\.toml: trust\.floor: and ceiling must"):
        from_mapping(EstimatorConfig, {"trust": {"floor": 0.5, "ceiling": 0.4}}, "t.toml")


def _still_robots(frames: int, config: EstimatorConfig):
    """Two robots side by side, told to drive apart at 2 m/s, that do not move: the radio is
    off, or they are stuck (told to drive at each other, the correction would explain their
    standing still: each blocks the other)."""
    truth = {1: Pose(-0.045, 0.0, math.pi), 2: Pose(0.045, 0.0, 0.0)}
    estimator = Estimator(config, truth)
    commands = {1: Control(2.0, 0.0), 2: Control(2.0, 0.0)}
    states = []
    for k in range(1, frames):
        frame = VisionFrame(k / FPS, own=(truth[2], truth[1]), frame_number=k)
        states.append(estimator.step(frame, commands))
    return estimator, truth, states


def test_robots_that_ignore_their_commands_lose_the_trust_and_keep_their_ids():
    # the trust falls from 0.9 to an even bet and stays there: the filter's velocity, shared
    # by both models, learns to cancel part of the command, so neither model is right alone
    estimator, truth, states = _still_robots(30, EstimatorConfig())
    assert max(estimator.own.trust) < 0.6
    for state in states:
        assert not swapped_ids(truth, {r.id: r.pose for r in state.own})
        assert all(math.dist((r.pose.x, r.pose.y), (truth[r.id].x, truth[r.id].y)) < 0.005
                   for r in state.own)


def test_robots_that_follow_their_commands_keep_the_trust():
    estimator = Estimator(EstimatorConfig(), {1: Pose(-0.5, 0.0, 0.0)})
    v, pose = 0.0, Pose(-0.5, 0.0, 0.0)
    for k in range(1, 30):  # the drive model's own lag: the robot is the model
        v += (1.0 - v) * (1 - math.exp(-(1 / FPS) / 0.05))
        pose = Pose(pose.x + v / FPS, 0.0, 0.0)
        estimator.step(VisionFrame(k / FPS, own=(pose,), frame_number=k), {1: Control(1.0, 0.0)})
    assert estimator.own.trust[0] > 0.8
