"""The kernels' compile in the background on a first start (``docs/notes/runtime.md``, "The
first start"): one process, holding a file lock in the cache folder, compiles every kernel
for the signatures a run meets (the warm-up scene under every contact solver) and leaves the
marker of a complete cache; every process that waits for it runs the kernels as Python
meanwhile and switches to the compiled ones when it is done.

``python -m mi20.services.kernels`` is that process: it compiles, or waits for the one that
does, and exits 0 when the cache is complete.
"""

from __future__ import annotations

import fcntl
import os
import subprocess
import sys
import threading
import time
import traceback
from collections.abc import Callable
from pathlib import Path

from mi20 import jit

#: What the compiling process writes in the cache folder: its pid, and what it did.
PID_FILE, LOG_FILE = "compile.pid", "compile.log"
COMPILING = ("mi20: compiling the kernels in the background (first start after an install or "
             "an upgrade, about two minutes); running interpreted until then")


def say(line: str) -> None:
    """One line on stderr, at once: a log file or ``docker compose logs`` shows it too."""
    print(line, file=sys.stderr, flush=True)


def compile_all() -> int:
    """Compile every kernel the warm-up scene meets under every contact solver (this process
    must have imported ``mi20.jit`` with ``MI20_JIT=compile``), then write the marker; how
    many entry signatures it compiled."""
    from mi20.collision.correction import CollisionConfig, Solver
    from mi20.estimator.settings import EstimatorConfig
    from mi20.runtime.warmup import warm_up

    if not jit.COMPILES:  # the kernels would run as Python and the marker list nothing
        raise RuntimeError(f"the kernels do not compile in this process: run it with "
                           f"MI20_JIT={jit.COMPILE_NOW}")
    for solver in Solver:
        warm_up(EstimatorConfig(collision=CollisionConfig(solver=solver)))
    compiled = jit.signatures()
    jit.mark_complete(compiled)
    return sum(len(signatures) for signatures in compiled.values())


def _log(folder: Path, line: str) -> None:
    """A line in the cache folder's compile log (who compiled, who waited, how long)."""
    with (folder / LOG_FILE).open("a", encoding="utf-8") as log:
        log.write(f"{time.strftime('%Y-%m-%dT%H:%M:%S')} pid {os.getpid()}: {line}\n")


def main() -> int:
    """Compile into the cache folder, or wait for the process that holds its lock; 0 once
    the cache is complete."""
    folder = jit.CACHE_DIR
    if folder is None:
        say("mi20: no cache folder can be written: the kernels compile in each process")
        return 1
    with (folder / jit.LOCK).open("a") as lock:
        started = time.monotonic()
        fcntl.flock(lock, fcntl.LOCK_EX)  # one compiles; the others wait here for it
        if jit.cache_complete(folder):
            _log(folder, f"waited {time.monotonic() - started:.1f} s for the compile")
            return 0
        (folder / PID_FILE).write_text(str(os.getpid()), encoding="utf-8")
        _log(folder, "compiling")
        try:
            entries = compile_all()
        except Exception:  # said in the log that the failure message points to
            _log(folder, "the compile failed:\n" + traceback.format_exc())
            return 1
        _log(folder, f"compiled {entries} entry signatures in {time.monotonic() - started:.1f} s")
        return 0


def compile_in_background(switch: bool = True, announce: Callable[[str], None] = say,
                          said_already: bool = False) -> threading.Thread | None:
    """On a first start (the cache not complete), start the compiling process (detached:
    it fills the cache even if this command ends first) and say so, unless ``said_already``
    (a module under ``mi20 launch``, which said it for the system); with ``switch``, a
    thread waits for it, loads the compiled kernels and offers them to the estimator
    (``mi20.jit.offer``), which puts them in place before its next frame. None when the
    kernels are compiled already."""
    if jit.COMPILES:
        return None
    if not said_already:
        announce(COMPILING)
    started = time.monotonic()
    env = {**os.environ, "MI20_JIT": jit.COMPILE_NOW}
    child = subprocess.Popen([sys.executable, "-m", "mi20.services.kernels"], env=env,
                             stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL, start_new_session=True)
    if not switch:
        return None

    def wait_and_load() -> None:
        if child.wait() != 0 or not jit.cache_complete():
            announce(f"mi20: the background compile failed (exit {child.returncode}; see "
                     f"{jit.CACHE_DIR}/{LOG_FILE}): the kernels stay interpreted")
            return
        loaded = jit.load_compiled()
        jit.offer(loaded, lambda count: announce(
            f"mi20: compiled kernels ready (took {time.monotonic() - started:.0f} s)"))

    watcher = threading.Thread(target=wait_and_load, name="mi20-kernels", daemon=True)
    watcher.start()
    return watcher


def compile_first(command: str, announce: Callable[[str], None] = say) -> None:
    """For a command that measures or replays (``bench``, ``eval``, ``soak``, ``demo``,
    ``replay``): on a first start, compile in the foreground, saying so, then put the
    compiled kernels in place; they never run interpreted. Ctrl-C stops it (and the
    compile: it is this command's child)."""
    if jit.COMPILES:
        return
    announce(f"mi20 {command}: compiling the kernels first (first start after an install or an "
             "upgrade, about two minutes)")
    started = time.monotonic()
    env = {**os.environ, "MI20_JIT": jit.COMPILE_NOW}
    done = subprocess.run([sys.executable, "-m", "mi20.services.kernels"], env=env,
                          stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, check=False)
    failed = done.returncode != 0 or not jit.cache_complete()
    if failed:
        announce(f"mi20 {command}: the compile failed (exit {done.returncode}; see "
                 f"{jit.CACHE_DIR}/{LOG_FILE}): compiling here, on first use")
    jit.use_compiled(jit.load_compiled())
    jit.COMPILES = True
    if failed:  # each kernel compiles on its first call: nothing is ready yet
        return
    announce(f"mi20: compiled kernels ready (took {time.monotonic() - started:.0f} s)")


if __name__ == "__main__":
    if os.environ.get("MI20_JIT") != jit.COMPILE_NOW:  # by hand: this process must compile
        os.execve(sys.executable, [sys.executable, "-m", "mi20.services.kernels"],
                  {**os.environ, "MI20_JIT": jit.COMPILE_NOW})
    sys.exit(main())
