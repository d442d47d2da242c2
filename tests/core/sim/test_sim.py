"""The simulated field (pymunk), its camera and its scenarios."""

import itertools
import math

import numpy as np
import pytest

from mi20.collision.sat import penetration
from mi20.field import Field
from mi20.geometry import Box, Pose
from mi20.sim.camera import Camera, CameraConfig
from mi20.sim.physics import SimConfig, SimField, SimRobotConfig, Team
from mi20.sim.recording import record
from mi20.sim.scenarios import SCENARIOS

FIELD = Field.named("5x5")


def _speed(sim, robot_id=1):
    truth = next(r for r in sim.robots() if r.id == robot_id)
    return truth, math.hypot(truth.velocity.vx, truth.velocity.vy)


def test_a_commanded_speed_is_reached_with_the_motor_time_constant():
    robot = SimRobotConfig()
    sim = SimField(FIELD, {1: Pose(0, 0, 0.7)})
    sim.command(Team.OWN, 1, 0.3, 0.3)  # gentle: the tyres do not slip
    sim.advance(robot.motor_time_constant)
    _, speed = _speed(sim)
    assert speed == pytest.approx(0.3 * (1 - math.exp(-1)), rel=0.05)
    sim.advance(5 * robot.motor_time_constant)
    truth, speed = _speed(sim)
    assert speed == pytest.approx(0.3, rel=0.02)
    # along its heading
    assert math.atan2(truth.velocity.vy, truth.velocity.vx) == pytest.approx(0.7, abs=1e-3)


def test_top_speed_and_turning():
    sim = SimField(FIELD, {1: Pose(-0.8, 0, 0)})
    sim.command(Team.OWN, 1, 5.0, 5.0)  # beyond the top speed
    sim.advance(0.6)
    _, speed = _speed(sim)
    assert speed == pytest.approx(SimRobotConfig().top_speed, rel=0.02)
    sim = SimField(FIELD, {1: Pose(0, 0, 0)})
    sim.command(Team.OWN, 1, -0.2, 0.2)  # turn on the spot
    sim.advance(0.5)
    truth, speed = _speed(sim)
    assert truth.velocity.omega == pytest.approx(0.4 / SimRobotConfig().wheel_base, rel=0.05)
    assert speed < 0.01


def test_a_shoved_robot_slides_but_the_tyres_brake_it():
    sim = SimField(FIELD, {1: Pose(0, 0, 0)})
    sim._robots[(Team.OWN, 1)].body.velocity = (0.0, 1.0)  # a sideways shove
    sim.advance(1 / 60)
    truth, _ = _speed(sim)
    assert 0.0 < truth.velocity.vy < 1.0
    sim.advance(0.5)
    truth, speed = _speed(sim)
    assert speed < 1e-3


def test_robots_pushed_together_never_overlap():
    box = Box()
    sim = SimField(FIELD, {1: Pose(-0.3, 0, 0), 2: Pose(0.3, 0.02, math.pi)},
                   {1: Pose(0.0, -0.3, math.pi / 2)})
    sim.command(Team.OWN, 1, 2.0, 2.0)
    sim.command(Team.OWN, 2, 2.0, 2.0)
    sim.command(Team.OPPONENT, 1, 2.0, 2.0)
    worst, met = 0.0, False
    for _ in range(120):
        sim.advance(1 / 120)
        met |= bool(sim.contacts())
        robots = sim.robots()
        for i, a in enumerate(robots):
            for b in robots[i + 1:]:
                hit = penetration(box, a.pose, box, b.pose)
                worst = max(worst, hit.depth if hit else 0.0)
    assert met
    assert worst < 0.001  # pymunk's contact slop plus what one step of a 4 m/s closing adds


def test_walls_keep_robots_and_ball_in():
    # both beside the goal, driven into the end wall
    sim = SimField(FIELD, {1: Pose(0.9, -0.5, 0)}, ball=(0.9, 0.5))
    sim.command(Team.OWN, 1, 2.0, 2.0)
    sim.kick_ball(5.0, 0.0)
    for _ in range(60):
        sim.advance(1 / 60)
        robot = sim.robots()[0].pose
        ball = sim.ball()
        assert robot.x <= 1.1 - 0.0375 + 0.002
        assert ball.x <= 1.1 - SimConfig().ball.radius + 0.002


def test_the_ball_rolls_into_the_goal_and_a_robot_drives_in_after_it():
    sim = SimField(FIELD, {1: Pose(0.8, 0.0, 0)}, ball=(0.9, 0.05))
    sim.command(Team.OWN, 1, 1.0, 1.0)
    sim.kick_ball(2.0, 0.0)
    sim.advance(1.5)
    ball, robot = sim.ball(), sim.robots()[0].pose
    assert 1.1 < ball.x <= 1.25 - SimConfig().ball.radius + 0.002  # in, held by the back
    assert 1.1 < robot.x <= 1.25 - 0.0375 + 0.002
    assert FIELD.contains(ball.x, ball.y) and FIELD.contains(robot.x, robot.y)


