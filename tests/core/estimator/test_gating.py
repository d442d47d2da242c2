"""Gating: the paper's nearest rule and the global assignment."""

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.stats import chi2

from mi20.estimator import loop
from mi20.estimator.banks import Shape, make_bank
from mi20.estimator.filters import Backend, RobotNoise
from mi20.estimator.gating import (
    GatingConfig,
    GlobalGating,
    NearestGating,
    assign_gated,
    gate_costs,
    gating_for,
    global_assignment,
    nearest,
)
from mi20.estimator.settings import EstimatorConfig
from mi20.geometry import Pose
from mi20.world import VisionFrame


def test_nearest_takes_the_closest_pairs_first():
    predicted = np.array([[0.0, 0.0], [0.1, 0.0]])
    measured = np.array([[0.11, 0.0], [0.04, 0.0]])
    # prediction 1 is 1 cm from measurement 0: that pair goes first; then 0 with 1
    assert sorted(nearest(predicted, measured, np.array([0.05, 0.05]))) == [(0, 1), (1, 0)]


def test_nearest_respects_each_threshold():
    predicted = np.array([[0.0, 0.0]])
    measured = np.array([[0.06, 0.0]])
    assert nearest(predicted, measured, np.array([0.05])) == []
    assert nearest(predicted, measured, np.array([0.075])) == [(0, 0)]


def test_nearest_can_be_wrong_where_global_is_right():
    # greedy takes the 1 cm pair and leaves the other prediction 9 cm away
    predicted = np.array([[0.0, 0.0], [0.05, 0.0]])
    measured = np.array([[0.04, 0.0], [0.1, 0.0]])
    greedy = nearest(predicted, measured, np.array([0.2, 0.2]))
    assert sorted(greedy) == [(0, 1), (1, 0)]
    costs = np.sum((predicted[:, None] - measured[None]) ** 2, axis=2)
    assert sorted(global_assignment(costs, costs <= 1.0)) == [(0, 0), (1, 1)]


def test_global_assignment_drops_pairs_beyond_the_gate():
    costs = np.array([[1.0, 50.0], [60.0, 70.0]])
    assert global_assignment(costs, costs <= 10.0) == [(0, 0)]
    assert global_assignment(np.empty((0, 3)), np.empty((0, 3), bool)) == []


def test_global_assignment_never_returns_an_inadmissible_pair():
    # the cheap pair (0, 1) is ruled out; the assignment must make do without it
    costs = np.array([[5.0, 0.1], [0.2, 9.0]])
    admissible = np.array([[True, False], [True, True]])
    assert sorted(global_assignment(costs, admissible)) == [(0, 0), (1, 1)]


def test_mahalanobis_costs_wrap_the_heading():
    z_hat = np.array([[0.0, 0.0, math.pi - 0.01]])
    s_inv = np.array([np.diag([1 / 0.01**2, 1 / 0.01**2, 1 / 0.1**2])])
    measured = np.array([[0.01, 0.0, -math.pi + 0.01]])
    # residual (0.01, 0, 0.02): 1 + 0.04
    costs, admissible = gate_costs(z_hat, s_inv, measured, np.array([0.05]), gate=0.5)
    assert costs[0, 0] == pytest.approx(1.04)
    assert admissible[0, 0]  # outside the chi-square gate, but within 5 cm


def test_a_far_detection_outside_the_gate_is_not_admissible():
    s_inv = np.array([np.diag([1 / 0.01**2] * 2 + [1 / 0.1**2])])
    measured = np.array([[0.06, 0.0, 0.0], [0.01, 0.0, 0.0]])
    costs, admissible = gate_costs(np.zeros((1, 3)), s_inv, measured, np.array([0.05]),
                                   gate=16.0)
    assert not admissible[0, 0] and admissible[0, 1]  # 36 is outside the gate, 1 within
    assert costs[0, 1] == pytest.approx(1.0)
    assert costs[0, 0] > 1e6  # priced out: no assignment takes it while another will do
    assert assign_gated(costs, admissible) == [(0, 1)]


def test_chi_square_gate():
    settings = GatingConfig(probability=0.99)
    assert settings.gate(3) == pytest.approx(chi2.ppf(0.99, 3))


def test_settings_are_checked():
    with pytest.raises(ValueError, match="threshold"):
        GatingConfig(threshold=0.5, max_threshold=0.1)
    with pytest.raises(ValueError):
        GatingConfig(method="closest")


def _hypotheses(z_hat, moved, s_inv, measured, partial, thresholds=(0.0,), gate=9.0):
    from mi20.estimator._gating_kernels import hypothesis_gate_costs

    return hypothesis_gate_costs(np.array(z_hat, dtype=float), np.array(moved, dtype=float),
                                 np.array(s_inv, dtype=float), np.array(measured, dtype=float),
                                 np.array(thresholds, dtype=float), gate, partial)


