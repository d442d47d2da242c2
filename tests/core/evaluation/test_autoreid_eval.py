"""The measurement of automatic re-identification on recorded runs: an injected swap,
its repair by commanded motion, and no false re-identification."""

from mi20.evaluation import autoreid as autoreid_eval


def test_an_injected_swap_is_repaired_where_the_robots_move_apart_and_distinctly():
    result = autoreid_eval.run("center-5x5", 0)
    assert result.repaired_after is not None and result.repaired_after <= 1.0
    assert result.motion_before_repair <= 1.0
    assert result.false_reidentifications == 0


def test_without_free_distinctive_motion_nothing_is_repaired_and_nothing_is_swapped():
    result = autoreid_eval.run("pinned", 0)  # pinned against a wall: pushed, not driven
    assert result.distinctive < 0.1
    assert result.repaired_after is None and result.false_reidentifications == 0
