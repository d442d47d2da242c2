"""The estimator on scripted trajectories with vision noise."""

import dataclasses
import math

import numpy as np
import pytest

from mi20.collision.correction import CollisionMode
from mi20.estimator.gating import GatingMethod
from mi20.estimator.loop import Estimator
from mi20.estimator.motion import Control
from mi20.estimator.settings import EstimatorConfig
from mi20.evaluation.scripted import VisionNoise, head_on, observe
from mi20.evaluation.swaps import swapped_ids
from mi20.geometry import Pose
from mi20.world import BallDetection, Visibility, VisionFrame

FPS = 30.0


def _config(mode="full", gating="nearest", **tracking):
    base = EstimatorConfig()
    return dataclasses.replace(
        base,
        collision=dataclasses.replace(base.collision, mode=CollisionMode(mode)),
        gating=dataclasses.replace(base.gating, method=GatingMethod(gating)),
        tracking=dataclasses.replace(base.tracking, **tracking),
    )


def _run_head_on(mode, gating, seed):
    script = head_on(speed=2.0, fps=FPS, seed=seed)
    estimator = Estimator(_config(mode, gating), script[0].truth)
    swapped = False
    collided = False
    for scripted in script:
        state = estimator.step(scripted.frame, scripted.controls)
        collided |= any(r.collided for r in state.own)
        swapped |= bool(swapped_ids(scripted.truth, {r.id: r.pose for r in state.own}))
    return swapped, collided


@pytest.mark.parametrize("seed", range(5))
def test_head_on_without_correction_swaps_the_ids(seed):
    swapped, collided = _run_head_on("off", "nearest", seed)
    assert swapped and not collided


@pytest.mark.parametrize("seed", range(5))
@pytest.mark.parametrize("mode", ["full", "no-physics"])
@pytest.mark.parametrize("gating", ["nearest", "global"])
def test_head_on_with_correction_keeps_the_ids(seed, mode, gating):
    swapped, collided = _run_head_on(mode, gating, seed)
    assert collided and not swapped


def _straight_line(n_frames, speed=1.0, drop=(), seed=1):
    noise = VisionNoise()
    rng = np.random.default_rng(seed)
    frames = []
    for k in range(n_frames):
        if k in drop:
            continue
        t = k / FPS
        truth = {7: Pose(-0.8 + speed * t, 0.2, 0.0), 3: Pose(0.9, -0.3 + 0.5 * t, math.pi / 2)}
        frames.append((observe(t, k, truth, noise, rng), truth))
    return frames


def test_tracks_two_robots_closely():
    frames = _straight_line(40)
    estimator = Estimator(_config(), frames[0][1])
    controls = {7: Control(1.0, 0.0), 3: Control(0.5, 0.0)}
    errors = []
    for frame, truth in frames:
        state = estimator.step(frame, controls)
        for r in state.own:
            errors.append(math.dist((r.pose.x, r.pose.y), (truth[r.id].x, truth[r.id].y)))
            assert r.visibility is Visibility.SEEN
    assert max(errors[10:]) < 0.005
    assert [r.id for r in state.own] == [3, 7]
    assert state.robot(7).velocity.vx == pytest.approx(1.0, abs=0.1)


def test_dropped_frames_are_a_longer_step():
    frames = _straight_line(40, drop={20, 21, 22})
    estimator = Estimator(_config(), frames[0][1])
    for frame, truth in frames:
        state = estimator.step(frame, {7: Control(1.0, 0.0), 3: Control(0.5, 0.0)})
        assert not swapped_ids(truth, {r.id: r.pose for r in state.own})
    assert state.robot(7).pose.x == pytest.approx(truth[7].x, abs=0.005)


def test_without_controls_robots_are_predicted_at_constant_velocity():
    frames = _straight_line(40)
    estimator = Estimator(_config(), frames[0][1])
    for frame, _ in frames:
        state = estimator.step(frame)
    assert state.robot(7).velocity.vx == pytest.approx(1.0, abs=0.1)


