"""The ball scenarios' simulated field: the ball's bounce set per pair, the camera's view of
the ball, the ball's draws, and kicks fired at a robot's front with their truth."""

import math

import numpy as np
import pytest

from mi20.field import Field
from mi20.geometry import Pose
from mi20.sim.camera import Camera, CameraConfig
from mi20.sim.physics import SimBallConfig, SimConfig, SimField, Team
from mi20.sim.recording import record
from mi20.sim.scenarios import SCENARIOS, SUITES
from mi20.sim.worlds import MISMATCHED_BALL, BallRanges, Span, WorldRanges

FIELD = Field.named("5x5")


def _bounce_off_wall(restitution):
    """The ball's speed just after it bounces off the bottom wall, kicked at it at 2 m/s."""
    sim = SimField(FIELD, {1: Pose(0.5, 0.5, 0.0)}, ball=(0.0, 0.0),
                   config=SimConfig(ball=SimBallConfig(wall_restitution=restitution)))
    sim.kick_ball(0.0, -2.0)
    while sim.ball().vy < 0:
        sim.advance(sim.step_length)
    return sim.ball().vy


@pytest.mark.parametrize("restitution", [0.4, 0.8])
def test_the_ball_bounces_off_a_wall_as_drawn(restitution):
    # it meets the wall 0.9 - 0.02135 m on, having slowed at 0.4 m/s^2: sqrt(4 - 0.8 d)
    arriving = math.sqrt(4.0 - 2 * 0.4 * (FIELD.width / 2 - 0.02135))
    assert _bounce_off_wall(restitution) == pytest.approx(restitution * arriving, abs=0.02)


def test_the_ball_bounces_off_a_robot_as_drawn_and_the_contact_is_noted():
    speeds = {}
    for restitution in (0.0, 0.7):
        sim = SimField(FIELD, {1: Pose(0.3, 0.0, 0.0)}, ball=(0.0, 0.0),
                       config=SimConfig(ball=SimBallConfig(robot_restitution=restitution)))
        sim.kick_ball(1.0, 0.0)
        sim.advance(0.3)
        speeds[restitution] = sim.ball().vx
        assert sim.ball_contacts() == {(Team.OWN, 1)}
        assert sim.ball_contacts() == set()  # each call: the touches since the last
    # dead: it moves on with the robot it hit (0.046 kg into 0.5 kg); bouncy: it comes back
    assert 0.0 <= speeds[0.0] < 0.1
    assert speeds[0.7] < -0.3


def test_a_robot_is_noted_at_the_speed_it_met_the_ball_not_the_one_it_was_left_with():
    """A robot at 1 m/s into a ball against the wall: stopped dead by the contact, it
    drove into the ball at 1 m/s (a push kick's truth reads this, pinch-mm seed 34)."""
    y_ball = -FIELD.width / 2 + 0.02135
    sim = SimField(FIELD, {1: Pose(0.0, y_ball + 0.25, -math.pi / 2)}, ball=(0.0, y_ball))
    for _ in range(60):
        sim.command(Team.OWN, 1, 1.0, 1.0)
        sim.advance(1 / 60)
        approaches = sim.ball_approaches()
        if approaches:
            break
    assert approaches[(Team.OWN, 1)] == pytest.approx(1.0, abs=0.02)
    assert abs(sim.robots()[0].velocity.vy) < 0.1  # what the period's end shows
    assert sim.ball_approaches() == {}  # each call: the touches since the last


def test_without_pairs_set_the_bounce_is_pymunks_product_as_before():
    sim = SimField(FIELD, {1: Pose(0.3, 0.0, 0.0)}, ball=(0.0, 0.0))
    sim.kick_ball(1.0, 0.0)
    sim.advance(0.3)
    assert 0.0 <= sim.ball().vx < 0.1  # the robots' elasticity is 0: the product is 0


