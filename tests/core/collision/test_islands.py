"""The bounded island solver: work that does not grow with the pile-up, and what it does
when its budget runs out."""

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mi20.collision._kernels import SEPARATED
from mi20.collision.correction import CollisionConfig, CollisionMode, MovingBody, correct
from mi20.collision.sat import penetration
from mi20.field import Field
from mi20.geometry import Box, Pose, Velocity

CUBE = Box()
DT = 1 / 30
WALLS = Field.named("5x5").walls


def _body(last, pred, mass=0.5):
    last, pred = Pose(*last), Pose(*pred)
    v = Velocity((pred.x - last.x) / DT, (pred.y - last.y) / DT, (pred.theta - last.theta) / DT)
    return MovingBody(CUBE, mass, last, pred, v)


def _pile(n, speed=3.0, spread=0.0):
    """n robots in a ring, all driving at its centre: a pile-up (``spread`` makes the k-th
    robot faster by k x spread m/s and turns the ring a little, so contacts come one by one)."""
    out = []
    for k in range(n):
        a = math.tau * k / n + 0.05 * k * (spread > 0)
        speed_k = speed + spread * k
        start = (0.2 * math.cos(a), 0.2 * math.sin(a), a + math.pi)
        end = (start[0] - speed_k * DT * math.cos(a), start[1] - speed_k * DT * math.sin(a),
               a + math.pi)
        out.append(_body(start, end))
    return out


def _overlap(bodies, result):
    poses = [b.pose for b in result.bodies]
    worst = 0.0
    for i in range(len(poses)):
        for j in range(i + 1, len(poses)):
            hit = penetration(CUBE, poses[i], CUBE, poses[j])
            worst = max(worst, hit.depth if hit else 0.0)
    return worst


def test_a_lone_head_on_is_the_papers_impulse_exactly():
    # one contact time, one pass: j = -(1 + e) v_AB.n / (1/M_A + 1/M_B) with 6 m/s closing
    bodies = [_body((-0.1, 0.3, 0), (0, 0.3, 0)), _body((0.1, 0.3, math.pi), (0, 0.3, math.pi))]
    result = correct(bodies, DT, CollisionConfig(restitution=0.5), WALLS)
    a, b = result.bodies
    assert a.velocity.vx == pytest.approx(-1.5) and b.velocity.vx == pytest.approx(1.5)
    assert (result.resolved, result.budget_hit) == (1, False)


def test_a_push_travels_along_a_touching_row_in_one_contact_time():
    # A hits B, which touches C, which touches D: the impulses of one contact time carry the
    # push to D (sequential impulses), instead of one contact time per robot
    bodies = [_body((-0.3, 0, 0), (-0.0, 0, 0)), _body((0.075, 0, 0), (0.075, 0, 0)),
              _body((0.150, 0, 0), (0.150, 0, 0)), _body((0.225, 0, 0), (0.225, 0, 0))]
    result = correct(bodies, DT, CollisionConfig(restitution=0.0, substeps=1), WALLS)
    assert not result.budget_hit
    assert result.bodies[3].velocity.vx > 0.5  # the far robot was pushed too
    momentum = sum(0.5 * b.velocity.vx for b in result.bodies)
    assert momentum == pytest.approx(0.5 * 9.0, rel=1e-6)  # A's 9 m/s, shared


@pytest.mark.parametrize("n", [4, 8, 12, 16])
def test_the_work_is_bounded_whatever_the_pile_up(n):
    # every contact a contact time or a separation of a candidate pair: at most
    # substeps x pairs touching + one separation per pair, however deep the pile
    settings = CollisionConfig(substeps=4)
    result = correct(_pile(n), DT, settings, WALLS)
    pairs = n * (n - 1) // 2
    assert result.resolved <= settings.substeps * pairs + 2 * pairs
    assert all(math.isfinite(b.pose.x) for b in result.bodies)


def test_a_budget_too_small_says_so_and_stops_the_pile_in_order():
    # one contact time for an uneven pile of eight: the rest of the frame is not resolved, so
    # the robots stop where the first of the others meets them; nothing passes through anything
    bodies = _pile(8, speed=2.0, spread=0.4)
    result = correct(bodies, DT, CollisionConfig(substeps=1), WALLS)
    assert result.budget_hit
    assert _overlap(bodies, result) <= SEPARATED
    for body, got in zip(bodies, result.bodies, strict=True):  # none beyond the centre
        start = math.hypot(body.last.x, body.last.y)
        assert math.hypot(got.pose.x, got.pose.y) <= start + 1e-9
        assert math.hypot(got.pose.x, got.pose.y) >= CUBE.half_length - 1e-6


