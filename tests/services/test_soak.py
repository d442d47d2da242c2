"""mi20 soak: the window bookkeeping on hand-made frames, and a short real run."""

import os
import signal
from types import SimpleNamespace

import pytest

from mi20.evaluation.soak import verdict
from mi20.services.cli import main
from mi20.services.system import soak
from mi20.services.system.soak import SoakReport, Window, _Watcher


def _state(elapsed, frame_number, answered, latencies=()):
    """What the watcher reads of the running system after a world state."""
    return SimpleNamespace(
        elapsed=elapsed, sim=SimpleNamespace(dongle=SimpleNamespace(latencies=list(latencies))),
        estimator=SimpleNamespace(last=SimpleNamespace(frame_number=frame_number, contacts=0),
                                  counters=SimpleNamespace(frames=answered)))


def test_frames_lost_are_the_numbers_up_to_the_last_answered_that_never_came_through():
    watcher = _Watcher(window=10.0, on_window=None)
    watcher(_state(0.1, frame_number=5, answered=1))  # the first world state: frame 5
    assert watcher.first_number == 5 and watcher.lost == 0
    watcher(_state(0.2, frame_number=9, answered=4))  # frames 5..9 are 5; 4 answered
    assert watcher.lost == 1


def test_a_window_closes_with_its_own_latencies_frames_and_losses():
    closed = []
    watcher = _Watcher(window=1.0, on_window=closed.append)
    watcher(_state(0.5, 1, 1, latencies=[0.001, 0.003]))
    watcher(_state(1.0, 3, 2, latencies=[0.002]))  # frame 2 lost; the window ends
    [window] = closed
    assert (window.frames, window.lost) == (2, 1)
    assert window.p50_ms == pytest.approx(2.0)
    assert window.p99_ms == pytest.approx(1.0 + 2.0 * 0.99)  # between 1 and 3 ms
    watcher(_state(2.0, 4, 3, latencies=[0.010]))
    assert (closed[1].frames, closed[1].lost, closed[1].p50_ms) == (1, 0, pytest.approx(10.0))


def _report(**changes):
    windows = [Window(0, 300, 30000, 0, 2.0, 4.0, 100.0, 5.0, 1.0),
               Window(300, 600, 30000, 0, 2.0, 5.0, 100.0, 5.0, 1.0),
               Window(600, 1200, 60000, 0, 2.0, 4.5, 100.0, 5.0, 1.0)]
    summary = SimpleNamespace(radio_failure=None, robots_stopped=True)
    flat = [(10.0 * k, 100.0) for k in range(121)]  # 20 min at 100 MB
    fields = {"seconds": 1200.0, "windows": windows, "memory": flat, "lost": 0,
              "camera_frames": 120000, "summary": summary} | changes
    return SoakReport(**fields)


def test_the_verdict_judges_every_goal_and_names_each_missed():
    assert verdict(_report().judgements()) == "PASS"
    growing = [(10.0 * k, 100.0 + k / 30) for k in range(121)]  # 0.2 MB a minute: 12 MB/h
    judged = _report(memory=growing, lost=3).judgements()
    assert verdict(judged) == "FAIL"
    assert [j.said for j in judged if j.met is False] == [
        "memory grew +12.0 MB/h over 15 min after the warm-up (goal < 10)",
        "3 of 120000 frames lost (goal 0)"]
    stopped = SimpleNamespace(radio_failure=None, robots_stopped=False)
    assert verdict(_report(summary=stopped).judgements()) == "FAIL"


def test_a_short_run_is_not_judged_on_memory_nor_steadiness_but_on_frames_lost():
    short = _report(seconds=48.0, windows=[Window(0, 48, 4800, 0, 2.0, 4.0, 100.0, 5.0, 1.0)],
                    memory=[(0.0, 100.0), (10.0, 100.2), (48.0, 100.7)])
    memory, lost, latency = short.judgements()
    assert memory.met is None and memory.said.startswith("memory not judged")
    assert latency.met is None and "not judged" in latency.said
    assert lost.met is True
    assert verdict(short.judgements()) == "NOT JUDGED"
    assert verdict(_report(seconds=48.0, memory=short.memory, lost=1).judgements()) == "FAIL"


def test_a_short_soak_runs_11v11_at_100_frames_a_second_and_says_its_verdict_last(capsys):
    code = main(["soak", "--minutes", "0.2", "--window", "4"])
    lines = capsys.readouterr().out.strip().splitlines()
    # 12 s: too short to judge memory or steadiness; every frame answered, robots stopped
    last = lines[-1]
    assert last.startswith("mi20 soak: NOT JUDGED after 0.2 min: memory not judged"), lines[-5:]
    assert " 0 of " in last and "frames lost" in last and "FAIL" not in last
    assert code == 3  # the exit code says what the line says
    assert sum("min:" in line and "frames" in line for line in lines) >= 3  # the windows
    assert "Soak, 11v11 at 100 frames/s" in "\n".join(lines)
    system, config = soak.soak_system()
    assert config.field.size == "7x7"
    assert (system.sim.own, system.sim.opponents, system.sim.camera_rate) == (11, 11, 100.0)


def test_the_camera_to_estimator_chain_loses_no_frame():
    """Every camera frame is tracked: the camera's and the vision receiver's links queue
    (bounded) instead of replacing a frame still in flight, so a stall is caught up. At 50
    frames/s, 22 robots, there is room on a loaded machine; frames lost are counted by
    number, so one skipped shows."""
    import asyncio

    report = asyncio.run(soak.soak(minutes=0.15, window=3.0, rate=50.0))
    assert report.camera_frames > 300
    assert report.lost == 0
    assert sum(w.frames for w in report.windows) == report.summary.frames


@pytest.mark.parametrize(("signum", "code"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_soak_cut_short_by_a_signal_exits_128_plus_its_number(signum, code, monkeypatch,
                                                                 capsys):
    from mi20.services.cli import soak as soak_command

    real = soak_command.soak

    async def signalled_at_the_first_frame(*args, on_frame, **kwargs):
        sent = []

        def frame(state) -> None:
            if not sent:  # as kill (SIGTERM) or Ctrl-C (SIGINT) would, from outside
                sent.append(os.kill(os.getpid(), signum))
            on_frame(state)
        return await real(*args, on_frame=frame, **kwargs)

    monkeypatch.setattr(soak_command, "soak", signalled_at_the_first_frame)
    assert main(["soak", "--minutes", "1"]) == code
    assert "mi20 soak: interrupted after" in capsys.readouterr().out
