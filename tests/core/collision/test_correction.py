"""Pre-collision correction and response for whole frames: by hand and as invariants."""

import math

import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from mi20.collision._kernels import SEPARATED  # what counts as apart: a micrometre
from mi20.collision.correction import CollisionConfig, CollisionMode, MovingBody, correct
from mi20.collision.first_contact import first_contact
from mi20.collision.sat import penetration
from mi20.field import Field
from mi20.geometry import Box, Pose, Velocity

CUBE = Box()
DT = 1 / 30
FIELD = Field.named("5x5")
WALLS = FIELD.walls

#: Every test runs with both solvers: the bounded islands and the event-ordered reference.
pytestmark = pytest.mark.parametrize("solver", ["islands", "events"])


def _body(last, pred, mass=0.5):
    last, pred = Pose(*last), Pose(*pred)
    v = Velocity((pred.x - last.x) / DT, (pred.y - last.y) / DT, (pred.theta - last.theta) / DT)
    return MovingBody(CUBE, mass, last, pred, v)


def _settings(mode="full", solver="islands", **kw):
    return CollisionConfig(mode=CollisionMode(mode), solver=solver, **kw)


def _head_on():
    return [_body((-0.1, 0, 0), (0, 0, 0)), _body((0.1, 0, math.pi), (0, 0, math.pi))]


def _max_overlap(bodies, result):
    worst = 0.0
    poses = [b.pose for b in result.bodies]
    for i in range(len(poses)):
        for j in range(i + 1, len(poses)):
            hit = penetration(bodies[i].box, poses[i], bodies[j].box, poses[j])
            worst = max(worst, hit.depth if hit else 0.0)
    return worst


def test_head_on_inelastic_stops_both_where_they_touch(solver):
    result = correct(_head_on(), DT, _settings(solver=solver, restitution=0.0), WALLS)
    a, b = result.bodies
    assert (a.pose.x, b.pose.x) == pytest.approx((-0.0375, 0.0375))
    assert a.velocity.vx == pytest.approx(0.0, abs=1e-12)
    assert b.velocity.vx == pytest.approx(0.0, abs=1e-12)
    assert a.collided and b.collided
    [contact] = result.contacts
    assert contact.t == pytest.approx(0.625)
    assert contact.point == pytest.approx((0.0, 0.0), abs=1e-9)


def test_head_on_elastic_bounces_back_for_the_rest_of_the_frame(solver):
    result = correct(_head_on(), DT, _settings(solver=solver, restitution=1.0), WALLS)
    a, b = result.bodies
    # 3 m/s each, exchanged at t* = 0.625, then 0.375 of a frame backwards
    assert a.velocity.vx == pytest.approx(-3.0)
    assert a.pose.x == pytest.approx(-0.0375 - 0.375 * 0.1)
    assert b.pose.x == pytest.approx(0.0375 + 0.375 * 0.1)


def test_no_physics_stays_at_the_pre_collision_point_with_the_velocity_that_implies(solver):
    bodies = _head_on()
    a, b = correct(bodies, DT, _settings("no-physics", solver=solver), WALLS).bodies
    assert (a.pose.x, b.pose.x) == pytest.approx((-0.0375, 0.0375))
    # from -0.1 to -0.0375 in one frame: 1.875 m/s, not the predicted 3 m/s
    assert a.velocity.vx == pytest.approx(0.0625 / DT)
    assert b.velocity.vx == pytest.approx(-0.0625 / DT)


def test_off_changes_nothing(solver):
    bodies = _head_on()
    result = correct(bodies, DT, _settings("off", solver=solver), WALLS)
    assert [b.pose for b in result.bodies] == [b.pred for b in bodies]
    assert not any(b.collided for b in result.bodies)


def test_robots_that_do_not_meet_are_untouched(solver):
    bodies = [_body((-0.5, 0, 0), (-0.4, 0, 0)), _body((0.5, 0, 0), (0.4, 0, 0))]
    result = correct(bodies, DT, _settings(solver=solver), WALLS)
    assert [b.pose for b in result.bodies] == [b.pred for b in bodies]
    assert result.contacts == ()


