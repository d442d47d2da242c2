"""The paper's octagon: its vertices, and the contact configuration on its boundary."""

import math

import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from mi20.collision.critical_area import CrossingPaths, octagon, on_boundary, segment_entry
from mi20.collision.first_contact import first_contact
from mi20.collision.sat import penetration
from mi20.geometry import Box, Pose

CUBE = Box()


def _robots_at(config, paths, theta_i, theta_j):
    (s_i, s_j), (mx, my) = config, paths.intersection
    di, dj = paths.direction_i, paths.direction_j
    return Pose(mx + s_i * di[0], my + s_i * di[1], theta_i), Pose(mx + s_j * dj[0],
                                                                    my + s_j * dj[1], theta_j)


@pytest.mark.parametrize("gamma", [0.3, math.pi / 4, math.pi / 2, 2.0, 2.8])
@pytest.mark.parametrize("boxes", [(CUBE, CUBE), (Box(0.05, 0.02), Box(0.03, 0.04))])
def test_every_vertex_is_a_touching_configuration(gamma, boxes):
    box_i, box_j = boxes
    paths = CrossingPaths.through((0.0, 0.0), 0.0, (0.0, 0.0), gamma)
    for vertex in octagon(box_i, box_j, gamma):
        a, b = _robots_at(vertex, paths, 0.0, gamma)
        touching = penetration(box_i, a, box_j, b)
        assert touching is None or touching.depth < 1e-12  # touching, not overlapping
        # pulled 0.1 mm towards the octagon's centre, the robots overlap
        inner = (vertex[0] * (1 - 1e-3), vertex[1] * (1 - 1e-3))
        a, b = _robots_at(inner, paths, 0.0, gamma)
        assert penetration(box_i, a, box_j, b) is not None


def test_acute_vertex_by_hand():
    # gamma = 90 degrees, cubes: r = q = w / 1, so the octagon is a square of side 4 l
    vertices = octagon(CUBE, CUBE, math.pi / 2)
    assert vertices[0] == pytest.approx((-0.075, -0.075))
    assert vertices[4] == pytest.approx((0.075, 0.075))


def test_obtuse_is_the_mirror_of_acute():
    acute = octagon(CUBE, Box(0.05, 0.02), math.pi / 3)
    obtuse = octagon(CUBE, Box(0.05, 0.02), 2 * math.pi / 3)
    assert obtuse == [pytest.approx((a, -b)) for a, b in acute]


def test_parallel_paths_have_no_octagon():
    with pytest.raises(ValueError, match="gamma"):
        octagon(CUBE, CUBE, 0.0)
    with pytest.raises(ValueError, match="parallel"):
        CrossingPaths.through((0, 0), 0.3, (1, 1), 0.3 + math.pi)


@given(
    theta_i=st.floats(-math.pi, math.pi),
    theta_j=st.floats(-math.pi, math.pi),
    start_i=st.floats(-0.4, -0.1), start_j=st.floats(-0.4, -0.1),
    travel_i=st.floats(0.0, 0.5), travel_j=st.floats(0.0, 0.5),
)
def test_contact_lies_on_the_octagon_and_matches_the_slab_sweep(
    theta_i, theta_j, start_i, start_j, travel_i, travel_j
):
    assume(abs(math.sin(theta_j - theta_i)) > 0.05)
    paths = CrossingPaths.through((0.0, 0.0), theta_i, (0.0, 0.0), theta_j)
    start, end = (start_i, start_j), (start_i + travel_i, start_j + travel_j)
    last_i, last_j = _robots_at(start, paths, theta_i, theta_j)
    pred_i, pred_j = _robots_at(end, paths, theta_i, theta_j)
    assume(penetration(CUBE, last_i, CUBE, last_j) is None)
    shape = octagon(CUBE, CUBE, paths.gamma)
    contact = first_contact(CUBE, last_i, pred_i, CUBE, last_j, pred_j)
    t_paper = segment_entry(shape, start, end)
    if contact is None:
        assert t_paper is None
        return
    assert t_paper == pytest.approx(contact.t, abs=1e-9)
    where = paths.configuration((contact.pose_a.x, contact.pose_a.y),
                                (contact.pose_b.x, contact.pose_b.y))
    assert on_boundary(shape, where, 1e-9)
