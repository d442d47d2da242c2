"""First contact time t*: the reference vectors and hand-computed cases."""

import math
from pathlib import Path

import pytest

from mi20.collision.first_contact import first_contact
from mi20.collision.sat import penetration
from mi20.geometry import Box, Pose

CUBE = Box()


def _contact(a_last, a_pred, b_last, b_pred):
    return first_contact(CUBE, Pose(*a_last), Pose(*a_pred), CUBE, Pose(*b_last), Pose(*b_pred))


SHARED_CASES = Path(__file__).resolve().parents[4] / "shared" / "design" / "collision-cases.json"


@pytest.mark.skipif(not SHARED_CASES.exists(), reason="no shared/ beside this clone")
def test_the_copied_reference_cases_are_the_design_s():
    copy = Path(__file__).resolve().parents[2] / "data" / "collision-cases.json"
    assert copy.read_bytes() == SHARED_CASES.read_bytes()


def test_reference_cases(collision_cases):
    assert len(collision_cases) == 20
    for case in collision_cases:
        a, b = case["robot_a"], case["robot_b"]
        contact = _contact(a["last"], a["pred"], b["last"], b["pred"])
        if case["t_star"] is None:
            assert contact is None, case["name"]
            continue
        assert contact is not None, case["name"]
        assert contact.t == pytest.approx(case["t_star"], abs=1e-7), case["name"]
        assert (contact.pose_a.x, contact.pose_a.y) == pytest.approx(case["contact_a"], abs=1e-7)
        assert (contact.pose_b.x, contact.pose_b.y) == pytest.approx(case["contact_b"], abs=1e-7)


def test_head_on_by_hand():
    # 0.2 m apart, closing at 0.2 m per frame: touching when 0.075 apart, t = 0.125/0.2
    contact = _contact((-0.1, 0, 0), (0, 0, 0), (0.1, 0, math.pi), (0, 0, math.pi))
    assert contact.t == pytest.approx(0.625)
    assert contact.axis == pytest.approx((1.0, 0.0))


def test_crossing_by_hand():
    # A along x, B along y; B's path is the binding one: it touches A's bottom when
    # B's y reaches -0.075 at t = 0.05 (B's x = 0 is then inside A's x-extent)
    contact = _contact((-0.08, 0, 0), (0.02, 0, 0), (0, -0.08, math.pi / 2),
                       (0, 0.02, math.pi / 2))
    assert contact.t == pytest.approx(0.05)


def test_parallel_same_lane_catching_up():
    # closing speed 0.11 per frame over a 0.045 gap
    contact = _contact((-0.12, 0, 0), (0.02, 0, 0), (0, 0, 0), (0.03, 0, 0))
    assert contact.t == pytest.approx(0.045 / 0.11)


def test_parallel_lanes_that_never_meet():
    assert _contact((-0.1, 0.08, 0), (0.1, 0.08, 0), (0.1, 0, 0), (-0.1, 0, 0)) is None


def test_one_robot_standing_still():
    # B still at the origin, A drives into its left face: contact when A's x = -0.075
    contact = _contact((-0.2, 0.01, 0), (0.0, 0.01, 0), (0, 0, 0), (0, 0, 0))
    assert contact.t == pytest.approx(0.125 / 0.2)
    assert contact.pose_b == Pose(0, 0, 0)


def test_both_still_and_apart():
    assert _contact((0, 0, 0), (0, 0, 0), (0.2, 0, 0), (0.2, 0, 0)) is None


def test_tunnelling_through_is_caught():
    # so fast that the prediction is past the other robot: the swept motion still hits it
    contact = _contact((-0.3, 0, 0), (0.3, 0, 0), (0, 0, 0), (0, 0, 0))
    assert contact is not None
    assert contact.t == pytest.approx(0.225 / 0.6)


def test_already_overlapping_at_the_start():
    contact = _contact((0, 0, 0), (0.01, 0, 0), (0.07, 0, 0), (0.07, 0, 0))
    assert contact.t == 0.0
    assert contact.axis is None


def test_refined_orientation_gives_touching_poses():
    # A turns while it drives in: the poses returned must touch, not overlap
    a_last, a_pred = Pose(-0.2, 0.0, 0.0), Pose(0.0, 0.0, 0.6)
    b = Pose(0.02, 0.02, 0.3)
    contact = first_contact(CUBE, a_last, a_pred, CUBE, b, b)
    assert contact is not None and 0 < contact.t < 1
    hit = penetration(CUBE, contact.pose_a, CUBE, contact.pose_b)
    assert hit is None or hit.depth < 1e-9
    bigger = Pose(contact.pose_a.x + 1e-4, contact.pose_a.y, contact.pose_a.theta)
    assert penetration(CUBE, bigger, CUBE, contact.pose_b) is not None