def test_a_robot_along_a_corner_wall_slides_along_it():
    # heading into the bottom-right corner at 45 degrees to both walls: the corner's cut
    # wall stops it face to face, where the rectangle's corner would have held it 5 cm deeper
    sim = SimField(FIELD, {1: Pose(0.9, -0.7, -math.pi / 4)})
    sim.command(Team.OWN, 1, 1.0, 1.0)
    sim.advance(1.0)
    robot = sim.robots()[0].pose
    corner_wall = next(w for w in FIELD.walls if w.inward[0] < 0 and w.inward[1] > 0)
    assert corner_wall.clearance(robot.x, robot.y) == pytest.approx(0.0375, abs=0.002)


def test_the_ball_rolls_to_a_stop():
    sim = SimField(FIELD, {}, ball=(0, 0))
    sim.kick_ball(0.4, 0.0)
    sim.advance(0.5)
    assert sim.ball().vx == pytest.approx(0.4 - 0.5 * SimConfig().ball.rolling_deceleration,
                                          abs=0.02)
    sim.advance(2.0)
    assert abs(sim.ball().vx) < 1e-3


def test_camera_noise_has_the_configured_sigma():
    config = CameraConfig(position_noise=0.002, heading_noise=0.03)
    camera = Camera(config, np.random.default_rng(3))
    sim = SimField(FIELD, {k: Pose(-0.8 + 0.2 * k, 0.1 * k, 0.1 * k) for k in range(1, 8)})
    truth = {r.id: r.pose for r in sim.robots()}
    dx, dth = [], []
    for _ in range(400):
        frame = camera.capture(sim)
        for rid, seen in zip(frame.own_ids, frame.frame.own, strict=True):
            dx += [seen.x - truth[rid].x, seen.y - truth[rid].y]
            dth.append(math.remainder(seen.theta - truth[rid].theta, math.tau))
    # 5600 samples: the sample sigma is within a few percent of the true one
    assert np.std(dx) == pytest.approx(0.002, rel=0.05)
    assert np.std(dth) == pytest.approx(0.03, rel=0.06)
    assert abs(np.mean(dx)) < 1e-4


def test_camera_reports_anonymously_shuffled_and_can_drop_and_miss():
    sim = SimField(FIELD, {k: Pose(0.2 * k - 0.5, 0, 0) for k in range(1, 6)})
    camera = Camera(CameraConfig(drop_rate=0.3, miss_rate=0.2), np.random.default_rng(1))
    frames = [camera.capture(sim) for _ in range(300)]
    kept = [f for f in frames if f is not None]
    assert 0.6 < len(kept) / 300 < 0.8
    assert len({f.own_ids for f in kept}) > 10  # the order changes from frame to frame
    seen = sum(len(f.frame.own) for f in kept) / (5 * len(kept))
    assert seen == pytest.approx(0.8, abs=0.05)


def test_a_recording_is_deterministic_for_a_seed():
    a, b = record(SCENARIOS["center-5x5"], 4), record(SCENARIOS["center-5x5"], 4)
    assert [f.camera.frame for f in a.frames] == [f.camera.frame for f in b.frames]
    c = record(SCENARIOS["center-5x5"], 5)
    assert a.own_start != c.own_start


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_every_scenario_makes_robots_collide_inside_the_field(name):
    # a ball scenario's robots meet the ball (pymunk's contacts), the others each other
    scenario = SCENARIOS[name]
    recording = record(scenario, 0)
    if scenario.has_ball:  # or a kicker fires, the ball at its front
        assert any(robots for _, robots in recording.ball_touches) or recording.kicks
    else:
        assert any(f.contacts for f in recording.frames)
    field = scenario.field
    for f in recording.frames:
        for robot in f.camera.robots:
            assert field.contains(robot.pose.x, robot.pose.y)
    rate = recording.world.camera.rate
    stamps = [f.camera.frame.timestamp for f in recording.frames]
    assert all(b - a == pytest.approx(1 / rate) or b - a > 1 / rate
               for a, b in itertools.pairwise(stamps))


def test_physics_rate_must_be_at_least_500():
    with pytest.raises(ValueError, match="500"):
        SimConfig(physics_rate=300.0)


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_no_two_robots_start_on_top_of_each_other(name):
    # boxes of 8.5 x 9 cm (a robot with wheels proud of its sides, and 5 mm) never overlap
    probe = Box(0.0425, 0.045)
    for seed in range(30):
        starts = [p.start for p in SCENARIOS[name].setup(seed).plans.values()]
        for k, a in enumerate(starts):
            for b in starts[k + 1:]:
                assert penetration(probe, a, probe, b) is None
