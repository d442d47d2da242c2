"""Which commands a frame is predicted with, when it is tracked late."""

from mi20.estimator.motion import Control
from mi20.runtime.command_history import CommandHistory


def test_a_frame_tracked_late_gets_the_commands_in_force_when_it_was_taken():
    history = CommandHistory(size=3)
    assert history.at(1.0) == {}  # no command yet: standing still
    slow, fast = {1: Control(0.1, 0.0)}, {1: Control(1.0, 0.0)}
    history.record(1.0, slow)
    history.record(2.0, fast)
    assert history.at(1.5) is slow  # decided at 1.0, before the 2.0 one
    assert history.at(2.0) is fast  # decided on this very frame
    assert history.at(9.0) is fast
    assert history.at(0.5) is slow  # older than all held: the oldest


def test_it_holds_only_the_last_few():
    history = CommandHistory(size=2)
    first, second, third = ({1: Control(v, 0.0)} for v in (0.1, 0.2, 0.3))
    for t, controls in ((1.0, first), (2.0, second), (3.0, third)):
        history.record(t, controls)
    assert history.at(1.0) is second  # the first is gone: the oldest held stands in
