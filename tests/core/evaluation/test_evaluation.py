"""The evaluation: counting as the paper did, on fixed seeds, and the results file."""

import json
import math
import time

import pytest

from mi20.collision.correction import CollisionMode
from mi20.estimator.gating import GatingMethod
from mi20.estimator.settings import EstimatorConfig
from mi20.evaluation.paper import (
    Collision,
    RunResult,
    Spread,
    Variant,
    _collisions,
    _typical,
    run_job,
    summarise,
)
from mi20.services.cli import main
from mi20.sim.scenarios import SCENARIOS

FULL_GLOBAL = Variant(CollisionMode.FULL, GatingMethod.GLOBAL)
OFF_NEAREST = Variant(CollisionMode.OFF, GatingMethod.NEAREST)


def test_collisions_are_runs_of_contact_frames():
    # (frame, MP, MC, in contact, true speed)
    series = [(0, 0.01, 0.01, False, 1.0), (1, 0.02, 0.01, True, 1.0),
              (2, 0.04, 0.02, True, 1.0), (3, 0.01, 0.01, False, 1.0),
              (4, 0.03, 0.005, True, 1.0)]
    first, second = _collisions(series)
    assert first == Collision(2, 0.04, 0.02, pytest.approx(0.03), pytest.approx(0.015))
    assert second == Collision(1, 0.03, 0.005, 0.03, 0.005)


def test_typical_errors_skip_still_robots_and_frames_near_a_collision():
    series = [(k, 0.001 * k, 0.0, k == 10, 0.0 if k == 1 else 1.0) for k in range(20)]
    # frames 5-15 are within 5 of the contact at 10; frame 1 stands still
    assert _typical(series) == pytest.approx([0.0, 0.002, 0.003, 0.004, 0.016, 0.017, 0.018,
                                              0.019])


def test_summary_counts_swaps_runs_and_collisions():
    c = Collision(3, 0.02, 0.01, 0.015, 0.005)
    results = [RunResult("center-5x5", s, FULL_GLOBAL, swaps, (c,) * s, (0.001,), None)
               for s, swaps in ((1, 0), (2, 2), (3, 1))]
    [row] = summarise(results)
    assert (row.runs, row.swaps, row.runs_with_swap, row.collisions) == (3, 3, 2, 6)
    assert row.peak_mp_cm == Spread(pytest.approx(2.0), pytest.approx(0.0))
    assert row.typical_mp_cm.mean == pytest.approx(0.1)


def test_spread_of_nothing_is_empty_not_an_error():
    empty = Spread.of([])
    assert math.isnan(empty.mean)
    assert empty.as_dict() == {"mean": None, "std": None}


@pytest.mark.parametrize("name", sorted(s for s in SCENARIOS if not SCENARIOS[s].has_ball))
@pytest.mark.parametrize("seed", [0, 1])
def test_full_correction_with_global_gating_never_swaps(name, seed):
    [result] = run_job(name, seed, [FULL_GLOBAL], EstimatorConfig(), metrics=False)
    assert result.swaps == 0
    assert result.collisions  # the run did have collisions to get through


@pytest.mark.parametrize(("name", "seed"), [("scrum-5x5-mm", 9), ("noisy-5x5", 41),
                                            ("heavy-light-mm", 36)])
def test_the_hardest_runs_of_the_50_run_evaluation_keep_every_id(name, seed):
    # each broke one way of gating a corrected robot: against the whole segment from
    # prediction to correction (scrum: a long correction's middle passed another robot's
    # detection), against its two ends only (noisy: the robot ended half way, turned), and
    # with the priors shrinking the gate (heavy-light: a blocked robot lost its detection)
    [result] = run_job(name, seed, [FULL_GLOBAL], EstimatorConfig(), metrics=False)
    assert result.swaps == 0


def test_without_correction_fast_collisions_swap_ids():
    swaps = [run_job("fast-5x5", seed, [OFF_NEAREST, FULL_GLOBAL], EstimatorConfig(),
                     metrics=False)
             for seed in range(3)]
    assert all(off.swaps > 0 for off, _ in swaps)
    assert all(full.swaps == 0 for _, full in swaps)


def test_correction_brings_the_error_over_a_collision_down():
    runs = [run_job("center-5x5", seed, [FULL_GLOBAL], EstimatorConfig(), metrics=False)[0]
            for seed in range(4)]
    collisions = [c for run in runs for c in run.collisions]
    mp = sum(c.avg_mp for c in collisions) / len(collisions)
    mc = sum(c.avg_mc for c in collisions) / len(collisions)
    assert mc < 0.7 * mp


