"""The ball evaluation and its criterion: recorded ball scenarios measured through stand-in
estimators whose answers are the truth, or the truth biased, so that every figure is known."""

import dataclasses
import math

import numpy as np
import pytest

from mi20.estimator.loop import Estimator
from mi20.estimator.motion import WallLines, roll
from mi20.estimator.settings import EstimatorConfig
from mi20.evaluation import ball as ball_eval
from mi20.evaluation import ballmetrics as m
from mi20.evaluation.ball import BallEvaluation, BallRow, evaluate, summarise, variant_config
from mi20.evaluation.base import run_all
from mi20.evaluation.criterion import judge_ball
from mi20.evaluation.paper import _prepare
from mi20.geometry import Velocity
from mi20.sim.physics import Team
from mi20.sim.recording import record
from mi20.sim.scenarios import SCENARIOS
from mi20.world import BallState, Kick, RobotRef, RobotState, Visibility, WorldState


class _Result:
    def __init__(self, world):
        self.world = world


def _truthful(recording, bias=(0.0, 0.0), kick_delay=0, hide_unseen=False):
    """A stand-in for the estimator answering each frame with the truth: the ball (moved
    by ``bias``, m), the own robots, the true possessor and each kick ``kick_delay`` frames
    after its first frame."""
    by_number = {f.camera.frame.frame_number: f for f in recording.frames}
    rate = recording.world.camera.rate
    kicks = {}
    for k in recording.kicks:
        kicks.setdefault(m.first_frame_after(k.t, rate) + kick_delay, []).append(k)
    sizes = {key: (c.length, c.width) for key, c in recording.world.robots.items()}

    class Bank:  # the ball filter as the evaluation reads its prediction of a frame
        x = np.zeros((0, 4))

        def __len__(self):
            return len(self.x)

    class Stand:
        def __init__(self, config, own):
            self.ball_bank = Bank()

        def reidentify(self, truth):
            raise AssertionError("the truth never swaps")

        def associate(self, frame, corrected):
            pass

        def process(self, frame, controls):
            recorded = by_number[frame.frame_number]
            truth, robots = recorded.camera.ball, recorded.camera.robots
            # it predicts each frame's ball as it will answer it
            self.ball_bank.x = np.array([[truth.x + bias[0], truth.y + bias[1], 0.0, 0.0]])
            self.associate(frame, None)
            ball = None
            if truth is not None and not (hide_unseen and not frame.balls):
                ball = BallState(truth.x + bias[0], truth.y + bias[1], truth.vx, truth.vy)
            def states(team, offset):  # opponents' tracks numbered apart from their ids
                return tuple(RobotState(r.id + offset, r.pose, Velocity(0, 0, 0),
                                        Visibility.SEEN, False, r.pose, r.pose)
                             for r in robots if r.team is team)

            holder = m.holder((truth.x, truth.y), (((r.team, r.id), r.pose,
                                                    *sizes[(r.team, r.id)]) for r in robots),
                              recording.world.ball.radius)
            possession = None if holder is None else RobotRef(
                str(holder[0]), holder[1] + (100 if holder[0] is Team.OPPONENT else 0))
            said = tuple(Kick(RobotRef(str(k.robot[0]), k.robot[1]), k.t, k.x, k.y, k.vx,
                              k.vy, k.t, k.x, k.y)
                         for k in kicks.get(frame.frame_number, ()))
            return _Result(WorldState(frame.timestamp, frame.frame_number,
                                      states(Team.OWN, 0), states(Team.OPPONENT, 100), ball,
                                      0, possession=possession, kicks=said))

    return Stand


@pytest.fixture(scope="module")
def kick_run():
    recording = record(SCENARIOS["kick"], 3)
    assert [k.kind for k in recording.kicks] == ["kicker"]
    return recording


def test_one_frame_ahead_is_the_estimators_own_prediction_of_the_next_frame():
    # without ball-robot contact (the reference) that is the previous estimate rolled by
    # the [ball] model (the walls and friction): the evaluation reads it off the filter, so
    # that a model with contact is measured by its own prediction too
    recording = record(SCENARIOS["crowd-mm"], 1)
    config = variant_config(EstimatorConfig(), "5x5", "reference")
    estimator = ball_eval.Estimator(config, recording.own_start)
    priors = ball_eval._priors(estimator)
    lines = WallLines.of(config.field.build().walls)
    previous, compared = None, 0
    for f in _prepare(recording, config.robot.wheel_base):
        world = estimator.process(f.frame, f.controls).world
        if previous is not None:
            rolled, _ = roll(previous[0], f.frame.timestamp - previous[1], config.ball, lines)
            assert priors[-1] == pytest.approx(tuple(rolled[:2, 0]), abs=1e-12)
            compared += 1
        previous = (np.array([[world.ball.x], [world.ball.y], [world.ball.vx],
                              [world.ball.vy]]), f.frame.timestamp)
    assert compared > 30