def test_a_robot_that_disappears_coasts_then_is_lost_and_never_takes_another_measurement():
    frames = _straight_line(50)
    estimator = Estimator(_config(lost_after=0.3), frames[0][1])
    visibility = []
    for frame, _truth in frames:
        if frame.frame_number >= 20:  # robot 3 (heading +y) is taken off the field
            frame = VisionFrame(frame.timestamp, own=tuple(
                p for p in frame.own if abs(p.theta) < 0.5), frame_number=frame.frame_number)
        state = estimator.step(frame)
        visibility.append(state.robot(3).visibility)
        assert state.robot(7).visibility is Visibility.SEEN
    assert visibility[20] is Visibility.COASTING
    assert visibility[-1] is Visibility.LOST
    assert Visibility.LOST in visibility[20:31]
    # the lost robot stays where it was last seen, not on robot 7
    assert state.robot(3).pose.x == pytest.approx(0.9, abs=0.05)


def test_a_lost_robot_is_found_again_by_an_unclaimed_detection():
    estimator = Estimator(_config(lost_after=0.1), {1: Pose(0, 0, 0), 2: Pose(0.5, 0, 0)})
    t = 0.0
    for _ in range(10):
        t += 1 / FPS
        state = estimator.step(VisionFrame(t, own=(Pose(0, 0, 0),)))
    assert state.robot(2).visibility is Visibility.LOST
    t += 1 / FPS
    state = estimator.step(VisionFrame(t, own=(Pose(0.52, 0.0, 0.0), Pose(0, 0, 0))))
    assert state.robot(2).visibility is Visibility.SEEN
    assert state.robot(1).pose.x == pytest.approx(0.0, abs=1e-3)


def test_opponents_are_born_and_dropped():
    estimator = Estimator(_config(opponent_timeout=0.2), {})
    t = 0.0
    for _ in range(10):
        t += 1 / FPS
        seen = (Pose(0.1 * t, 0, 0), Pose(-0.5, 0.5, 1.0))
        state = estimator.step(VisionFrame(t, opponents=seen))
    assert len(state.opponents) == 2
    ids = {r.id for r in state.opponents}
    for _ in range(10):
        t += 1 / FPS
        state = estimator.step(VisionFrame(t, opponents=(Pose(-0.5, 0.5, 1.0),)))
    assert len(state.opponents) == 1
    assert state.opponents[0].id in ids


def test_the_ball_is_tracked_and_bounces_off_a_wall():
    estimator = Estimator(_config(), {})
    t, x, vx = 0.0, 0.9, 2.0
    wall = 1.1 - estimator.config.ball.radius
    for _ in range(30):
        t += 1 / FPS
        x += vx / FPS
        if x > wall:
            x, vx = wall - (x - wall), -vx * estimator.config.ball.wall_restitution
        state = estimator.step(VisionFrame(t, balls=(BallDetection(x, 0.5),)))  # beside the goal
    assert state.ball.seen
    assert state.ball.x == pytest.approx(x, abs=0.01)
    assert state.ball.vx < 0.0


def test_the_ball_is_tracked_into_the_goal():
    # through the mouth (|y| < 0.2) at 1 m/s, past the goal line x = 1.1: no wall there, so
    # the ball's prediction rolls on with it, to within a millimetre or two of each sighting
    estimator = Estimator(_config(), {})
    t, x = 0.0, 0.9
    for _ in range(9):
        t += 1 / FPS
        x += 1.0 / FPS
        state = estimator.step(VisionFrame(t, balls=(BallDetection(x, 0.0),)))
        assert state.ball.x == pytest.approx(x, abs=0.003)
    assert x > 1.15 and state.ball.vx > 0.9


def test_timestamps_must_increase():
    estimator = Estimator(_config(), {1: Pose(0, 0, 0)})
    estimator.step(VisionFrame(1.0, own=(Pose(0, 0, 0),)))
    with pytest.raises(ValueError, match="not after"):
        estimator.step(VisionFrame(1.0, own=(Pose(0, 0, 0),)))


