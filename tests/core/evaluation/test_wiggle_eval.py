"""Identification by wiggle, closed loop on a mismatched simulated field: crossed ids put
right within a second of the first crossed robot's wiggle, never without one, and nothing
swapped where nothing was wrong."""

import pytest

from mi20.evaluation import wiggle as wiggle_eval


@pytest.mark.parametrize("case", ["crossed-at-start", "swapped-while-lost"])
def test_crossed_ids_are_put_right_by_a_wiggle_and_stay_crossed_without(case):
    shown = wiggle_eval.run(case, seed=3)
    assert shown.crossed and shown.false == 0 and not shown.crossed_at_end
    assert shown.after_motion is not None and shown.after_motion <= 1.0
    held = wiggle_eval.run(case, seed=3, wiggle=False)
    assert held.crossed and held.repaired_after is None and held.crossed_at_end


def test_where_nothing_is_wrong_the_wiggle_swaps_nothing():
    run = wiggle_eval.run("no-swap", seed=3)
    assert not run.crossed and run.false == 0 and not run.crossed_at_end


def test_an_unknown_case_is_refused():
    with pytest.raises(ValueError, match="unknown case 'x'"):
        wiggle_eval.run("x", seed=0)