def test_already_overlapping_robots_separate_in_inverse_proportion_to_mass(solver):
    heavy = _body((0, 0, 0), (0, 0, 0), mass=1.5)
    light = _body((0.065, 0, 0), (0.065, 0, 0), mass=0.5)
    a, b = correct([heavy, light], DT, _settings(solver=solver), WALLS).bodies
    # 1 cm overlap: the heavy robot moves a quarter of it, the light one three quarters
    assert a.pose.x == pytest.approx(-0.0025)
    assert b.pose.x == pytest.approx(0.0725)


def test_a_push_into_a_row_of_robots_moves_them_all_and_overlaps_none(solver):
    # A at 6.6 m/s drives into B, which touches C; perfectly inelastic: momentum is shared
    bodies = [_body((-0.2, 0, 0), (0.02, 0, 0)), _body((0.075, 0, 0), (0.075, 0, 0)),
              _body((0.150, 0, 0), (0.150, 0, 0))]
    result = correct(bodies, DT, _settings(solver=solver, restitution=0.0), WALLS)
    assert _max_overlap(bodies, result) <= SEPARATED
    momentum = sum(0.5 * b.velocity.vx for b in result.bodies)
    assert momentum == pytest.approx(0.5 * 6.6, rel=1e-6)
    assert all(b.collided for b in result.bodies)
    assert result.bodies[2].pose.x > 0.150  # the push reached the far robot


def test_wall_stops_a_robot_at_the_wall(solver):
    robot = _body((1.0, 0.5, 0.0), (1.1, 0.5, 0.0))  # beside the goal, into the end wall
    [r] = correct([robot], DT, _settings(solver=solver, wall_restitution=0.0), WALLS).bodies
    assert r.pose.x == pytest.approx(1.1 - 0.0375)
    assert r.velocity.vx == pytest.approx(0.0, abs=1e-12)


def test_wall_bounces_with_its_restitution(solver):
    robot = _body((0.0, -0.8, math.pi / 2), (0.0, -0.9, math.pi / 2))  # 3 m/s down
    [r] = correct([robot], DT, _settings(solver=solver, wall_restitution=0.5), WALLS).bodies
    wall_y = -0.9 + 0.0375
    t_star = (-0.8 - wall_y) / 0.1
    assert r.velocity.vy == pytest.approx(1.5)
    assert r.pose.y == pytest.approx(wall_y + (1 - t_star) * DT * 1.5)


def test_a_robot_driven_deep_into_the_goal_is_left_there(solver):
    # the goal mouth is 0.4 m wide and 0.15 m deep behind x = 1.1: a robot driving in is no
    # collision, and none pulls it back into the field
    robot = _body((1.12, 0.05, 0.0), (1.19, 0.05, 0.0))
    [r] = correct([robot], DT, _settings(solver=solver), WALLS).bodies
    assert (r.pose.x, r.pose.y) == pytest.approx((1.19, 0.05))
    assert not r.collided


def test_a_robot_in_the_goal_stops_at_its_back_wall(solver):
    robot = _body((1.15, 0.0, 0.0), (1.25, 0.0, 0.0))
    [r] = correct([robot], DT, _settings(solver=solver, wall_restitution=0.0), WALLS).bodies
    assert r.pose.x == pytest.approx(1.1 + 0.15 - 0.0375)
    assert r.collided


def test_a_robot_entering_the_goal_beside_the_post_hits_the_post(solver):
    # its upper half would pass the post at (1.1, 0.2): its face meets the post's corner
    robot = _body((1.0, 0.21, 0.0), (1.1, 0.21, 0.0))
    [r] = correct([robot], DT, _settings(solver=solver, wall_restitution=0.0), WALLS).bodies
    assert r.collided
    # its upper half meets the end wall face to face, its lower half goes on into the goal:
    # held at the wall and turned by the push off its centre
    assert r.pose.x < 1.1 - 0.0375 + 1e-9
    assert r.pose.theta > 0.1
    deepest = max((hit.depth for w in WALLS if (hit := penetration(CUBE, r.pose, w.box, w.pose))),
                  default=0.0)
    assert deepest <= SEPARATED