def test_the_camera_loses_the_ball_near_a_robot_and_its_noise_is_its_own():
    sim = SimField(FIELD, {1: Pose(0.0, 0.0, 0.0)}, ball=(0.065, 0.0))
    near = Camera(CameraConfig(ball_hidden_within=0.07), np.random.default_rng(0))
    assert near.capture(sim).frame.balls == ()
    far = Camera(CameraConfig(ball_hidden_within=0.06), np.random.default_rng(0))
    assert len(far.capture(sim).frame.balls) == 1
    # the ball's noise scales the same draws: None is the robots' noise, draw for draw
    frames = [Camera(CameraConfig(ball_noise=noise), np.random.default_rng(3)).capture(sim)
              for noise in (None, 0.0015, 0.0)]
    assert frames[0].frame == frames[1].frame
    assert frames[2].frame.balls[0].x == 0.065 and frames[2].frame.own == frames[0].frame.own


def test_a_ball_scenarios_worlds_draw_the_ball():
    keys = [(Team.OWN, 1)]
    world = WorldRanges(ball=BallRanges()).draw(np.random.default_rng(0), keys)
    assert world.ball == SimBallConfig(robot_restitution=0.35, robot_friction=0.2,
                                       wall_restitution=0.6)
    assert (world.camera.ball_noise, world.camera.ball_hidden_within) == (0.0015, 0.0)
    assert "ball" in world.as_dict()
    assert "ball" not in WorldRanges().draw(np.random.default_rng(0), keys).as_dict()
    wide = WorldRanges(ball=BallRanges(hidden_within=Span(0.07))).mismatched()
    assert wide.ball.hidden_within == Span(0.07)  # what the scenario pins stays
    assert wide.ball.robot_restitution == MISMATCHED_BALL.robot_restitution
    assert wide.drop_rate == Span(0.0, 0.2)
    for seed in range(20):
        drawn = wide.draw(np.random.default_rng(seed), keys)
        assert 0.1 <= drawn.ball.rolling_deceleration <= 0.8
        assert 0.0 <= drawn.ball.robot_restitution <= 0.7
        assert 0.4 <= drawn.ball.wall_restitution <= 0.8
        assert 0.0 <= drawn.camera.ball_noise <= 0.003 and drawn.camera.drop_rate <= 0.2


def test_the_robot_scenarios_keep_their_ball_and_camera():
    for name in SUITES["mismatch"]:
        world = SCENARIOS[name].world
        assert world.ball is None and world.drop_rate == Span(0.0, 0.3)


def test_a_kick_leaves_the_kickers_front_along_its_heading_and_is_recorded():
    for seed in range(5):
        recording = record(SCENARIOS["kick"], seed)
        [kick] = recording.kicks
        assert kick.kind == "kicker" and 1.0 <= math.hypot(kick.vx, kick.vy) <= 3.0
        after = next(f for f in recording.frames if f.camera.frame.timestamp > kick.t + 0.05)
        robot = next(r for r in after.camera.robots if (r.team, r.id) == kick.robot)
        ball = after.camera.ball
        heading = math.atan2(ball.y - robot.pose.y, ball.x - robot.pose.x)
        assert abs(math.remainder(heading - robot.pose.theta, math.tau)) < 0.2


def test_a_robot_at_full_speed_into_the_ball_is_a_push_kick():
    kinds = [k.kind for seed in range(5) for k in record(SCENARIOS["robot-hits-ball"],
                                                          seed).kicks]
    assert kinds and set(kinds) == {"push"}


def test_two_robots_driving_into_the_ball_from_either_side_are_push_kicks():
    # pinch-mm seed 34: both meet it at about 0.75 m/s; by the period's end the squeeze has
    # stopped them, and the ball shoots out sideways at 1.2 m/s
    kicks = record(SCENARIOS["pinch-mm"], 34).kicks
    assert {k.robot for k in kicks} == {(Team.OWN, 1), (Team.OWN, 2)}
    assert {k.kind for k in kicks} == {"push"}
