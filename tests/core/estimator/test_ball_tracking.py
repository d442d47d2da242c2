"""The ball in the estimator: occluded by a robot, coasting, lost and found again; the
likeliest of several detections; pushed by a robot; and the robots' numbers untouched by it."""

import dataclasses
import itertools
from functools import cache

import numpy as np
import pytest

from mi20.estimator.filters import Backend
from mi20.estimator.loop import Estimator
from mi20.estimator.motion import Control
from mi20.estimator.settings import EstimatorConfig
from mi20.field import Field
from mi20.geometry import Pose
from mi20.sim.game import record_game
from mi20.world import BallDetection, BallVisibility, RobotRef, VisionFrame

DT = 1 / 60
ROBOT = Pose(0.0, 0.0, 0.0)
FRONT = 0.0375 + 0.02135 + 0.0005  # a ball just clear of the robot's front


def _config(**ball):
    base = EstimatorConfig()
    return dataclasses.replace(base, ball=dataclasses.replace(base.ball, **ball))


def _frame(k, own=(ROBOT,), opponents=(), balls=()):
    return VisionFrame(k * DT, own=tuple(own), opponents=tuple(opponents),
                       balls=tuple(BallDetection(x, y) for x, y in balls), frame_number=k)


def _seen_then_hidden(estimator, ball, seen=30, hidden=10, **robots):
    """The ball seen still at ``ball`` for ``seen`` frames, then unseen: the world states of
    the unseen frames."""
    for k in range(seen):
        estimator.step(_frame(k, balls=(ball,), **robots))
    return [estimator.step(_frame(seen + k, **robots)) for k in range(hidden)]


def test_unseen_beside_a_robot_the_ball_is_occluded_by_it():
    estimator = Estimator(_config(), {1: ROBOT})
    worlds = _seen_then_hidden(estimator, (FRONT, 0.0))
    assert all(w.ball.visibility is BallVisibility.OCCLUDED for w in worlds)
    assert all(w.ball.hidden_by == RobotRef("own", 1) for w in worlds)
    assert not worlds[0].ball.seen
    # it reappears where it hid: the gate takes it
    world = estimator.step(_frame(40, balls=((FRONT + 0.001, 0.0),)))
    assert world.ball.visibility is BallVisibility.SEEN and world.ball.hidden_by is None
    assert estimator.extra_ball_detections == 0


def test_the_occluded_balls_covariance_grows():
    estimator = Estimator(_config(), {1: ROBOT})
    spreads = []
    for k in range(40):
        estimator.step(_frame(k, balls=((FRONT, 0.0),) if k < 30 else ()))
        spreads.append(estimator.ball_bank.P[0, 0, 0])
    assert all(b > a for a, b in itertools.pairwise(spreads[30:]))


def test_an_opponent_hides_it_by_its_track_id():
    estimator = Estimator(_config(), {1: Pose(-0.5, 0.0, 0.0)})
    worlds = _seen_then_hidden(estimator, (0.5 - FRONT, 0.0), own=(Pose(-0.5, 0.0, 0.0),),
                               opponents=(Pose(0.5, 0.0, 0.0),))
    assert worlds[-1].ball.visibility is BallVisibility.OCCLUDED
    assert worlds[-1].ball.hidden_by == RobotRef("opponent", 0)


def test_the_nearest_of_two_robots_hides_it():
    own = (Pose(0.0, 0.0, 0.0), Pose(0.16, 0.0, 0.0))
    estimator = Estimator(_config(), {1: own[0], 2: own[1]})
    worlds = _seen_then_hidden(estimator, (0.1, 0.0), own=own)
    assert worlds[-1].ball.hidden_by == RobotRef("own", 2)


def test_unseen_in_the_open_it_coasts_then_is_lost_then_found_anywhere():
    estimator = Estimator(_config(lost_after=0.5), {1: ROBOT})
    worlds = _seen_then_hidden(estimator, (0.5, 0.3), hidden=40)
    assert worlds[0].ball.visibility is BallVisibility.COASTING
    assert worlds[0].ball.hidden_by is None
    # lost once unseen for longer than 0.5 s (30 frames)
    states = [w.ball.visibility for w in worlds]
    assert states[:30] == [BallVisibility.COASTING] * 30
    assert states[31:] == [BallVisibility.LOST] * 9
    world = estimator.step(_frame(70, balls=((-0.8, -0.3),)))
    assert world.ball.seen
    assert (world.ball.x, world.ball.y, world.ball.vx, world.ball.vy) == (-0.8, -0.3, 0, 0)


