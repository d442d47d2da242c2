"""The wiggle: robots in doubt turn in place in turn, left then right, then rest; the
others keep the policy's commands; a robot found after being lost is asked again."""

import pytest

from mi20.checks import InvalidSetting
from mi20.control import Wheels
from mi20.decision import Decision, DecisionConfig
from mi20.geometry import Pose, Velocity
from mi20.wiggle import Wiggle, WiggleSettings
from mi20.world import RobotState, Visibility, WorldState

BASE = 0.08  # wheel base (m): a 4 rad/s turn in place is the wheels at -0.16 and +0.16 m/s
SETTINGS = WiggleSettings(rate=4.0, turn=0.3, rest=0.2)


def _world(t, visibility=None):
    visibility = visibility or {}
    return WorldState(t, round(t * 100), tuple(
        RobotState(i, Pose(0.3 * i, 0, 0), Velocity(0, 0, 0),
                   visibility.get(i, Visibility.SEEN), False, Pose(0.3 * i, 0, 0),
                   Pose(0.3 * i, 0, 0)) for i in (1, 2, 3)), (), None, 0)


POLICY = {1: Wheels(0.5, 0.5), 2: Wheels(0.2, 0.3), 3: Wheels(0.0, 0.0)}


def test_at_the_start_each_robot_turns_left_then_right_then_rests_in_id_order():
    wiggle = Wiggle(SETTINGS, BASE)
    left, right = Wheels(-0.16, 0.16), Wheels(0.16, -0.16)
    expected = [(0.0, 1, left), (0.29, 1, left), (0.31, 1, right), (0.59, 1, right),
                (0.61, 1, Wheels(0.0, 0.0)), (0.79, 1, Wheels(0.0, 0.0)),
                (0.81, 2, left), (1.42, 2, Wheels(0.0, 0.0)), (1.62, 3, left)]
    for t, robot, wheels in expected:
        out = wiggle.apply(_world(t), POLICY)
        assert out[robot].left == pytest.approx(wheels.left), (t, robot)
        assert out[robot].right == pytest.approx(wheels.right), (t, robot)
        assert {i: w for i, w in out.items() if i != robot} == \
            {i: w for i, w in POLICY.items() if i != robot}  # the others as the policy said
    assert wiggle.apply(_world(2.5), POLICY) == POLICY and wiggle.done == 3


def test_a_robot_found_after_it_was_lost_is_asked_again():
    wiggle = Wiggle(WiggleSettings(at_start=False), BASE)
    assert wiggle.apply(_world(0.0), POLICY) == POLICY  # nothing in doubt
    assert wiggle.apply(_world(0.1, {2: Visibility.LOST}), POLICY) == POLICY
    assert wiggle.apply(_world(0.2, {2: Visibility.COASTING}), POLICY) == POLICY
    found = wiggle.apply(_world(0.3), POLICY)
    assert found[2] == Wheels(pytest.approx(-0.16), pytest.approx(0.16))
    assert found[1] == POLICY[1]


def test_without_when_found_a_lost_robot_is_left_alone_and_a_lost_one_is_not_wiggled():
    wiggle = Wiggle(WiggleSettings(when_found=False), BASE)
    first = wiggle.apply(_world(0.0, {1: Visibility.LOST}), POLICY)  # 1 lost: 2 goes first
    assert first[2].left == pytest.approx(-0.16) and first[1] == POLICY[1]
    wiggle.apply(_world(0.1), POLICY)  # 1 found: not asked again
    assert list(wiggle.queue) == [3]


def test_the_decision_module_applies_it_over_its_policy():
    decision = Decision(DecisionConfig("hold", wheel_base=BASE, wiggle=SETTINGS))
    out = decision.wheels(_world(0.0))
    assert out[1].left == pytest.approx(-0.16) and out[2] == Wheels.stop()
    assert Decision(DecisionConfig("hold", wheel_base=BASE)).wheels(_world(0.0))[1] == \
        Wheels.stop()


@pytest.mark.parametrize(("changes", "key"), [({"rate": 0.0}, "rate"), ({"turn": 3.0}, "turn"),
                                              ({"rest": -1.0}, "rest")])
def test_bad_settings_name_their_key(changes, key):
    with pytest.raises(InvalidSetting) as caught:
        WiggleSettings(**changes)
    assert caught.value.key == key