def test_a_robot_pushed_against_the_wall_is_kept_inside():
    # robot 1 drives into the right wall of the 5x5 field beside the goal and keeps pushing
    estimator = Estimator(_config(), {1: Pose(1.0, 0.5, 0.0)})
    t = 0.0
    for _ in range(20):
        t += 1 / FPS
        x = min(1.0 + 1.0 * t, 1.1 - 0.0375)
        state = estimator.step(VisionFrame(t, own=(Pose(x, 0.5, 0.0),)), {1: Control(2.0, 0.0)})
        r = state.robot(1)
        assert r.corrected.x <= 1.1 - 0.0375 + 1e-9
        if r.collided:  # where it touched: on the wall's face, beside the robot
            assert state.contact_points
            for px, py in state.contact_points:
                assert px == pytest.approx(1.1, abs=1e-6) and abs(py - 0.5) <= 0.0375 + 1e-6
        else:
            assert not state.contact_points
    assert r.collided
    assert r.predicted.x > r.corrected.x  # the paper's MP went into the wall, MC did not


def test_a_robot_driven_deep_into_the_goal_is_tracked_there():
    # through the goal mouth (0.4 m wide) up to the back of the goal, 0.15 m behind x = 1.1:
    # no wall correction pulls the estimate back into the field
    estimator = Estimator(_config(), {1: Pose(0.9, 0.05, 0.0)})
    t = 0.0
    for _ in range(20):
        t += 1 / FPS
        x = min(0.9 + 1.0 * t, 1.25 - 0.0375)
        state = estimator.step(VisionFrame(t, own=(Pose(x, 0.05, 0.0),)), {1: Control(1.0, 0.0)})
        r = state.robot(1)
        assert math.dist((r.pose.x, r.pose.y), (x, 0.05)) < 0.005
    assert r.pose.x > 1.2


def test_a_robot_driving_along_a_corner_wall_is_tracked_along_it():
    # the 45-degree wall of the bottom-right corner runs from (1.03, -0.9) to (1.1, -0.83);
    # a robot facing along it, one face on it, drives 2 cm along its middle: the wall
    # takes nothing from a motion along it, so the estimate follows the robot
    along, inward = (math.sqrt(0.5), math.sqrt(0.5)), (-math.sqrt(0.5), math.sqrt(0.5))
    middle, half = (1.065, -0.865), 0.0375 + 1e-4  # 0.1 mm off the wall

    def at(s):
        return Pose(middle[0] + half * inward[0] + s * along[0],
                    middle[1] + half * inward[1] + s * along[1], math.pi / 4)

    estimator = Estimator(_config(), {1: at(-0.01)})
    t = 0.0
    for k in range(1, 7):
        t = k / FPS
        truth = at(-0.01 + 0.1 * t)
        state = estimator.step(VisionFrame(t, own=(truth,)), {1: Control(0.1, 0.0)})
        r = state.robot(1)
        assert math.dist((r.pose.x, r.pose.y), (truth.x, truth.y)) < 0.002
        assert math.dist((r.corrected.x, r.corrected.y), (r.predicted.x, r.predicted.y)) < 1e-6
    assert r.visibility is Visibility.SEEN


def test_three_robots_in_a_scrum_keep_their_ids():
    # robots 1 and 2 pinch robot 3 from both sides while it stands still
    rng = np.random.default_rng(5)
    start = {1: Pose(-0.4, 0.0, 0.0), 2: Pose(0.4, 0.0, math.pi), 3: Pose(0.0, 0.0, 0.0)}
    estimator = Estimator(_config(), start)
    controls = {1: Control(1.5, 0.0), 2: Control(1.5, 0.0), 3: Control(0.0, 0.0)}
    for k in range(45):
        t = k / FPS
        run = min(0.4 - 0.075, 1.5 * max(0.0, t - 0.1) + 0.75 * min(t, 0.1))
        truth = {1: Pose(-0.4 + run, 0.0, 0.0), 2: Pose(0.4 - run, 0.0, math.pi), 3: start[3]}
        state = estimator.step(observe(t, k, truth, VisionNoise(), rng), controls)
        assert not swapped_ids(truth, {r.id: r.pose for r in state.own})
    assert any(r.collided for r in state.own)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"timestamp": math.nan}, "timestamp is not a finite number"),
        ({"timestamp": 0.0, "own": (Pose(0, 0, 0), Pose(0, math.inf, 0))}, r"own\[1\].y"),
        ({"timestamp": 0.0, "opponents": (Pose(0, 0, math.nan),)}, r"opponents\[0\].theta"),
        ({"timestamp": 0.0, "balls": (BallDetection(math.nan, 0),)}, r"balls\[0\].x"),
    ],
)
def test_a_frame_with_non_finite_numbers_is_refused_by_name(kwargs, message):
    with pytest.raises(ValueError, match=message):
        VisionFrame(**kwargs)


