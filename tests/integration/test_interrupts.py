"""Ctrl-C as a terminal sends it (SIGINT to the whole process group): clean stops, the
right exit codes, one line, no process left behind."""

import contextlib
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


def _mi20(*args: str, stderr=subprocess.PIPE) -> subprocess.Popen:
    """mi20 in its own process group, as a shell runs a command in a terminal."""
    return subprocess.Popen([sys.executable, "-m", "mi20.services.cli", *args],
                            stdout=subprocess.PIPE, stderr=stderr, text=True,
                            start_new_session=True)


@contextlib.contextmanager
def _reaped(*processes: subprocess.Popen):
    """Whatever the test does, no process group of these is left running after it."""
    try:
        yield
    finally:
        for process in processes:
            if process.poll() is None:
                os.killpg(process.pid, signal.SIGKILL)
                process.wait()


def test_ctrl_c_stops_mi20_eval_at_once_with_one_line(tmp_path):
    out = tmp_path / "out"
    eval_ = _mi20("eval", "--suite", "all", "--runs", "50", "--workers", "2", "--out", str(out))
    with _reaped(eval_):
        # the workers are up (the parent and two workers in the group): interrupt the group
        assert _wait_until(lambda: len(_group(eval_.pid)) >= 3, 60.0)
        os.killpg(eval_.pid, signal.SIGINT)
        stdout, stderr = eval_.communicate(timeout=10.0)
    assert eval_.returncode == 130, stdout + stderr
    assert "Traceback" not in stdout + stderr and "KeyboardInterrupt" not in stdout + stderr
    assert "mi20 eval: interrupted after" in stdout and "nothing written" in stdout
    assert not out.exists()
    assert _wait_until(lambda: not _group(eval_.pid), 5.0)  # no worker left running


def _first_message(url: str, timeout: float) -> bool:
    """Whether a message comes on this ZeroMQ link within ``timeout`` seconds."""
    import zmq

    context = zmq.Context()
    try:
        link = context.socket(zmq.SUB)
        link.setsockopt(zmq.SUBSCRIBE, b"")
        link.setsockopt(zmq.LINGER, 0)
        link.connect(url)
        return bool(link.poll(int(timeout * 1000)))
    finally:
        context.destroy(linger=0)


def _links_free(system) -> bool:
    from mi20.services.system.supervisor import busy_addresses

    return not busy_addresses(system)


def _launch(system_file, seconds: str = "300") -> subprocess.Popen:
    return _mi20("launch", "--config", str(system_file), "--duration", seconds)


def _linked(launched: subprocess.Popen, system_file):
    """The system as ``mi20 launch`` says its modules bound it (its 'linked' line)."""
    from mi20.services.system.config import load_system
    from mi20.services.system.handshake import resolved_system

    line = _line_with(launched.stdout, "mi20 launch: linked ", 120.0)
    assert line is not None, "mi20 launch never said where its modules bound"
    addresses = dict(item.split("=", 1) for item in line.split("linked ", 1)[1].split())
    return resolved_system(load_system(system_file)[0], addresses)


def _rest(stream, communicated: str) -> str:
    """What a pipe said after the lines ``_line_with`` took from it."""
    return _pending.pop(id(stream), [b""])[0].decode(errors="replace") + communicated


def test_ctrl_c_during_mi20_launch_stops_every_module_cleanly(system_file):
    launched = _launch(system_file)
    with _reaped(launched):
        system = _linked(launched, system_file)
        assert _first_message(system.links.world, 120.0)  # the system is up and running
        os.killpg(launched.pid, signal.SIGINT)  # Ctrl-C in its terminal
        stdout, stderr = launched.communicate(timeout=60.0)
        stdout = _rest(launched.stdout, stdout)
    assert launched.returncode == 0, stdout + stderr
    assert "5/5" in stdout and "Traceback" not in stdout + stderr
    # each module's last line of activity, rf's with the radio's state
    assert "rf: " in stdout and f"radio {system.radio.port}:" in stdout
    assert _wait_until(lambda: _links_free(system), 10.0)  # no module left holding a port


def test_modules_stop_by_themselves_when_their_launcher_is_killed(system_file):
    launched = _launch(system_file)
    try:
        system = _linked(launched, system_file)
        assert _first_message(system.links.world, 120.0)
    finally:
        os.killpg(launched.pid, signal.SIGKILL)  # no chance to stop its modules
        launched.wait(timeout=30.0)
    assert _wait_until(lambda: _links_free(system), 20.0)


