"""Worlds that are not the estimator's model: the draws, and the simulated field obeying them."""

import math

import numpy as np
import pytest

from mi20.estimator.settings import EstimatorConfig
from mi20.field import Field
from mi20.geometry import Pose
from mi20.sim.physics import SimField, SimRobotConfig, Team
from mi20.sim.recording import record
from mi20.sim.scenarios import SCENARIOS, SUITES
from mi20.sim.worlds import MISMATCHED, WIDE_BODY, Span, WorldRanges

FIELD = Field.named("5x5")
KEYS = [(Team.OWN, 1), (Team.OWN, 2), (Team.OPPONENT, 1)]


def test_a_fixed_span_draws_its_value_and_a_range_stays_in_it():
    rng = np.random.default_rng(0)
    assert Span(0.5).draw(rng) == 0.5
    draws = [Span(0.3, 1.0).draw(rng) for _ in range(200)]
    assert min(draws) >= 0.3 and max(draws) <= 1.0 and max(draws) - min(draws) > 0.5
    with pytest.raises(ValueError, match="below its start"):
        Span(1.0, 0.5)


def test_the_matched_world_is_the_estimators_model():
    world = WorldRanges().draw(np.random.default_rng(1), KEYS)
    model = EstimatorConfig()
    for cfg in world.robots.values():
        assert cfg.mass == model.robot.mass
        assert cfg.motor_time_constant == model.drive.motor_time_constant
        assert cfg.tyre_friction * 9.81 == pytest.approx(model.drive.max_acceleration, rel=1e-3)
        assert (cfg.length, cfg.width) == (0.075, 0.075) and cfg.command_delay == 0.0
    assert world.camera.rate == 30.0 and world.camera.drop_rate == 0.0


def test_a_mismatched_world_draws_each_robot_and_the_camera_from_wide_ranges():
    worlds = [MISMATCHED.draw(np.random.default_rng(seed), KEYS) for seed in range(40)]
    masses = {cfg.mass for w in worlds for cfg in w.robots.values()}
    assert len(masses) == 40 * len(KEYS)  # every robot its own
    assert min(masses) >= 0.4 and max(masses) <= 0.65
    floors = [w.robots[KEYS[0]].tyre_friction for w in worlds]
    assert min(floors) < 0.45 and max(floors) > 0.85  # slippery to grippy
    assert {w.robots[KEYS[0]].width for w in worlds} == {0.075, WIDE_BODY}
    rates = [w.camera.rate for w in worlds]
    assert min(rates) < 26 and max(rates) > 54
    assert max(w.camera.drop_rate for w in worlds) <= 0.3
    assert max(w.camera.position_noise for w in worlds) <= 0.003
    assert max(w.robots[KEYS[0]].command_delay for w in worlds) <= 0.06


def test_what_a_scenario_pins_stays_pinned_in_its_mismatched_variant():
    slippery, mismatched = SCENARIOS["slippery"], SCENARIOS["slippery-mm"]
    assert slippery.world.tyre_friction == Span(0.3)
    assert mismatched.world.tyre_friction == Span(0.3)  # still slippery
    assert mismatched.world.mass == MISMATCHED.mass  # the rest widened
    # the light and heavy robots' masses are pinned by the setup, in both variants
    for name in ("heavy-light", "heavy-light-mm"):
        world = record(SCENARIOS[name], 3).world
        assert sorted({cfg.mass for cfg in world.robots.values()}) == [0.3, 0.8]


def test_a_run_is_determined_by_its_seed_and_its_variant():
    a, b = record(SCENARIOS["center-5x5-mm"], 4), record(SCENARIOS["center-5x5-mm"], 4)
    assert a.world == b.world
    assert [f.camera.frame for f in a.frames] == [f.camera.frame for f in b.frames]
    matched = record(SCENARIOS["center-5x5"], 4)
    assert matched.own_start == a.own_start  # both variants set the same run up ...
    assert matched.world != a.world  # ... in different worlds