def test_a_full_budget_is_not_hit_by_an_ordinary_push():
    bodies = [_body((-0.2, 0.2, 0.1), (-0.05, 0.21, 0.12)), _body((0.0, 0.2, 0.3), (0, 0.2, 0.3))]
    assert not correct(bodies, DT, CollisionConfig(), WALLS).budget_hit


def test_a_robot_pushed_back_out_of_a_pile_stops_driving_into_it():
    # B stands pressed 4 mm into A at the start; A and B overlap again at the end as A
    # keeps pushing: the separation also takes away A's approach, or A would be predicted
    # into B next frame at a speed its position no longer explains
    a = MovingBody(CUBE, 0.5, Pose(0.0, 0.3, 0.0), Pose(0.0, 0.3, 0.0), Velocity(1.0, 0.0, 0.0))
    b = MovingBody(CUBE, math.inf, Pose(0.071, 0.3, 0.0), Pose(0.071, 0.3, 0.0),
                   Velocity(0.0, 0.0, 0.0))
    moved, _ = correct([a, b], DT, CollisionConfig(), WALLS).bodies
    assert moved.pose.x == pytest.approx(0.071 - 0.075, abs=SEPARATED)
    assert moved.velocity.vx == pytest.approx(0.0, abs=1e-9)


def test_turning_alone_brings_two_robots_together():
    # side by side, 1 cm apart; B turns 45 degrees in the frame and its corner sweeps into A:
    # held at either end's orientation the sweep sees nothing at the start, yet they meet
    a = _body((0.0, 0.3, 0.0), (0.0, 0.3, 0.0))
    b = _body((0.085, 0.3, 0.0), (0.085, 0.3, math.pi / 4))
    result = correct([a, b], DT, CollisionConfig(restitution=0.0), WALLS)
    [contact] = [c for c in result.contacts if c.b is not None]
    assert 0.0 < contact.t < 1.0
    assert _overlap([a, b], result) <= SEPARATED


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.floats(-0.3, 0.3), st.floats(-0.3, 0.3), st.floats(-math.pi, math.pi),
                          st.floats(-0.15, 0.15), st.floats(-0.15, 0.15), st.floats(-0.5, 0.5)),
                min_size=2, max_size=12),
       st.sampled_from(["full", "no-physics"]))
def test_no_overlap_is_left_unless_the_budget_says_so(robots, mode):
    bodies = [_body((x, y, t), (x + dx, y + dy, t + dt)) for x, y, t, dx, dy, dt in robots]
    result = correct(bodies, DT, CollisionConfig(mode=CollisionMode(mode)), WALLS)
    assert result.budget_hit or _overlap(bodies, result) <= SEPARATED


@pytest.mark.parametrize("mode", ["full", "no-physics"])
def test_a_robot_touching_another_at_the_start_does_not_drive_through_it(mode):
    # B touches A's right face when the frame starts (what a separation leaves) and is
    # predicted 0.2 m through it, ending clear on the other side: it must not get there
    a = _body((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    b = _body((0.075, 0.0, 0.0), (-0.2, 0.0, 0.0))
    settings = CollisionConfig(mode=CollisionMode(mode))
    ra, rb = correct([a, b], DT, settings, WALLS).bodies
    assert rb.pose.x >= ra.pose.x + 0.075 - SEPARATED
    assert rb.collided


def test_a_robot_of_infinite_mass_stops_at_a_wall():
    # no impulse moves it, and the separation cannot either: it is stopped where it meets
    # the wall (x <= 1.1 beside the goal), with the velocity its stop leaves it
    wall_x = 1.1 - 0.0375
    robot = _body((wall_x - 0.02, 0.5, 0.0), (wall_x + 0.05, 0.5, 0.0), mass=math.inf)
    [r] = correct([robot], DT, CollisionConfig(), WALLS).bodies
    assert r.pose.x == pytest.approx(wall_x, abs=1e-6)
    assert r.collided and abs(r.velocity.vx) < 1e-6


def test_two_robots_of_infinite_mass_touching_and_parting_are_left_alone():
    # touching when the frame starts and driving apart: nothing to stop
    a = _body((0.0, 0.0, 0.0), (-0.02, 0.0, 0.0), mass=math.inf)
    b = _body((0.075, 0.0, 0.0), (0.095, 0.0, 0.0), mass=math.inf)
    c = _body((0.15, 0.03, 0.0), (0.12, 0.03, 0.0))  # touching b too, and driving into it
    ra, rb, _ = correct([a, b, c], DT, CollisionConfig(), WALLS).bodies
    assert (ra.pose.x, rb.pose.x) == pytest.approx((-0.02, 0.095), abs=1e-9)