def test_a_second_mi20_launch_fails_at_once_naming_the_busy_address(system_file):
    import socket

    from mi20.services.system.config import load_system

    with socket.socket() as first:  # the world link of a system already running
        first.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        first.bind(("127.0.0.1", 0))
        first.listen()
        world = f"tcp://127.0.0.1:{first.getsockname()[1]}"
        system_file.write_text(system_file.read_text().replace(
            'world = "tcp://127.0.0.1:0"', f'world = "{world}"'))
        system, _ = load_system(system_file)
        second = _launch(system_file, "5")
        stdout, _ = second.communicate(timeout=60.0)
    assert second.returncode == 2
    assert f"{system.links.world} (the estimator's world link) is in use" in stdout
    assert "Summary" not in stdout  # nothing was started, so nothing to sum up


def _missing_radio(system_file):
    """The system with a radio device that is not there, and a wheels link rf can connect
    to by hand (no port 0 to ask its binder about)."""
    text = system_file.read_text()
    port = text.split('port = "socket://', 1)[1].split('"', 1)[0]
    wheels = f"ipc://{system_file.parent / 'wheels'}"
    system_file.write_text(text.replace(f'port = "socket://{port}"',
                                        'port = "/dev/ttyDOESNOTEXIST"')
                           .replace('wheels = "tcp://127.0.0.1:0"', f'wheels = "{wheels}"'))
    return system_file


def _line_with(stream, text: str, timeout: float) -> str | None:
    """The next line of a process's pipe that holds ``text``, read as it comes (from the
    descriptor, so that no line waits in a buffer the selector cannot see)."""
    import selectors

    pending = _pending.setdefault(id(stream), [b""])
    deadline = time.monotonic() + timeout
    with selectors.DefaultSelector() as selector:
        selector.register(stream.fileno(), selectors.EVENT_READ)
        while True:
            while b"\n" in pending[0]:
                line, pending[0] = pending[0].split(b"\n", 1)
                if text in line.decode(errors="replace"):
                    return line.decode(errors="replace")
            left = deadline - time.monotonic()
            if left <= 0 or not selector.select(left):
                return None
            chunk = os.read(stream.fileno(), 65536)
            if not chunk:
                return None
            pending[0] += chunk


_pending: dict[int, list[bytes]] = {}  # by the stream's identity: bytes read, no line yet


def test_the_rf_module_says_at_once_that_its_port_is_missing_and_fails(system_file):
    rf = _mi20("rf", "--config", str(_missing_radio(system_file)))
    with _reaped(rf):
        # no commands are needed for it to try the port: it says so while running ...
        assert _line_with(rf.stderr, "radio port /dev/ttyDOESNOTEXIST", 60.0)
        os.killpg(rf.pid, signal.SIGINT)
        _, stderr = rf.communicate(timeout=30.0)
    # ... and ends non-zero with one line naming the port and the reason
    assert rf.returncode == 1
    assert ("mi20 rf: the radio port /dev/ttyDOESNOTEXIST never opened:" in stderr
            and "No such file or directory" in stderr)
    assert "Traceback" not in stderr


def test_mi20_launch_whose_radio_never_opened_ends_non_zero_naming_it(system_file):
    launched = _launch(_missing_radio(system_file), "3")
    stdout, stderr = launched.communicate(timeout=120.0)
    assert launched.returncode == 1
    assert "4/5" in stdout and ("rf (exit code 1; its last words: mi20 rf: the radio port "
                                "/dev/ttyDOESNOTEXIST never opened") in stdout
    assert "mi20 rf: the radio port /dev/ttyDOESNOTEXIST never opened" in stderr