def test_a_ball_a_robot_hides_stays_occluded_past_the_time_and_is_then_found_anywhere():
    estimator = Estimator(_config(lost_after=0.2), {1: ROBOT})
    worlds = _seen_then_hidden(estimator, (FRONT, 0.0), hidden=20)
    assert all(w.ball.visibility is BallVisibility.OCCLUDED for w in worlds)
    assert worlds[-1].ball.hidden_by == RobotRef("own", 1)
    # unseen for longer than lost_after: the first detection takes it, wherever it is
    world = estimator.step(_frame(50, balls=((0.6, 0.4),)))
    assert world.ball.seen and (world.ball.x, world.ball.y) == (0.6, 0.4)


def test_without_ball_robot_contact_a_hidden_ball_is_lost_after_the_time():
    estimator = Estimator(_config(lost_after=0.2, robots=False), {1: ROBOT})
    worlds = _seen_then_hidden(estimator, (FRONT, 0.0), hidden=20)
    assert worlds[5].ball.visibility is BallVisibility.OCCLUDED
    assert worlds[-1].ball.visibility is BallVisibility.LOST
    assert worlds[-1].ball.hidden_by is None


def _bounced_off_a_still_robot(robots: bool, restitution: float = 0.7):
    """A ball rolling at 1.5 m/s into a still robot's front, unseen from the frame it
    touches: the robot's model bounces it back hard, the real ball stays against the face
    (it went unseen: it cannot have left the robot's reach). The unseen frames' worlds."""
    estimator = Estimator(_config(robots=robots, robot_restitution=restitution),
                          {1: ROBOT})
    worlds, x = [], 0.4
    for k in range(60):
        x = max(FRONT, x - 1.5 * DT)
        balls = ((x, 0.0),) if x > FRONT + 0.025 else ()
        world = estimator.step(_frame(k, balls=balls))
        if not balls:
            worlds.append(world)
    return worlds


def test_a_hidden_ball_bounced_out_of_a_robots_reach_is_held_at_its_box():
    worlds = _bounced_off_a_still_robot(True)
    assert len(worlds) > 30
    reach = FRONT - 0.0005 + EstimatorConfig().ball.occlusion_margin
    for world in worlds:
        assert world.ball.visibility is BallVisibility.OCCLUDED
        assert world.ball.hidden_by == RobotRef("own", 1)
        assert abs(world.ball.y) < 1e-6
        assert FRONT - 0.0005 - 1e-6 <= world.ball.x <= reach + 1e-6
    # the reference, which knows nothing of robots, lets it roll on through the robot
    assert _bounced_off_a_still_robot(False)[-1].ball.x < -0.1


@pytest.mark.parametrize("order", [0, 1])
def test_of_two_detections_the_likeliest_is_taken_and_the_other_counted(order):
    estimator = Estimator(_config(), {1: Pose(-0.5, 0.0, 0.0)})
    for k in range(30):
        estimator.step(_frame(k, own=(Pose(-0.5, 0.0, 0.0),), balls=((0.5, 0.0),)))
    balls = [(0.5005, 0.0), (0.7, 0.2)]  # the ball, and a hand
    world = estimator.step(_frame(30, own=(Pose(-0.5, 0.0, 0.0),),
                                  balls=balls if order == 0 else balls[::-1]))
    assert world.ball.x == pytest.approx(0.5, abs=0.001)
    assert estimator.extra_ball_detections == 1


def test_of_two_detections_far_from_the_ball_neither_is_taken():
    estimator = Estimator(_config(), {1: ROBOT})
    _seen_then_hidden(estimator, (FRONT, 0.0), hidden=3)
    world = estimator.step(_frame(33, balls=((0.6, 0.4), (-0.6, 0.4))))  # two hands
    assert world.ball.visibility is BallVisibility.OCCLUDED
    assert world.ball.x == pytest.approx(FRONT, abs=0.002)
    assert estimator.extra_ball_detections == 2