def test_a_timed_job_runs_once_untimed_first_in_each_process(monkeypatch):
    """The slowest frame's correction is of frames: a process's first job runs untimed in
    every variant first (compiled code loads on a kernel's first call), then timed; later
    jobs, of that scenario or another, are timed at once, and results are the same."""
    from mi20.evaluation import paper

    calls = []
    real = paper.evaluate

    def evaluate(recording, variant, base, keep_trace=False, clock=None, prepared=None,
                 world=None, mot_cache=None, metrics=True):
        calls.append((recording.seed, variant, clock is not None))
        return real(recording, variant, base, keep_trace, clock, prepared, world, mot_cache,
                    metrics)

    monkeypatch.setattr(paper, "_WARMED", set(), raising=False)
    monkeypatch.setattr(paper, "evaluate", evaluate)
    variants = (FULL_GLOBAL, OFF_NEAREST)
    untimed = run_job("center-5x5", 0, variants, EstimatorConfig())
    assert calls == [(0, v, False) for v in variants]  # not timed: nothing to warm
    calls.clear()
    first = run_job("center-5x5", 0, variants, EstimatorConfig(), clock=time.perf_counter_ns)
    assert calls == [(0, v, False) for v in variants] + [(0, v, True) for v in variants]
    calls.clear()
    run_job("center-5x5", 1, variants, EstimatorConfig(), clock=time.perf_counter_ns)
    assert calls == [(1, v, True) for v in variants]
    calls.clear()
    run_job("bottom-5x5", 2, variants, EstimatorConfig(), clock=time.perf_counter_ns)
    assert calls == [(2, v, True) for v in variants]  # the code is loaded: no second warm-up
    assert [r.swaps for r in first] == [r.swaps for r in untimed]
    assert all(r.worst_correct_ms >= 0 for r in first)


def test_a_job_scores_every_variant_by_clear_mot_unless_asked_not_to():
    scored = run_job("center-5x5", 0, (FULL_GLOBAL, OFF_NEAREST), EstimatorConfig())
    plain = run_job("center-5x5", 0, (FULL_GLOBAL, OFF_NEAREST), EstimatorConfig(),
                    metrics=False)
    assert all(r.mot_own["num_objects"] > 0 and r.mot_opponents is None for r in scored)
    assert all(r.mot_own is None for r in plain)
    assert [r.swaps for r in scored] == [r.swaps for r in plain]


def test_the_variants_of_a_job_share_its_world_so_that_it_is_pickled_once():
    """A job's results go to the parent together: one world dict, not one per variant."""
    import pickle

    results = run_job("center-5x5-mm", 0, (FULL_GLOBAL, OFF_NEAREST), EstimatorConfig())
    assert results[1].world is results[0].world
    again = pickle.loads(pickle.dumps(results))
    assert again[1].world is again[0].world


def test_mi20_eval_writes_results_and_plots(tmp_path, capsys):
    assert main(["eval", "--scenario", "center-5x5", "--runs", "2", "--seed", "3",
                 "--workers", "1", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "Table I" in out and "Positional errors" in out
    data = json.loads((tmp_path / "results.json").read_text())
    assert data["seed"] == 3
    assert len(data["rows"]) == 6  # three modes times two gatings
    keys = {"scenario", "mode", "gating", "runs", "swaps", "runs_with_swap", "collisions",
            "runs_with_lost_track", "typical_mp_cm", "peak_mp_cm", "peak_mc_cm", "avg_mp_cm",
            "avg_mc_cm", "worst_correct_ms", "mot_own", "mot_opponents", "frame_ms"}
    for row in data["rows"]:
        assert set(row) == keys
        assert set(row["mot_own"]) == {"mota", "motp_mm", "idf1", "switches", "fragmentations",
                                       "misses", "false_positives", "objects"}
        assert row["mot_own"]["objects"] > 0 and row["mot_opponents"] is None  # none there
        assert row["frame_ms"] > 0
        assert row["scenario"] == "center-5x5" and row["runs"] == 2
        assert row["mode"] in {"full", "no-physics", "off"}
        assert row["gating"] in {"nearest", "global"}
        for key in keys:
            if key.endswith("_cm"):
                assert set(row[key]) == {"mean", "std"}
        assert row["worst_correct_ms"] is not None and row["worst_correct_ms"] >= 0
    # every run with the world it drew: the paper's scenario is the model's own world
    assert [(r["scenario"], r["seed"]) for r in data["runs"]] == [("center-5x5", 3),
                                                                  ("center-5x5", 4)]
    for run in data["runs"]:
        assert run["world"]["camera"]["rate"] == 30.0
        assert {r["mass"] for r in run["world"]["robots"]} == {0.5}
        assert set(run["swaps"]) == {"full/nearest", "full/global", "no-physics/nearest",
                                     "no-physics/global", "off/nearest", "off/global"}
    assert isinstance(data["criterion"], list)
    assert "peer_rows" not in data  # no peer asked for
    assert "CLEAR-MOT and IDF1, own robots" in out
    for name in ("fig13-non-colliding.png", "fig14-colliding.png"):
        assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
