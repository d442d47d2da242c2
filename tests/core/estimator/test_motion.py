"""Motion models: hand-computed steps and Jacobians against finite differences."""

import math

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from mi20.estimator.motion import BallModel, Control, DriveModel, constant_velocity, drive, roll
from mi20.field import Field

MODEL = DriveModel(motor_time_constant=0.1, max_acceleration=8.0,
                   max_angular_acceleration=150.0, lateral_deceleration=8.0)
FIELD = Field.named("5x5")
WALLS = FIELD.walls


def _state(*values):
    return np.array(values, dtype=float).reshape(-1, 1)


def _numeric_jacobian(f, x, h=1e-7):
    jac = np.zeros((len(x), len(x)))
    for k in range(len(x)):
        e = np.zeros_like(x)
        e[k] = h
        jac[:, k] = ((f(x + e) - f(x - e)) / (2 * h))[:, 0]
    return jac


def test_control_from_wheels():
    c = Control.from_wheels(v_left=1.0, v_right=2.0, wheel_base=0.05)
    assert c.v == pytest.approx(1.5)
    assert c.omega == pytest.approx(20.0)


def test_speed_follows_the_command_with_the_motor_time_constant():
    # no rate limit in the way: after one time constant 63 % of the step is reached
    model = DriveModel(0.1, 1e6, 1e6, 8.0)
    x = _state(0, 0, 0, 0, 0, 0)
    for _ in range(10):
        x, _ = drive(x, Control(1.0, 0.0), 0.01, model)
    assert x[3, 0] == pytest.approx(1 - math.exp(-1), rel=1e-9)
    assert x[4, 0] == pytest.approx(0.0)


def test_acceleration_is_limited():
    x, _ = drive(_state(0, 0, 0, 0, 0, 0), Control(2.0, 0.0), 1 / 30, MODEL)
    assert x[3, 0] == pytest.approx(8.0 / 30)  # alpha * 2 = 0.57 m/s would exceed 8 m/s^2
    assert x[0, 0] == pytest.approx((8.0 / 30) / 2 / 30)  # mean speed over the step


def test_robot_drives_along_its_heading():
    x = _state(0, 0, math.pi / 2, 0, 1.0, 0)
    x, _ = drive(x, Control(1.0, 0.0), 0.1, MODEL)
    assert x[0, 0] == pytest.approx(0.0, abs=1e-12)
    assert x[1, 0] == pytest.approx(0.1)


def test_sideways_slide_is_braked_by_the_tyres():
    x = _state(0, 0, 0, 0, 0.5, 0)  # shoved sideways at 0.5 m/s
    x, _ = drive(x, Control(0.0, 0.0), 0.02, MODEL)
    assert x[4, 0] == pytest.approx(0.5 - 8.0 * 0.02)
    assert x[1, 0] == pytest.approx(0.02 * (0.5 + 0.34) / 2)
    x, _ = drive(x, Control(0.0, 0.0), 0.1, MODEL)  # brakes to a stop, not beyond
    assert x[4, 0] == 0.0


@given(st.lists(st.floats(-3, 3), min_size=6, max_size=6), st.floats(-2, 2), st.floats(-10, 10),
       st.floats(0.005, 0.1))
def test_drive_jacobian_matches_finite_differences(values, cv, cw, dt):
    # away from the kink where the tyres brake a sideways slide to a stop exactly within
    # dt (there the model has no derivative, and finite differences straddle it)
    lateral = -math.sin(values[2]) * values[3] + math.cos(values[2]) * values[4]
    assume(abs(abs(lateral) - MODEL.lateral_deceleration * dt) > 1e-4)
    x = _state(*values)
    control = Control(cv, cw)
    _, jac = drive(x, control, dt, MODEL)
    numeric = _numeric_jacobian(lambda s: drive(s, control, dt, MODEL)[0], x)
    assert np.allclose(jac, numeric, atol=1e-5)


