"""The first start after an install (docs/notes/runtime.md, "The first start"): the kernels
run as Python while one background process fills the cache, then the running estimator
switches to the compiled ones with the same results; a later start compiles nothing.

A truly cold compile takes a minute or more, and the suite has one already (its own first,
tests/conftest.py): these tests start "cold" from a private cache folder holding numba's
files but not the marker of a complete compile, so the background process finds every kernel
in numba's cache and finishes in seconds, through the same steps."""

import os
import pickle
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

from mi20 import jit
from mi20.services.kernels import COMPILING, LOG_FILE, PID_FILE

ROOT = Path(__file__).resolve().parents[2]
READY = "mi20: compiled kernels ready (took "


def cold_cache(tmp_path: Path) -> Path:
    """A private cache base (MI20_CACHE_DIR) whose folder for these sources holds numba's
    cached kernels but no marker: a first start, minus numba's minute."""
    assert jit.CACHE_DIR is not None and jit.cache_complete()
    base = tmp_path / "cache"
    shutil.copytree(jit.CACHE_DIR, base / jit.CACHE_DIR.name,
                    ignore=shutil.ignore_patterns(jit.MARKER, "compile.*"))
    return base


def mi20(*argv: str, cache: Path | None = None, **popen) -> subprocess.Popen:
    """``mi20 argv`` with no terminal (stdout and stderr to pipes), in ``cache`` if given."""
    env = {k: v for k, v in os.environ.items() if k not in ("MI20_JIT", "MI20_CACHE_DIR")}
    if cache is not None:
        env["MI20_CACHE_DIR"] = str(cache)
    return subprocess.Popen([sys.executable, "-m", "mi20.services.cli", *argv], cwd=ROOT,
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, **popen)


def wait_for_the_compile(folder: Path, timeout: float = 120.0) -> None:
    """Until the background compile (detached: it outlives the command) has exited."""
    pid = int((folder / PID_FILE).read_text())
    deadline = time.monotonic() + timeout
    while Path(f"/proc/{pid}").exists() and time.monotonic() < deadline:
        time.sleep(0.1)  # polling a process that is not this one's child, bounded
    assert not Path(f"/proc/{pid}").exists(), "the background compile did not finish"


def test_two_cold_starts_show_the_world_at_once_and_one_compiles(tmp_path):
    """Two first starts at once, with no terminal: each says on stderr that the kernels
    compile in the background and runs at once (a world state within 10 s, where the compile
    in the foreground took a minute or more); one process compiles, the other waits for it;
    the longer run switches to the compiled kernels when it is done, and says so."""
    cache = cold_cache(tmp_path)
    system = tmp_path / "system.toml"  # the control link on any free port: two runs at once
    system.write_text('[links]\ncontrol = "tcp://127.0.0.1:0"\n')
    durations = (30.0, 4.0)  # the "compile" from numba's cache: 10 s or so, within the first
    folder = cache / jit.CACHE_DIR.name
    runs = []
    for duration in durations:
        runs.append((time.monotonic(), mi20("run", "--duration", str(duration), "--config",
                                            str(system), cache=cache)))
        deadline = time.monotonic() + 60
        while not (folder / PID_FILE).exists() and time.monotonic() < deadline:
            time.sleep(0.05)  # the second starts once the first's compile holds the lock
    outputs = [(*run.communicate(timeout=120), time.monotonic() - started)  # shorter first
               for started, run in reversed(runs)][::-1]
    for (_, run), (out, err, _) in zip(runs, outputs, strict=True):
        assert run.returncode == 0, out + err
        assert err.startswith(COMPILING)  # the first thing said, in a log as in a terminal
        assert "mi20 all-in-one:" in out and "Summary" in out  # the world states shown
    (_, first_err, first_wall), _ = outputs
    assert READY in first_err
    assert first_wall - durations[0] < 10.0  # its start before its first frame (and its end)
    wait_for_the_compile(folder)
    assert jit.cache_complete(folder)
    log = (folder / LOG_FILE).read_text().splitlines()
    assert sum(" compiling" in line for line in log) == 1  # the lock: one compiled,
    assert sum(" waited " in line for line in log) == 1  # the other waited for it