def test_the_reference_is_the_estimator_without_ball_robot_contact():
    base = EstimatorConfig()
    assert variant_config(base, "5x5", "mi20").ball == base.ball
    reference = variant_config(base, "5x5", "reference")
    assert reference.ball == dataclasses.replace(base.ball, robots=False)
    assert reference.robot_noise == base.robot_noise and reference.collision == base.collision


def test_a_perfect_estimate_measures_no_error_and_every_kick(monkeypatch, kick_run):
    monkeypatch.setattr(ball_eval, "Estimator", _truthful(kick_run))
    run = evaluate(kick_run, "mi20", EstimatorConfig())
    assert max(run.position) == 0.0 and max(run.contact_velocity, default=0.0) == 0.0
    assert (run.kicks, run.kicks_within_2, run.kick_delays, run.false_detections) == (
        1, 1, (0,), 0)
    assert run.possession_right == run.frames and run.lost == 0 and run.swaps == 0
    # every frame but the first (and those after a dropped one) predicted from the last
    assert len(run.ahead) == run.frames - 1 and max(run.ahead) == 0.0


def test_an_opponent_holding_the_ball_is_told_by_its_track(monkeypatch):
    recording = record(SCENARIOS["kick"], 0)
    assert recording.kicks[0].robot == (Team.OPPONENT, 1)
    monkeypatch.setattr(ball_eval, "Estimator", _truthful(recording))
    run = evaluate(recording, "mi20", EstimatorConfig())
    assert run.possession_right == run.frames
    # naming nobody is right only where nobody holds it
    held = sum(1 for f in recording.frames if m.holder(
        (f.camera.ball.x, f.camera.ball.y), (((r.team, r.id), r.pose, 0.075, 0.075)
                                             for r in f.camera.robots), 0.02135))
    assert held > 0  # the frames before the kick leaves its front

    class Nobody(_truthful(recording)):
        def process(self, frame, controls):
            world = super().process(frame, controls).world
            return _Result(dataclasses.replace(world, possession=None))

    monkeypatch.setattr(ball_eval, "Estimator", Nobody)
    assert evaluate(recording, "mi20", EstimatorConfig()).possession_right == run.frames - held


def test_the_error_while_occluded_is_taken_where_the_ball_is_unseen_near_a_robot(
        monkeypatch):
    recording = record(SCENARIOS["occluded-mm"], 1)
    hidden = sum(1 for f in recording.frames if not f.camera.frame.balls and any(
        math.hypot(r.pose.x - f.camera.ball.x, r.pose.y - f.camera.ball.y) < 0.09
        for r in f.camera.robots))
    assert hidden == 11
    monkeypatch.setattr(ball_eval, "Estimator", _truthful(recording, bias=(0.0, 0.02)))
    run = evaluate(recording, "mi20", EstimatorConfig())
    assert run.occluded == pytest.approx([0.02] * hidden)


def test_a_biased_estimate_measures_its_bias(monkeypatch, kick_run):
    monkeypatch.setattr(ball_eval, "Estimator", _truthful(kick_run, bias=(0.03, 0.04)))
    run = evaluate(kick_run, "mi20", EstimatorConfig())
    assert run.position == pytest.approx([0.05] * len(run.position))
    assert run.ahead == pytest.approx([0.05] * len(run.ahead))
    assert [row.position_rmse_mm for row in summarise([run])] == [pytest.approx(50.0)]


def test_late_kicks_miss_the_two_frames_and_frames_without_a_ball_are_lost(monkeypatch):
    recording = record(SCENARIOS["kick-mm"], 0)
    unseen = [f for f in recording.frames if not f.camera.frame.balls]
    first_seen = next(k for k, f in enumerate(recording.frames) if f.camera.frame.balls)
    assert recording.kicks and unseen  # the ball hidden near a robot in two frames
    monkeypatch.setattr(ball_eval, "Estimator",
                        _truthful(recording, kick_delay=3, hide_unseen=True))
    run = evaluate(recording, "mi20", EstimatorConfig())
    assert (run.kicks, run.kicks_within_2, run.kick_delays) == (1, 0, (3,))
    assert run.lost == sum(1 for f in recording.frames[first_seen:] if not f.camera.frame.balls)
    assert run.occluded == ()  # no estimate while unseen: lost, not an occluded error


def _row(scenario, variant, **figures):
    values = dict(runs=50, frames=3000, position_rmse_mm=3.0, contact_position_p95_mm=5.0,
                  contact_velocity_p95_mm_s=100.0, ahead_p95_mm=5.0,
                  contact_ahead_p95_mm=10.0, occluded_p95_mm=10.0, occluded_frames=100,
                  contact_frames=500, lost_frames=0, kicks=0, kick_recall_2=math.nan,
                  kick_precision=math.nan, kick_delay_median=math.nan,
                  runs_with_false_kick=0, possession_right=0.9, runs_with_swap=0)
    values.update(figures)
    return BallRow(scenario, variant, **values)


