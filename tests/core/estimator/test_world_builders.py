"""The estimator's fast builders of world-state objects give the very objects the classes'
own constructors give (``mi20.estimator.loop``, ``_pose``, ``_velocity``, ``_robot``)."""

from __future__ import annotations

import dataclasses
import pickle

import pytest

from mi20.estimator import loop
from mi20.geometry import Pose, Velocity
from mi20.world import RobotState, Visibility, WorldState


@pytest.mark.parametrize("cls", [Pose, Velocity, RobotState, WorldState])
def test_built_classes_have_nothing_the_builders_skip(cls):
    """The builders skip ``__init__``: the classes must have no ``__post_init__`` and no
    field the builders leave unset."""
    assert not hasattr(cls, "__post_init__")
    assert tuple(f.name for f in dataclasses.fields(cls)) == cls.__slots__


def test_builders_give_the_constructors_objects():
    pose, predicted = loop._pose(0.25, -0.5, 3.0), loop._pose(0.1, 0.2, -1.0)
    velocity = loop._velocity(1.5, -0.25, 7.0)
    robot = loop._robot(3, pose, velocity, Visibility.COASTING, True, predicted, pose)
    expected = RobotState(3, Pose(0.25, -0.5, 3.0), Velocity(1.5, -0.25, 7.0),
                          Visibility.COASTING, True, Pose(0.1, 0.2, -1.0), Pose(0.25, -0.5, 3.0))
    assert type(robot) is RobotState and type(pose) is Pose and type(velocity) is Velocity
    assert robot == expected and hash(robot) == hash(expected)
    assert repr(robot) == repr(expected)
    assert pickle.loads(pickle.dumps(robot)) == expected
    with pytest.raises(dataclasses.FrozenInstanceError):
        pose.x = 1.0  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        robot.id = 4  # type: ignore[misc]


def test_the_world_builder_gives_the_constructor_s_object():
    robot = loop._robot(3, loop._pose(0.25, -0.5, 3.0), loop._velocity(1.5, -0.25, 7.0),
                        Visibility.SEEN, False, loop._pose(0.1, 0.2, -1.0),
                        loop._pose(0.1, 0.2, -1.0))
    world = loop._world(1.5, 45, (robot,), (), None, 2, 1, True, ((0.1, 0.2),))
    expected = WorldState(timestamp=1.5, frame_number=45, own=(robot,), opponents=(), ball=None,
                          contacts=2, unmatched_own=1, budget_hit=True,
                          contact_points=((0.1, 0.2),))
    assert type(world) is WorldState and world == expected and repr(world) == repr(expected)
    assert pickle.loads(pickle.dumps(world)) == expected
    with pytest.raises(dataclasses.FrozenInstanceError):
        world.contacts = 3  # type: ignore[misc]