def test_a_robot_along_a_corner_wall_is_not_pulled_off_it(solver):
    # driving along the 45-degree wall of the bottom-right corner, touching it: the wall
    # only stops motion into it, and a robot sliding along it keeps its path
    theta = math.pi / 4
    reach = CUBE.projection_radius(theta, -math.sqrt(0.5), math.sqrt(0.5))
    # the corner wall runs from (1.03, -0.9) to (1.1, -0.83); its inward normal (-1, 1)/sqrt2
    middle = (1.065, -0.865)
    centre = (middle[0] - reach * math.sqrt(0.5), middle[1] + reach * math.sqrt(0.5))
    # 7 mm along the 9.9 cm wall, each way: its corners stay clear of the end walls
    start = (centre[0] - 0.005, centre[1] - 0.005, theta)
    end = (centre[0] + 0.005, centre[1] + 0.005, theta)
    [r] = correct([_body(start, end)], DT, _settings(solver=solver), WALLS).bodies
    assert (r.pose.x, r.pose.y) == pytest.approx(end[:2], abs=1e-9)


def test_a_robot_on_the_wall_by_rounding_is_not_through_it(solver):
    wall = next(w for w in WALLS if w.inward == (-1.0, 0.0) and w.start[1] > 0)  # x <= 1.1
    reach = CUBE.projection_radius(0.3, *wall.inward)
    on_wall = Pose(1.1 - reach + 1e-15, 0.5, 0.3)  # what pushing it back leaves
    hit = first_contact(CUBE, on_wall, on_wall, wall.box, wall.pose, wall.pose, skin=1e-10)
    assert hit is None  # touching and not moving: nothing to do, no endless "through"
    within = Pose(1.1 - reach + 0.5 * SEPARATED, 0.5, 0.3)  # what a separation leaves
    assert first_contact(CUBE, within, within, wall.box, wall.pose, wall.pose, skin=1e-10) is None
    deeper = Pose(1.1 - reach + 1e-5, 0.5, 0.3)
    assert first_contact(CUBE, deeper, deeper, wall.box, wall.pose, wall.pose,
                         skin=1e-10).axis is None  # overlapping: separated instead


def test_a_robot_just_pushed_back_from_a_wall_does_not_use_up_the_frame(solver):
    # 1 um into the right wall, while a second robot drives into a third
    bodies = [_body((1.1 - 0.0375 + 1e-6, 0.5, 0.0), (1.1 - 0.0375 + 1e-6, 0.5, 0.0)),
              _body((-0.2, 0.0, 0.0), (0.0, 0.0, 0.0)), _body((0.05, 0.0, 0.0), (0.05, 0.0, 0.0))]
    result = correct(bodies, DT, _settings(solver=solver, restitution=0.0), WALLS)
    assert result.bodies[1].velocity.vx == pytest.approx(3.0, rel=1e-6)  # shared 6 m/s
    assert [c for c in result.contacts if c.b is not None]
    assert len(result.contacts) < 5


def test_slow_resting_overlap_is_still_separated(solver):
    # touching and closing by 50 um: too slow for a contact, the last pass separates them
    bodies = [_body((0.0, 0.0, 0.0), (0.00005, 0.0, 0.0)), _body((0.075, 0.0, 0.0),
                                                                   (0.075, 0.0, 0.0))]
    result = correct(bodies, DT, _settings(solver=solver), WALLS)
    assert _max_overlap(bodies, result) <= SEPARATED


def test_a_robot_outside_the_field_is_put_back(solver):
    robot = _body((1.12, 0.5, 0.0), (1.12, 0.5, 0.0))
    [r] = correct([robot], DT, _settings(solver=solver), WALLS).bodies
    assert r.pose.x == pytest.approx(1.1 - 0.0375)
    assert r.collided


def test_walls_can_be_switched_off(solver):
    robot = _body((1.12, 0.5, 0.0), (1.12, 0.5, 0.0))
    [r] = correct([robot], DT, _settings(solver=solver, walls=False), WALLS).bodies
    assert r.pose.x == 1.12 and not r.collided


coordinate = st.floats(-0.15, 0.15)
angle = st.floats(-math.pi, math.pi)
pose = st.tuples(coordinate, coordinate, angle)
step = st.tuples(st.floats(-0.15, 0.15), st.floats(-0.15, 0.15), st.floats(-0.3, 0.3))


