"""Ctrl-C as a terminal sends it (SIGINT to the whole process group): clean stops, the
right exit codes, one line, no process left behind."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path


def _group(pgid: int) -> list[int]:
    """The live processes of a process group (zombies do not count)."""
    members = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[2]) == pgid and fields[0] != "Z":
            members.append(int(stat.parent.name))
    return members


def _wait_until(predicate, timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.05)
    return predicate()


def _mi20(*args: str) -> subprocess.Popen:
    """mi20 in its own process group, as a shell runs a command in a terminal."""
    return subprocess.Popen([sys.executable, "-m", "mi20.services.cli", *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)


def test_ctrl_c_stops_mi20_eval_at_once_with_one_line(tmp_path):
    out = tmp_path / "out"
    eval_ = _mi20("eval", "--suite", "all", "--runs", "50", "--workers", "2", "--out", str(out))
    try:
        # the workers are up (the parent and two workers in the group): interrupt the group
        assert _wait_until(lambda: len(_group(eval_.pid)) >= 3, 60.0)
        os.killpg(eval_.pid, signal.SIGINT)
        stdout, stderr = eval_.communicate(timeout=10.0)
    finally:
        if eval_.poll() is None:
            os.killpg(eval_.pid, signal.SIGKILL)
            eval_.wait()
    assert eval_.returncode == 130, stdout + stderr
    assert "Traceback" not in stdout + stderr and "KeyboardInterrupt" not in stdout + stderr
    assert "mi20 eval: interrupted after" in stdout and "nothing written" in stdout
    assert not out.exists()
    assert _wait_until(lambda: not _group(eval_.pid), 5.0)  # no worker left running
