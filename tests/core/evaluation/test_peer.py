"""The Stone Soup peer: its ids as mi20 gets its own, its swaps counted as mi20's, and a
short real run on the same detections."""

from mi20.estimator.settings import EstimatorConfig
from mi20.evaluation import peer
from mi20.evaluation.paper import _prepare
from mi20.evaluation.peer import PeerTrack, assign, evaluate_peer, summarise_peer
from mi20.sim.recording import record
from mi20.sim.scenarios import SCENARIOS


def test_each_robot_takes_the_nearest_free_track_within_reach():
    tracks = [PeerTrack(0, 0.0, 0.0, None), PeerTrack(1, 0.3, 0.0, None),
              PeerTrack(2, 0.29, 0.02, None), PeerTrack(3, 2.0, 2.0, None)]
    ids = {1: 7}  # track 1 is robot 7's already
    assign(ids, {5: (0.01, 0.0), 6: (0.3, 0.0), 7: (0.3, 0.0), 8: (1.0, 1.0)}, tracks)
    # 5 takes track 0, 6 the free track 2 (1 is taken), 8 nothing within 10 cm
    assert ids == {1: 7, 0: 5, 2: 6}


class _Scripted:
    """A stand-in tracker: each frame's tracks from a script, whatever the detections."""

    def __init__(self, script):
        self.script, self.k = script, 0

    def step(self, t, detections):
        tracks = self.script[self.k] if self.k < len(self.script) else self.script[-1]
        self.k += 1
        return [PeerTrack(i, x, y, (x, y)) for i, (x, y) in tracks.items()]


def _peer_on(script, monkeypatch, scenario="bottom-5x5"):
    """The peer's result on a recorded run of two robots, its tracks scripted by truth:
    ``script(k, truth)`` gives frame k's tracks (track id: position)."""
    recording = record(SCENARIOS[scenario], 0)
    frames = _prepare(recording, EstimatorConfig().robot.wheel_base)
    scripted = [script(k, {rid: (p.x, p.y) for rid, p in f.truth.items()})
                for k, f in enumerate(frames)]
    trackers = iter([_Scripted(scripted), _Scripted([{}])])
    monkeypatch.setattr(peer.StoneSoupTracker, "for_config",
                        classmethod(lambda cls, config, noise=1.0: next(trackers)))
    return evaluate_peer(scenario, 0, recording.own_start, frames, EstimatorConfig())


def test_tracks_that_follow_their_robots_keep_the_start_ids(monkeypatch):
    # confirmed from the second frame on, as Stone Soup's initiator does: not a lost id
    result = _peer_on(lambda k, truth: {10 + rid: xy for rid, xy in truth.items() if k},
                      monkeypatch)
    assert (result.swaps, result.lost_while_seen) == (0, 0)
    [row] = summarise_peer([result])
    assert (row.mot_own.switches, row.mot_own.misses, row.mot_own.false_positives) == (0, 2, 0)
    assert row.mot_opponents is None  # no opponent on the field, none tracked


def test_tracks_that_trade_robots_swap_once_and_are_reidentified(monkeypatch):
    def crossed(k, truth):  # from frame 20 on, each track sits on the other robot
        (_, pa), (_, pb) = sorted(truth.items())
        return {10: pa, 11: pb} if k < 20 else {10: pb, 11: pa}

    result = _peer_on(crossed, monkeypatch)
    # one swap at frame 20; the ids are taken again from the truth and hold after it
    assert result.swaps == 1 and result.lost_while_seen == 0
    # CLEAR-MOT sees the ids as the evaluation gives them: swapped for a frame, then back
    assert peer.MotScores.of([result.mot_own]).switches == 4


def test_a_deleted_track_loses_its_robot_until_a_new_one_is_given_the_id(monkeypatch):
    def deleted(k, truth):  # robot 2's track gone in frames 20-21, a new track from 22
        (_, pa), (_, pb) = sorted(truth.items())
        return {10: pa} if 20 <= k < 22 else {10: pa, (11 if k < 20 else 12): pb}

    result = _peer_on(deleted, monkeypatch)
    # robot 2 seen without its id in frames 20-22: the new track takes the id after its
    # first frame is judged, as mi20's estimator is re-identified after a swapped frame
    assert (result.swaps, result.lost_while_seen) == (0, 3)


def test_stone_soup_tracks_two_robots_from_their_start():
    recording = record(SCENARIOS["bottom-5x5-mm"], 0)
    frames = _prepare(recording, EstimatorConfig().robot.wheel_base)
    result = evaluate_peer("bottom-5x5-mm", 0, recording.own_start, frames, EstimatorConfig())
    [row] = summarise_peer([result])
    scores = row.mot_own
    assert scores.objects == 2 * len(frames)
    # the initiator confirms a track on its second detection: each robot missed once
    assert scores.misses >= 2 and scores.idf1 > 0.5
    assert row.collisions > 0 and row.typical_mp_cm.mean < 2.0
    assert result.frame_ns == (0, 0)  # untimed
