"""Gating: the paper's nearest rule and the global assignment."""

import math

import numpy as np
import pytest
from scipy.stats import chi2

from mi20.gating import GatingSettings, assign_gated, gate_costs, global_assignment, nearest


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
    settings = GatingSettings(probability=0.99)
    assert settings.gate(3) == pytest.approx(chi2.ppf(0.99, 3))


def test_settings_are_checked():
    with pytest.raises(ValueError, match="threshold"):
        GatingSettings(threshold=0.5, max_threshold=0.1)
    with pytest.raises(ValueError):
        GatingSettings(method="closest")


def test_a_moved_robot_is_gated_against_the_segment_from_prediction_to_correction():
    # predicted at the origin, corrected to (1, 0, 0): unit covariance, gate 9
    from mi20.bank_kernels import gate_costs, segment_gate_costs

    z_hat, moved, s_inv = np.array([[1.0, 0.0, 0.0]]), np.array([[1.0, 0.0, 0.0]]), \
        np.eye(3)[None]
    measured = np.array([[0.5, 0.2, 0.0],  # beside the middle of the segment
                         [2.0, 0.0, 0.0],  # a correction's length beyond it: not believed
                         [-1.0, 0.0, 0.0],  # as far behind the prediction
                         [0.0, 0.0, 0.3]])  # at the prediction, turned
    costs, admissible = segment_gate_costs(z_hat, moved, s_inv, measured, np.array([0.0]), 9.0)
    assert costs[0] == pytest.approx([0.04, 1.0, 1.0, 0.09])
    assert admissible.all()
    # not moved: the plain gate
    still = segment_gate_costs(z_hat, np.zeros((1, 3)), s_inv, measured, np.array([0.0]), 9.0)
    plain = gate_costs(z_hat, s_inv, measured, np.array([0.0]), 9.0)
    assert np.allclose(still[0], plain[0]) and (still[1] == plain[1]).all()


def test_the_segment_s_closest_point_is_the_mahalanobis_one_across_the_heading_wrap():
    from mi20.bank_kernels import segment_gate_costs

    # predicted at the origin, corrected to (1, 1): x four times as certain as y. The
    # Mahalanobis-closest point to (1, 0) is at s = 0.8 (cost 0.8), not the Euclidean s = 0.5
    # (cost 1.25); a detection 10 sigma off is not admissible and priced out
    s_inv = np.diag([4.0, 1.0, 1.0])[None]
    costs, admissible = segment_gate_costs(
        np.array([[1.0, 1.0, 0.0]]), np.array([[1.0, 1.0, 0.0]]), s_inv,
        np.array([[1.0, 0.0, 0.0], [1.0, -9.0, 0.0]]), np.array([0.0]), 9.0)
    assert costs[0, 0] == pytest.approx(0.8)
    assert admissible.tolist() == [[True, False]] and costs[0, 1] > 1e6
    # heading: predicted 3.0 rad, corrected by +0.2 to 3.2 (wrapped: -3.083); a detection at
    # -3.1 rad lies on the segment, 0.183 rad past the prediction
    corrected = np.array([[0.0, 0.0, math.remainder(3.2, math.tau)]])
    costs, _ = segment_gate_costs(corrected, np.array([[0.0, 0.0, 0.2]]), np.eye(3)[None],
                                  np.array([[0.0, 0.0, -3.1]]), np.array([0.0]), 9.0)
    assert costs[0, 0] == pytest.approx(0.0, abs=1e-12)
