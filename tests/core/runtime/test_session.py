"""The estimator's run without I/O: start rules, a clock that goes back, latency
compensation's clock, tracker times; this PC's time passed in."""

import itertools
import math

import pytest

from mi20.estimator.motion import Control
from mi20.estimator.settings import EstimatorConfig
from mi20.geometry import Pose
from mi20.runtime.autoreid import AutoReidConfig
from mi20.runtime.session import LatencyConfig, NotTracking, RuleNotMet, Session, UnknownRobot
from mi20.world import VisionFrame

START = {1: Pose(-0.5, 0.0, 0.0), 2: Pose(0.0, 0.0, 0.0), 3: Pose(0.5, 0.0, 0.0)}


def test_swaps_sets_and_refuses_unknown_robots():
    session = Session(EstimatorConfig(), START)
    assert session.reidentify(swap=(2, 3)) == "swapped robots 2 and 3"
    assert session.estimator.own.ids == [1, 2, 3]
    assert session.reidentify(poses=((1, Pose(0.25, 0.5, 1.0)),)) == \
        "set robot 1 to (0.250, 0.500, 1.000)"
    assert session.estimator.own_bank.get([0])[0][0][:3].tolist() == [0.25, 0.5, 1.0]
    with pytest.raises(UnknownRobot, match=r"robot 9 is not tracked \(tracked: 1, 2, 3\)"):
        session.reidentify(swap=(2, 9))


def test_a_line_up_starts_tracking_from_the_first_frame_that_shows_it():
    session = Session(EstimatorConfig(), None, line_up=3)
    with pytest.raises(NotTracking, match="3 own robots in a row"):
        session.reidentify(swap=(1, 2))
    assert session.track(VisionFrame(0.0, own=(Pose(0.1, 0, 0),)), 0.0) is None
    row = (Pose(0.4, 0.0, 0.0), Pose(-0.4, 0.0, 0.0), Pose(0.0, 0.0, 0.0))
    world = session.track(VisionFrame(0.1, own=row), 0.1)
    assert [(r.id, round(r.pose.x, 3)) for r in world.own] == [(1, -0.4), (2, 0.0), (3, 0.4)]
    assert session.waited == 1


def test_vision_s_ids_start_tracking_when_every_robot_is_labelled():
    session = Session(EstimatorConfig(), None, line_up=2, from_ids=True)
    row = (Pose(0.4, 0.0, 0.0), Pose(-0.4, 0.0, 0.0))
    assert session.track(VisionFrame(0.0, own=row), 0.0) is None  # anonymous: wait
    assert session.track(VisionFrame(0.05, own=row, own_ids=(5, None)), 0.0) is None
    world = session.track(VisionFrame(0.1, own=row, own_ids=(5, 3)), 0.0)
    assert [(r.id, round(r.pose.x, 3)) for r in world.own] == [(3, -0.4), (5, 0.4)]


def test_a_source_whose_clock_goes_back_restarts_tracking_from_the_last_poses():
    session = Session(EstimatorConfig(), START)
    frame = (Pose(-0.5, 0, 0), Pose(0, 0, 0), Pose(0.5, 0, 0))
    assert session.track(VisionFrame(100.0, own=frame), 0.0) is not None
    assert session.track(VisionFrame(99.99, own=frame), 0.0) is None  # a late one: dropped
    assert session.dropped == 1
    again = session.track(VisionFrame(5.0, own=frame), 0.0)  # the camera system restarted
    assert again is not None and session.restarts == 1
    assert [round(r.pose.x, 3) for r in again.own] == [-0.5, 0.0, 0.5]


def test_with_compensation_each_world_state_carries_the_robots_ahead():
    session = Session(EstimatorConfig(), {1: Pose(0.0, 0.0, 0.0)},
                      compensation=LatencyConfig(compensate=True, camera=0.04,
                                                   command=0.02))
    frame = VisionFrame(10.0, own=(Pose(0.0, 0.0, 0.0),), t_received=1000.04)
    world = session.track(frame, now=1000.05)  # tracked 10 ms after it came in
    assert session.clock_offset == pytest.approx(1000.04 - 0.04 - 10.0)
    # camera 40 ms + 10 ms here + command 20 ms
    assert world.ahead.horizon == pytest.approx(0.07)
    session.command(10.0, ((1, 1.0, 1.0),), now=1000.05)  # acts at 10.07 on the frame clock
    assert session.acting.at(10.07) == {1: Control(1.0, 0.0)}
    later = session.track(VisionFrame(10.1, own=(Pose(0.0, 0.0, 0.0),), t_received=1000.14),
                          now=1000.15)
    assert later.ahead.own[0].pose.x > 0.0  # driven forward by the command in force
    # a frame stamped by a clock far from ours: no prediction, and it is said
    stale = VisionFrame(10.2, own=(Pose(0.0, 0.0, 0.0),), t_received=1000.2)
    far = session.track(stale, now=5000.0)
    assert far.ahead.horizon == 0.0 and session.horizons_clamped == 1