def test_extra_and_missing_detections_are_counted_not_misassigned():
    estimator = Estimator(_config(), {1: Pose(0, 0, 0), 2: Pose(0.5, 0, 0)})
    seen = (Pose(0, 0, 0), Pose(0.5, 0, 0), Pose(-0.6, 0.4, 0))
    state = estimator.step(VisionFrame(0.0, own=seen))
    assert state.unmatched_own == 1
    state = estimator.step(VisionFrame(1 / FPS))
    assert {r.visibility for r in state.own} == {Visibility.COASTING}


def test_a_lost_robot_that_reappears_far_away_is_found_again():
    estimator = Estimator(_config(lost_after=0.1), {1: Pose(0, 0, 0), 2: Pose(0.5, 0, 0)})
    t = 0.0
    for _ in range(10):  # robot 2 is picked up off the field
        t += 1 / FPS
        state = estimator.step(VisionFrame(t, own=(Pose(0, 0, 0),)))
    assert state.robot(2).visibility is Visibility.LOST
    t += 1 / FPS  # and put down 1 m away: the only own robot nobody claims
    state = estimator.step(VisionFrame(t, own=(Pose(0, 0, 0), Pose(-0.5, -0.6, 1.0))))
    assert state.robot(2).visibility is Visibility.SEEN
    assert state.robot(2).pose.x == pytest.approx(-0.5, abs=0.01)
    assert state.robot(1).pose.x == pytest.approx(0.0, abs=1e-3)


def test_rough_initial_poses_are_assigned_by_the_closest_overall_match():
    estimator = Estimator(_config(), {1: Pose(-0.5, 0, 0), 2: Pose(0.5, 0, 0)})
    state = estimator.step(VisionFrame(0.0, own=(Pose(0.9, 0.1, 0), Pose(-0.9, -0.1, 0))))
    assert state.robot(1).pose.x == pytest.approx(-0.9, abs=0.05)
    assert state.robot(2).pose.x == pytest.approx(0.9, abs=0.05)
    assert all(r.visibility is Visibility.SEEN for r in state.own)


def test_controls_must_be_controls_and_finite():
    estimator = Estimator(_config(), {1: Pose(0, 0, 0)})
    estimator.step(VisionFrame(0.0, own=(Pose(0, 0, 0),)))
    with pytest.raises(TypeError, match="control of robot 1 must be a Control"):
        estimator.step(VisionFrame(0.1, own=(Pose(0, 0, 0),)), {1: (1.0, 0.0)})
    with pytest.raises(ValueError, match="not finite"):
        Control(math.nan, 0.0)
    state = estimator.step(VisionFrame(0.1, own=(Pose(0, 0, 0),)), {1: Control(0.0, 0.0)})
    assert math.isfinite(state.robot(1).pose.x)


def test_robot_ids_must_be_integers():
    with pytest.raises(TypeError, match="integers"):
        Estimator(_config(), {"one": Pose(0, 0, 0)})


def test_reidentify_starts_the_named_robots_afresh():
    estimator = Estimator(_config(), {1: Pose(0, 0, 0), 2: Pose(0.5, 0, 0)})
    estimator.step(VisionFrame(0.0, own=(Pose(0, 0, 0), Pose(0.5, 0, 0))))
    estimator.reidentify({1: Pose(0.5, 0, 0), 2: Pose(0, 0, 0)})  # the operator swaps them
    state = estimator.step(VisionFrame(1 / FPS, own=(Pose(0, 0, 0), Pose(0.5, 0, 0))))
    assert state.robot(1).pose.x == pytest.approx(0.5, abs=1e-3)
    assert state.robot(2).pose.x == pytest.approx(0.0, abs=1e-3)


