"""mi20 bench: it measures every stage and writes its figures; no timing is asserted."""

import json

from mi20.estimator.settings import EstimatorConfig
from mi20.services.cli import main


def test_bench_writes_a_row_per_case_class_and_stage(tmp_path, capsys):
    path = tmp_path / "bench.json"
    code = main(["bench", "--frames", "150", "--json", str(path)])
    lines = capsys.readouterr().out.splitlines()
    assert "Estimator latency" in "\n".join(lines)
    figures = json.loads(path.read_text())
    rows = figures["rows"]
    # the verdict: a line per target, and the exit code says whether all passed
    verdicts = [line for line in lines if line.startswith(("PASS ", "FAIL "))]
    assert len(verdicts) == len(figures["targets"]) == 3
    assert code == (0 if all(line.startswith("PASS") for line in verdicts) else 1)
    assert [t["passed"] for t in figures["targets"]] == [v.startswith("PASS") for v in verdicts]
    stages = {"total", "predict", "correct", "associate", "update"}
    cases = {"5v5", "11v11", "5v5-reference", "11v11-reference"}
    for row in rows:
        assert set(row) == {"case", "collisions", "stage", "frames", "p50_ms", "p99_ms",
                            "max_ms", "contacts_p99", "ball_contact_frames"}
        assert row["case"] in cases
        assert row["collisions"] in {True, False}
        assert row["stage"] in stages
        assert 0 < row["p50_ms"] <= row["p99_ms"] <= row["max_ms"]
        assert (row["contacts_p99"] > 0) == row["collisions"] or not row["collisions"]
        assert 0 <= row["ball_contact_frames"] <= row["frames"]
    for case in cases:
        mine = [r for r in rows if r["case"] == case]
        assert {r["stage"] for r in mine} == stages
        assert sum(r["frames"] for r in mine if r["stage"] == "total") == 150
    # the ball is in play: robots touch it in the recorded games
    assert sum(r["ball_contact_frames"] for r in rows
               if r["case"] == "5v5" and r["stage"] == "total") > 0
    # the reference runs the same frames: it corrects collisions in the same frames
    for case in ("5v5", "11v11"):
        ours = {r["collisions"]: r["frames"] for r in rows
                if r["case"] == case and r["stage"] == "total"}
        reference = {r["collisions"]: r["frames"] for r in rows
                     if r["case"] == f"{case}-reference" and r["stage"] == "total"}
        assert abs(ours.get(True, 0) - reference.get(True, 0)) < 15


def test_bench_refuses_too_few_frames(capsys):
    assert main(["bench", "--frames", "10"]) == 2


def test_bench_pipeline_refuses_rounds_too_short_to_leave_their_warm_up_out(capsys):
    assert main(["bench", "--pipeline", "--seconds", "2", "--rounds", "4"]) == 2
    assert "rounds of 0.5 s; each needs at least 1 s" in capsys.readouterr().out


def test_bench_pipeline_measures_both_modes_beside_their_floor(tmp_path, capsys):
    path = tmp_path / "pipeline.json"
    code = main(["bench", "--pipeline", "--seconds", "3", "--rounds", "2", "--json",
                 str(path)])
    figures = json.loads(path.read_text())
    assert code == (0 if all(t["passed"] for t in figures["targets"]) else 1)
    assert len(figures["targets"]) == 4  # p50 and p99 of each mode
    rows = figures["rows"]
    assert [r["mode"] for r in rows] == ["all-in-one", "networked"]
    for row in rows:
        assert {"frames", "p50_ms", "p99_ms", "floor_p50_ms", "floor_p99_ms",
                "p50_x_floor"} <= set(row)
        # most of the 2 x (90 - 30) camera frames kept, each round's first 30 left out
        # (all 180 would be more than 140)
        assert 60 < row["frames"] <= 140 and 60 < row["floor_frames"] <= 140
        assert 0 < row["p50_ms"] <= row["p99_ms"]
        assert 0 < row["floor_p50_ms"] <= row["floor_p99_ms"]
        assert row["p50_x_floor"] == round(row["p50_ms"] / row["floor_p50_ms"], 2)
    assert (figures["goal_p50_x_floor"], figures["goal_p99_x_floor"]) == (1.3, 3.0)
    out = capsys.readouterr().out
    assert "x floor" in out
    assert out.splitlines()[-1].startswith(("PASS pipeline networked p99 <= 3 x floor: ",
                                            "FAIL pipeline networked p99 <= 3 x floor: "))


