"""The warm-up scene takes the estimator through a collision, the path that compiles the
contact solver, whatever the configured solver."""

import pytest

from mi20.collision.correction import CollisionConfig, Solver
from mi20.estimator.settings import EstimatorConfig
from mi20.runtime.warmup import warm_up


@pytest.mark.parametrize("solver", ["islands", "events"])
def test_the_scene_corrects_a_collision(solver):
    assert warm_up(EstimatorConfig(collision=CollisionConfig(solver=Solver(solver)))) > 0


def test_the_scene_runs_the_balls_contact_search(monkeypatch):
    # the ball passes a robot near enough for the compiled search: a start compiles it
    from mi20.collision import _ball_kernels

    calls = []
    search = _ball_kernels.first_hit
    monkeypatch.setattr(_ball_kernels, "first_hit", lambda *a: calls.append(a) or search(*a))
    warm_up(EstimatorConfig())
    assert calls
