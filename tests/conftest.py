"""Shared test settings: hypothesis profiles and the reference collision cases (a copy of
shared/design/collision-cases.json in tests/data, so that a clone tests on its own)."""

import contextlib
import gc
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

#: The suite's own first compile of the kernels (a fresh clone: about two minutes), started here
#: before any test module imports mi20 and run while the tests that need no kernel run
#: first; the kernels run as Python until then (``mi20.jit``, docs/notes/runtime.md).
#: ``python -m mi20.services.kernels`` returns at once when the cache is complete.
_COMPILE = subprocess.Popen([sys.executable, "-m", "mi20.services.kernels"],
                            env={**os.environ, "MI20_JIT": "compile"},
                            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL)
#: The tests that run no kernel, in the suite's first minutes while the cache fills.
NO_KERNELS = ("tests/protocol/", "tests/typing/", "tests/test_docs.py",
              "tests/services/test_docker.py", "tests/services/test_cli_imports.py")

settings.register_profile(
    "default", deadline=None, max_examples=200, suppress_health_check=[HealthCheck.too_slow]
)
settings.register_profile(
    "thorough", deadline=None, max_examples=2000, suppress_health_check=[HealthCheck.too_slow]
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))

DATA = Path(__file__).resolve().parent / "data"


@pytest.fixture(scope="session")
def collision_cases() -> list[dict]:
    """The brute-force reference cases of estimator.md section 4."""
    return json.loads((DATA / "collision-cases.json").read_text())["cases"]


ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture
def system_file(tmp_path):
    """A system file for the networked modules, every link and the dongle on port 0 (any
    free port): each module binds and says which port it got, and ``mi20 launch`` (or the
    tests' ``processes.start_all``) tells its peers, so no port is picked by binding and
    closing a socket first."""
    path = tmp_path / "system.toml"
    path.write_text(f"""
estimator = "{ROOT / 'configs' / 'estimator.toml'}"
[links]
camera = "tcp://127.0.0.1:0"
vision = "tcp://127.0.0.1:0"
world = "tcp://127.0.0.1:0"
wheels = "tcp://127.0.0.1:0"
truth = "tcp://127.0.0.1:0"
control = "tcp://127.0.0.1:0"
[radio]
port = "socket://127.0.0.1:0"
dongle_port = 0
""")
    return path


def pytest_collection_modifyitems(items):
    """The tests under tests/integration/ start real processes: marked ``integration`` so
    that ``-m "not integration"`` runs the fast layers alone."""
    for item in items:
        if "integration" in Path(str(item.path)).parts:
            item.add_marker(pytest.mark.integration)
    # What needs no kernel first, while the cache may still be filling: always, so that every
    # pytest-xdist worker collects the same order whether or not its compile has finished.
    items.sort(key=lambda item: not _runs_no_kernel(item))


def _runs_no_kernel(item) -> bool:
    where = Path(str(item.path)).relative_to(ROOT).as_posix()
    return where.startswith(NO_KERNELS)


@pytest.hookimpl(hookwrapper=True, tryfirst=True)  # outside pytest-timeout's wrapper
def pytest_runtest_protocol(item, nextitem):
    """Before the first test that may run a kernel: the compile finished, and this process
    switched to the compiled kernels (as ``mi20 run`` does), so that every test runs them
    compiled and every process a test starts finds the cache complete. Here, not in the
    test's setup: the wait is the suite's, not counted in that test's timeout."""
    if not (_runs_no_kernel(item) or _switched):
        _switch_to_the_compiled_kernels()
    yield


def _switch_to_the_compiled_kernels() -> None:
    if _COMPILE.wait() != 0:
        pytest.exit("the kernels did not compile (python -m mi20.services.kernels)", 1)
    from mi20 import jit

    if not jit.COMPILES:
        jit.use_compiled(jit.load_compiled())
    _switched.append(True)


_switched: list[bool] = []


def _live_descendants() -> dict[int, str]:
    """This process's live (not zombie) descendants: pid -> command line."""
    children: dict[int, list[int]] = {}
    states: dict[int, str] = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:
            continue  # gone meanwhile
        state, ppid = stat.rpartition(")")[2].split()[:2]
        children.setdefault(int(ppid), []).append(int(entry.name))
        states[int(entry.name)] = state
    found, todo = {}, list(children.get(os.getpid(), []))
    while todo:
        pid = todo.pop()
        todo += children.get(pid, [])
        if states.get(pid) != "Z":
            try:
                found[pid] = (Path(f"/proc/{pid}/cmdline").read_bytes()
                              .replace(b"\0", b" ").decode(errors="replace").strip())
            except OSError:
                continue
    return found


def _open_sockets() -> set[str]:
    """This process's open sockets, as /proc names them (socket:[inode])."""
    names = set()
    for fd in Path("/proc/self/fd").iterdir():
        try:
            target = os.readlink(fd)
        except OSError:
            continue
        if target.startswith("socket:"):
            names.add(target)
    return names


def _settled(probe, before, timeout: float = 5.0):
    """What ``probe()`` finds beyond ``before``, once it is empty or ``timeout`` passed: a
    process or socket on its way out gets the time to go."""
    deadline = time.monotonic() + timeout
    while True:
        extra = {k: v for k, v in _as_dict(probe()).items() if k not in before}
        if not extra or time.monotonic() > deadline:
            return extra
        time.sleep(0.05)  # polling what the kernel shows, bounded by the deadline


def _as_dict(found) -> dict:
    return found if isinstance(found, dict) else dict.fromkeys(found, "")


@pytest.fixture(autouse=True)
def no_leaks():
    """Fail a test that leaves a child process running or a socket open (after killing the
    processes, so that the next test starts clean)."""
    processes, sockets = _live_descendants(), _open_sockets()
    yield
    left = _settled(_live_descendants, processes)
    for pid in left:
        with contextlib.suppress(ProcessLookupError):
            os.kill(pid, signal.SIGKILL)
    open_now = set(_open_sockets()) - sockets
    if open_now:  # a socket only unreferenced is closed by the collector, not leaked
        gc.collect()  # (90 ms with this heap: only when needed)
        open_now = _settled(_open_sockets, _as_dict(sockets))
    problems = [f"process {pid} still running: {command}" for pid, command in left.items()]
    if open_now:
        problems.append(f"{len(open_now)} socket(s) left open")
    if problems:
        pytest.fail("the test leaked: " + "; ".join(problems), pytrace=False)
