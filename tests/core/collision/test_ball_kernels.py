"""The ball's compiled contact search (``mi20.collision._ball_kernels``): Python's own
hypot to the bit, and the same box distance as ``ball_contact``'s."""

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from mi20.collision import _ball_kernels as kernels
from mi20.collision.ball_contact import box_distance

LENGTHS = st.floats(-10.0, 10.0, allow_nan=False) | st.floats(-1e-300, 1e-300) | st.sampled_from(
    [0.0, -0.0, 5e-324, 1e-310, 3.0, 4.0])


def test_hypot_rounds_as_python_does_where_the_c_library_does_not():
    # hand-picked: the C library's hypot (numba's, numpy's) ends ...246, Python's ...2461
    assert float(np.hypot(0.779, 0.133)) == 0.790272105037246
    assert kernels.py_hypot(0.779, 0.133) == math.hypot(0.779, 0.133) == 0.7902721050372461
    assert kernels.py_hypot(3.0, -4.0) == 5.0
    assert kernels.py_hypot(0.0, -0.0) == 0.0
    assert kernels.py_hypot(math.inf, math.nan) == kernels.py_hypot(math.nan, -math.inf) == math.inf
    assert math.isnan(kernels.py_hypot(1.0, math.nan))


@settings(max_examples=2000, deadline=None)
@given(LENGTHS, LENGTHS)
def test_hypot_is_pythons_to_the_bit(x, y):
    assert kernels.py_hypot(x, y) == math.hypot(x, y)
    assert kernels.py_hypot.py_func(x, y) == math.hypot(x, y)  # compiled or not


@settings(max_examples=300, deadline=None)
@given(st.floats(-0.2, 0.2), st.floats(-0.2, 0.2), st.floats(-7.0, 7.0))
def test_box_distance_is_ball_contacts_to_the_bit(px, py, theta):
    pose = (0.01, -0.02, theta)
    assert kernels.box_distance(px, py, *pose, 0.04, 0.03) == box_distance(px, py, pose, 0.04,
                                                                            0.03)


def test_no_robot_no_contact():
    t, k = kernels.first_hit(0.0, 0.0, 1.0, 0.0, 0.0, 0.01, np.zeros((0, 3)), np.zeros((0, 3)),
                             0.0, 0.02, 0.04, 0.04, -1, 64, 1e-5, 1e-7, 1e-9)
    assert (t, k) == (0.01, -1)


def test_the_earliest_of_two_robots_and_the_skipped_one_left_out():
    # ball at the origin at 1 m/s along x; boxes (half 0.04) ahead at 0.1 and 0.2: the
    # near faces at 0.06 and 0.16, touched (radius 0.02) at t = 0.04 and 0.14
    starts = np.array([[0.2, 0.0, 0.0], [0.1, 0.0, 0.0]])
    rates = np.zeros((2, 3))
    args = (0.0, 0.02, 0.04, 0.04)
    t, k = kernels.first_hit(0.0, 0.0, 1.0, 0.0, 0.0, 0.5, starts, rates, *args, -1, 64, 1e-5,
                             1e-7, 1e-9)
    assert k == 1 and math.isclose(t, 0.04, abs_tol=1e-9)
    t, k = kernels.first_hit(0.0, 0.0, 1.0, 0.0, 0.0, 0.5, starts, rates, *args, 1, 64, 1e-5,
                             1e-7, 1e-9)
    assert k == 0 and math.isclose(t, 0.14, abs_tol=1e-9)
