"""The criterion: the correction never hurts, judged on synthetic results."""

import dataclasses

from mi20.collision.correction import CollisionMode
from mi20.estimator.gating import GatingMethod
from mi20.evaluation.criterion import judge, judge_peer
from mi20.evaluation.mot import MotScores
from mi20.evaluation.paper import Row, Spread


def _row(scenario, mode, gating, runs_with_swap, avg_mc=0.4, peak_mc=0.8):
    return Row(scenario, CollisionMode(mode), GatingMethod(gating), 50, runs_with_swap,
               runs_with_swap, 100, 0, Spread(0.3, 0.1), Spread(1.5, 0.5),
               Spread(peak_mc, 0.3), Spread(1.0, 0.4), Spread(avg_mc, 0.2))


def _scenario(name, swaps, **kw):
    """Rows of one scenario: swaps[(mode, gating)] runs with a swap."""
    return [_row(name, mode, gating, swaps.get((mode, gating), 0), **kw)
            for mode in ("full", "no-physics", "off") for gating in ("nearest", "global")]


def test_a_scenario_that_keeps_every_rule_passes():
    rows = _scenario("two-push-one", {("off", "nearest"): 19, ("off", "global"): 18,
                                      ("full", "nearest"): 1})
    assert judge(rows) == []


def test_a_swap_with_full_correction_and_global_gating_is_a_breach():
    rows = _scenario("pinned-mm", {("full", "global"): 1, ("off", "nearest"): 10,
                                   ("off", "global"): 9})
    [breach] = judge(rows)
    assert str(breach) == ("pinned-mm: full correction with global gating swaps: "
                           "in 1 of 50 runs")


def test_a_correction_that_hurts_is_a_breach():
    rows = _scenario("slippery", {("full", "nearest"): 6, ("off", "nearest"): 4})
    assert [b.rule for b in judge(rows)] == ["the correction hurts (nearest gating)"]


def test_a_scenario_made_to_be_hard_that_is_not_is_a_breach():
    assert [b.rule for b in judge(_scenario("spin-contact", {}))] == ["not hard"]
    assert judge(_scenario("scrum-5x5", {})) == []  # ours, but not one made to be hard


def test_the_papers_scenarios_keep_its_results():
    good = _scenario("center-5x5", {("off", "nearest"): 8, ("no-physics", "nearest"): 1})
    assert judge(good) == []
    # no-physics swapping more often than off is reported in the table, not judged
    assert judge(_scenario("center-5x5", {("off", "nearest"): 2,
                                          ("no-physics", "nearest"): 5})) == []
    worse = _scenario("center-5x5", {("full", "nearest"): 1}, avg_mc=0.8)
    assert [str(b) for b in judge(worse)] == [
        "center-5x5: the correction hurts (nearest gating): full swaps in 1 runs, off in 0",
        "center-5x5: full correction swaps (nearest gating): 1 swaps in 50 runs; the paper "
        "had none",
        "center-5x5: Table I's shape: without correction no run swaps: the scenario is not the "
        "paper's",
        "center-5x5: avg mc above the paper's: 0.800 cm against 0.723 cm"]


def _switches(scenario, ours, theirs):
    """mi20's full/global row and the peer's row of one scenario, with these ID switches."""
    from mi20.evaluation.peer import PeerRow

    def scores(switches):
        return MotScores(0.99, 1.0, 0.99, switches, 0, 0, 0, 1000)

    row = dataclasses.replace(_row(scenario, "full", "global", 0), mot_own=scores(ours))
    spread = Spread(0.3, 0.1)
    peer = PeerRow(scenario, "stonesoup", 50, 0, 0, 10, 0, spread, spread, spread,
                   scores(theirs), None, 1.0)
    return row, peer


def test_mi20_against_the_peer_no_more_switches_anywhere_and_a_tenth_over_all():
    pairs = [_switches("a", 0, 12), _switches("b", 1, 3), _switches("c", 0, 0)]
    rows, peers = zip(*pairs, strict=True)
    assert judge_peer(rows, peers) == []  # 1 against 15: a fifteenth
    pairs.append(_switches("d", 2, 1))  # more than the peer here, 3 against 16 over all
    rows, peers = zip(*pairs, strict=True)
    assert [str(b) for b in judge_peer(rows, peers)] == [
        "d: more ID switches than stonesoup: 2 against 1",
        "all: ID switches above a tenth of the peer's: 3 against 16"]
    # exactly a tenth holds; a scenario the peer has no figures for is not judged
    row, peer = _switches("e", 1, 10)
    lone = dataclasses.replace(_switches("f", 5, 0)[1], mot_own=None)
    assert judge_peer([row, _switches("f", 5, 0)[0]], [peer, lone]) == []