@pytest.mark.parametrize("ball", [(0.5, 0.5), (FRONT, 0.0)])
def test_a_lone_detection_beyond_the_gate_is_taken(ball):
    # a kick the model did not see coming, in the open or off a robot: the only ball seen
    estimator = Estimator(_config(), {1: ROBOT})
    for k in range(30):
        estimator.step(_frame(k, balls=(ball,)))
    world = estimator.step(_frame(30, balls=((ball[0] + 0.05, ball[1]),)))
    assert world.ball.seen and world.ball.x > ball[0] + 0.01 and world.ball.vx > 0.3
    assert estimator.extra_ball_detections == 0


def _dribble(robots: bool):
    """A robot driving at 0.5 m/s with the ball at its front, the ball unseen after the
    start: the ball at the end, the robot's x, and the world states."""
    estimator = Estimator(_config(robots=robots), {1: ROBOT})
    worlds, x = [], 0.0
    for k in range(60):
        speed = 0.5 if k >= 10 else 0.0
        x += speed * DT
        pose = Pose(x, 0.0, 0.0)
        balls = ((x + FRONT, 0.0),) if k < 10 else ()
        worlds.append(estimator.step(_frame(k, own=(pose,), balls=balls),
                                     {1: Control(speed, 0.0)}))
    return worlds[-1].ball, x, worlds


def test_a_ball_held_at_a_robots_front_moves_with_it_while_hidden():
    ball, x, worlds = _dribble(True)
    assert ball.visibility is BallVisibility.OCCLUDED and ball.hidden_by == RobotRef("own", 1)
    assert ball.x - x >= 0.0375 + 0.02135 - 1e-6  # not inside the robot: pushed along
    assert ball.vx > 0.3
    assert any(w.contacts for w in worlds[10:])
    passed, _, _ = _dribble(False)  # without the contact it stays put: the robot drives over
    assert passed.x < x


@cache
def _game():
    return record_game(3, Field.named("5x5"), 600, seed=3)


def _play(config, stage_by_stage=False):
    game = _game()
    estimator = Estimator(config, game.own_start)
    if stage_by_stage:
        estimator._fused = estimator._fused_correct = estimator._fused_gating = False
    wheel_base = config.robot.wheel_base
    out = []
    for g in game.frames:
        controls = {rid: Control.from_wheels(w.left, w.right, wheel_base)
                    for rid, w in g.wheels.items()}
        world = estimator.step(g.frame, controls)
        out.append((world, estimator.own_bank.x.copy(), estimator.own_bank.P.copy(),
                    estimator.opponent_bank.x.copy(), estimator.ball_bank.x.copy(),
                    estimator.ball_bank.P.copy(), len(estimator.ball_contacts)))
    return out


def test_the_robots_numbers_do_not_depend_on_the_ball_contact():
    # a game whose robots rush the ball: the ball meets them, the robots' numbers stay
    with_contact, without = _play(_config()), _play(_config(robots=False))
    assert sum(c for *_, c in with_contact) > 0  # the ball did meet robots
    for a, b in zip(with_contact, without, strict=True):
        assert a[0].own == b[0].own and a[0].opponents == b[0].opponents
        assert np.array_equal(a[1], b[1]) and np.array_equal(a[2], b[2])
        assert np.array_equal(a[3], b[3])


def test_the_ball_is_the_same_on_the_fused_and_the_stage_by_stage_paths():
    fused, staged = _play(_config()), _play(_config(), stage_by_stage=True)
    for a, b in zip(fused, staged, strict=True):
        assert a[0] == b[0]
        assert np.array_equal(a[4], b[4]) and np.array_equal(a[5], b[5])


def test_the_filterpy_backend_tracks_the_ball_with_its_contacts_too():
    base = _config()
    reference = dataclasses.replace(base, filter=dataclasses.replace(
        base.filter, backend=Backend.FILTERPY))
    batched, slow = _play(base)[:200], _play(reference)[:200]
    for a, b in zip(batched, slow, strict=True):
        assert a[0].ball.visibility == b[0].ball.visibility
        np.testing.assert_allclose(a[4], b[4], atol=1e-6)