def test_tracker_packets_are_stamped_in_unix_time_whatever_the_source_s_clock():
    session = Session(EstimatorConfig(), START,
                      compensation=LatencyConfig(compensate=True, camera=0.03))
    simulated = VisionFrame(5.0, t_received=1.8e9)  # the simulated field's clock
    assert session.captured(simulated, 0.0) == pytest.approx(1.8e9 - 0.03)
    ssl_vision = VisionFrame(1.8e9 - 0.03, t_received=1.8e9)  # SSL-Vision: Unix time
    assert session.captured(ssl_vision, 0.0) == 1.8e9 - 0.03


def test_by_the_start_rule_a_line_up_gives_the_ids_again_left_to_right():
    session = Session(EstimatorConfig(), None, line_up=3)
    row = (Pose(-0.4, 0.0, 0.0), Pose(0.0, 0.0, 0.0), Pose(0.4, 0.0, 0.0))
    session.track(VisionFrame(0.0, own=row), 0.0)
    session.reidentify(swap=(1, 3))  # the operator got it wrong
    moved = (Pose(0.45, 0.2, 0.0), Pose(-0.35, 0.1, 0.0), Pose(0.05, -0.1, 0.0))
    session.track(VisionFrame(0.1, own=moved), 0.1)
    detail = session.reidentify(by_rule=True)
    assert detail.startswith("by the start rule, set robot 1 to (-0.350, 0.100")
    world = session.track(VisionFrame(0.2, own=moved), 0.2)
    assert [(r.id, round(r.pose.x, 2)) for r in world.own] == [(1, -0.35), (2, 0.05),
                                                                (3, 0.45)]


def test_by_the_start_rule_a_layout_takes_the_robots_put_back_on_their_spots():
    session = Session(EstimatorConfig(), START)
    back = (Pose(0.52, 0.03, 0.1), Pose(-0.47, -0.02, 0.0), Pose(0.01, 0.04, 0.0))
    session.track(VisionFrame(0.0, own=back), 0.0)
    session.reidentify(by_rule=True)
    rows = session.estimator.own_bank.x[:, :2].round(2).tolist()
    assert dict(zip(session.estimator.own.ids, rows, strict=True)) == {
        1: [-0.47, -0.02], 2: [0.01, 0.04], 3: [0.52, 0.03]}


def test_by_the_start_rule_a_frame_without_every_robot_is_refused_and_changes_nothing():
    session = Session(EstimatorConfig(), START)
    with pytest.raises(RuleNotMet, match="no frame tracked yet"):
        session.reidentify(by_rule=True)
    session.track(VisionFrame(0.0, own=(Pose(-0.5, 0, 0), Pose(0.5, 0, 0))), 0.0)
    before = session.estimator.own_bank.x.copy()
    with pytest.raises(RuleNotMet, match="shows 2 own robots; the start rule needs 3 own "
                                         "robots \\(one at each start spot\\)"):
        session.reidentify(by_rule=True)
    assert (session.estimator.own_bank.x == before).all()


def test_by_vision_s_labels_every_robot_must_carry_one():
    session = Session(EstimatorConfig(), None, line_up=2, from_ids=True)
    row = (Pose(0.4, 0.0, 0.0), Pose(-0.4, 0.0, 0.0))
    session.track(VisionFrame(0.0, own=row, own_ids=(1, 2)), 0.0)
    session.track(VisionFrame(0.1, own=row, own_ids=(None, 2)), 0.1)
    with pytest.raises(RuleNotMet, match="labelled; the start rule needs 2 own robots "
                                         "labelled by vision"):
        session.reidentify(by_rule=True)
    session.track(VisionFrame(0.2, own=row, own_ids=(2, 1)), 0.2)
    session.reidentify(by_rule=True)
    world = session.track(VisionFrame(0.3, own=row, own_ids=(2, 1)), 0.3)
    assert [(r.id, round(r.pose.x, 2)) for r in world.own] == [(1, -0.4), (2, 0.4)]


def test_settings_switched_off_switch_the_session_s_extras_off():
    off = Session(EstimatorConfig(), START, compensation=LatencyConfig(camera=0.03),
                  autoreid=AutoReidConfig())
    assert off.compensation is None and off.detector is None
    on = Session(EstimatorConfig(), START, compensation=LatencyConfig(compensate=True),
                 autoreid=AutoReidConfig(enabled=True))
    assert on.compensation is not None and on.detector is not None


