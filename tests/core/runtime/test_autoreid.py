"""Automatic re-identification by commanded motion: crossed labels found from command and
response, and none found where the motion cannot tell or the labels are right."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mi20.checks import InvalidSetting
from mi20.estimator.motion import Control
from mi20.geometry import Pose, Velocity
from mi20.runtime.autoreid import AutoReidConfig, SwapDetector
from mi20.world import RobotState, Visibility, WorldState

FPS = 30.0
TURNING, STRAIGHT = Control(0.3, 2.0), Control(0.5, 0.0)  # robot 2 turns, robot 3 runs


def _robot(robot_id, pose, control, collided=False):
    velocity = Velocity(control.v * math.cos(pose.theta), control.v * math.sin(pose.theta),
                        control.omega)
    return RobotState(robot_id, pose, velocity, Visibility.SEEN, collided, pose, pose)


def _frames(detector, motion_of, commands, seconds=1.0, collided=False):
    """Feed frames where the robot labelled i moves as ``motion_of[i]`` (its pose driven
    on at that speed and turn rate); the first suspicion, and the frame it came in."""
    poses = {i: Pose(0.0, 0.2 * i, 0.0) for i in motion_of}
    for k in range(int(seconds * FPS)):
        world = WorldState(k / FPS, k, tuple(_robot(i, poses[i], c, collided)
                                             for i, c in sorted(motion_of.items())), (),
                           None, 0)
        found = detector.observe(world, commands)
        if found is not None:
            return found, k
        for i, c in motion_of.items():  # on to the next frame's poses
            p, dt = poses[i], 1 / FPS
            heading = p.theta + c.omega * dt / 2
            poses[i] = Pose(p.x + c.v * dt * math.cos(heading),
                            p.y + c.v * dt * math.sin(heading), p.theta + c.omega * dt)
    return None, None


def test_labels_that_move_as_each_other_was_told_are_found_crossed():
    detector = SwapDetector()
    # robot 2 was told to turn, robot 3 to run straight: the track labelled 2 runs straight
    found, frame = _frames(detector, {2: STRAIGHT, 3: TURNING}, {2: TURNING, 3: STRAIGHT})
    assert (found.first, found.second) == (2, 3) and found.confidence > 0.9
    assert frame == AutoReidConfig().min_samples  # as soon as the window allows


def test_labels_that_move_as_told_are_left_alone():
    found, _ = _frames(SwapDetector(), {2: TURNING, 3: STRAIGHT}, {2: TURNING, 3: STRAIGHT},
                       seconds=3.0)
    assert found is None


def test_robots_told_the_same_cannot_be_told_apart():
    found, _ = _frames(SwapDetector(), {2: STRAIGHT, 3: STRAIGHT}, {2: STRAIGHT, 3: STRAIGHT},
                       seconds=3.0)
    assert found is None


def test_robots_in_a_collision_are_pushed_not_driven_and_do_not_count():
    found, _ = _frames(SwapDetector(), {2: STRAIGHT, 3: TURNING}, {2: TURNING, 3: STRAIGHT},
                       collided=True)
    assert found is None


def test_a_third_robot_does_not_hide_the_crossed_pair():
    found, _ = _frames(SwapDetector(), {1: Control(0.0, 0.0), 2: STRAIGHT, 3: TURNING},
                       {1: Control(0.0, 0.0), 2: TURNING, 3: STRAIGHT})
    assert (found.first, found.second) == (2, 3)


def test_bad_settings_are_refused_naming_the_key():
    with pytest.raises(InvalidSetting, match="ratio"):
        AutoReidConfig(ratio=1.5)


def _reference(detector, ids):
    """The rule, pair by pair and lag by lag in plain Python: each labelling's mean
    residual over the frames whose commands tell the two apart, at its best lag; a swap
    if the crossed one is under ``ratio`` times the kept one (the most confident pair)."""
    s = detector.settings
    best = None

    def d(p, q):
        return float(((p - q) ** 2).sum())
    for x, a in enumerate(ids):
        for b in ids[x + 1:]:
            ca, cb = detector._columns[a], detector._columns[b]
            kept_best = crossed_best = math.inf
            for j in range(len(s.lags)):
                kept = crossed = 0.0
                frames = 0
                for _, seen, told in detector._samples:
                    values = (seen[ca], seen[cb], told[j, ca], told[j, cb])
                    if any(math.isnan(v) for p in values for v in p):
                        continue
                    if d(told[j, ca], told[j, cb]) < s.min_difference:
                        continue
                    frames += 1
                    kept += d(seen[ca], told[j, ca]) + d(seen[cb], told[j, cb])
                    crossed += d(seen[ca], told[j, cb]) + d(seen[cb], told[j, ca])
                if frames >= s.min_samples:
                    kept_best = min(kept_best, kept / frames)
                    crossed_best = min(crossed_best, crossed / frames)
            if math.isfinite(kept_best) and kept_best > 0 and \
                    crossed_best < s.ratio * kept_best:
                confidence = 1.0 - crossed_best / kept_best
                if best is None or confidence > best[2]:
                    best = (a, b, confidence)
    return best


@settings(max_examples=30)
@given(st.integers(0, 2**32 - 1), st.integers(2, 5))
def test_all_pairs_at_once_judge_as_the_rule_pair_by_pair(seed, robots):
    rng = np.random.default_rng(seed)
    detector = SwapDetector(AutoReidConfig(min_samples=4))
    lags = len(detector.settings.lags)
    poses = {i: Pose(0.3 * i, 0.0, 0.0) for i in range(1, robots + 1)}
    labels = {i: i for i in poses}  # whose command each track follows: mostly two crossed
    if rng.random() < 0.7:
        a, b = rng.choice(list(poses), 2, replace=False).tolist()
        labels[a], labels[b] = b, a
    for k in range(25):
        t = k / FPS
        told = [{i: Control(*rng.choice([(0.0, 0.0), (0.5, 0.0), (0.0, 3.0)]))
                 for i in poses if rng.random() > 0.05} for _ in range(lags)]
        # each track moves about as some robot was told (crossed labels, at times), or not
        moves = {i: (told[0][labels[i]].v + rng.normal(0.0, 0.05),
                     told[0][labels[i]].omega + rng.normal(0.0, 0.3))
                 if labels[i] in told[0] and rng.random() < 0.8
                 else (rng.normal(0.0, 0.5), rng.normal(0.0, 2.0)) for i in poses}
        poses = {i: Pose(p.x + moves[i][0] * math.cos(p.theta) / FPS,
                         p.y + moves[i][0] * math.sin(p.theta) / FPS,
                         p.theta + moves[i][1] / FPS) for i, p in poses.items()}
        world = WorldState(t, k, tuple(_robot(i, p, Control(0.0, 0.0))
                                       for i, p in poses.items()
                                       if rng.random() > 0.1), (), None, 0)
        found = detector.observe(world, told)
        if not detector._samples or detector._samples[-1][0] != t:
            continue  # the first frame: no motion yet
        _, seen, now_told = detector._samples[-1]  # judged now: seen moving and told
        ids = sorted(i for i, c in detector._columns.items()
                     if not np.isnan(seen[c]).any() and not np.isnan(now_told[0, c]).any())
        if len(ids) >= 2:
            expected = _reference(detector, ids)
            got = None if found is None else (found.first, found.second, found.confidence)
            if expected is None:
                assert got is None
            else:
                assert got[:2] == expected[:2]
                assert got[2] == pytest.approx(expected[2])


def test_more_ids_than_a_team_has_start_the_columns_afresh_without_failing():
    detector = SwapDetector()
    for k in range(3):  # 40 robots, then 40 others: more than its 32 columns
        ids = range(40 * (k % 2), 40 * (k % 2) + 40)
        world = WorldState(k / FPS, k, tuple(_robot(i, Pose(0.01 * i, 0, 0), STRAIGHT)
                                             for i in ids), (), None, 0)
        assert detector.observe(world, {i: STRAIGHT for i in ids}) is None
    assert len(detector._columns) <= 32
