"""Possession and kicks (mi20.estimator.ball_events): the bands by hand, a kick's frame,
start and stop by hand, and what must not be a kick (noise, a wall, a push)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mi20.estimator.ball_events import (
    BallEvents,
    BallEventsConfig,
    KickDetector,
    Possession,
    box_gap,
    front_gap,
    roll,
)
from mi20.estimator.loop import Estimator
from mi20.estimator.motion import BallModel, WallLines
from mi20.estimator.settings import ConfigError, EstimatorConfig, from_mapping
from mi20.geometry import Box, Pose, Velocity
from mi20.world import (
    BallDetection,
    BallState,
    BallVisibility,
    RobotRef,
    RobotState,
    Visibility,
    VisionFrame,
)

BOX = Box(0.0375, 0.0375)
R = 0.02135
MODEL = BallModel()
CONFIG = EstimatorConfig()
WALLS = WallLines.of(CONFIG.field.build().walls)
DT = 1 / 60
FRONT = 0.0375 + R  # the ball's centre touching a robot's front face at the origin


def _robot(robot_id, x, y, theta=0.0, vx=0.0, vy=0.0):
    pose = Pose(x, y, theta)
    return RobotState(robot_id, pose, Velocity(vx, vy, 0.0), Visibility.SEEN, False, pose,
                      pose)


def _ball(x, y, visibility=BallVisibility.SEEN):
    return BallState(x, y, 0.0, 0.0, visibility)


# -- possession ---------------------------------------------------------------------------

def test_the_gaps_to_a_robot_s_front_and_box_by_hand():
    robot = _robot(1, 1.0, 0.5, math.pi / 2)  # facing +y: its front face is at y = 0.5375
    gap, across = front_gap(1.01, 0.5 + FRONT + 0.004, robot, BOX, R)
    assert gap == pytest.approx(0.004) and across == pytest.approx(0.01)
    assert box_gap(1.0 + 0.0375 + 0.03, 0.5, robot, BOX, R) == pytest.approx(0.03 - R)
    corner = box_gap(1.0 + 0.0375 + 0.03, 0.5 + 0.0375 + 0.04, robot, BOX, R)
    assert corner == pytest.approx(0.05 - R)  # 3-4-5 from the corner


def test_possession_is_taken_in_the_band_and_kept_in_the_wider_one():
    p = Possession(BallEventsConfig(), BOX, R)
    robot = (_robot(1, 0.0, 0.0),)
    own = RobotRef("own", 1)
    assert p.update(_ball(FRONT + 0.025, 0.0), robot, ()) is None  # 25 mm > 20 mm
    assert p.update(_ball(FRONT + 0.019, 0.0), robot, ()) == own
    assert p.update(_ball(FRONT + 0.029, 0.0), robot, ()) == own  # kept: within 20 + 10
    assert p.update(_ball(FRONT + 0.031, 0.0), robot, ()) is None  # released
    assert p.update(_ball(FRONT + 0.029, 0.0), robot, ()) is None  # not taken back out there
    # sideways: within the face's width to take it, 10 mm more to keep it
    assert p.update(_ball(FRONT, 0.0376), robot, ()) is None
    assert p.update(_ball(FRONT, 0.0374), robot, ()) == own
    assert p.update(_ball(FRONT, 0.047), robot, ()) == own
    assert p.update(_ball(FRONT, 0.048), robot, ()) is None
    # behind the robot, or the ball's centre behind the face: not held
    assert p.update(_ball(-FRONT, 0.0), robot, ()) is None
    assert p.update(_ball(0.0375 - 0.001, 0.0), robot, ()) is None


def test_the_closest_front_holds_it_and_a_lost_ball_is_held_by_none():
    p = Possession(BallEventsConfig(), BOX, R)
    own, theirs = (_robot(1, 0.0, 0.0),), (_robot(4, 2 * FRONT + 0.012, 0.0, math.pi),)
    assert p.update(_ball(FRONT + 0.004, 0.0), own, theirs) == RobotRef("own", 1)
    p.holder = None
    assert p.update(_ball(FRONT + 0.008, 0.0), own, theirs) == RobotRef("opponent", 4)
    assert p.update(_ball(FRONT + 0.004, 0.0), own, theirs) == RobotRef("opponent", 4)
    assert p.update(_ball(FRONT, 0.0, BallVisibility.LOST), own, theirs) is None
    assert p.update(None, own, theirs) is None


# -- the roll to a stop -------------------------------------------------------------------

def test_a_roll_that_meets_no_wall_stops_after_v_over_a_at_v2_over_2a():
    assert roll(-0.5, 0.0, 0.8, 0.0, MODEL, WALLS).stop == pytest.approx((2.0, 0.3, 0.0))


def test_a_roll_bounces_off_a_wall_and_keeps_its_restitution_of_the_speed():
    a, e = 0.4, 0.6
    d = 0.9 - R  # to the wall at y = 0.9
    hit = math.sqrt(4.0 - 2 * a * d)
    back = e * hit
    expected = ((2.0 - hit) / a + back / a, 0.5, d - back**2 / (2 * a))
    path = roll(0.5, 0.0, 0.0, 2.0, MODEL, WALLS)
    assert path.stop == pytest.approx(expected)
    assert path.points[1] == pytest.approx(((2.0 - hit) / a, 0.5, d))


@settings(max_examples=60, deadline=None)
@given(st.floats(-1.0, 1.0), st.floats(-0.8, 0.8), st.floats(-4.0, 4.0), st.floats(-4.0, 4.0),
       st.floats(0.0, 1.0))
def test_a_roll_stops_after_it_starts_inside_the_walls(x, y, vx, vy, a):
    model = BallModel(rolling_deceleration=a)
    path = roll(x, y, vx, vy, model, WALLS)
    times = [p[0] for p in path.points]
    assert times == sorted(times) and 0.0 <= path.stop[0] <= 30.0 + 1e-9
    assert abs(path.stop[1]) <= 1.25 and abs(path.stop[2]) <= 0.9


# -- kicks --------------------------------------------------------------------------------

def _detector(**changes):
    return KickDetector(BallEventsConfig(**changes), BOX, MODEL, WALLS)


def _run(detector, positions, robots=lambda t: ((), ()), times=None):
    """Feed the detector a detection at each position; the (frame, kick) of every kick."""
    kicks = []
    for k, (x, y) in enumerate(positions):
        t = k * DT if times is None else times[k]
        own, opponents = robots(t)
        kick = detector.update(t, BallDetection(x, y), _ball(x, y), own, opponents)
        if kick is not None:
            kicks.append((k, kick))
    return kicks


def _kicked(t0, x0, v, frames, direction=(1.0, 0.0), a=0.4):
    """A ball at rest at (x0, 0) kicked at t0 to speed v: its positions at k * DT."""
    out = []
    for k in range(frames):
        s = max(k * DT - t0, 0.0)
        s = min(s, v / a)
        d = v * s - a * s * s / 2
        out.append((x0 + d * direction[0], d * direction[1]))
    return out


def test_a_kick_from_rest_is_reported_on_the_second_frame_after_it_with_its_stop():
    t0 = 60.3 * DT  # 0.3 of a frame after frame 60: frame 61 shows the ball 23 mm out
    x0 = FRONT + 0.01
    kicker = (_robot(3, 0.0, 0.0),)
    kicks = _run(_detector(), _kicked(t0, x0, 2.0, 90), lambda t: (kicker, ()))
    assert len(kicks) == 1
    frame, kick = kicks[0]
    assert frame == 62  # frame 61 starts the change, 62 confirms it
    assert kick.robot == RobotRef("own", 3)
    assert kick.t == pytest.approx(t0, abs=1e-4)
    assert (kick.x, kick.y) == pytest.approx((x0, 0.0), abs=1e-4)
    assert (kick.vx, kick.vy) == pytest.approx((2.0, 0.0), abs=1e-3)
    # along y = 0 it rolls into the goal's mouth and off its back (x = 1.25) at 0.6
    a, d = 0.4, 1.25 - R - x0
    hit = math.sqrt(4.0 - 2 * a * d)
    back = 0.6 * hit
    assert kick.stop_t == pytest.approx(t0 + (2.0 - hit) / a + back / a, abs=1e-3)
    assert (kick.stop_x, kick.stop_y) == pytest.approx((1.25 - R - back**2 / (2 * a), 0.0),
                                                       abs=1e-3)


def test_a_kick_just_before_a_frame_is_reported_two_frames_after_it():
    t0 = 60.9 * DT  # frame 61 shows the ball only 3 mm out: within the gate
    kicker = (_robot(3, 0.0, 0.0),)
    kicks = _run(_detector(), _kicked(t0, FRONT, 2.0, 90), lambda t: (kicker, ()))
    assert [k for k, _ in kicks] == [63]
    assert kicks[0][1].t == pytest.approx(t0, abs=2e-3)


def test_a_kick_out_of_hiding_is_told_against_the_hidden_ball_s_estimate():
    """The ball rests at the robot's front, hidden for 0.5 s (longer than ``max_gap``):
    the estimate holds it there; it reappears kicked away at 2 m/s."""
    detector = _detector()
    kicker = (_robot(3, 0.0, 0.0),)
    t0 = 60.5 * DT
    kicks = []
    for k, (x, y) in enumerate(_kicked(t0, FRONT, 2.0, 90)):
        hidden = 30 <= k <= 62  # the camera loses it beside the robot, until it is 8 cm out
        ball = BallState(FRONT if hidden else x, 0.0, 0.0, 0.0,
                         BallVisibility.OCCLUDED if hidden else BallVisibility.SEEN)
        kick = detector.update(k * DT, None if hidden else BallDetection(x, y), ball,
                               kicker, ())
        if kick is not None:
            kicks.append((k, kick))
    # on its first detection out of hiding (63): 83 mm out, 40 mm beyond any hidden place
    assert [k for k, _ in kicks] == [63]
    kick = kicks[0][1]
    assert kick.robot == RobotRef("own", 3)
    assert 62 * DT <= kick.t <= 63 * DT  # no earlier than the last frame it was hidden
    assert kick.x == pytest.approx(FRONT, abs=1e-3)


def test_no_robot_near_no_kick_unless_none_is_required():
    kicks = _run(_detector(), _kicked(60.3 * DT, 0.0, 2.0, 90))
    assert kicks == []
    kicks = _run(_detector(require_robot=False), _kicked(60.3 * DT, 0.0, 2.0, 90))
    assert len(kicks) == 1 and kicks[0][1].robot is None


@pytest.mark.parametrize("seed", range(4))
def test_a_ball_rolling_freely_with_3_mm_of_noise_gives_no_kick_in_10_s(seed):
    rng = np.random.default_rng(seed)
    frames = 600
    # 1.2 m/s at an angle, from a robot it has left (it stops after 3 s), then at rest
    clean = _kicked(-1.0, -0.8, 1.6, frames, (math.cos(0.4), math.sin(0.4)))
    noisy = [(x + rng.normal(0, 0.003), y + rng.normal(0, 0.003)) for x, y in clean]
    detector = _detector(require_robot=False)
    bystander = (_robot(1, clean[-1][0] - FRONT - 0.005, clean[-1][1]),)
    assert _run(detector, noisy, lambda t: (bystander, ())) == []
    assert detector.changes == 0


@pytest.mark.parametrize("seed", range(3))
def test_a_bounce_off_a_wall_is_a_change_but_no_kick(seed):
    from mi20.estimator.motion import roll as predict

    rng = np.random.default_rng(seed)
    x = np.array([[0.3], [0.2], [0.3], [1.5]])  # into the wall at y = 0.9
    positions = []
    for _ in range(120):
        positions.append((x[0, 0] + rng.normal(0, 0.002), x[1, 0] + rng.normal(0, 0.002)))
        x, _ = predict(x, DT, MODEL, WALLS)
    detector = _detector(require_robot=False)
    assert _run(detector, positions) == []
    assert detector.changes >= 1


def _push(speed, ball_speed, contact=1.0, frames=120):
    """A robot driving along +x at ``speed`` meets a ball at rest at x = 0.3 at ``contact``
    s; the ball leaves at ``ball_speed`` (and keeps it: the test is over before it slows)."""
    x_ball = 0.3
    robot_x0 = x_ball - FRONT - speed * contact

    def robots(t):
        return (_robot(2, robot_x0 + speed * t, 0.0, vx=speed),), ()

    positions = [(x_ball + ball_speed * max(k * DT - contact, 0.0), 0.0)
                 for k in range(frames)]
    return positions, robots


def test_a_robot_pushing_the_ball_slowly_or_at_its_own_speed_is_no_kick():
    for speed in (0.4, 0.8, 1.5):  # 0.4: too little gained; 0.8 and 1.5: as fast as the robot
        positions, robots = _push(speed, speed)
        detector = _detector()
        assert _run(detector, positions, robots) == [], speed


def test_a_robot_hitting_the_ball_at_speed_kicks_it():
    positions, robots = _push(1.5, 2.1, contact=60.5 * DT)
    kicks = _run(_detector(), positions, robots)
    assert len(kicks) == 1 and kicks[0][0] == 62
    kick = kicks[0][1]
    assert kick.robot == RobotRef("own", 2)
    assert kick.t == pytest.approx(60.5 * DT, abs=1e-4)
    assert math.hypot(kick.vx, kick.vy) == pytest.approx(2.1 + 0.4 * DT, abs=1e-3)
    assert kick.stop_t > kick.t


def test_a_lone_noisy_detection_is_no_change():
    positions = [(0.3, 0.0)] * 40
    positions[20] = (0.36, 0.0)  # 60 mm off, once
    detector = _detector(require_robot=False)
    assert _run(detector, positions) == [] and detector.changes == 0


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.integers(5, 40), st.floats(-3, 3), st.floats(-3, 3)),
                min_size=1, max_size=6))
def test_with_a_robot_required_no_robot_means_no_kick(segments):
    """Any motion, jumps in velocity and all: with no robot on the field, no kick."""
    detector = _detector()
    x = y = 0.0
    positions = []
    for frames, vx, vy in segments:
        for _ in range(frames):
            x, y = x + vx * DT, y + vy * DT
            positions.append((x, y))
    assert _run(detector, positions) == []
    assert detector.kicks == 0


def test_a_lost_ball_starts_afresh_and_forgets_the_kick_it_rolled_from():
    detector = _detector(require_robot=False)
    _run(detector, _kicked(60.3 * DT, 0.0, 2.0, 70))
    assert detector.rolling is not None
    detector.update(70 * DT, None, _ball(0.0, 0.0, BallVisibility.LOST), (), ())
    assert detector.rolling is None and not detector.fit.points


# -- settings and the estimator -----------------------------------------------------------

def test_the_settings_name_the_key_they_refuse():
    with pytest.raises(ConfigError, match=r"ball_events\.window: must be at least 2"):
        from_mapping(EstimatorConfig, {"ball_events": {"window": 1}}, "test.toml")
    with pytest.raises(ConfigError, match=r"ball_events\.noise: must be positive"):
        from_mapping(EstimatorConfig, {"ball_events": {"noise": 0.0}}, "test.toml")
    config = from_mapping(EstimatorConfig, {"ball_events": {"push_margin": 0.5}}, "t.toml")
    assert config.ball_events.push_margin == 0.5


def test_the_estimator_reports_who_holds_the_ball_and_the_kick_in_its_world_state():
    estimator = Estimator(EstimatorConfig(), {1: Pose(0.0, 0.0, 0.0)})
    t0 = 30.3 * DT
    worlds = []
    for k, (x, y) in enumerate(_kicked(t0, FRONT + 0.005, 2.0, 60)):
        frame = VisionFrame(k * DT, own=(Pose(0.0, 0.0, 0.0),), balls=(BallDetection(x, y),),
                            frame_number=k)
        worlds.append(estimator.step(frame))
    assert all(w.possession == RobotRef("own", 1) for w in worlds[2:30])
    assert worlds[40].possession is None
    kicked = [(k, w.kicks) for k, w in enumerate(worlds) if w.kicks]
    assert len(kicked) == 1 and kicked[0][0] == 32
    kick = kicked[0][1][0]
    assert kick.robot == RobotRef("own", 1) and kick.t == pytest.approx(t0, abs=1e-3)
    assert estimator.ball_events.kicks.rolling == kick


def test_ball_events_hand_back_the_holder_and_the_kicks_of_a_frame():
    events = BallEvents(BallEventsConfig(), BOX, MODEL, WALLS)
    robot = (_robot(1, 0.0, 0.0),)
    holder, kicks = events.update(0.0, BallDetection(FRONT, 0.0), _ball(FRONT, 0.0), robot, ())
    assert holder == RobotRef("own", 1) and kicks == ()


@settings(max_examples=30, deadline=None)
@given(st.floats(1.0, 3.0), st.floats(-math.pi, math.pi), st.floats(0.0, 0.99),
       st.floats(-0.6, 0.6), st.floats(-0.4, 0.4))
def test_a_kick_stops_after_it_starts_inside_the_field(speed, heading, phase, x0, y0):
    """A robot facing any way kicks a resting ball at 1-3 m/s at any moment of a frame:
    one kick, by it, starting then, stopping later and inside the walls."""
    c, s = math.cos(heading), math.sin(heading)
    robot = (_robot(5, x0 - FRONT * c, y0 - FRONT * s, heading),)
    t0 = (60 + phase) * DT
    positions = [(x0 + dx * c - dy * s, y0 + dx * s + dy * c)
                 for dx, dy in _kicked(t0, 0.0, speed, 66)]
    kicks = _run(_detector(), positions, lambda t: (robot, ()))
    assert len(kicks) == 1 and kicks[0][0] in (62, 63)
    kick = kicks[0][1]
    assert kick.robot == RobotRef("opponent", 5) or kick.robot == RobotRef("own", 5)
    assert kick.t == pytest.approx(t0, abs=2e-3)
    assert kick.stop_t >= kick.t
    assert abs(kick.stop_x) <= 1.25 and abs(kick.stop_y) <= 0.9


@pytest.mark.parametrize(("speed", "radius"), [(1.0, 0.4), (1.0, 0.15)])
def test_a_ball_dribbled_round_a_curve_with_noise_is_no_kick(speed, radius):
    """A robot drives a circle with the ball at its front (which, turning, moves faster
    than the robot's centre) for 10 s, 3 mm of noise: many changes on the tight curve,
    no kick."""
    turn = speed / radius
    for seed in range(3):
        rng = np.random.default_rng(seed)

        def robots(t):
            th = turn * t
            pose = Pose(radius * math.sin(th), -radius * math.cos(th), th)
            return (RobotState(1, pose, Velocity(speed * math.cos(th), speed * math.sin(th),
                                                 turn), Visibility.SEEN, False, pose, pose),), ()

        positions = []
        for k in range(600):
            pose = robots(k * DT)[0][0].pose
            positions.append((pose.x + FRONT * math.cos(pose.theta) + rng.normal(0, 0.003),
                              pose.y + FRONT * math.sin(pose.theta) + rng.normal(0, 0.003)))
        assert _run(_detector(), positions, robots) == [], seed


def test_a_turning_robot_s_front_sweeping_the_ball_along_is_no_kick():
    """A robot turning at 20 rad/s on the spot moves its front, under the ball, at
    20 * 0.059 = 1.18 m/s: the ball leaving sideways at 1.3 m/s is swept, not kicked (and
    kicked at 1.6 m/s)."""
    pose = Pose(0.0, 0.0, 0.0)
    turning = (RobotState(1, pose, Velocity(0.0, 0.0, 20.0), Visibility.SEEN, False, pose,
                          pose),)
    for speed, kicked in ((1.3, False), (1.6, True)):
        positions = [(FRONT, speed * max(k * DT - 60.5 * DT, 0.0)) for k in range(90)]
        kicks = _run(_detector(), positions, lambda t: (turning, ()))
        assert len(kicks) == kicked, speed


# -- out of hiding, the motion before, squeezed against a wall ------------------------------

def _frames(detector, frames, robots):
    """Feed (k, detection or None, estimate) per frame at k * DT (frames absent from the
    list are dropped: never seen by the detector); the (frame, kick) of every kick."""
    kicks = []
    for k, detection, ball in frames:
        own, opponents = robots(k * DT)
        kick = detector.update(k * DT, detection, ball, own, opponents)
        if kick is not None:
            kicks.append((k, kick))
    return kicks


def _hidden_kick(hidden_until, dropped=()):
    """A ball at rest at the front of robot 3 (at the origin), hidden from frame 30 to
    ``hidden_until``, kicked at 2 m/s at 60.5 frames; the estimate holds it at the front."""
    out = []
    for k, (x, y) in enumerate(_kicked(60.5 * DT, FRONT, 2.0, 90)):
        if k in dropped:
            continue
        hidden = 30 <= k <= hidden_until
        ball = BallState(FRONT if hidden else x, 0.0, 0.0, 0.0,
                         BallVisibility.OCCLUDED if hidden else BallVisibility.SEEN)
        out.append((k, None if hidden else BallDetection(x, y), ball))
    return out


def test_a_kick_out_of_hiding_is_reported_on_the_first_detection_and_refined_on_the_next():
    detector = _detector()
    kicker = (_robot(3, 0.0, 0.0),)
    # the camera sees it again at frame 63, 2.5 frames after the kick, 83 mm out: more
    # than occlusion_distance (90 mm) from the robot's centre by 40 mm in 3 frames
    kicks = _frames(detector, _hidden_kick(62), lambda t: (kicker, ()))
    assert [k for k, _ in kicks] == [63]
    kick = kicks[0][1]
    assert kick.robot == RobotRef("own", 3)
    assert kick.t == pytest.approx(62 * DT)  # the last frame it was hidden
    assert kick.x == pytest.approx(FRONT, abs=1e-3)
    # from the front to 2.5 frames of 2 m/s in one frame: about 5 m/s, said at once
    assert kick.vx == pytest.approx(2.5 * 2.0, rel=0.02) and kick.vy == pytest.approx(0.0)
    # the next detection refines the kick that rolls, and is not a second kick
    assert detector.kicks == 1 and detector.changes == 1
    assert detector.rolling.vx == pytest.approx(2.0, abs=0.02)
    assert detector.rolling.t == pytest.approx(62 * DT)  # still no earlier than hidden


def test_a_kick_unseen_for_dropped_frames_is_reported_on_the_first_detection():
    detector = _detector()
    kicker = (_robot(3, 0.0, 0.0),)
    # not hidden: frames 61 and 62 dropped; frame 63 shows it 2.5 frames out (83 mm)
    kicks = _frames(detector, _hidden_kick(0, dropped=(61, 62)), lambda t: (kicker, ()))
    assert [k for k, _ in kicks] == [63]
    # the lower bound: (83 - 12.7 mm) over 3 frames is 1.4 m/s, and the line from the
    # ball's rest at frame 60 to it 1.66 m/s
    assert kicks[0][1].t == pytest.approx(60 * DT)
    assert kicks[0][1].vx == pytest.approx(0.083 / (3 * DT), rel=0.02)
    assert detector.kicks == 1


def test_without_a_gap_the_first_detection_off_the_motion_waits_for_the_second():
    kicker = (_robot(3, 0.0, 0.0),)
    kicks = _frames(_detector(), _hidden_kick(0), lambda t: (kicker, ()))
    assert [k for k, _ in kicks] == [62]  # as before: a lone detection could be an outlier


@pytest.mark.parametrize("seed", range(20))
def test_a_noisy_reappearance_beside_the_robot_that_hid_it_is_no_kick(seed):
    """A ball at rest beside a robot driving slowly past it (0.3 m/s) is hidden while the
    robot's centre is within 7 cm; the estimate, held at the robot's reach, moves with it
    and is 2-5 cm off when the ball reappears with 3 mm of noise; frames dropped too."""
    rng = np.random.default_rng(seed)
    detector = _detector()
    speed, ball_x, ball_y = 0.3, 0.3, 0.06

    def robots(t):
        return (_robot(4, 0.1 + speed * t, 0.0, vx=speed),), ()

    frames = []
    for k in range(120):
        rx = 0.1 + speed * k * DT
        if rng.random() < 0.2:
            continue  # dropped
        hidden = math.hypot(rx - ball_x, ball_y) < 0.07
        x, y = ball_x + rng.normal(0, 0.003), ball_y + rng.normal(0, 0.003)
        if hidden:
            ball = BallState(rx + 0.01, 0.06, speed, 0.0, BallVisibility.OCCLUDED)
            frames.append((k, None, ball))
        else:
            frames.append((k, BallDetection(x, y), _ball(x, y)))
    assert _frames(detector, frames, robots) == []
    assert detector.kicks == 0


def test_a_hidden_estimate_standing_still_does_not_make_a_bounce_a_kick():
    """A ball rolling at 0.48 m/s meets a robot coming at it at 0.3 m/s and bounces off at
    0.68 m/s (crowd-mm seed 41): a gain of 0.2 m/s. Hidden for two frames before, the
    estimate held still where the ball rolled on: a line through it and the detections
    gives the ball 0.2 m/s before, and the bounce 0.5 m/s gained."""
    detector = _detector()
    robot = (_robot(5, 0.2 - FRONT - 0.01, 0.0, vx=0.3),)
    frames, v_in, v_out, hit = [], -0.48, 0.68, 10
    for k in range(3, 20):
        t = k * DT
        x = 0.2 + v_in * (t - hit * DT) if k <= hit else 0.2 + v_out * (t - hit * DT)
        if k in (8, 9):  # hidden: the estimate held at frame 7's
            x7 = 0.2 + v_in * (7 - hit) * DT
            frames.append((k, None, BallState(x7, 0.0, 0.0, 0.0, BallVisibility.OCCLUDED)))
        else:
            frames.append((k, BallDetection(x, 0.0), _ball(x, 0.0)))
    detector.fit.reset()
    assert _frames(detector, frames[:3], lambda t: (robot, ())) == []  # three detections
    kicks = _frames(detector, frames[3:], lambda t: (robot, ()))
    assert kicks == [] and detector.changes >= 1


@pytest.mark.parametrize(("off_wall", "kicked"), [(0.002, False), (0.03, True)])
def test_a_ball_squeezed_out_between_a_robot_and_a_wall_is_no_kick(off_wall, kicked):
    """A robot facing the bottom wall (y = -0.9) holds the ball against it; the ball shoots
    out along the wall at 1.2 m/s, the robot still (pinch-mm seed 11: a wedge drives the
    ball faster than the robot). 3 cm off the wall, the same is a kick."""
    y = -0.9 + R + off_wall
    robot = (_robot(6, 0.3, y + FRONT, -math.pi / 2),)
    positions = [(0.3 + 1.2 * max(k * DT - 60.5 * DT, 0.0), y) for k in range(90)]
    kicks = _run(_detector(), positions, lambda t: (robot, ()))
    assert len(kicks) == int(kicked)


def test_a_ball_that_jumps_faster_than_any_kick_is_no_kick():
    # a ball at rest at robot 3's front, hidden, then seen 0.6 m away one frame later (put
    # back on the centre spot after a goal, a second ball): 36 m/s, over the 10 m/s limit
    detector = _detector()
    kicker = (_robot(3, 0.0, 0.0),)
    frames = [(k, BallDetection(FRONT, 0.0), BallState(FRONT, 0.0, 0.0, 0.0))
              for k in range(30)]
    frames += [(30 + k, None, BallState(FRONT, 0.0, 0.0, 0.0, BallVisibility.OCCLUDED))
               for k in range(3)]
    frames += [(33 + k, BallDetection(FRONT + 0.6, 0.0), BallState(FRONT + 0.6, 0.0, 0.0, 0.0))
               for k in range(5)]
    assert _frames(detector, frames, lambda t: (kicker, ())) == []
    assert detector.kicks == 0