def test_a_lost_robot_never_takes_a_shoved_live_robots_detection():
    estimator = Estimator(_config(lost_after=0.1), {1: Pose(0, 0, 0), 2: Pose(0.5, 0.5, 0)})
    t = 0.0
    for _ in range(10):  # robot 2 disappears and is lost
        t += 1 / FPS
        state = estimator.step(VisionFrame(t, own=(Pose(0, 0, 0),)))
    assert state.robot(2).visibility is Visibility.LOST
    t += 1 / FPS  # robot 1 is shoved 6 cm, beyond its 5 cm gate
    state = estimator.step(VisionFrame(t, own=(Pose(0.06, 0, 0),)))
    assert state.robot(2).visibility is Visibility.LOST
    assert state.robot(2).pose.x == pytest.approx(0.5, abs=0.01)
    t += 1 / FPS  # with its gate grown, robot 1 takes it back
    state = estimator.step(VisionFrame(t, own=(Pose(0.06, 0, 0),)))
    assert state.robot(1).visibility is Visibility.SEEN


def test_swap_moves_the_labels_and_each_track_keeps_its_filter():
    estimator = Estimator(_config(), {1: Pose(-0.5, 0, 0), 2: Pose(0, 0, 0), 3: Pose(0.5, 0, 0)})
    frame = (Pose(-0.5, 0, 0), Pose(0, 0, 0), Pose(0.5, 0, 0))
    estimator.step(VisionFrame(0.0, own=frame))
    before = estimator.own_bank.get(np.arange(3))[1].copy()  # covariances by row
    estimator.swap(2, 3)  # the robots labelled 2 and 3 were each other
    assert estimator.own.ids == [1, 2, 3]  # rows stay sorted by id
    after = estimator.own_bank.get(np.arange(3))[1]
    assert np.array_equal(after[1], before[2]) and np.array_equal(after[2], before[1])
    state = estimator.step(VisionFrame(1 / FPS, own=frame))
    assert [r.id for r in state.own] == [1, 2, 3]
    assert state.robot(2).pose.x == pytest.approx(0.5, abs=1e-3)  # 2 is the one at 0.5
    assert state.robot(3).pose.x == pytest.approx(0.0, abs=1e-3)
    assert state.robot(1).pose.x == pytest.approx(-0.5, abs=1e-3)
    with pytest.raises(KeyError):
        estimator.swap(1, 9)
    assert estimator.own.ids == [1, 2, 3]  # nothing changed by the refused swap


def test_detections_labelled_by_vision_go_to_their_robots_and_the_rest_by_place():
    estimator = Estimator(_config(), {1: Pose(-0.1, 0, 0), 2: Pose(0.1, 0, 0), 3: Pose(0.5, 0, 0)})
    frame = (Pose(-0.1, 0, 0), Pose(0.1, 0, 0), Pose(0.5, 0, 0))
    estimator.step(VisionFrame(0.0, own=frame))
    # vision says the robot at -0.1 is 2 and the one at 0.1 is 1 (its patterns know); the
    # third carries an id nobody has and is matched by place
    state = estimator.step(VisionFrame(1 / FPS, own=frame, own_ids=(2, 1, 9)))
    assert state.robot(2).pose.x == pytest.approx(-0.1, abs=0.02)
    assert state.robot(1).pose.x == pytest.approx(0.1, abs=0.02)
    assert state.robot(3).pose.x == pytest.approx(0.5, abs=1e-3)
    assert [r.visibility for r in state.own] == [Visibility.SEEN] * 3


def test_a_label_far_beyond_its_robot_s_gate_is_matched_by_place_instead():
    estimator = Estimator(_config(), {1: Pose(-0.5, 0, 0), 2: Pose(0.5, 0, 0)})
    frame = (Pose(-0.5, 0, 0), Pose(0.5, 0, 0))
    estimator.step(VisionFrame(0.0, own=frame))
    # labels swapped across a metre: a pattern mix-up, not a robot that jumped
    state = estimator.step(VisionFrame(1 / FPS, own=frame, own_ids=(2, 1)))
    assert state.robot(1).pose.x == pytest.approx(-0.5, abs=1e-3)
    assert state.robot(2).pose.x == pytest.approx(0.5, abs=1e-3)
