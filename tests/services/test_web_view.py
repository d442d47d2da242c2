"""What the field view's page is sent: the field's shape, each frame with its truth and
figures, and a log's frames played, paused and sought."""

import asyncio
import dataclasses
import math

import pytest

from mi20.estimator.settings import EstimatorConfig, FieldConfig
from mi20.geometry import Pose, Velocity
from mi20.services.web.commands import Playback
from mi20.services.web.feeds import LogFeed
from mi20.services.web.view import Figures, field_message, frame_message
from mi20.world import BallState, RobotState, Visibility, WorldState

FIGURES = Figures(30.0, {"estimator": (0.002, 0.01)}, 1, frozenset({2}), 10, 3)


def _robot(robot_id, x, y, collided=False):
    pose = Pose(x, y, 0.0)
    return RobotState(robot_id, pose, Velocity(0.5, 0.0, 0.0), Visibility.SEEN, collided,
                      Pose(x + 0.01, y, 0.0) if collided else pose,
                      Pose(x - 0.01, y, 0.1) if collided else pose)


def test_the_field_is_sent_to_scale_with_its_goals_and_robots():
    message = field_message(EstimatorConfig(field=FieldConfig(size="3x3")), "live", True)
    assert (message["length"], message["width"]) == (1.5, 1.3)
    assert message["goal_width"] == 0.4 and message["goal_depth"] == 0.1
    xs = [x for x, _ in message["boundary"]]
    assert min(xs) == pytest.approx(-0.85) and max(xs) == pytest.approx(0.85)  # goal backs
    assert message["robot"] == {"half_length": 0.0375, "half_width": 0.0375}
    assert message["centre_radius"] == 0.2 and message["goal_area"] == [0.15, 0.5]
    assert (message["mode"], message["control"]) == ("live", True)


def test_a_frame_carries_robots_contacts_ball_truth_and_figures():
    world = WorldState(12.5, 7, (_robot(1, 0.1, 0.2, collided=True), _robot(2, -0.3, 0.0)),
                       (_robot(0, 0.5, 0.5),), BallState(0.0, 0.1, 1.0, -1.0), 2,
                       contact_points=((0.14, 0.2),))
    truth = WorldState(12.5, 7, (_robot(1, 0.1, 0.21), _robot(2, -0.3, 0.01)), (), None, 0)
    message = frame_message(world, truth, FIGURES)
    one, two = message["own"]
    assert one["predicted"] == pytest.approx([0.11, 0.2, 0.0])
    assert one["corrected"] == pytest.approx([0.09, 0.2, 0.1])
    assert "predicted" not in two and two["swapped"] and not one["swapped"]
    assert message["opponents"][0]["id"] == 0 and "swapped" in message["opponents"][0]
    assert message["contact_points"] == [[0.14, 0.2]] and message["contacts"] == 2
    assert message["ball"] == {"x": 0.0, "y": 0.1, "vx": 1.0, "vy": -1.0, "seen": True,
                               "visibility": "seen"}
    assert message["possession"] is None and message["kick"] is None
    assert message["truth"]["own"][0] == {"id": 1, "x": 0.1, "y": 0.21, "theta": 0.0}
    assert message["figures"]["latency"] == {"estimator": [0.002, 0.01]}
    assert "index" not in message
    assert frame_message(world, None, FIGURES)["truth"] is None
    assert message["truth"]["ball"] is None and message["figures"]["score"] is None


def test_a_game_s_frame_carries_the_true_ball_and_the_score():
    world = WorldState(1.0, 3, (_robot(1, 0.1, 0.2),), (), BallState(0.3, 0.1, 0, 0), 0)
    truth = WorldState(1.0, 3, (_robot(1, 0.1, 0.2),), (), BallState(0.31, 0.1, 0, 0), 0)
    message = frame_message(world, truth, dataclasses.replace(FIGURES, score="2:1"))
    assert message["truth"]["ball"] == {"x": 0.31, "y": 0.1}
    assert message["figures"]["score"] == "2:1"


def test_a_log_s_panel_counts_the_goals_its_truth_shows():
    from mi20.field import Field

    frames = []
    for k, x in enumerate((0.9, 1.15, 1.2, 0.0, 0.5)):  # in the goal at +x from frame 1
        ball = BallState(x, 0.0, 0, 0)
        frames.append((WorldState(0.1 * k, k, (_robot(1, 0.0, 0.5),), (), ball, 0),
                       WorldState(0.1 * k, k, (_robot(1, 0.0, 0.5),), (), ball, 0)))
    feed = LogFeed(frames, field_=Field.named("5x5"), ball_radius=0.02)
    assert [f.score for f in feed.figures] == ["0:0", "1:0", "1:0", "1:0", "1:0"]
    assert {f.score for f in LogFeed(frames).figures} == {None}  # no field: no score


def _log(frames=5, swap_from=3):
    """Frames 0.1 s apart; from ``swap_from`` the estimate's 1 and 2 are crossed."""
    out = []
    for k in range(frames):
        truth = WorldState(k * 0.1, k, (_robot(1, -0.5, 0.0), _robot(2, 0.5, 0.0)), (), None,
                           0)
        a, b = ((0.5, -0.5) if k >= swap_from else (-0.5, 0.5))
        out.append((WorldState(k * 0.1, k, (_robot(1, a, 0.0, collided=k == 1),
                                            _robot(2, b, 0.0)), (), None, 0), truth))
    return out