SWITCH = """
import sys
from mi20 import jit
from mi20.estimator.loop import Estimator
from mi20.estimator.motion import Control
from mi20.estimator.settings import EstimatorConfig
from mi20.sim.game import record_game

config = EstimatorConfig()
game = record_game(5, config.field.build(), 320)
controls = [{rid: Control.from_wheels(w.left, w.right, config.robot.wheel_base)
             for rid, w in g.wheels.items()} for g in game.frames]

def run(estimator, frames):
    return [estimator.step(g.frame, c) for g, c in frames]

assert not jit.COMPILES and len(jit.interpreted()) == len(jit.KERNELS) > 0
frames = list(zip(game.frames, controls))
switched = Estimator(config, game.own_start)  # made, and half run, interpreted
before = run(switched, frames[:290])  # (Python's own hypot differed at frame 279)
jit.offer(jit.load_compiled(), lambda count: print("switched", count, file=sys.stderr))
after = run(switched, frames[290:])  # its first step puts the compiled kernels in place
assert jit.COMPILES and not jit.interpreted()
held = [name for module in list(sys.modules.values())
        if getattr(module, "__name__", "").startswith("mi20.")
        for name, value in vars(module).items() if isinstance(value, jit.Kernel)]
assert held == [], held  # every module's globals hold the dispatchers now
compiled = run(Estimator(config, game.own_start), frames)
collided = sum(any(r.collided for r in w.own) for w in compiled)
print(len(compiled), collided, before + after == compiled)
"""