def test_bench_pipeline_says_why_a_mode_gave_no_figures(monkeypatch, capsys):
    from mi20.services.cli import bench
    from mi20.services.system.pipeline import PipelineError

    async def broken(*_args):
        raise PipelineError("no world state came: the modules never linked up")

    monkeypatch.setattr(bench, "measure_all_in_one", broken)
    assert main(["bench", "--pipeline", "--seconds", "1", "--rounds", "1"]) == 1
    assert "all-in-one: no world state came" in capsys.readouterr().out


def test_every_figure_of_a_row_comes_from_the_same_frames_times():
    """p50, p99 and worst of a row are of one set of times (each frame's faster of the
    runs): a stall in one run, here every tenth clock reading of the first, shows in none,
    so p99 can never exceed the worst as it did (2.11 against 0.88 ms)."""
    from mi20.evaluation.bench import time_estimator
    from mi20.field import Field
    from mi20.sim.game import record_game

    game = record_game(2, Field.named("5x5"), 100)
    readings = 0
    now = 0

    def clock() -> int:
        """1 us a reading; in the first run (100 frames of four stages: at least 400
        readings), every tenth of the first 400 stalls 5 ms."""
        nonlocal readings, now
        readings += 1
        now += 5_000_000 if readings <= 400 and readings % 10 == 0 else 1_000
        return now

    rows = time_estimator("5v5", game, EstimatorConfig(), clock, runs=2)
    assert readings >= 800  # two runs: the stalls all fell in the first
    for row in rows:
        assert row["p50_ms"] <= row["p99_ms"] <= row["max_ms"] < 1.0, row


def test_the_first_frames_go_through_untimed_before_a_single_timed_run(monkeypatch):
    """A kernel's first call loads the compiled code (the reference's worst frame showed
    2.6 s): an untimed pass over the first frames, past the first corrected collision, comes
    before the timed runs, so a one-run row times frames, not start-up."""
    from mi20.evaluation import bench
    from mi20.field import Field
    from mi20.sim.game import record_game

    game = record_game(2, Field.named("5x5"), 200)  # its first collision at frame 189
    calls = []
    process = bench.Estimator.process

    def noted(self, frame, control, clock_ns):
        calls.append((self, clock_ns))  # the object, not its id: a freed one's id is reused
        return process(self, frame, control, clock_ns)

    def timed() -> int:
        return 0

    monkeypatch.setattr(bench.Estimator, "process", noted)
    rows = bench.time_estimator("5v5", game, EstimatorConfig(), timed, runs=1)
    first_timed = next(k for k, (_, clock) in enumerate(calls) if clock is timed)
    assert first_timed >= bench.WARM_FRAMES
    assert {clock for _, clock in calls[:first_timed]} == {bench._untimed}
    assert len({estimator for estimator, _ in calls[:first_timed]}) == 1  # its own estimator
    assert calls[first_timed][0] is not calls[0][0]  # the timed run starts afresh
    assert len(calls) - first_timed == len(game.frames)
    assert any(row["collisions"] for row in rows)


def _row(case, collisions, p99):
    return {"case": case, "collisions": collisions, "stage": "total", "p99_ms": p99}