def test_a_pose_off_the_field_is_refused_and_changes_nothing():
    from mi20.runtime.session import OffField

    session = Session(EstimatorConfig(), START)
    before = session.estimator.own_bank.x.copy()
    with pytest.raises(OffField, match=r"robot 2: x = 5 m is off the 2.2 x 1.8 m field \(a "
                                       r"robot's centre heading 0 rad stays within "
                                       r"±1.0625 m, its goals aside\)"):
        session.reidentify(poses=((1, Pose(0.2, 0.0, 0.0)), (2, Pose(5.0, 5.0, 0.0))))
    assert (session.estimator.own_bank.x == before).all()


def test_by_the_layout_rule_robots_in_play_far_from_their_spots_are_refused():
    """Robots 1 and 2 crossed in play, nowhere near their spots: the least total distance
    would hand out ids at random (2 crossed ids became 4); refused, naming the spot and how
    far its robot stands, and nothing changes."""
    session = Session(EstimatorConfig(), START)
    session.track(VisionFrame(0.0, own=tuple(START.values())), 0.0)
    in_play = (Pose(0.3, 0.6, 0.0), Pose(-0.2, -0.5, 0.0), Pose(0.8, -0.3, 0.0))
    session.track(VisionFrame(0.1, own=in_play), 0.1)
    before = session.estimator.own_bank.x.copy()
    with pytest.raises(RuleNotMet, match=r"frame 0: no robot stands on robot \d's spot "
                                         r"\(-?0\.\d{3}, 0\.000\): the one it would take is "
                                         r"0\.\d{3} m away \(at most 0\.10 m\)"):
        session.reidentify(by_rule=True)
    assert (session.estimator.own_bank.x == before).all()


def _lose_everyone(session, start, until, step=0.05):
    """Frames with no own robot from ``start`` to ``until`` (s): every track is lost."""
    t = start
    while t < until:
        session.track(VisionFrame(t), t)
        t += step
    return t


def _drive(session, t, waypoints, step=0.05, speed=0.5):
    """Frames of the robots driving straight from waypoint to waypoint at ``speed`` (m/s),
    then standing still for half a second; the time after the last."""
    for a, b in itertools.pairwise(waypoints):
        far = max(math.dist((p.x, p.y), (q.x, q.y)) for p, q in zip(a, b, strict=True))
        steps = max(1, math.ceil(far / (speed * step)))
        for k in range(1 if t else 0, steps + 1):
            f = k / steps
            own = tuple(Pose(p.x + f * (q.x - p.x), p.y + f * (q.y - p.y), 0.0)
                        for p, q in zip(a, b, strict=True))
            session.track(VisionFrame(t, own=own), t)
            t += step
    for _ in range(10):
        session.track(VisionFrame(t, own=waypoints[-1]), t)
        t += step
    return t


def test_robots_all_lost_and_put_back_on_their_spots_get_their_ids_by_the_rule(caplog):
    """A kick-off after a goal: robots 1 and 3 were lost each near the other's spot, and
    the lost tracks would take the detections nearest their last poses (1 and 3 swapped);
    the frame that shows them back on their spots meets the rule, and it gives the ids."""
    session = Session(EstimatorConfig(), START)
    t = _drive(session, 0.0, [tuple(START.values()),  # 1 and 3 round 2 to each other's spot
                              (Pose(-0.5, 0.4, 0.0), Pose(0.0, 0.0, 0.0), Pose(0.5, -0.4, 0.0)),
                              (Pose(0.45, 0.4, 0.0), Pose(0.0, 0.0, 0.0), Pose(-0.45, -0.4, 0.0)),
                              (Pose(0.45, 0.05, 0.0), Pose(0.0, 0.0, 0.0),
                               Pose(-0.45, -0.05, 0.0))])
    assert {r.id: round(r.pose.x, 2) for r in session.last.own} == {1: 0.45, 2: 0.0, 3: -0.45}
    t = _lose_everyone(session, t, t + 1.0)
    assert all(r.visibility == "lost" for r in session.last.own)
    with caplog.at_level("WARNING", logger="mi20.runtime.session"):
        back = session.track(VisionFrame(t, own=tuple(START.values())[::-1]), t)
    assert {r.id: round(r.pose.x, 2) for r in back.own} == {1: -0.5, 2: 0.0, 3: 0.5}
    assert back.in_doubt == () and session.rule_reapplied == 1
    assert "every own robot was lost; frame 0 meets the start rule: robots 1, 2, 3 " \
           "identified by it again" in caplog.text
    later = session.track(VisionFrame(t + 0.05, own=tuple(START.values())), t + 0.05)
    assert {r.id: round(r.pose.x, 2) for r in later.own} == {1: -0.5, 2: 0.0, 3: 0.5}