def test_the_draw_goes_into_the_results_as_it_was_made():
    world = record(SCENARIOS["two-push-one-mm"], 2).world
    data = world.as_dict()
    assert data["camera"]["rate"] == pytest.approx(world.camera.rate, abs=1e-6)
    assert [(r["team"], r["id"]) for r in data["robots"]] == [("own", 1), ("own", 2),
                                                                ("own", 3)]
    assert data["robots"][0]["mass"] == pytest.approx(world.robots[(Team.OWN, 1)].mass,
                                                      abs=1e-6)


def test_a_heavy_robot_pushes_a_light_one_back():
    configs = {(Team.OWN, 1): SimRobotConfig(mass=0.8), (Team.OWN, 2): SimRobotConfig(mass=0.3)}
    sim = SimField(FIELD, {1: Pose(-0.2, 0.3, 0.0), 2: Pose(0.2, 0.3, math.pi)}, robots=configs)
    sim.command(Team.OWN, 1, 1.5, 1.5)
    sim.command(Team.OWN, 2, 1.5, 1.5)
    sim.advance(1.0)
    heavy, light = sim.robots()
    assert heavy.pose.x > 0.05  # the heavier robot's tyres win: it drives the light one back
    assert light.pose.x - heavy.pose.x == pytest.approx(0.075, abs=0.003)


def test_a_robots_wheels_act_on_a_command_after_its_delay():
    late = {(Team.OWN, 1): SimRobotConfig(command_delay=0.05)}
    sim = SimField(FIELD, {1: Pose(0.0, 0.0, 0.0), 2: Pose(0.0, 0.5, 0.0)}, robots=late)
    for rid in (1, 2):
        sim.command(Team.OWN, rid, 1.0, 1.0)
    sim.advance(0.04)
    delayed, prompt = sim.robots()
    assert delayed.pose.x == pytest.approx(0.0, abs=1e-6)  # not yet
    assert prompt.pose.x > 0.005
    sim.advance(0.1)
    assert sim.robots()[0].pose.x > 0.005


def test_wheels_proud_of_the_sides_make_a_wider_body():
    # driving into the bottom wall at an angle, each ends up held against it on a corner:
    # its centre half the box's extent across the wall off it, hl |sin(theta)| + hw cos(theta),
    # with hw 3.75 cm for the square robot and half of 8 cm for the one with proud wheels
    wide = {(Team.OWN, 2): SimRobotConfig(width=WIDE_BODY)}
    sim = SimField(FIELD, {1: Pose(-0.5, -0.8, -0.25), 2: Pose(0.2, -0.8, -0.25)}, robots=wide)
    for rid in (1, 2):
        sim.command(Team.OWN, rid, 0.5, 0.5)
    sim.advance(1.0)
    narrow, broad = sim.robots()
    for robot, half_width in ((narrow, 0.0375), (broad, WIDE_BODY / 2)):
        theta = robot.pose.theta
        assert -0.25 < theta < -0.1  # still turned into the wall
        extent = 0.0375 * abs(math.sin(theta)) + half_width * math.cos(theta)
        assert robot.pose.y + 0.9 == pytest.approx(extent, abs=0.001)
    assert broad.pose.y - narrow.pose.y > 0.001


def test_the_suites():
    assert SUITES["paper"] == ("center-5x5", "bottom-5x5", "side-7x7")
    assert set(SUITES["mismatch"]) == {f"{name}-mm" for name in (
        "center-5x5", "bottom-5x5", "side-7x7", "scrum-5x5", "two-push-one", "line-of-three",
        "pinned", "spin-contact", "slippery", "heavy-light", "into-goal", "line-of-four")}
    assert SUITES["ball"] == tuple(x for name in (
        "shot-at-robot", "robot-hits-ball", "dribble", "pinch", "occluded", "crowd", "kick")
        for x in (name, f"{name}-mm"))
    assert set(SUITES["all"]) == set(SUITES["paper"]) | set(SUITES["hard"]) | set(
        SUITES["mismatch"]) | set(SUITES["ball"])
    assert all(SCENARIOS[name].hard for name in SUITES["mismatch"])
    assert all(SCENARIOS[name].has_ball and not SCENARIOS[name].hard
               for name in SUITES["ball"])
