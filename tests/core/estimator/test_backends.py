"""The batched filters give filterpy's numbers: in the whole estimator, frame by frame, over
mismatched worlds with dropped frames, coasting and corrections, and in the evaluation."""

import dataclasses

import numpy as np
import pytest

from mi20.collision.correction import CollisionMode
from mi20.estimator.filters import Backend, FilterConfig
from mi20.estimator.gating import GatingMethod
from mi20.estimator.loop import Estimator
from mi20.estimator.settings import EstimatorConfig
from mi20.evaluation.paper import Variant, _prepare, run_job, variant_config
from mi20.sim.recording import record
from mi20.sim.scenarios import SCENARIOS
from mi20.world import Visibility


def _on(backend: Backend) -> EstimatorConfig:
    return dataclasses.replace(EstimatorConfig(), filter=FilterConfig(backend=backend))


BANKS = ("own_bank", "opponent_bank", "ball_bank")


RUNS = [  # mismatched worlds with dropped frames, corrections and (nearest gating) coasting
    ("pinned-mm", 1, "full", "nearest"), ("center-5x5-mm", 2, "full", "nearest"),
    ("bottom-5x5-mm", 0, "full", "nearest"), ("line-of-four-mm", 5, "no-physics", "nearest"),
    ("slippery-mm", 3, "full", "global"), ("scrum-5x5-mm", 0, "full", "global"),
]


@pytest.mark.parametrize("scenario, seed, mode, gating", RUNS)
def test_both_backends_run_the_estimator_to_the_same_states_and_covariances(
        scenario, seed, mode, gating):
    recording = record(SCENARIOS[scenario], seed)
    variant = Variant(CollisionMode(mode), GatingMethod(gating))
    estimators = [Estimator(variant_config(_on(b), SCENARIOS[scenario].field_size, variant),
                            recording.own_start) for b in (Backend.BATCHED, Backend.FILTERPY)]
    frames = _prepare(recording, EstimatorConfig().robot.wheel_base)
    dropped = coasting = corrected = 0
    previous = None
    for f in frames:
        batched, reference = (e.process(f.frame, f.controls) for e in estimators)
        for name in BANKS:
            a, b = (getattr(e, name) for e in estimators)
            assert len(a) == len(b)
            assert np.allclose(a.x, b.x, rtol=1e-9, atol=1e-9), (name, f.frame.frame_number)
            assert np.allclose(a.P, b.P, rtol=1e-9, atol=1e-9), (name, f.frame.frame_number)
        assert [(r.id, r.visibility) for r in batched.world.own] == \
            [(r.id, r.visibility) for r in reference.world.own]
        # the same corrections: the solver's choices do not hang on the last bits
        assert batched.corrected.contacts == reference.corrected.contacts
        assert np.allclose(batched.corrected.own, reference.corrected.own, rtol=0, atol=1e-9)
        number = f.frame.frame_number
        dropped += previous is not None and number > previous + 1
        previous = number
        coasting += sum(r.visibility is Visibility.COASTING for r in batched.world.own)
        corrected += batched.corrected.contacts > 0
    # the run exercised what the backends could differ in
    assert dropped and corrected
    assert coasting or gating == "global"  # global gating rarely leaves a robot unmatched


@pytest.mark.parametrize("scenario, seed", [("center-5x5", 0), ("slippery-mm", 3),
                                            ("line-of-four-mm", 5)])
def test_the_evaluation_s_figures_are_the_same_on_both_backends(scenario, seed):
    variants = [Variant(m, g) for m in CollisionMode for g in GatingMethod]
    batched = run_job(scenario, seed, variants, _on(Backend.BATCHED), metrics=False)
    reference = run_job(scenario, seed, variants, _on(Backend.FILTERPY), metrics=False)
    for a, b in zip(batched, reference, strict=True):
        assert a.swaps == b.swaps and a.lost_while_seen == b.lost_while_seen
        assert len(a.collisions) == len(b.collisions)
        for ca, cb in zip(a.collisions, b.collisions, strict=True):
            assert ca.frames == cb.frames
            assert np.allclose(dataclasses.astuple(ca), dataclasses.astuple(cb),
                               rtol=0, atol=1e-9)
        assert np.allclose(a.typical_mp, b.typical_mp, rtol=0, atol=1e-9)


def test_only_the_reference_backend_imports_filterpy():
    """filterpy takes about a second to import: a process that runs the batched banks (every
    ``mi20 eval`` worker, every start) does not load it; the reference backend does."""
    import subprocess
    import sys

    script = """
import sys
from mi20.estimator.filters import Backend
from mi20.estimator.loop import Estimator
from mi20.estimator.settings import EstimatorConfig
from mi20.geometry import Pose
Estimator(EstimatorConfig(), {1: Pose(0.0, 0.0, 0.0)})
print("filterpy" in sys.modules, end=" ")
from mi20.estimator.banks import make_bank, Shape
from mi20.estimator.filters import RobotNoise
make_bank(Backend.FILTERPY, Shape.robot(RobotNoise())).add(__import__("numpy").zeros(3))
print("filterpy" in sys.modules)
"""
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["False", "True"]