@st.composite
def frames(draw, min_size=2, max_size=4, turning=True):
    n = draw(st.integers(min_size, max_size))
    bodies = []
    for _ in range(n):
        last = draw(pose)
        dx, dy, dth = draw(step)
        if not turning:
            dth = 0.0
        mass = draw(st.sampled_from([0.5, 0.5, 1.0, math.inf]))
        bodies.append(_body(last, (last[0] + dx, last[1] + dy, last[2] + dth), mass))
    return bodies


@given(frames(), st.sampled_from(["full", "no-physics"]), st.floats(0.0, 1.0))
def test_no_pair_overlaps_after_correction(solver, bodies, mode, e):
    assume(sum(math.isinf(b.mass) for b in bodies) <= 1)
    result = correct(bodies, DT, _settings(mode, solver=solver, restitution=e), WALLS)
    assert result.budget_hit or _max_overlap(bodies, result) <= SEPARATED


def _separate_at_start(bodies):
    return all(
        penetration(a.box, a.last, b.box, b.last) is None
        for k, a in enumerate(bodies) for b in bodies[k + 1:]
    )


@given(frames(turning=False))
def test_pre_collision_step_never_moves_a_robot_past_its_prediction(solver, bodies):
    assume(_separate_at_start(bodies))
    result = correct(bodies, DT, _settings("no-physics", solver=solver), WALLS)
    for body, corrected in zip(bodies, result.bodies, strict=True):
        last, pred, got = body.last, body.pred, corrected.pose
        along = math.dist((last.x, last.y), (got.x, got.y)) + math.dist(
            (got.x, got.y), (pred.x, pred.y))
        assert along == pytest.approx(math.dist((last.x, last.y), (pred.x, pred.y)), abs=1e-9)


@given(frames(min_size=2, max_size=4), st.randoms(use_true_random=False),
       st.sampled_from(["full", "no-physics"]))
def test_result_does_not_depend_on_the_order_of_the_robots(solver, bodies, rnd, mode):
    # two robots identical in every respect may swap places: nothing tells them apart
    assume(len({(b.last, b.pred, b.mass) for b in bodies}) == len(bodies))
    order = list(range(len(bodies)))
    rnd.shuffle(order)
    settings = _settings(mode, solver=solver)
    straight = correct(bodies, DT, settings, WALLS).bodies
    shuffled = correct([bodies[i] for i in order], DT, settings, WALLS).bodies
    for rank, i in enumerate(order):
        assert shuffled[rank] == straight[i]


finite = st.floats(-3.0, 3.0)


@given(st.tuples(finite, finite, st.floats(-10, 10)), st.tuples(finite, finite, st.floats(-10, 10)),
       st.tuples(finite, finite, st.floats(-10, 10)), st.tuples(finite, finite, st.floats(-10, 10)))
def test_everything_stays_finite_for_any_pair_of_poses(solver, a_last, a_pred, b_last, b_pred):
    bodies = [_body(a_last, a_pred), _body(b_last, b_pred)]
    result = correct(bodies, DT, _settings(solver=solver), WALLS)
    for b in result.bodies:
        values = (b.pose.x, b.pose.y, b.pose.theta, b.velocity.vx, b.velocity.vy, b.velocity.omega)
        assert all(math.isfinite(v) for v in values)
    assert result.budget_hit or _max_overlap(bodies, result) <= SEPARATED


def test_identical_poses_are_separated(solver):
    bodies = [_body((0, 0, 0), (0, 0, 0)), _body((0, 0, 0), (0, 0, 0))]
    result = correct(bodies, DT, _settings(solver=solver), WALLS)
    assert _max_overlap(bodies, result) <= SEPARATED
    a, b = result.bodies
    assert math.dist((a.pose.x, a.pose.y), (b.pose.x, b.pose.y)) == pytest.approx(0.075)


def test_without_physics_a_robot_slides_along_the_wall(solver):
    # driving right along the bottom wall, heading slightly into it: only the part of the
    # motion into the wall is taken away
    robot = _body((0.0, -0.86, -0.05), (0.1, -0.87, -0.05))
    [r] = correct([robot], DT, _settings("no-physics", solver=solver), WALLS).bodies
    assert r.pose.x == pytest.approx(0.1)
    reach = CUBE.projection_radius(-0.05, 0.0, 1.0)
    assert r.pose.y == pytest.approx(-0.9 + reach)
    assert r.collided