def test_a_moved_robot_costs_its_likelihood_under_right_wrong_and_partly_right():
    # predicted at the origin, corrected to (1, 0, 0), unit covariance
    corrected, move, unit = [[1.0, 0.0, 0.0]], [[1.0, 0.0, 0.0]], np.eye(3)[None]
    # right or wrong, half each: at the correction, -2 ln(e^0 / 2 + e^(-1/2) / 2)
    costs, admissible = _hypotheses(corrected, move, unit, [[1.0, 0.0, 0.0], [0.0, 0.0, 0.0]],
                                    partial=0.0)
    assert costs[0] == pytest.approx([0.4381403928, 0.4381403928])
    assert admissible.all()
    # only partly right: beside the middle, (0.5, 0.2): -2 ln of the mean over s of
    # e^(-((0.5 - s)^2 + 0.04) / 2), = e^-0.02 sqrt(2 pi) (Phi(0.5) - Phi(-0.5))
    costs, _ = _hypotheses(corrected, move, unit, [[0.5, 0.2, 0.0]], partial=1.0)
    assert costs[0, 0] == pytest.approx(0.1219556010)
    # a detection 10 sigma from every hypothesis is not admissible and is priced out
    costs, admissible = _hypotheses(corrected, move, unit, [[0.5, 10.0, 0.0]], partial=0.2)
    assert not admissible[0, 0] and costs[0, 0] > 1e6


def test_a_robot_the_correction_did_not_move_gets_the_plain_gate():
    z_hat, s_inv = np.array([[1.0, 0.0, 0.0]]), np.diag([4.0, 1.0, 1.0])[None]
    measured = np.array([[0.5, 0.2, 0.0], [2.0, 0.0, 0.3], [1.0, -9.0, 0.0]])
    still = _hypotheses(z_hat, np.zeros((1, 3)), s_inv, measured, partial=0.2)
    plain = gate_costs(z_hat, s_inv, measured, np.array([0.0]), 9.0)
    assert np.allclose(still[0], plain[0]) and (still[1] == plain[1]).all()


def test_the_ends_of_a_long_correction_are_believed_more_than_its_middle():
    # a correction 10 sigma long: a detection 1.5 sigma off its end costs less than one
    # lying right on its middle, so a robot's segment passing another robot's detection
    # does not outbid that robot (the pile-up of scrum-5x5-mm, seed 9)
    costs, _ = _hypotheses([[10.0, 0.0, 0.0]], [[10.0, 0.0, 0.0]], np.eye(3)[None],
                           [[11.5, 0.0, 0.0], [5.0, 0.0, 0.0]], partial=0.2)
    assert costs[0, 0] < costs[0, 1]


def test_the_heading_residual_is_wrapped_for_every_hypothesis():
    # predicted at 3.0 rad, corrected by +0.2 to 3.2 (wrapped: -3.083); detections at the
    # correction and at the prediction, given across the wrap, cost as they do unwrapped
    corrected = [[0.0, 0.0, math.remainder(3.2, math.tau)]]
    wrapped, _ = _hypotheses(corrected, [[0.0, 0.0, 0.2]], np.eye(3)[None],
                             [[0.0, 0.0, 3.2 - math.tau], [0.0, 0.0, 3.0]], partial=0.2)
    plain, _ = _hypotheses([[0.0, 0.0, 0.2]], [[0.0, 0.0, 0.2]], np.eye(3)[None],
                           [[0.0, 0.0, 0.2], [0.0, 0.0, 0.0]], partial=0.2)
    assert wrapped[0] == pytest.approx(plain[0], abs=1e-12)


@settings(max_examples=300, deadline=None)
@given(move=st.tuples(*[st.floats(-3.0, 3.0)] * 2, st.floats(-1.0, 1.0)),
       detection=st.tuples(*[st.floats(-60.0, 60.0)] * 2, st.floats(-3.2, 3.2)),
       scales=st.tuples(*[st.floats(0.2, 5.0)] * 3), partial=st.floats(0.0, 1.0))
def test_the_closed_form_is_the_integral_anywhere(move, detection, scales, partial):
    # against numerical quadrature of the same mixture, near and 60 sigma away alike, the
    # heading residual taken at the segment's middle and run on from there (across the
    # wrap too: a detection facing the other way must cost much, never -inf)
    from scipy.integrate import quad

    s_inv = np.diag(scales)
    m, measured = np.array(move), np.array(detection)  # predicted at the origin
    assume(float(m @ s_inv @ m) > 1e-6)
    middle = math.remainder(measured[2] - 0.5 * m[2], math.tau)

    def q(s):
        y = np.array([measured[0] - s * m[0], measured[1] - s * m[1],
                      middle + (0.5 - s) * m[2]])
        return float(y @ s_inv @ y)

    lowest = min(q(s) for s in np.linspace(0.0, 1.0, 2001))
    mean, _ = quad(lambda s: math.exp(-0.5 * (q(s) - lowest)), 0.0, 1.0, epsabs=0,
                   epsrel=1e-11, limit=200)
    likelihood = (1 - partial) / 2 * (math.exp(-0.5 * (q(1.0) - lowest))
                                      + math.exp(-0.5 * (q(0.0) - lowest))) + partial * mean
    expected = lowest - 2.0 * math.log(likelihood)
    costs, _ = _hypotheses([m.tolist()], [m.tolist()], s_inv[None], [measured.tolist()],
                           partial, gate=1e12)
    assert math.isfinite(costs[0, 0])
    assert costs[0, 0] == pytest.approx(expected, rel=1e-7, abs=1e-7)


