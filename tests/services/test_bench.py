"""mi20 bench: it measures every stage and writes its figures; no timing is asserted."""

import json

from mi20.services.cli import main


def test_bench_writes_a_row_per_case_class_and_stage(tmp_path, capsys):
    path = tmp_path / "bench.json"
    assert main(["bench", "--frames", "150", "--json", str(path)]) == 0
    assert "Estimator latency" in capsys.readouterr().out
    rows = json.loads(path.read_text())["rows"]
    stages = {"total", "predict", "correct", "associate", "update"}
    cases = {"5v5", "11v11", "5v5-reference", "11v11-reference"}
    for row in rows:
        assert set(row) == {"case", "collisions", "stage", "frames", "p50_ms", "p99_ms",
                            "max_ms", "contacts_p99"}
        assert row["case"] in cases
        assert row["collisions"] in {True, False}
        assert row["stage"] in stages
        assert 0 < row["p50_ms"] <= row["p99_ms"] and row["max_ms"] > 0
        assert (row["contacts_p99"] > 0) == row["collisions"] or not row["collisions"]
    for case in cases:
        mine = [r for r in rows if r["case"] == case]
        assert {r["stage"] for r in mine} == stages
        assert sum(r["frames"] for r in mine if r["stage"] == "total") == 150
    # the reference runs the same frames: it corrects collisions in the same frames
    for case in ("5v5", "11v11"):
        ours = {r["collisions"]: r["frames"] for r in rows
                if r["case"] == case and r["stage"] == "total"}
        reference = {r["collisions"]: r["frames"] for r in rows
                     if r["case"] == f"{case}-reference" and r["stage"] == "total"}
        assert abs(ours.get(True, 0) - reference.get(True, 0)) < 15


def test_bench_refuses_too_few_frames(capsys):
    assert main(["bench", "--frames", "10"]) == 2


def test_bench_pipeline_measures_both_modes_beside_their_floor(tmp_path, capsys):
    path = tmp_path / "pipeline.json"
    assert main(["bench", "--pipeline", "--seconds", "2", "--json", str(path)]) == 0
    figures = json.loads(path.read_text())
    rows = figures["rows"]
    assert [r["mode"] for r in rows] == ["all-in-one", "networked"]
    for row in rows:
        assert {"frames", "p50_ms", "p99_ms", "floor_p50_ms", "floor_p99_ms",
                "p50_x_floor"} <= set(row)
        assert row["frames"] > 50  # most of the 120 camera frames were answered
        assert 0 < row["p50_ms"] <= row["p99_ms"]
        assert 0 < row["floor_p50_ms"] <= row["floor_p99_ms"]
        assert row["p50_x_floor"] == round(row["p50_ms"] / row["floor_p50_ms"], 2)
    assert figures["goal_p50_x_floor"] == 1.3
    out = capsys.readouterr().out
    assert "x floor" in out and "of the floor:" in out.splitlines()[-1]


def test_bench_pipeline_says_why_a_mode_gave_no_figures(monkeypatch, capsys):
    from mi20.services.cli import bench
    from mi20.services.system.pipeline import PipelineError

    async def broken(*_args):
        raise PipelineError("no world state came: the modules never linked up")

    monkeypatch.setattr(bench, "measure_all_in_one", broken)
    assert main(["bench", "--pipeline", "--seconds", "1"]) == 1
    assert "all-in-one: no world state came" in capsys.readouterr().out
