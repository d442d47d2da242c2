"""The wiggle: robots in doubt turn in place in turn, left then right, then rest; the
others keep the policy's commands; a robot found after being lost is asked again."""

import pytest

from mi20.checks import InvalidSetting
from mi20.geometry import Pose, Velocity
from mi20.team.control import Wheels
from mi20.team.decision import Decision, DecisionConfig
from mi20.team.wiggle import Wiggle, WiggleConfig
from mi20.world import RobotState, Visibility, WorldState

BASE = 0.08  # wheel base (m): a 4 rad/s turn in place is the wheels at -0.16 and +0.16 m/s
SETTINGS = WiggleConfig(rate=4.0, turn=0.3, rest=0.2, settle=0.0, frames=1)


def _world(t, visibility=None):
    visibility = visibility or {}
    return WorldState(t, round(t * 100), tuple(
        RobotState(i, Pose(0.3 * i, 0, 0), Velocity(0, 0, 0),
                   visibility.get(i, Visibility.SEEN), False, Pose(0.3 * i, 0, 0),
                   Pose(0.3 * i, 0, 0)) for i in (1, 2, 3)), (), None, 0)


POLICY = {1: Wheels(0.5, 0.5), 2: Wheels(0.2, 0.3), 3: Wheels(0.0, 0.0)}
LEFT, RIGHT, STILL = Wheels(-0.16, 0.16), Wheels(0.16, -0.16), Wheels(0.0, 0.0)


def test_at_the_start_each_robot_turns_left_pauses_turns_right_and_rests_in_id_order():
    wiggle = Wiggle(SETTINGS, BASE)
    expected = [(0.0, 1, LEFT), (0.29, 1, LEFT), (0.31, 1, STILL), (0.49, 1, STILL),
                (0.51, 1, RIGHT), (0.79, 1, RIGHT), (0.81, 1, STILL), (0.99, 1, STILL),
                (1.01, 2, LEFT), (1.62, 2, RIGHT), (2.02, 3, LEFT)]
    for t, robot, wheels in expected:
        out = wiggle.apply(_world(t), POLICY)
        assert out[robot].left == pytest.approx(wheels.left), (t, robot)
        assert out[robot].right == pytest.approx(wheels.right), (t, robot)
        assert {i: w for i, w in out.items() if i != robot} == \
            {i: w for i, w in POLICY.items() if i != robot}  # the others as the policy said
    assert wiggle.apply(_world(3.1), POLICY) == POLICY and wiggle.done == 3
    assert [(i, round(t, 2)) for i, t in wiggle.began] == [(1, 0.0), (2, 1.01), (3, 2.02)]


def test_at_the_start_the_first_wiggle_waits_for_the_estimate_to_settle():
    wiggle = Wiggle(WiggleConfig(settle=0.3), BASE)
    assert wiggle.apply(_world(1.0), POLICY) == POLICY
    assert wiggle.apply(_world(1.29), POLICY) == POLICY
    assert wiggle.apply(_world(1.31), POLICY)[1].right > 0  # robot 1 turns left


def test_a_slow_camera_s_wiggle_lasts_long_enough_for_its_frames():
    # world states every 50 ms (a 20 frames/s camera): each turn lasts 8 of them, 0.4 s
    wiggle = Wiggle(WiggleConfig(rate=4.0, turn=0.3, rest=0.2, settle=0.1, frames=8),
                    BASE)
    turns = {}
    for k in range(40):
        t = round(0.05 * k, 2)
        turns[t] = wiggle.apply(_world(t), POLICY)[1].right
    began = wiggle.began[0][1]
    assert began == pytest.approx(0.1)
    assert turns[round(began + 0.35, 2)] > 0 and turns[round(began + 0.45, 2)] == 0  # left
    assert turns[round(began + 0.65, 2)] < 0 and turns[round(began + 1.0, 2)] == 0  # right


def test_a_robot_found_after_it_was_lost_is_asked_again():
    wiggle = Wiggle(WiggleConfig(at_start=False, rate=4.0), BASE)
    assert wiggle.apply(_world(0.0), POLICY) == POLICY  # nothing in doubt
    assert wiggle.apply(_world(0.1, {2: Visibility.LOST}), POLICY) == POLICY
    assert wiggle.apply(_world(0.2, {2: Visibility.COASTING}), POLICY) == POLICY
    found = wiggle.apply(_world(0.3), POLICY)
    assert found[2] == Wheels(pytest.approx(-0.16), pytest.approx(0.16))
    assert found[1] == POLICY[1]


def test_without_when_found_a_lost_robot_is_left_alone_and_a_lost_one_is_not_wiggled():
    wiggle = Wiggle(WiggleConfig(when_found=False, rate=4.0, settle=0.0), BASE)
    first = wiggle.apply(_world(0.0, {1: Visibility.LOST}), POLICY)  # 1 lost: 2 goes first
    assert first[2].left == pytest.approx(-0.16) and first[1] == POLICY[1]
    wiggle.apply(_world(0.1), POLICY)  # 1 found: not asked again
    assert list(wiggle.queue) == [3]


def test_the_decision_module_applies_it_over_its_policy():
    decision = Decision(DecisionConfig("hold", wiggle=True), BASE, wiggle=SETTINGS)
    out = decision.wheels(_world(0.0))
    assert out[1].left == pytest.approx(-0.16) and out[2] == Wheels.stop()
    held = Decision(DecisionConfig("hold"), BASE, wiggle=SETTINGS)  # the table says no
    assert held.wiggle is None and held.wheels(_world(0.0))[1] == Wheels.stop()


def test_the_decision_table_s_wiggle_keys_make_its_settings():
    config = DecisionConfig("hold", wiggle=True, wiggle_rate=4.0, wiggle_turn=0.4,
                            wiggle_rest=0.2)
    decision = Decision(config, BASE)
    assert decision.wiggle.settings == WiggleConfig(rate=4.0, turn=0.4, rest=0.2)
    assert decision.wiggle.wheel_base == BASE


@pytest.mark.parametrize(("changes", "key"), [({"rate": 0.0}, "rate"), ({"turn": 3.0}, "turn"),
                                              ({"rest": -1.0}, "rest"),
                                              ({"settle": 9.0}, "settle")])
def test_bad_settings_name_their_key(changes, key):
    with pytest.raises(InvalidSetting) as caught:
        WiggleConfig(**changes)
    assert caught.value.key == key


def test_a_clock_that_goes_back_starts_the_wiggles_afresh():
    wiggle = Wiggle(SETTINGS, BASE)
    wiggle.apply(_world(10.0), POLICY)  # robot 1 turning left since 10.0
    restarted = wiggle.apply(_world(0.0), POLICY)  # the source restarted: robot 1 afresh
    assert restarted[1].left == pytest.approx(-0.16)
    assert wiggle.apply(_world(0.31), POLICY)[1] == STILL  # its pause, by the new clock
    assert [i for i, _ in wiggle.began] == [1, 1]