def _driving(estimator, vx, frames=30, ball_at=None):
    """The own robot seen driving along x at ``vx`` from the origin for ``frames`` frames,
    no ball; then a frame with the ball detected ``ball_at`` (m) ahead of its centre: that
    frame's world state."""
    for k in range(frames):
        estimator.step(_frame(k, own=(Pose(vx * k * DT, 0.0, 0.0),)))
    x = vx * frames * DT
    return estimator.step(_frame(frames, own=(Pose(x, 0.0, 0.0),), balls=((x + ball_at, 0.0),)))


def test_a_ball_first_seen_at_the_front_of_a_robot_driving_it_moves_with_it():
    # dribble-mm: the ball hidden at the front emerges mid-push; started still, its first
    # estimate was the robot's whole speed off
    world = _driving(Estimator(_config(), {1: ROBOT}), 0.5, ball_at=FRONT + 0.01)
    assert world.ball.seen
    assert world.ball.vx == pytest.approx(0.5, abs=0.02)
    assert world.ball.vy == pytest.approx(0.0, abs=0.02)


def test_a_ball_first_seen_before_a_robot_backing_off_or_without_contact_is_still():
    backing = _driving(Estimator(_config(), {1: ROBOT}), -0.5, ball_at=FRONT + 0.01)
    assert (backing.ball.vx, backing.ball.vy) == (0.0, 0.0)
    reference = _driving(Estimator(_config(robots=False), {1: ROBOT}), 0.5,
                         ball_at=FRONT + 0.01)
    assert (reference.ball.vx, reference.ball.vy) == (0.0, 0.0)
    far = _driving(Estimator(_config(), {1: ROBOT}), 0.5, ball_at=0.2)
    assert (far.ball.vx, far.ball.vy) == (0.0, 0.0)


def test_a_hidden_ball_held_on_a_robot_that_reaches_a_wall_stays_inside_the_field():
    # the 5x5 field's wall along y = -0.9; a robot facing it, its front 0.0125 m off it
    # (no room for the ball, 0.0427 across); the ball's prediction 0.02 past the wall line,
    # 0.07 from the robot's centre: beyond its reach (touching plus the margin, 0.06385
    # along -y), it is set on that reach (y -0.91385, past the wall) and then held a hair
    # inside the wall, y = -0.9 + radius, with no speed across it (uncertain by 1 cm, the
    # 6 mm short of the reach is well within the gate)
    robot = Pose(0.0, -0.85, -np.pi / 2)
    estimator = Estimator(_config(), {1: robot})
    for k in range(5):
        estimator.step(_frame(k, own=(robot,), balls=((0.5, 0.0),)))
    bank = estimator.ball_bank
    bank.set(np.array([0]), np.array([[0.0, -0.92, 0.0, -0.3]]),
             np.diag([1e-4, 1e-4, 1.0, 1.0])[None])
    assert estimator._hide_ball() == RobotRef("own", 1)
    x, y, vx, vy = bank.x[0].tolist()
    assert y == pytest.approx(-0.9 + 0.02135 + 1e-7, abs=1e-9)
    assert vy == 0.0
    assert (x, vx) == pytest.approx((0.0, 0.0), abs=1e-3)  # on the robot's line, still


def test_a_hidden_ball_keeps_its_slide_along_the_face_only_the_first_time_it_is_held():
    # a still robot at the origin; the ball's prediction 0.08 beside its +y face, moving
    # (0.3, 0.2): held on the reach (y = 0.06385) it keeps its slide along the face (0.3)
    # the first time since it was seen, and only the robot's velocity (none) the next
    estimator = Estimator(_config(), {1: ROBOT})
    for k in range(5):
        estimator.step(_frame(k, balls=((0.5, 0.0),)))
    bank = estimator.ball_bank
    P = np.diag([1e-4, 1e-4, 1.0, 1.0])[None]
    bank.set(np.array([0]), np.array([[0.0, 0.08, 0.3, 0.2]]), P)
    assert estimator._hide_ball() == RobotRef("own", 1)
    assert bank.x[0].tolist() == pytest.approx([0.0, 0.06385, 0.3, 0.0], abs=1e-3)
    estimator._ball_shadow = RobotRef("own", 1)  # as ``process`` notes it
    bank.set(np.array([0]), np.array([[0.0, 0.08, 0.3, 0.2]]), P)
    estimator._hide_ball()
    assert bank.x[0].tolist() == pytest.approx([0.0, 0.06385, 0.0, 0.0], abs=1e-3)
