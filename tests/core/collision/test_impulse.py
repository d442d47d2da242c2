"""Collision response: impulse, contact point and normal, by hand and as invariants."""

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from mi20.collision.impulse import (
    RigidBody,
    Velocity,
    collide,
    face_contact_point,
    fixed_body,
    impulse,
    moment_of_inertia,
    robot_contact,
)
from mi20.geometry import Box, Pose

CUBE = Box()
MASS = 0.5


def _robot(x, y, vx, vy=0.0, omega=0.0, mass=MASS):
    return RigidBody.robot(CUBE, Pose(x, y, 0.0), Velocity(vx, vy, omega), mass)


def test_moment_of_inertia_uses_full_side_lengths():
    # I = M (L^2 + W^2) / 12 with L = W = 0.075
    assert moment_of_inertia(0.5, CUBE) == pytest.approx(0.5 * (0.075**2 * 2) / 12)


def test_head_on_equal_masses_inelastic_equalises():
    # A on the right moving left, B on the left moving right; normal from B to A is +x
    a, b = _robot(0.0375, 0, -2.0), _robot(-0.0375, 0, 2.0)
    va, vb = collide(a, b, (0.0, 0.0), (1.0, 0.0), restitution=0.0)
    assert va.vx == pytest.approx(0.0) and vb.vx == pytest.approx(0.0)
    assert va.omega == pytest.approx(0.0) and vb.omega == pytest.approx(0.0)


def test_head_on_equal_masses_elastic_exchanges():
    a, b = _robot(0.0375, 0, -2.0), _robot(-0.0375, 0, 1.0)
    va, vb = collide(a, b, (0.0, 0.0), (1.0, 0.0), restitution=1.0)
    assert va.vx == pytest.approx(1.0) and vb.vx == pytest.approx(-2.0)


def test_impulse_by_hand():
    # j = -(1 + e) v_AB.n / (1/M_A + 1/M_B) for a central hit: -(1.5)(-3)/(2/0.5) = 1.125
    a, b = _robot(0.0375, 0, -2.0), _robot(-0.0375, 0, 1.0)
    assert impulse(a, b, (0.0, 0.0), (1.0, 0.0), 0.5) == pytest.approx(1.125)


def test_off_centre_hit_spins_the_robot():
    # B (still) is pushed in -x at a point 3 cm above its centre: it turns anticlockwise
    a = _robot(0.0375, 0.03, -1.0)
    b = _robot(-0.0375, 0.0, 0.0)
    va, vb = collide(a, b, (0.0, 0.03), (1.0, 0.0), restitution=0.0)
    assert vb.omega > 0.0
    assert va.vx > -1.0 and vb.vx < 0.0
    # by hand: r_BP = (0.0375, 0.03), r_perp = (-0.03, 0.0375), r_perp.n = -0.03
    i = moment_of_inertia(MASS, CUBE)
    j = 1.0 / (2 / MASS + 0.0 + 0.03**2 / i)  # A hits centrally (r_AP.n = 0)
    assert vb.vx == pytest.approx(-j / MASS)
    assert vb.omega == pytest.approx(0.03 * j / i)  # -(r_perp.n) j / I with r_perp.n = -0.03


def test_separating_bodies_get_no_impulse():
    a, b = _robot(0.0375, 0, 1.0), _robot(-0.0375, 0, -1.0)
    assert impulse(a, b, (0.0, 0.0), (1.0, 0.0), 0.0) == 0.0


def test_a_wall_has_infinite_mass():
    robot = _robot(0.0, 0.0, 0.0, vy=-1.0)
    wall = fixed_body((0.0, -0.0375))
    v, still = collide(robot, wall, (0.0, -0.0375), (0.0, 1.0), restitution=1.0)
    assert v.vy == pytest.approx(1.0)
    assert still == Velocity(0.0, 0.0, 0.0)


def test_vertex_on_edge_contact_point():
    # B rotated 45 degrees, its corner touching A's right face at (0.0375, 0)
    pose_a = Pose(0.0, 0.0, 0.0)
    pose_b = Pose(0.0375 + 0.0375 * math.sqrt(2), 0.0, math.pi / 4)
    point, normal = robot_contact(CUBE, pose_a, CUBE, pose_b, (1.0, 0.0), owner=0)
    assert point == pytest.approx((0.0375, 0.0), abs=1e-12)
    assert normal == (-1.0, -0.0)  # from B towards A


def test_face_to_face_contact_is_the_middle_of_the_shared_segment():
    # B's left face on A's right face, shifted up by 5 cm: shared y from 0.0125 to 0.0375
    point, _ = robot_contact(CUBE, Pose(0, 0, 0), CUBE, Pose(0.075, 0.05, 0), (1.0, 0.0), 0)
    assert point == pytest.approx((0.0375, 0.025))


def test_contact_on_a_wall_is_the_middle_of_the_face():
    # bottom face on the wall y = -0.5
    point = face_contact_point(CUBE, Pose(0.3, -0.4625, 0.0), (0.3, -0.5), (0.0, 1.0), math.inf)
    assert point == pytest.approx((0.3, -0.5))


speeds = st.floats(-3.0, 3.0)
offsets = st.floats(-0.0375, 0.0375)


@given(vax=speeds, vay=speeds, wa=st.floats(-20, 20), vbx=speeds, vby=speeds,
       wb=st.floats(-20, 20), mass_a=st.floats(0.1, 2.0), mass_b=st.floats(0.1, 2.0),
       contact_y=offsets, angle=st.floats(-1.0, 1.0), e=st.floats(0.0, 1.0))
def test_impulse_conserves_momentum_and_never_adds_energy(vax, vay, wa, vbx, vby, wb, mass_a,
                                                           mass_b, contact_y, angle, e):
    a = RigidBody.robot(CUBE, Pose(0.0375, 0.0, 0.0), Velocity(vax, vay, wa), mass_a)
    b = RigidBody.robot(CUBE, Pose(-0.0375, 0.0, 0.0), Velocity(vbx, vby, wb), mass_b)
    normal = (math.cos(angle), math.sin(angle))
    va, vb = collide(a, b, (0.0, contact_y), normal, e)

    def normal_speed(v_a, v_b):  # relative velocity of the contact points along n
        r_a, r_b = (-contact_y, -0.0375), (-contact_y, 0.0375)  # perp of r_AP and r_BP
        ua = (v_a.vx + v_a.omega * r_a[0], v_a.vy + v_a.omega * r_a[1])
        ub = (v_b.vx + v_b.omega * r_b[0], v_b.vy + v_b.omega * r_b[1])
        return (ua[0] - ub[0]) * normal[0] + (ua[1] - ub[1]) * normal[1]

    before_n = normal_speed(a.velocity, b.velocity)
    after_n = normal_speed(va, vb)
    # Newton's law of restitution at P, or nothing when they already part
    assert after_n == pytest.approx(-e * before_n if before_n < 0 else before_n, abs=1e-9)
    px = mass_a * (va.vx - vax) + mass_b * (vb.vx - vbx)
    py = mass_a * (va.vy - vay) + mass_b * (vb.vy - vby)
    assert abs(px) < 1e-9 and abs(py) < 1e-9

    def energy(v, mass):
        return 0.5 * mass * (v.vx**2 + v.vy**2) + 0.5 * moment_of_inertia(mass, CUBE) * v.omega**2

    before = energy(a.velocity, mass_a) + energy(b.velocity, mass_b)
    after = energy(va, mass_a) + energy(vb, mass_b)
    assert after <= before + 1e-9
