"""Every evaluation in one shape (jobs, run, summarise, judge): the summaries and verdicts on
synthetic runs, where the goals tip, without the CLI."""

import json
import math

import pytest

from mi20.collision.correction import CollisionMode
from mi20.estimator.gating import GatingMethod
from mi20.estimator.settings import EstimatorConfig
from mi20.evaluation import autoreid, latency, wiggle
from mi20.evaluation.autoreid import AutoReidEvaluation, AutoReidRun
from mi20.evaluation.base import Evaluation, median, run_all
from mi20.evaluation.latency import LatencyEvaluation, LatencyRun
from mi20.evaluation.paper import ALL_VARIANTS, Collision, PaperEvaluation, RunResult, Variant
from mi20.evaluation.wiggle import WiggleEvaluation, WiggleRun

CONFIG = EstimatorConfig()


@pytest.mark.parametrize("evaluation", [
    LatencyEvaluation(CONFIG), AutoReidEvaluation(CONFIG, ("center-5x5",), 2),
    WiggleEvaluation(CONFIG, 2), PaperEvaluation(CONFIG, ("center-5x5",), 2)])
def test_every_evaluation_has_the_one_shape(evaluation):
    assert isinstance(evaluation, Evaluation)


def test_median_of_nothing_is_nan():
    assert math.isnan(median([]))
    assert median([3.0, 1.0, 2.0]) == 2.0


def _latency_runs(ratio_at_fastest):
    runs = []
    for speed in latency.SPEEDS:
        ratio = ratio_at_fastest if speed == latency.SPEEDS[-1] else 10.0
        runs += [LatencyRun(speed, False, (0.02, 0.04)), LatencyRun(speed, True,
                                                                    (0.03 / ratio,) * 2)]
    return runs


def test_latency_jobs_are_each_speed_without_then_with_compensation():
    assert LatencyEvaluation(CONFIG, speeds=(0.5, 1.5)).jobs() == [
        (0.5, False), (0.5, True), (1.5, False), (1.5, True)]


def test_latency_summary_is_a_row_per_speed_as_latency_json_has_it():
    evaluation = LatencyEvaluation(CONFIG, seconds=5.0)
    summary = evaluation.summarise(_latency_runs(4.0))
    assert [r.speed for r in summary.rows] == list(latency.SPEEDS)
    fastest = summary.rows[-1]
    assert (fastest.samples, fastest.without_mean_m) == (2, pytest.approx(0.03))
    assert fastest.ratio == pytest.approx(4.0)
    figures = summary.as_dict()
    assert list(figures) == ["camera_latency_s", "command_delay_s", "seconds", "rows"]
    assert (figures["camera_latency_s"], figures["seconds"]) == (0.04, 5.0)
    assert list(figures["rows"][0]) == ["speed", "samples", "without_mean_m", "without_p95_m",
                                        "with_mean_m", "with_p95_m", "ratio"]


def test_latency_goal_tips_at_the_goal_ratio_at_the_fastest_speed():
    evaluation = LatencyEvaluation(CONFIG)
    met = evaluation.judge(evaluation.summarise(_latency_runs(latency.GOAL_RATIO * 1.01)))
    missed = evaluation.judge(evaluation.summarise(_latency_runs(latency.GOAL_RATIO * 0.99)))
    assert met.met and not missed.met
    assert missed.finding == ("at 1.5 m/s the error is 3.0x smaller with compensation "
                              "(goal: 3x)")


def test_latency_without_error_with_compensation_is_infinitely_smaller():
    [row] = LatencyEvaluation(CONFIG, speeds=(1.0,)).summarise(
        [LatencyRun(1.0, False, (0.01,)), LatencyRun(1.0, True, (0.0,))]).rows
    assert row.ratio == math.inf


def _autoreid(scenario, repaired_after, motion, distinctive, false=0):
    return AutoReidRun(scenario, 0, repaired_after, motion, distinctive, false)


def test_autoreid_summary_counts_quick_repairs_and_runs_with_the_time_for_one():
    evaluation = AutoReidEvaluation(CONFIG, ("a", "b"), 3)
    assert evaluation.jobs()[:4] == [("a", 0), ("a", 1), ("a", 2), ("b", 0)]
    summary = evaluation.summarise([
        _autoreid("a", 0.5, 0.4, 2.0), _autoreid("a", 3.0, 1.5, 1.5),
        _autoreid("a", None, None, 0.2, false=1), _autoreid("b", 0.2, 0.2, 0.3)])
    a, b = summary.rows
    assert (a.scenario, a.runs, a.repaired, a.within_1s_of_motion, a.false) == ("a", 3, 2, 1, 1)
    assert (a.with_1s_of_motion, a.of_them_repaired_within_1s) == (2, 1)
    assert (a.repair_median_s, a.distinctive_median_s) == (1.75, 1.5)
    assert (b.runs, b.with_1s_of_motion) == (1, 0)
    verdict = evaluation.judge(summary)
    assert not verdict.met
    assert verdict.finding.startswith("repaired within 1 s of motion in 2 of 4 runs; 1 false")
    assert json.loads(json.dumps(summary.as_dict()))["rows"][1]["scenario"] == "b"