def test_results_are_the_same_before_and_after_the_switch():
    """One estimator runs its first 290 frames of a 5v5 game interpreted and the rest
    compiled, switched between two frames: every world state equals a compiled run's."""
    env = {**os.environ, "MI20_JIT": jit.INTERPRETED}
    done = subprocess.run([sys.executable, "-c", SWITCH], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    frames, collided, same = done.stdout.split()
    assert "switched " in done.stderr
    assert int(frames) == 320 and int(collided) > 20  # collisions corrected on both sides
    assert same == "True"


WARM = """
import sys
from mi20 import jit
from mi20.services.cli import main
code = main(["run", "--duration", "1", "--config", sys.argv[1]])
print(code, jit.COMPILES, len(jit.KERNELS), file=sys.stderr)
"""


def test_a_later_start_compiles_nothing_and_never_runs_interpreted(tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("MI20_JIT", "MI20_CACHE_DIR")}
    system = tmp_path / "system.toml"
    system.write_text('[links]\ncontrol = "tcp://127.0.0.1:0"\n')
    done = subprocess.run([sys.executable, "-c", WARM, str(system)], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "compil" not in done.stderr.lower()  # no line about compiling, in the background
    assert done.stderr.split()[-3:] == ["0", "True", "0"]  # no kernel ever made interpreted


def test_a_command_that_measures_compiles_first_and_never_runs_interpreted(tmp_path):
    """``mi20 demo`` (as ``bench``, ``eval``, ``soak``, ``replay``) on a first start compiles
    before it begins, saying so, and shows what a later start shows."""
    cold = mi20("demo", cache=cold_cache(tmp_path))
    out, err = cold.communicate(timeout=120)
    assert cold.returncode == 0, err
    assert err.startswith("mi20 demo: compiling the kernels first") and READY in err
    warm = mi20("demo")
    assert warm.communicate(timeout=120) == (out, "")


def test_a_compile_that_fails_says_why_in_the_log_the_message_names(tmp_path, monkeypatch):
    """The background compile's own errors go nowhere (it is detached): its log, which the
    failure message points to, must hold them, and the process must say it failed."""
    from mi20.services import kernels

    def broken() -> int:
        raise RuntimeError("no LLVM today")

    monkeypatch.setattr(jit, "CACHE_DIR", tmp_path)
    monkeypatch.setattr(kernels, "compile_all", broken)
    assert kernels.main() == 1
    log = (tmp_path / LOG_FILE).read_text()
    assert "the compile failed" in log and "RuntimeError: no LLVM today" in log


def test_a_command_that_measures_does_not_say_ready_when_the_compile_failed(monkeypatch):
    """After 'the compile failed ... compiling here, on first use' nothing is ready yet."""
    from mi20.services import kernels

    said = []
    monkeypatch.setattr(jit, "COMPILES", False)
    monkeypatch.setattr(jit, "cache_complete", lambda folder=None: False)
    monkeypatch.setattr(jit, "load_compiled", lambda: {})
    monkeypatch.setattr(jit, "use_compiled", lambda loaded: 0)
    monkeypatch.setattr(kernels.subprocess, "run",
                        lambda *a, **k: subprocess.CompletedProcess(a, 1))
    kernels.compile_first("bench", said.append)
    assert len(said) == 2 and "the compile failed" in said[1], said
    assert not any("ready" in line for line in said)


class _Compile:
    """A stand-in for the detached compiling process: it is started, and never waited on."""

    def __init__(self, *args, **kwargs) -> None:
        self.returncode = 0


def test_a_module_under_launch_leaves_the_compile_line_to_launch(monkeypatch, capsys):
    """A cold ``mi20 launch`` said "compiling the kernels in the background" twice: once
    itself, once from its estimator module. The module (started with the supervisor's pid
    in its environment) starts the compile without saying it again; alone it says it."""
    from mi20.estimator.settings import EstimatorConfig
    from mi20.services import kernels
    from mi20.services.cli import output
    from mi20.services.cli.prepare import prepared
    from mi20.services.system.single import SUPERVISOR_ENV

    monkeypatch.setattr(jit, "COMPILES", False)
    monkeypatch.setattr(kernels.subprocess, "Popen", _Compile)
    console = output.console(stderr=True)
    monkeypatch.setenv(SUPERVISOR_ENV, "1")
    assert prepared("estimator", EstimatorConfig(), console, runs_kernels=False)
    assert COMPILING not in capsys.readouterr().err
    monkeypatch.delenv(SUPERVISOR_ENV)
    assert prepared("estimator", EstimatorConfig(), console, runs_kernels=False)
    assert capsys.readouterr().err.count(COMPILING) == 1


def test_the_compile_run_by_hand_compiles_and_its_marker_lists_the_kernels(tmp_path):
    """``python -m mi20.services.kernels`` typed by hand (no ``MI20_JIT``) had run the
    warm-up interpreted and marked the cache complete with nothing compiled: every later
    process then compiled on first use. It must compile, whatever the environment says."""
    cache = cold_cache(tmp_path)
    env = {k: v for k, v in os.environ.items() if k not in ("MI20_JIT", "MI20_CACHE_DIR")}
    env["MI20_CACHE_DIR"] = str(cache)
    done = subprocess.run([sys.executable, "-m", "mi20.services.kernels"], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    marker = cache / jit.CACHE_DIR.name / jit.MARKER
    compiled = pickle.loads(marker.read_bytes())
    assert sum(len(signatures) for signatures in compiled.values()) > 0  # was 0


def test_compile_all_refuses_a_process_whose_kernels_run_as_python(monkeypatch, tmp_path):
    from mi20.services import kernels

    monkeypatch.setattr(jit, "COMPILES", False)
    monkeypatch.setattr(jit, "CACHE_DIR", tmp_path)
    with pytest.raises(RuntimeError, match="MI20_JIT=compile"):
        kernels.compile_all()
    assert not (tmp_path / jit.MARKER).exists()