def test_constant_velocity_by_hand():
    x, jac = constant_velocity(_state(1, 2, 0.5, 0.3, -0.6, 2.0), 0.1)
    assert x[:, 0] == pytest.approx([1.03, 1.94, 0.7, 0.3, -0.6, 2.0])
    assert jac[0, 3] == jac[1, 4] == jac[2, 5] == 0.1


def test_ball_rolls_slower_and_stops():
    model = BallModel(rolling_deceleration=0.4)
    x, _ = roll(_state(0, 0, 1.0, 0), 0.1, model, WALLS)
    assert x[2, 0] == pytest.approx(0.96)
    assert x[0, 0] == pytest.approx(0.098)  # mean of 1.0 and 0.96 m/s over 0.1 s
    x, _ = roll(_state(0, 0, 0.02, 0), 0.1, model, WALLS)  # stops after 0.05 s
    assert x[2, 0] == 0.0
    assert x[0, 0] == pytest.approx(0.02**2 / (2 * 0.4))


def test_ball_bounces_off_the_wall():
    model = BallModel(radius=0.02, rolling_deceleration=0.0, wall_restitution=0.5)
    x, _ = roll(_state(1.0, 0.5, 2.0, 0), 0.1, model, WALLS)  # would reach 1.2; wall at 1.08
    assert x[0, 0] == pytest.approx(1.08 - 0.5 * 0.12)
    assert x[2, 0] == pytest.approx(-1.0)
    assert x[1, 0] == pytest.approx(0.5)


def test_ball_rolls_into_the_goal_and_bounces_off_its_back():
    model = BallModel(radius=0.02, rolling_deceleration=0.0, wall_restitution=0.5)
    # from x = 1.0 at 3 m/s it would reach 1.3; the goal's back wall is at 1.1 + 0.15
    x, _ = roll(_state(1.0, 0.05, 3.0, 0), 0.1, model, WALLS)
    assert x[0, 0] == pytest.approx(1.23 - 0.5 * 0.07)
    assert x[2, 0] == pytest.approx(-1.5)


def test_ball_bounces_off_a_corner_wall_at_45_degrees():
    model = BallModel(radius=0.02, rolling_deceleration=0.0, wall_restitution=1.0)
    # rolling straight into the bottom-right corner's cut, the line x - y = 1.1 + 0.9 - 0.07
    x, _ = roll(_state(1.0, -0.8, 1.0, -1.0), 0.06, model, WALLS)
    # an elastic bounce off a 45-degree wall turns (1, -1) into (-1, 1)
    assert x[2, 0] == pytest.approx(-1.0)
    assert x[3, 0] == pytest.approx(1.0)


@given(st.floats(-1.05, 1.05), st.floats(-0.85, 0.85), st.floats(-4, 4), st.floats(-4, 4))
def test_ball_jacobian_matches_finite_differences(px, py, vx, vy):
    x = _state(px, py, vx, vy)
    model = BallModel()
    _, jac = roll(x, 1 / 30, model, WALLS)
    numeric = _numeric_jacobian(lambda s: roll(s, 1 / 30, model, WALLS)[0], x, h=1e-9)
    # the model has kinks (a wall, a wall's end, the stop): skip points near them
    free, _ = roll(x, 1 / 30, model, ())
    ex, ey = free[0, 0], free[1, 0]
    near_kink = abs(math.hypot(vx, vy) - 0.4 / 30) < 1e-6 or any(
        abs(model.radius - w.clearance(ex, ey)) < 1e-3 or abs(w.along(ex, ey)) < 1e-3
        or abs(w.along(ex, ey) - w.length) < 1e-3 for w in WALLS)
    if not near_kink:
        assert np.allclose(jac, numeric, atol=1e-4)


def test_bad_settings_are_refused():
    with pytest.raises(ValueError, match="motor_time_constant"):
        DriveModel(motor_time_constant=0.0)
    with pytest.raises(ValueError, match="wall_restitution"):
        BallModel(wall_restitution=1.5)