def test_the_estimator_targets_pass_within_their_limit_and_fail_beyond_or_unmeasured():
    from mi20.evaluation.bench import ESTIMATOR_TARGETS, judge_estimator

    assert ESTIMATOR_TARGETS == {("11v11", True): 1.0, ("5v5", False): 0.3,
                                 ("5v5", True): 0.5}
    judged = judge_estimator([_row("11v11", True, 1.0), _row("11v11", False, 9.0),
                              _row("5v5", False, 0.31), _row("5v5", True, 0.2),
                              _row("5v5-reference", True, 0.1)])
    assert [j.passed for j in judged] == [True, False, True]
    assert judged[1].line() == "FAIL estimator 5v5 without collisions, p99 <= 0.3 ms: 0.31 ms"
    assert judged[0].line() == "PASS estimator 11v11 with collisions, p99 <= 1 ms: 1 ms"
    missing = judge_estimator([_row("5v5", False, 0.1)])
    assert [j.passed for j in missing] == [False, True, False]
    assert missing[0].line().endswith(": not measured")


def test_the_pipeline_targets_are_p50_and_p99_over_the_floor_of_each_mode():
    from mi20.evaluation.bench import judge_pipeline

    judged = judge_pipeline([{"mode": "all-in-one", "p50_x_floor": 1.3, "p99_x_floor": 3.1},
                             {"mode": "networked", "p50_x_floor": 1.31, "p99_x_floor": 1.9}])
    assert [(j.target, j.limit, j.passed) for j in judged] == [
        ("pipeline all-in-one p50", 1.3, True), ("pipeline all-in-one p99", 3.0, False),
        ("pipeline networked p50", 1.3, False), ("pipeline networked p99", 3.0, True)]


def test_ctrl_c_stops_either_bench_with_a_line_and_exit_code_130(monkeypatch, capsys):
    from mi20.services.cli import bench

    def interrupted(*_args, **_kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(bench, "record_game", interrupted)
    assert main(["bench", "--frames", "100"]) == 130
    monkeypatch.setattr(bench, "measure_floor", interrupted)
    monkeypatch.setattr(bench, "measure_all_in_one", interrupted)
    assert main(["bench", "--pipeline", "--seconds", "1", "--rounds", "1"]) == 130
    err = capsys.readouterr().err
    assert err.count("mi20 bench: interrupted; no figures reported") == 2


def test_a_round_the_system_ended_on_ctrl_c_stops_the_bench_there(monkeypatch, capsys):
    """In one process the system takes Ctrl-C as a clean stop and returns: the bench must
    stop too, not run on to the next round."""
    import signal

    from mi20.services.cli import bench
    from mi20.services.system import signals

    async def stopped_by_ctrl_c(*_args):
        signals.note(signal.SIGINT)
        return [0.002] * 100

    async def floor(*_args):
        raise AssertionError("the floor ran after Ctrl-C")

    monkeypatch.setattr(bench, "measure_all_in_one", stopped_by_ctrl_c)
    monkeypatch.setattr(bench, "measure_floor", floor)
    assert main(["bench", "--pipeline", "--seconds", "1", "--rounds", "1"]) == 130
    assert "interrupted" in capsys.readouterr().err
    signals.forget()


def test_a_networked_round_that_ctrl_c_ended_before_any_figure_says_interrupted(
        monkeypatch, capsys):
    import signal

    from mi20.services.cli import bench
    from mi20.services.system import signals
    from mi20.services.system.pipeline import PipelineError

    async def figures(*_args):
        return [0.002] * 100

    async def stopped_early(*_args):
        signals.note(signal.SIGINT)  # the supervisor took Ctrl-C before a world state came
        raise PipelineError("no world state came within 90 s: the modules never linked up")

    monkeypatch.setattr(bench, "measure_all_in_one", figures)
    monkeypatch.setattr(bench, "measure_floor", figures)
    monkeypatch.setattr(bench, "measure_networked", stopped_early)
    assert main(["bench", "--pipeline", "--seconds", "1", "--rounds", "1"]) == 130
    out = capsys.readouterr()
    assert "interrupted" in out.err and "never linked up" not in out.out
    signals.forget()
