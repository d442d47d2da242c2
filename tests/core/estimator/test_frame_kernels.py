"""The compiled stages (``_frame_kernels``: one call a stage) give the stage-by-stage path's
numbers to the bit, and leave the assignment to scipy."""

import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment

from mi20.collision.correction import CollisionMode
from mi20.estimator.gating import GatingMethod
from mi20.estimator.loop import Estimator
from mi20.estimator.motion import Control
from mi20.estimator.settings import EstimatorConfig
from mi20.evaluation.paper import Variant, _prepare, variant_config
from mi20.evaluation.swaps import swapped_ids
from mi20.geometry import Pose
from mi20.sim.recording import record
from mi20.sim.scenarios import SCENARIOS
from mi20.world import Visibility, VisionFrame

BANKS = ("own_bank", "opponent_bank", "ball_bank")
RUNS = [  # collisions, pile-ups, dropped frames, lost robots and swaps repaired
    ("scrum-5x5", 0, "full"), ("line-of-four-mm", 5, "full"), ("noisy-5x5", 1, "full"),
    ("pinned-mm", 1, "no-physics"), ("heavy-light", 2, "off"),
]


def _stage_by_stage(estimator: Estimator) -> Estimator:
    """The estimator made to take the stage-by-stage path the filterpy backend takes."""
    estimator._fused = estimator._fused_correct = estimator._fused_gating = False
    return estimator


def _assert_same_banks(first: Estimator, second: Estimator) -> None:
    """Every bank's states and covariances equal to the bit."""
    for name in BANKS:
        assert np.array_equal(getattr(first, name).x, getattr(second, name).x), name
        assert np.array_equal(getattr(first, name).P, getattr(second, name).P), name


@pytest.mark.parametrize("scenario, seed, mode", RUNS)
def test_one_call_a_stage_gives_the_numbers_of_the_stage_by_stage_path(scenario, seed, mode):
    recording = record(SCENARIOS[scenario], seed)
    config = variant_config(EstimatorConfig(), SCENARIOS[scenario].field_size,
                            Variant(CollisionMode(mode), GatingMethod.GLOBAL))
    fused, reference = (Estimator(config, recording.own_start) for _ in range(2))
    assert fused._fused and fused._fused_gating
    assert fused._fused_correct == (mode != "off")
    _stage_by_stage(reference)
    corrected = 0
    for f in _prepare(recording, config.robot.wheel_base):
        a, b = (e.process(f.frame, f.controls) for e in (fused, reference))
        assert a.world == b.world, f.frame.frame_number
        _assert_same_banks(fused, reference)
        assert np.array_equal(fused.own.trust, reference.own.trust)
        assert np.array_equal(fused.own.threshold, reference.own.threshold)
        assert sorted(a.association.own) == sorted(b.association.own)
        assert a.association.opponents == b.association.opponents
        for field in ("own_moved", "opponents_moved"):
            moved = getattr(a.corrected, field), getattr(b.corrected, field)
            assert (moved[0] is None) == (moved[1] is None)
            assert moved[0] is None or np.array_equal(*moved)
        corrected += bool(a.corrected.own_collided.any())
        if swapped_ids(f.truth, {r.id: r.pose for r in a.world.own}):
            for e in (fused, reference):
                e.reidentify(f.truth)
    assert corrected or mode == "off"


def test_a_lost_robot_takes_what_no_live_one_claimed_on_either_path():
    # robot 2 unseen past lost_after, then seen again elsewhere, beside a robot that sits
    # at the place robot 2 was lost; an opponent leaves and a new one comes
    config = EstimatorConfig()
    start = {1: Pose(0.0, 0.0, 0.0), 2: Pose(0.5, 0.0, 0.0)}
    fused, reference = (Estimator(config, start) for _ in range(2))
    _stage_by_stage(reference)
    lost = 0
    for k in range(1, 90):
        t = k / 30
        own = [Pose(0.01 * k, 0.0, 0.0)]
        if k < 10 or k > 60:
            own.append(Pose(0.5 if k < 10 else -0.4, 0.3 if k > 60 else 0.0, 0.1))
        opponents = (Pose(0.3, -0.3, 0.0),) if k < 40 else (Pose(-0.3, 0.4, 1.0),)
        frame = VisionFrame(t, own=tuple(own), opponents=opponents, frame_number=k)
        a, b = (e.process(frame, {1: Control(0.3, 0.0), 2: Control(0.0, 0.0)})
                for e in (fused, reference))
        assert a.world == b.world, k
        _assert_same_banks(fused, reference)
        lost += any(r.visibility is Visibility.LOST for r in a.world.own)
    assert lost and fused.own.state.tolist() == [0, 0]  # lost, then found again


