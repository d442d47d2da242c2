"""The seam between the two contact solvers: one ContactSolver made from the settings, once."""

import dataclasses
import math

import numpy as np
import pytest

import mi20.estimator.loop as loop
from mi20.collision import events, islands
from mi20.collision.correction import (
    MAX_CONTACT_RECORDS,
    CollisionConfig,
    CollisionMode,
    FrameBodies,
    KernelSolver,
    MovingBody,
    Solver,
    WallBodies,
    contact_solver,
    correct_frame,
    uncorrected,
)
from mi20.estimator.settings import EstimatorConfig
from mi20.field import Field
from mi20.geometry import Box, Pose, Velocity
from mi20.runtime.warmup import FRAMES, warm_up

DT = 1 / 30
WALLS = WallBodies.of(Field.named("5x5").walls)


def _head_on() -> FrameBodies:
    """Two robots driving into each other: every solver changes both."""
    def body(x, theta, vx):
        last = Pose(x, 0.0, theta)
        return MovingBody(Box(), 0.5, last, Pose(x + vx * DT, 0.0, theta), Velocity(vx, 0, 0))

    return FrameBodies.of([body(-0.1, 0.0, 3.0), body(0.1, math.pi, -3.0)])


def _into_the_wall() -> FrameBodies:
    """A robot driving into the 5x5 field's top wall (its face at y = 0.9 m) within the frame."""
    last, pred = Pose(0.3, 0.80, math.pi / 2), Pose(0.3, 0.90, math.pi / 2)
    return FrameBodies.of([MovingBody(Box(), 0.5, last, pred, Velocity(0.0, 3.0, 0.0))])


@pytest.mark.parametrize(("solver", "module"), [(Solver.ISLANDS, islands),
                                                (Solver.EVENTS, events)])
def test_the_settings_choose_the_kernel(solver, module):
    made = contact_solver(CollisionConfig(solver=solver))
    assert isinstance(made, KernelSolver)
    # looked up now, not at collection: the suite may have switched to the compiled kernels
    assert made.solve_frame is module.solve_frame


def test_each_solver_gets_its_own_budget_and_the_contact_model():
    settings = CollisionConfig(mode=CollisionMode.NO_PHYSICS, restitution=0.1,
                                  wall_restitution=0.2, refinements=3, skin=1e-9, substeps=3,
                                  iterations=5, separation_passes=7, events_per_robot=11,
                                  impulses_per_pair=13)
    made = contact_solver(settings)
    assert made.model == (False, 0.1, 0.2, 3, 1e-9)
    assert made.limits == (3, 5, 7, MAX_CONTACT_RECORDS)
    reference = contact_solver(dataclasses.replace(settings, solver=Solver.EVENTS))
    assert reference.limits == (11, 13, 7, MAX_CONTACT_RECORDS)


def test_mode_off_leaves_the_frame_as_predicted():
    bodies = _head_on()
    solver = contact_solver(CollisionConfig(mode=CollisionMode.OFF))
    assert solver is uncorrected
    result = solver(bodies, DT, WALLS)
    assert np.array_equal(result.pose, bodies.pred)
    assert np.array_equal(result.velocity, bodies.velocity)
    assert not result.collided.any() and result.records.shape == (0, 7)


@pytest.mark.parametrize("solver", list(Solver))
@pytest.mark.parametrize("mode", [CollisionMode.FULL, CollisionMode.NO_PHYSICS])
def test_a_solver_made_once_answers_as_correct_frame(solver, mode):
    settings = CollisionConfig(mode=mode, solver=solver)
    made = contact_solver(settings)
    for bodies in (_head_on(), _into_the_wall()):
        once, again = made(bodies, DT, WALLS), correct_frame(bodies, DT, settings, WALLS)
        assert once.collided.all()
        for name in ("pose", "velocity", "collided", "records"):
            assert np.array_equal(getattr(once, name), getattr(again, name)), name
        assert (once.resolved, once.budget_hit) == (again.resolved, again.budget_hit)


@pytest.mark.parametrize("solver", list(Solver))
def test_without_walls_a_solver_ignores_the_walls_it_is_given(solver):
    bodies = _into_the_wall()
    with_walls = contact_solver(CollisionConfig(solver=solver))(bodies, DT, WALLS)
    without = contact_solver(CollisionConfig(solver=solver, walls=False))(bodies, DT, WALLS)
    assert with_walls.pose[0, 1] <= 0.9 - Box().half_length + 1e-9 and with_walls.collided[0]
    assert np.array_equal(without.pose, bodies.pred) and not without.collided.any()


def test_the_estimator_chooses_its_solver_once_and_uses_it_every_frame(monkeypatch):
    made, calls = [], []

    def counting(settings):
        solver = contact_solver(settings)
        made.append(settings)

        def solve(bodies, dt, walls):
            calls.append(dt)
            return solver(bodies, dt, walls)

        return solve

    monkeypatch.setattr(loop, "contact_solver", counting)
    config = EstimatorConfig(collision=CollisionConfig(solver=Solver.EVENTS))
    assert warm_up(config) > 0  # a collision was corrected, through the solver made once
    assert made == [config.collision]
    assert len(calls) == FRAMES - 1  # every frame after the first (dt > 0)
