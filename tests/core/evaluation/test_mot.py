"""CLEAR-MOT and IDF1 from py-motmetrics: its figures against a small case done by hand."""

import math

import numpy as np
import pytest

from mi20.evaluation.mot import THRESHOLD, MotRun, MotScores

A, B = (0.0, 0.0), (1.0, 0.0)
#: Five frames of two robots, 1 at A and 2 at B: (track ids, their positions).
#: 0, 1: tracks 10 and 20 on them, 1 cm and 2 cm off once; 2: track 20 gone, a new track
#: 30 on robot 2 (a switch); 3: robot 1 has no track (a miss, then a fragmentation, as it
#: is tracked again after); 4: track 10 back on robot 1, and track 40 on nothing (a false
#: positive).
FRAMES = [
    ((10, 20), [(0.01, 0.0), B]),
    ((10, 20), [A, (1.02, 0.0)]),
    ((10, 30), [A, B]),
    ((30,), [B]),
    ((10, 30, 40), [A, B, (5.0, 5.0)]),
]


def _counts(frames=FRAMES):
    run = MotRun()
    for ids, xy in frames:
        run.update((1, 2), np.array([A, B]), ids, np.array(xy))
    return run.counts()


def test_the_library_scores_the_hand_made_case_as_done_by_hand():
    scores = MotScores.of([_counts()])
    # 10 true robot-frames; 1 miss + 1 false positive + 1 switch: MOTA 1 - 3/10
    assert (scores.objects, scores.misses, scores.false_positives) == (10, 1, 1)
    assert (scores.switches, scores.fragmentations) == (1, 1)
    assert scores.mota == pytest.approx(0.7)
    # 9 matches, 1 cm + 2 cm of distance between them: 3.33 mm
    assert scores.motp_mm == pytest.approx(30 / 9)
    # the best one-to-one ids: 1-10 (4 frames), 2-30 (3): IDTP 7 of 10 true and 10 tracked
    assert scores.idf1 == pytest.approx(2 * 7 / (10 + 10))


def test_runs_merge_by_summing_their_counts():
    one = _counts()
    twice = MotScores.of([one, one, None])  # a run without a frame adds nothing
    assert (twice.switches, twice.misses, twice.objects) == (2, 2, 20)
    assert twice.mota == pytest.approx(0.7) and twice.idf1 == pytest.approx(0.7)
    assert MotScores.of([None]) is None
    assert MotRun().counts() is None


def test_a_track_matches_within_half_a_robot():
    near = THRESHOLD - 0.001
    far = THRESHOLD + 0.001
    for offset, misses in ((near, 0), (far, 1)):
        run = MotRun()
        run.update((1,), np.array([A]), (10,), np.array([(offset, 0.0)]))
        scores = MotScores.of([run.counts()])
        assert (scores.misses, scores.false_positives) == (misses, misses)
    assert THRESHOLD == 0.0375


def test_scores_go_to_json_with_nan_as_none():
    scores = MotScores(math.nan, 1.23456, 1.0, 0, 0, 0, 0, 0)
    assert scores.as_dict() == {"mota": None, "motp_mm": 1.2346, "idf1": 1.0, "switches": 0,
                                "fragmentations": 0, "misses": 0, "false_positives": 0,
                                "objects": 0}