def test_the_fused_gating_assigns_by_scipy(monkeypatch):
    """The fused path prices the pairs in a kernel and leaves the optimal assignment to
    scipy's ``linear_sum_assignment``, once per kind and frame (the design card's "assignment
    from scipy"), with the same pairs as the stage-by-stage path."""
    import scipy.optimize

    calls = []

    def counted(costs):
        calls.append(costs.shape)
        return linear_sum_assignment(costs)

    monkeypatch.setattr(scipy.optimize, "linear_sum_assignment", counted)
    recording = record(SCENARIOS["scrum-5x5"], 0)
    config = variant_config(EstimatorConfig(), SCENARIOS["scrum-5x5"].field_size,
                            Variant(CollisionMode.FULL, GatingMethod.GLOBAL))
    estimator = Estimator(config, recording.own_start)
    frames = _prepare(recording, config.robot.wheel_base)
    for f in frames:
        estimator.process(f.frame, f.controls)
    own = len(recording.own_start)
    assert sum(shape[0] == own for shape in calls) >= len(frames) - 1  # every frame's own


def test_the_gating_s_inverses_are_numpy_s():
    from mi20.estimator.gating import inverses

    rng = np.random.default_rng(3)
    a = rng.normal(size=(50, 3, 3)) * 0.05
    matrices = a @ np.swapaxes(a, 1, 2) + np.eye(3) * 1e-4
    assert np.array_equal(inverses(matrices), np.linalg.inv(matrices))


@pytest.mark.parametrize("gating, solver", [(GatingMethod.NEAREST, "islands"),
                                            (GatingMethod.GLOBAL, "events")])
def test_a_stage_that_falls_back_gives_the_numbers_of_the_stage_by_stage_path(gating, solver):
    """Nearest gating (the association stage by stage, the update fused) and the events
    solver (the correction stage by stage, prediction and update fused) against the path
    with nothing fused, to the bit."""
    import dataclasses

    from mi20.collision.correction import Solver

    recording = record(SCENARIOS["scrum-5x5"], 0)
    config = variant_config(EstimatorConfig(), SCENARIOS["scrum-5x5"].field_size,
                            Variant(CollisionMode.FULL, gating))
    config = dataclasses.replace(config, collision=dataclasses.replace(
        config.collision, solver=Solver(solver)))
    mixed, reference = (Estimator(config, recording.own_start) for _ in range(2))
    assert mixed._fused and mixed._fused_gating == (gating is GatingMethod.GLOBAL)
    assert mixed._fused_correct == (solver == "islands")
    _stage_by_stage(reference)
    corrected = 0
    for f in _prepare(recording, config.robot.wheel_base):
        a, b = (e.process(f.frame, f.controls) for e in (mixed, reference))
        assert a.world == b.world, f.frame.frame_number
        _assert_same_banks(mixed, reference)
        corrected += bool(a.corrected.own_collided.any())
    assert corrected


def test_labelled_detections_give_the_numbers_of_the_stage_by_stage_path():
    """Detections a vision system labelled (``own_ids``) take the association stage by
    stage; the fused prediction and update around it give the same numbers, a label mixed
    up by the vision system included."""
    config = EstimatorConfig()
    start = {1: Pose(0.0, 0.0, 0.0), 2: Pose(0.5, 0.0, 0.0)}
    fused, reference = (Estimator(config, start) for _ in range(2))
    _stage_by_stage(reference)
    for k in range(1, 60):
        own = (Pose(0.01 * k, 0.0, 0.0), Pose(0.5, 0.01 * k, 0.1))
        ids = (1, 2) if k % 7 else (2, 1)  # now and then a label on the wrong robot
        frame = VisionFrame(k / 30, own=own, opponents=(Pose(-0.4, 0.3, 0.0),),
                            frame_number=k, own_ids=ids)
        a, b = (e.process(frame, {1: Control(0.3, 0.0), 2: Control(0.0, 0.3)})
                for e in (fused, reference))
        assert a.world == b.world, k
        _assert_same_banks(fused, reference)
    assert [r.id for r in a.world.own] == [1, 2]