def _reference(scenario):
    return _row(scenario, "reference", occluded_p95_mm=90.0, contact_velocity_p95_mm_s=400.0,
                contact_ahead_p95_mm=40.0)


def test_the_ball_criterion_holds_when_every_rule_does():
    rows = [_row("pinch-mm", "mi20"), _reference("pinch-mm"),
            _row("kick-mm", "mi20", kicks=50, kick_recall_2=0.96, kick_precision=1.0),
            _reference("kick-mm")]
    assert judge_ball(rows) == []


@pytest.mark.parametrize(("figures", "rule"), [
    ({"occluded_p95_mm": 21.0}, "p95 error while occluded above 20 mm"),
    ({"occluded_p95_mm": 19.9, "occluded_frames": 3}, None),
    ({"contact_velocity_p95_mm_s": 201.0},
     "p95 velocity error after contact above half the reference's"),
    ({"contact_ahead_p95_mm": 20.5},
     "p95 one-frame-ahead error after contact above half the reference's"),
    ({"kicks": 40, "kick_recall_2": 0.9, "kick_precision": 1.0},
     "kick recall within 2 frames below 95 %"),
    ({"kicks": 40, "kick_recall_2": 1.0, "kick_precision": math.nan},
     "kick precision below 95 %"),
    ({"runs_with_false_kick": 1}, "a kick reported in a run without one"),
    ({"runs_with_swap": 2}, "an id swaps"),
])
def test_each_ball_rule_breaks_on_its_own(figures, rule):
    rows = [_row("crowd-mm", "mi20", **figures), _reference("crowd-mm")]
    assert [b.rule for b in judge_ball(rows)] == ([] if rule is None else [rule])


def test_a_third_of_the_reference_binds_when_the_reference_is_good():
    rows = [_row("occluded-mm", "mi20", occluded_p95_mm=15.0),
            _row("occluded-mm", "reference", occluded_p95_mm=30.0,
                 contact_velocity_p95_mm_s=400.0, contact_ahead_p95_mm=40.0)]
    [breach] = judge_ball(rows)
    assert str(breach) == ("occluded-mm: p95 error while occluded above a third of the "
                           "reference's: 15.0 mm against 10.0")


def test_matched_scenarios_are_judged_for_swaps_only():
    rows = [_row("pinch", "mi20", occluded_p95_mm=900.0, runs_with_swap=1), _reference("pinch")]
    assert [b.rule for b in judge_ball(rows)] == ["an id swaps"]


def test_todays_estimator_is_measured_and_judged_on_two_seeds():
    # the evaluation measures main's estimator truthfully; reference and mi20 are the same
    # estimator until ball-robot contact is implemented, so their rows may only differ there
    evaluation = BallEvaluation(EstimatorConfig(), ("occluded-mm", "kick-mm"), 2, 0)
    summary, verdict = run_all(evaluation)
    assert [(r.scenario, r.variant) for r in summary.rows] == [
        ("occluded-mm", "mi20"), ("occluded-mm", "reference"), ("kick-mm", "mi20"),
        ("kick-mm", "reference")]
    kick = summary.rows[2]
    assert kick.kicks == 2 and kick.frames > 0 and kick.runs_with_false_kick == 0
    assert verdict.met == (not judge_ball(summary.rows))
    assert len(summary.runs) == 4 and set(summary.runs[0]["swaps"]) == {"mi20", "reference"}


def test_a_pinch_against_a_wall_keeps_the_ball_on_the_field():
    # pinch-mm, seed 4: a robot pushes the ball into the wall (y = 0.9) with no room for
    # its estimated box. The ball was pushed through the wall at 1.3 m/s and coasted off
    # the field (to y = 2.4) while hidden; the wall now holds it
    recording = record(SCENARIOS["pinch-mm"], 4)
    config = variant_config(EstimatorConfig(), SCENARIOS["pinch-mm"].field_size, "mi20")
    estimator = Estimator(config, recording.own_start)
    for f in _prepare(recording, config.robot.wheel_base):
        ball = estimator.process(f.frame, f.controls).world.ball
        assert ball is None or abs(ball.y) <= 0.9 - config.ball.radius + 1e-6


def test_a_ball_pinched_between_two_robots_is_no_worse_with_contact():
    # pinch-mm, seed 0: two robots close on the ball. Bounced from one to the other it was
    # shot out of the pinch at 1.7 m/s: occluded p95 1437 mm against the reference's 427
    recording = record(SCENARIOS["pinch-mm"], 0)
    base = EstimatorConfig()
    prepared = _prepare(recording, base.robot.wheel_base)
    mi20, reference = (evaluate(recording, v, base, prepared) for v in ball_eval.VARIANTS)
    assert len(mi20.occluded) == len(reference.occluded) > 0
    assert m.p95(mi20.occluded) <= m.p95(reference.occluded)