def test_a_log_s_figures_count_swaps_collisions_and_the_rate_up_to_each_frame():
    feed = LogFeed(_log())
    assert [f.swaps for f in feed.figures] == [0, 0, 0, 2, 2]
    assert feed.figures[3].swapped == {1, 2}
    assert [f.corrected for f in feed.figures] == [0, 1, 1, 1, 1]
    assert feed.figures[4].rate == pytest.approx(10.0)
    assert feed.latest()["index"] == 0 and feed.latest()["playing"] is False


def test_a_log_seeks_plays_to_its_end_and_pauses():
    async def scenario():
        feed = LogFeed(_log(), speed=1000.0)
        playing = asyncio.create_task(feed.run())
        try:
            answer = await feed.handle(Playback("seek", 2))
            assert answer["ok"] and feed.latest()["frame_number"] == 2
            assert answer["detail"] == "seek at 3 of 5"  # counted from 1, as the page does
            refused = await feed.handle(Playback("seek", 5))
            assert not refused["ok"]
            assert refused["detail"] == "6 is past the log's end (it has 5 world states)"
            await feed.handle(Playback("play"))
            async with feed.changed:  # played to the last frame, then stopped there
                await asyncio.wait_for(feed.changed.wait_for(
                    lambda: feed.index == 4 and not feed.playing), 5.0)
            await feed.handle(Playback("play"))  # at the end: from the start again
            assert feed.index == 0 and feed.playing
            await feed.handle(Playback("pause"))
            stopped_at = feed.index
            assert not feed.playing and feed.latest()["playing"] is False
            # paused: nothing moves in 100 of the frames' intervals (0.1 ms each here)
            await asyncio.sleep(100 * 0.1 / 1000)
            assert feed.index == stopped_at
        finally:
            playing.cancel()
    asyncio.run(scenario())


def test_a_log_cannot_be_re_identified_and_an_empty_one_is_refused():
    from mi20.protocol.messages import Reidentify

    answer = asyncio.run(LogFeed(_log()).handle(Reidentify(swap=(1, 2))))
    assert not answer["ok"] and "recorded game" in answer["detail"]
    with pytest.raises(ValueError, match="no world state"):
        LogFeed([])


def test_frames_are_sent_in_si_units():
    message = frame_message(WorldState(0.0, 0, (_robot(1, 1.0, 0.5),), (), None, 0), None,
                            FIGURES)
    assert message["own"][0]["x"] == 1.0 and math.isclose(message["own"][0]["vx"], 0.5)


def test_a_seek_while_playing_is_shown_and_played_on_from():
    async def scenario():
        feed = LogFeed(_log(frames=50), speed=0.5)  # 0.2 s between frames
        playing = asyncio.create_task(feed.run())
        try:
            await feed.handle(Playback("play"))
            await asyncio.sleep(0)  # the player now waits for frame 1's time
            await feed.handle(Playback("seek", 30))
            async with feed.changed:  # the next frame shown is the one after the seek's
                await asyncio.wait_for(feed.changed.wait_for(lambda: feed.index != 30), 5.0)
            assert feed.index == 31
        finally:
            playing.cancel()
    asyncio.run(scenario())


def test_a_frame_carries_the_ids_in_doubt_for_the_page():
    world = WorldState(0.0, 0, (_robot(1, 0.1, 0.0), _robot(2, 0.4, 0.0)), (), None, 0,
                       in_doubt=(1, 2))
    assert frame_message(world, None, FIGURES)["in_doubt"] == [1, 2]
    assert frame_message(dataclasses.replace(world, in_doubt=()), None,
                         FIGURES)["in_doubt"] == []


def test_a_frame_carries_who_holds_the_ball_and_a_kick_s_path_for_two_seconds():
    from mi20.services.web.view import KickPaths
    from mi20.world import BallVisibility, Kick, RobotRef

    kick = Kick(RobotRef("own", 1), 10.0, 0.5, 0.0, 0.0, 2.0, 13.2, 0.5, -0.6)
    figures = dataclasses.replace(FIGURES, kicks=3, kick=kick)
    paths = KickPaths(EstimatorConfig())
    shown = []
    for t in (9.9, 10.0, 11.9, 12.1):
        world = WorldState(t, 7, (_robot(1, 0.0, 0.0),), (),
                           BallState(0.5, 0.0, 0.0, 2.0, BallVisibility.OCCLUDED), 0,
                           possession=RobotRef("opponent", 4))
        shown.append(frame_message(world, None, figures, paths=paths))
    assert [m["kick"] is not None for m in shown] == [False, True, True, False]
    message = shown[1]
    assert message["possession"] == {"team": "opponent", "id": 4}
    assert message["ball"]["visibility"] == "occluded" and message["figures"]["kicks"] == 3
    drawn = message["kick"]
    assert drawn["robot"] == {"team": "own", "id": 1} and drawn["stop"] == [0.5, -0.6]
    # up to the wall at y = 0.9 (less the ball's radius), and back down to where it stops
    path = drawn["path"]
    assert len(path) == 3 and path[0] == [0.5, 0.0]
    assert path[1] == pytest.approx([0.5, 0.9 - 0.02135])
    assert path[2] == pytest.approx([0.5, -0.605031], abs=1e-5)
    straight = frame_message(dataclasses.replace(world, timestamp=11.0), None, figures)
    assert straight["kick"]["path"] == [[0.5, 0.0], [0.5, -0.6]]  # no field: start to stop
