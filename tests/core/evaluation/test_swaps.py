"""The swap test shared by the evaluation, the demo and the status tables."""

from mi20.evaluation.swaps import swapped_ids
from mi20.geometry import Pose

TRUTH = {1: Pose(0.0, 0.0, 0.0), 2: Pose(0.10, 0.0, 0.0)}


def test_an_estimate_nearer_its_own_robot_is_kept():
    assert swapped_ids(TRUTH, {1: Pose(0.04, 0.0, 0.0), 2: Pose(0.07, 0.01, 0.0)}) == set()


def test_an_estimate_nearer_another_robot_is_a_swap():
    # 0.051 m from robot 1 and 0.049 m from robot 2: just past the midpoint
    assert swapped_ids(TRUTH, {1: Pose(0.051, 0.0, 0.0), 2: Pose(0.1, 0.0, 0.0)}) == {1}


def test_both_ids_exchanged_are_both_swapped():
    assert swapped_ids(TRUTH, {1: Pose(0.1, 0.0, 0.0), 2: Pose(0.0, 0.0, 0.0)}) == {1, 2}


def test_without_truth_nothing_is_judged():
    assert swapped_ids({}, {1: Pose(5.0, 5.0, 0.0)}) == set()