def test_a_module_started_by_hand_reports_a_line_a_second_with_v(system_file):
    import zmq

    from mi20.protocol.messages import encode
    from mi20.services.system.handshake import parse_bound
    from mi20.world import VisionFrame

    # two of them side by side: bound to port 0, each gets ports of its own and says which
    quiet = _mi20("vision", "--config", str(system_file))
    # -v logs debug messages too: they go where nobody has to read them
    vision = _mi20("vision", "-v", "--config", str(system_file), stderr=subprocess.DEVNULL)
    context = zmq.Context()
    camera = context.socket(zmq.PUB)
    camera.setsockopt(zmq.LINGER, 0)
    with _reaped(quiet, vision):
        try:
            bound = _line_with(vision.stdout, "mi20 vision bound: ", 60.0)
            assert bound is not None
            assert _line_with(vision.stdout, "mi20 vision: 0 in, 0 out, 0 errors", 60.0)
            camera.connect(parse_bound("vision", bound)["camera"])
            frame, line = 0, None
            while line is None and frame < 600:  # until a frame got through the subscription
                frame += 1
                camera.send(encode(VisionFrame(timestamp=frame / 30.0, frame_number=frame)))
                line = _line_with(vision.stdout, "mi20 vision:", 2.0)
                line = line if line and not line.startswith("mi20 vision: 0 in") else None
            assert line and " out, 0 errors, latency " in line
            for process in (quiet, vision):
                os.killpg(process.pid, signal.SIGINT)
            quiet_out, _ = quiet.communicate(timeout=30.0)
            vision.communicate(timeout=30.0)
        finally:
            context.destroy(linger=0)
    # without -v a module prints nothing while it runs, but where it bound port 0
    [only] = quiet_out.splitlines()
    assert parse_bound("vision", only).keys() == {"camera", "vision"}
    assert (quiet.returncode, vision.returncode) == (0, 0)


def _child(parent: int, module: str) -> int | None:
    """The pid of ``mi20 MODULE`` started by process ``parent``, if it runs."""
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            ppid = int(stat.read_text().rsplit(")", 1)[1].split()[1])
            command = (stat.parent / "cmdline").read_bytes().split(b"\0")
        except (OSError, IndexError, ValueError):
            continue
        if ppid == parent and module.encode() in command:
            return int(stat.parent.name)
    return None


def test_a_module_killed_under_mi20_launch_is_named_with_its_signal(system_file):
    launched = _launch(system_file)
    with _reaped(launched):
        system = _linked(launched, system_file)
        assert _first_message(system.links.world, 120.0)
        estimator = _child(launched.pid, "estimator")
        assert estimator is not None
        os.kill(estimator, signal.SIGKILL)  # it says nothing: it has no chance to
        stdout, stderr = launched.communicate(timeout=60.0)
        stdout = _rest(launched.stdout, stdout)
    assert launched.returncode == 1, stdout + stderr
    assert "mi20 launch: estimator (killed by SIGKILL, with no message) stopped before the " \
           "end" in stdout
    assert "its last words" not in stdout and "Traceback" not in stdout + stderr


def test_mi20_status_watches_mi20_run_as_it_watches_launch(system_file, tmp_path, capsys):
    from mi20.services.cli import main

    ran = _mi20("run", "--config", str(system_file), "--duration", "300")
    with _reaped(ran):
        # its world-state and truth links on port 0: it says where they bound
        line = _line_with(ran.stdout, "mi20 run: status links ", 120.0)
        assert line is not None, "mi20 run never said where mi20 status finds it"
        links = dict(item.split("=", 1) for item in line.split("status links ", 1)[1].split())
        watched = tmp_path / "watched.toml"
        watched.write_text(f'[links]\nworld = "{links["world"]}"\ntruth = "{links["truth"]}"\n')
        assert main(["status", "--config", str(watched), "--duration", "2", "--wait", "60"]) == 0
        out = capsys.readouterr().out
        os.killpg(ran.pid, signal.SIGINT)  # Ctrl-C in its terminal
        stdout, stderr = ran.communicate(timeout=60.0)
    summary = out.strip().splitlines()[-1]
    frames = int(summary.split("mi20 status: ", 1)[1].split()[0])
    assert frames > 30 and ", 0 ID swaps against the truth;" in summary, summary
    assert "mi20 status:" in out and "mi20 launch:" not in out  # its table is its own
    assert ran.returncode == 0 and "Summary" in stdout, stdout + stderr


def test_a_one_line_error_stays_one_line_in_a_log_80_columns_wide(system_file):
    import socket

    with socket.socket() as first:  # the world link of a system already running
        first.bind(("127.0.0.1", 0))
        first.listen()
        world = f"tcp://127.0.0.1:{first.getsockname()[1]}"
        system_file.write_text(system_file.read_text().replace(
            'world = "tcp://127.0.0.1:0"', f'world = "{world}"'))
        second = subprocess.run(
            [sys.executable, "-m", "mi20.services.cli", "launch", "--config", str(system_file)],
            capture_output=True, text=True, timeout=60, env={**os.environ, "COLUMNS": "80"})
    assert second.returncode == 2
    [line] = second.stdout.splitlines()  # however long, as a log keeps it
    assert line == (f"mi20 launch: {world} (the estimator's world link) is in use: is "
                    "another mi20 running on this PC?")