def test_robots_all_lost_that_come_back_elsewhere_keep_their_ids_in_doubt(caplog):
    """Back, but not on their spots (the cameras restarted mid-game): the lost tracks take
    the detections and their ids are in doubt, in every world state, until re-identified."""
    session = Session(EstimatorConfig(), START)
    session.track(VisionFrame(0.0, own=tuple(START.values())), 0.0)
    t = _lose_everyone(session, 0.05, 1.0)
    elsewhere = (Pose(-0.5, 0.5, 0.0), Pose(0.0, 0.5, 0.0), Pose(0.5, 0.5, 0.0))
    with caplog.at_level("WARNING", logger="mi20.runtime.session"):
        back = session.track(VisionFrame(t, own=elsewhere), t)
    assert back.in_doubt == (1, 2, 3) and session.rule_reapplied == 0
    assert "frame 0 does not meet the start rule (no robot stands on robot " in caplog.text
    assert "their ids in doubt until re-identified" in caplog.text
    again = session.track(VisionFrame(t + 0.05, own=elsewhere), t + 0.05)
    assert again.in_doubt == (1, 2, 3)
    session.reidentify(swap=(1, 2))  # the operator looked: 1 and 2 are settled
    assert session.track(VisionFrame(t + 0.1, own=elsewhere), t + 0.1).in_doubt == (3,)
    session.reidentify(poses=((3, Pose(0.5, 0.5, 0.0)),))
    assert session.track(VisionFrame(t + 0.15, own=elsewhere), t + 0.15).in_doubt == ()


def test_a_line_up_after_all_were_lost_waits_for_the_whole_row():
    """Left to right: robots coming back one by one are in doubt; the first frame with the
    whole row gives the ids again from left to right."""
    session = Session(EstimatorConfig(), None, line_up=2)
    session.track(VisionFrame(0.0, own=(Pose(-0.4, 0.0, 0.0), Pose(0.4, 0.0, 0.0))), 0.0)
    t = _lose_everyone(session, 0.05, 1.0)
    one = session.track(VisionFrame(t, own=(Pose(0.3, -0.2, 0.0),)), t)
    assert one.in_doubt == (1, 2)
    row = (Pose(0.3, -0.2, 0.0), Pose(-0.3, -0.2, 0.0))
    both = session.track(VisionFrame(t + 0.05, own=row), t + 0.05)
    assert both.in_doubt == () and session.rule_reapplied == 1
    assert {r.id: round(r.pose.x, 2) for r in both.own} == {1: -0.3, 2: 0.3}


def test_a_team_scattered_after_all_were_lost_is_no_line_up_and_its_ids_stay_in_doubt(caplog):
    """Left to right: the whole team back at once but scattered over the field (the cameras
    restarted mid-game) is not a row: numbering it by x would give ids at random."""
    session = Session(EstimatorConfig(), None, line_up=3)
    session.track(VisionFrame(0.0, own=tuple(START.values())), 0.0)
    t = _lose_everyone(session, 0.05, 1.0)
    scattered = (Pose(0.3, 0.5, 0.0), Pose(-0.3, -0.4, 0.0), Pose(0.6, 0.0, 0.0))
    with caplog.at_level("WARNING", logger="mi20.runtime.session"):
        back = session.track(VisionFrame(t, own=scattered), t)
    assert back.in_doubt == (1, 2, 3) and session.rule_reapplied == 0
    assert "not in a row: the robots' y spread over 0.90 m (at most 0.10 m)" in caplog.text
    assert session.track(VisionFrame(t + 0.05, own=scattered), t + 0.05).in_doubt == (1, 2, 3)
    # a row within the band is one (the robots of a kick-off stand a few cm off a line)
    again = Session(EstimatorConfig(), None, line_up=3)
    again.track(VisionFrame(0.0, own=tuple(START.values())), 0.0)
    t = _lose_everyone(again, 0.05, 1.0)
    row = (Pose(0.3, 0.3, 0.0), Pose(-0.3, 0.32, 0.0), Pose(0.0, 0.25, 0.0))
    lined_up = again.track(VisionFrame(t, own=row), t)
    assert lined_up.in_doubt == () and again.rule_reapplied == 1
    assert {r.id: round(r.pose.x, 2) for r in lined_up.own} == {1: -0.3, 2: 0.0, 3: 0.3}