def test_autoreid_goal_is_every_run_repaired_quickly_and_none_falsely():
    evaluation = AutoReidEvaluation(CONFIG, ("a",), 2)
    quick = [_autoreid("a", 0.5, autoreid.QUICK_MOTION, 2.0)] * 2
    assert evaluation.judge(evaluation.summarise(quick)).met
    one_false = [*quick[:1], _autoreid("a", 0.5, 0.5, 2.0, false=1)]
    assert not evaluation.judge(evaluation.summarise(one_false)).met


def _wiggle(case, shown, crossed, repaired_after=None, after_motion=None, false=0):
    return WiggleRun(case, 0, shown, crossed, repaired_after, after_motion,
                     crossed and repaired_after is None, false)


def test_wiggle_summary_is_a_row_per_case_and_wiggle_in_the_order_of_the_runs():
    evaluation = WiggleEvaluation(CONFIG, 2, seed=5)
    jobs = evaluation.jobs()
    assert len(jobs) == 2 * 2 * len(wiggle.CASES)
    assert jobs[:3] == [("crossed-at-start", True, 5), ("crossed-at-start", True, 6),
                        ("crossed-at-start", False, 5)]
    summary = evaluation.summarise([
        _wiggle("crossed-at-start", True, True, 1.2, 0.4),
        _wiggle("crossed-at-start", True, True, 2.0, 1.5),
        _wiggle("crossed-at-start", False, True), _wiggle("no-swap", True, False)])
    shown, held, nothing = summary.rows
    assert (shown.runs, shown.crossed, shown.repaired, shown.within_1s) == (2, 2, 2, 1)
    assert (shown.repair_median_s, shown.repair_max_s) == (1.6, 2.0)
    assert (held.wiggle, held.repaired, held.crossed_at_end) == (False, 0, 1)
    assert math.isnan(held.repair_max_s) and nothing.crossed == 0
    verdict = evaluation.judge(summary)
    assert not verdict.met and "in 1 of 2 runs; 0 false" in verdict.finding


def test_wiggle_goal_ignores_the_runs_without_it_but_not_their_false_ones():
    evaluation = WiggleEvaluation(CONFIG, 1)
    shown = _wiggle("crossed-at-start", True, True, 1.0, wiggle.QUICK_REPAIR)
    held = _wiggle("crossed-at-start", False, True)
    assert evaluation.judge(evaluation.summarise([shown, held])).met
    falsely = _wiggle("no-swap", False, False, false=1)
    assert not evaluation.judge(evaluation.summarise([shown, held, falsely])).met


def _paper_run(seed, variant, swaps, trace=None):
    collision = Collision(3, 0.02, 0.005, 0.01, 0.004)
    return RunResult("two-push-one", seed, variant, swaps, (collision,), (0.001,), trace)


def test_paper_jobs_keep_a_trace_of_the_first_run_only():
    jobs = PaperEvaluation(CONFIG, ("a", "b"), 2, seed=7).jobs()
    assert [(j.scenario, j.seed, j.keep_trace) for j in jobs] == [
        ("a", 7, True), ("a", 8, False), ("b", 7, False), ("b", 8, False)]


def test_paper_summary_and_verdict_follow_the_criterion():
    evaluation = PaperEvaluation(CONFIG, ("two-push-one",), 2)
    full = Variant(CollisionMode.FULL, GatingMethod.GLOBAL)

    def job(seed, full_swaps, trace=None):  # off swaps in every run, full/global as told
        return [_paper_run(seed, v, 1 if v.mode is CollisionMode.OFF
                           else full_swaps if v == full else 0, trace) for v in ALL_VARIANTS]

    trace = {1: ((0, 0.01, 0.01, False),)}
    summary = evaluation.summarise([job(1, 0), job(0, 0, trace)])
    assert len(summary.rows) == len(ALL_VARIANTS)
    assert [r["seed"] for r in summary.runs] == [0, 1]
    assert summary.traced is not None and summary.traced.seed == 0
    holds = evaluation.judge(summary)
    assert holds.met and holds.breaches == ()
    broken = evaluation.judge(evaluation.summarise([job(0, 1), job(1, 0)]))
    assert not broken.met and broken.finding == "in 1 scenario(s):"
    assert broken.breaches == ("two-push-one: full correction with global gating swaps: in 1 "
                               "of 2 runs",)


def test_run_all_runs_every_job_in_order_then_summarises_and_judges():
    summary, verdict = run_all(AutoReidEvaluation(CONFIG, ("center-5x5",), 1, seed=0))
    [row] = summary.rows
    assert (row.scenario, row.runs, row.false) == ("center-5x5", 1, 0)
    assert verdict.met == (row.within_1s_of_motion == 1)
