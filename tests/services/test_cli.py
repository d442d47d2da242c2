"""The mi20 command: help, the demonstration, config errors."""

import json
import os
import shutil
import signal
import subprocess
import sys

import pytest

from mi20.services.cli import main


def test_help_lists_the_subcommands(capsys):
    with pytest.raises(SystemExit) as done:
        main(["--help"])
    assert done.value.code == 0
    out = capsys.readouterr().out
    assert "demo" in out and "state estimator" in out


def test_demo_keeps_ids_with_correction_and_swaps_without(capsys):
    assert main(["demo", "--seed", "3"]) == 0
    out = capsys.readouterr().out
    summary = out[out.index("Summary"):]
    full = next(line for line in summary.splitlines() if " full " in line)
    off = next(line for line in summary.splitlines() if " off " in line)
    assert "IDs kept" in full
    assert "frame" in off and "IDs kept" not in off


def test_a_bad_config_is_reported_not_raised(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("[gating]\nmetod = 'global'\n")
    assert main(["demo", "--config", str(bad)]) == 2
    err = capsys.readouterr().err
    assert f"{bad}: gating.metod: unknown key" in err


def test_the_installed_command_runs():
    exe = shutil.which("mi20") or str(__import__("pathlib").Path(sys.executable).with_name("mi20"))
    done = subprocess.run([exe, "demo", "--help"], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0
    assert "drive at each other" in done.stdout


@pytest.mark.parametrize(("args", "message"), [
    (["demo", "--seed", "-3"], "a seed is zero or more"),
    (["demo", "--speed", "nan"], "speed must be more than 0"),
    (["demo", "--speed", "10"], "at most 3 m/s"),
])
def test_bad_arguments_are_refused_with_a_reason(capsys, args, message):
    with pytest.raises(SystemExit) as done:
        main(args)
    assert done.value.code == 2
    assert message in capsys.readouterr().err


@pytest.mark.parametrize("args", [["-v", "demo"], ["demo", "-v"]])
def test_verbose_before_or_after_the_subcommand(args):
    from mi20.services.cli import build_parser

    assert build_parser().parse_args(args).verbose is True


def test_version_is_the_package_s(capsys):
    import tomllib
    from pathlib import Path

    with pytest.raises(SystemExit) as exit_:
        main(["--version"])
    assert exit_.value.code == 0
    project = tomllib.loads((Path(__file__).resolve().parents[2] / "pyproject.toml").read_text())
    assert capsys.readouterr().out.strip() == f"mi20 {project['project']['version']}"


def test_mi20_eval_latency_prints_the_table_and_writes_the_figures(tmp_path, capsys):
    import json

    assert main(["eval", "--latency", "--seconds", "3", "--out", str(tmp_path),
                 "--strict"]) == 0
    out = capsys.readouterr().out
    assert "Latency compensation: camera 40 ms, command 20 ms" in out
    assert "Goal met: at 1.5 m/s the error is" in out
    rows = json.loads((tmp_path / "latency.json").read_text())["rows"]
    assert [r["speed"] for r in rows] == [0.5, 1.0, 1.5]
    assert all(r["with_mean_m"] < r["without_mean_m"] for r in rows)


def test_mi20_eval_autoreid_prints_the_repairs_and_writes_the_figures(tmp_path, capsys):
    import json

    assert main(["eval", "--autoreid", "--scenario", "center-5x5", "--runs", "1",
                 "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "Automatic re-identification" in out and "0 false" in out
    [row] = json.loads((tmp_path / "autoreid.json").read_text())["rows"]
    assert row["scenario"] == "center-5x5" and row["runs"] == 1 and row["false"] == 0
    assert row["with_1s_of_motion"] <= row["runs"]


def test_mi20_eval_wiggle_prints_the_cases_and_writes_the_figures(tmp_path, capsys):
    import json

    assert main(["eval", "--wiggle", "--runs", "1", "--seed", "3", "--strict",
                 "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "Identification by wiggle" in out and "Goal met" in out
    rows = json.loads((tmp_path / "wiggle.json").read_text())["rows"]
    by_case = {(r["case"], r["wiggle"]): r for r in rows}
    assert len(rows) == 6
    assert by_case[("crossed-at-start", True)]["within_1s"] == 1
    assert by_case[("crossed-at-start", False)]["repaired"] == 0
    assert by_case[("no-swap", True)]["false"] == 0


class _Squares:
    """A made-up evaluation: each job's square; Ctrl-C at job ``stop``; with ``marker``, the
    first job finishes only after the second has (so a pool finishes them out of order)."""

    def __init__(self, jobs, stop=None, marker=None):
        self._jobs, self.stop, self.marker = jobs, stop, marker

    def jobs(self):
        return self._jobs

    def run(self, job):
        import time
        from pathlib import Path

        if job == self.stop:
            raise KeyboardInterrupt
        if self.marker is not None and job == self._jobs[1]:
            Path(self.marker).touch()
        if self.marker is not None and job == self._jobs[0]:
            deadline = time.monotonic() + 30
            while not Path(self.marker).exists():  # waits on the second job, bounded
                assert time.monotonic() < deadline, "the second job never finished"
                time.sleep(0.01)
        return job * job

    def summarise(self, results):
        return sorted(results)

    def judge(self, summary):
        from mi20.evaluation.base import Verdict

        return Verdict(sum(summary) < 100, f"{sum(summary)}")


@pytest.mark.parametrize("workers", [1, 2])
def test_every_evaluation_runs_under_the_one_progress_helper(workers, tmp_path):
    from rich.console import Console

    from mi20.services.cli.evaluate import run_with_progress

    marker = tmp_path / "second-done" if workers > 1 else None
    evaluation = _Squares([1, 2, 3, 4], marker=marker)
    results = run_with_progress(evaluation, Console(quiet=True), "squares", workers)
    assert results == [1, 4, 9, 16]  # in the order of the jobs, though the first ended last


def test_ctrl_c_during_the_runs_says_how_many_finished():
    import signal

    from rich.console import Console

    from mi20.services.cli.evaluate import Interrupted, run_with_progress

    term = signal.getsignal(signal.SIGTERM)
    with pytest.raises(Interrupted, match="interrupted after 2 of 4 runs"):
        run_with_progress(_Squares([1, 2, 3, 4], stop=3), Console(quiet=True), "squares")
    assert signal.getsignal(signal.SIGTERM) is term  # put back


def test_mi20_eval_interrupted_writes_nothing_and_exits_130(tmp_path, capsys, monkeypatch):
    from mi20.evaluation.latency import LatencyEvaluation

    def interrupted(_self, _job):
        raise KeyboardInterrupt

    monkeypatch.setattr(LatencyEvaluation, "run", interrupted)
    assert main(["eval", "--latency", "--out", str(tmp_path)]) == 130
    assert "mi20 eval: interrupted after 0 of 6 runs; nothing written" in capsys.readouterr().out
    assert not (tmp_path / "latency.json").exists()


@pytest.mark.parametrize(("flags", "kind"), [
    (["--latency", "--autoreid", "--wiggle"], "LatencyEvaluation"),
    (["--autoreid", "--wiggle"], "AutoReidEvaluation"), (["--wiggle"], "WiggleEvaluation"),
    ([], "PaperEvaluation"), (["--suite", "ball"], "BallEvaluation"),
    (["--suite", "all"], "Together")])
def test_mi20_eval_runs_the_first_evaluation_asked_for(flags, kind):
    from mi20.estimator.settings import EstimatorConfig
    from mi20.services.cli import build_parser
    from mi20.services.cli.evaluate import _chosen

    chosen = _chosen(build_parser().parse_args(["eval", *flags]), EstimatorConfig())
    assert type(chosen.evaluation).__name__ == kind


def test_mi20_eval_beside_the_peer_adds_its_row_and_its_time_per_frame(tmp_path, capsys,
                                                                     monkeypatch):
    monkeypatch.setenv("COLUMNS", "250")
    assert main(["eval", "--scenario", "bottom-5x5-mm", "--runs", "1", "--workers", "1",
                 "--peer", "stonesoup", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "stonesoup" in out and "Time per frame (ms, mean): mi20 (full, global)" in out
    results = json.loads((tmp_path / "results.json").read_text())
    [peer] = results["peer_rows"]
    assert (peer["scenario"], peer["peer"], peer["runs"]) == ("bottom-5x5-mm", "stonesoup", 1)
    assert peer["mot_own"]["objects"] > 0 and peer["frame_ms"] > 0
    assert {"swaps", "runs_with_swap", "typical_mp_cm", "peak_mp_cm"} <= set(peer)


def test_mi20_eval_peer_without_its_extra_says_how_to_install_it(tmp_path, capsys,
                                                                 monkeypatch):
    for name in [m for m in sys.modules if m == "stonesoup" or m.startswith("stonesoup.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "stonesoup", None)  # as if not installed
    assert main(["eval", "--runs", "1", "--peer", "stonesoup", "--out", str(tmp_path)]) == 2
    assert "pip install -e '.[peers]'" in capsys.readouterr().out
    assert not (tmp_path / "results.json").exists()


def test_mi20_eval_of_robot_and_ball_scenarios_prints_both_and_writes_one_file(
        tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("COLUMNS", "250")
    assert main(["eval", "--scenario", "center-5x5", "--scenario", "kick-mm", "--runs", "1",
                 "--workers", "1", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "Table I" in out and "The ball: mi20 beside the reference ([ball] robots" in out
    results = json.loads((tmp_path / "results.json").read_text())
    assert {r["scenario"] for r in results["rows"]} == {"center-5x5"}
    assert [(r["scenario"], r["variant"]) for r in results["ball"]["rows"]] == [
        ("kick-mm", "mi20"), ("kick-mm", "reference")]
    mi20_row = results["ball"]["rows"][0]
    assert mi20_row["kicks"] == 1 and 0.0 <= mi20_row["kick_recall_2"] <= 1.0
    assert isinstance(results["ball"]["criterion"], list)  # each breach, in words


@pytest.mark.parametrize(("signum", "code"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_mi20_eval_cut_short_by_a_signal_exits_128_plus_its_number(signum, code, tmp_path,
                                                                    capsys, monkeypatch):
    from mi20.evaluation.latency import LatencyEvaluation

    def signalled(_self, _job):  # as kill (SIGTERM) or Ctrl-C (SIGINT) would, from outside
        os.kill(os.getpid(), signum)
        return None

    monkeypatch.setattr(LatencyEvaluation, "run", signalled)
    assert main(["eval", "--latency", "--out", str(tmp_path)]) == code
    assert "mi20 eval: interrupted after 0 of 6 runs; nothing written" in capsys.readouterr().out


@pytest.mark.parametrize("columns", [None, "120"])
def test_mi20_eval_piped_or_at_120_columns_shows_every_scenario_name_whole(
        columns, tmp_path, capsys, monkeypatch):
    if columns is None:
        monkeypatch.delenv("COLUMNS", raising=False)  # a pipe as it comes: no width said
    else:
        monkeypatch.setenv("COLUMNS", columns)
    names = ("center-5x5-60fps", "line-of-four-mm")
    assert main(["eval", *[arg for name in names for arg in ("--scenario", name)], "--runs",
                 "1", "--workers", "1", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    for name in names:
        assert f"│ {name} " in out  # a row of Table I, named in full on one line
    assert "…" not in out  # no cell cut short
    if columns:
        assert max(len(line) for line in out.splitlines() if line.startswith("│")) <= 120