def test_a_detection_facing_the_other_way_costs_much_and_never_minus_infinity():
    # the case review found: a short move that turns, a tight covariance, a detection about
    # pi off in heading (the ends' residuals wrapped apart used to leave q(1) far from
    # right, and the cost went to -inf, which the assignment refuses)
    s_inv = np.diag([2.3e5, 2.3e5, 1060.0])[None]
    move = [[-0.004, 0.067, -0.23]]
    for heading in np.linspace(math.pi - 0.3, math.pi + 0.3, 61):
        costs, _ = _hypotheses(move, move, s_inv, [[-0.004, 0.06, heading]], 0.2,
                               thresholds=(0.05,))
        assert math.isfinite(costs[0, 0]) and costs[0, 0] > 1e3


def test_the_method_is_picked_by_the_settings():
    assert isinstance(gating_for(GatingConfig(method="nearest")), NearestGating)
    chosen = gating_for(GatingConfig(method="global", probability=0.99, partial=0.3))
    assert isinstance(chosen, GlobalGating)
    assert chosen.chi2_gate == pytest.approx(chi2.ppf(0.99, 3)) and chosen.partial == 0.3


def _two_robot_bank():
    bank = make_bank(Backend.BATCHED, Shape.robot(RobotNoise()))
    for pose in ((0.0, 0.0, 0.0), (0.05, 0.0, 0.0)):
        bank.add(np.array(pose))
    return bank


def test_each_method_matches_as_its_functions_do():
    # the greedy trap of test_nearest_can_be_wrong_where_global_is_right, through a bank
    bank, rows = _two_robot_bank(), np.array([0, 1])
    detections, thresholds = np.array([[0.04, 0.0, 0.0], [0.1, 0.0, 0.0]]), np.full(2, 0.2)
    settings = GatingConfig(method="global")
    by_nearest = NearestGating()(bank, rows, detections, thresholds, None)
    assert by_nearest == nearest(bank.x[:, :2], detections[:, :2], thresholds)
    by_global = GlobalGating(settings)(bank, rows, detections, thresholds, np.zeros((2, 3)))
    assert sorted(by_global) == [(0, 0), (1, 1)]
    assert by_global == assign_gated(*bank.gate(rows, detections, thresholds,
                                                 settings.gate(3)))


def test_global_gating_weighs_a_correction_that_moved_a_robot():
    # robot 1 was moved 4 cm along x by a correction, its covariance grown by the move: it
    # is costed under the hypotheses with the covariance it had before
    bank, rows = _two_robot_bank(), np.array([0, 1])
    detections, thresholds = np.array([[0.0, 0.0, 0.0], [0.01, 0.0, 0.0]]), np.full(2, 0.005)
    moved = np.array([[0.0, 0.0, 0.0], [0.04, 0.0, 0.0]])
    before = bank.P[:, :3, :3] + RobotNoise().measurement
    bank.P[1, :3, :3] += moved[1][:, None] * moved[1][None, :]  # as apply_correction grows it
    settings = GatingConfig(method="global")
    costs, admissible = _hypotheses(bank.x[:, :3], moved, np.linalg.inv(before), detections,
                                    settings.partial, thresholds, settings.gate(3))
    chosen = GlobalGating(settings)
    assert np.allclose(chosen._hypotheses(bank, rows, detections, thresholds, moved)[0],
                       costs, rtol=1e-12, atol=0)
    assert chosen(bank, rows, detections, thresholds, moved) == assign_gated(costs, admissible)
    assert sorted(assign_gated(costs, admissible)) == [(0, 0), (1, 1)]


def test_the_estimator_picks_its_gating_once_and_uses_it_every_frame(monkeypatch):
    picked, calls = [], []

    def counting(settings):
        chosen = gating_for(settings)
        picked.append(chosen)

        def match(*args):
            calls.append(args)
            return chosen(*args)
        return match

    monkeypatch.setattr(loop, "gating_for", counting)
    config = dataclasses.replace(EstimatorConfig(), gating=GatingConfig(method="global"))
    estimator = loop.Estimator(config, {1: Pose(0.0, 0.0, 0.0)})
    for k in range(1, 6):
        estimator.step(VisionFrame(k / 30, own=(Pose(0.01 * k, 0.0, 0.0),), frame_number=k))
    assert len(picked) == 1 and isinstance(picked[0], GlobalGating)
    assert len(calls) == 4  # every frame after the first, which assigns by closest overall
