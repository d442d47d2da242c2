"""The field view's commands at their edges: an address already taken, a bad --ui, a link
on any free port, and mi20 ui stopped with nothing to show; each one line and an exit code
that tells the truth."""

import os
import signal
import socket
import threading

import pytest

from mi20.services.cli import main
from mi20.services.cli.argtypes import listen_address


@pytest.fixture
def taken():
    """A port something on 127.0.0.1 listens on."""
    holder = socket.socket()
    holder.bind(("127.0.0.1", 0))
    holder.listen()
    yield holder.getsockname()[1]
    holder.close()


@pytest.mark.parametrize(("text", "address"), [
    ("8020", ("", 8020)), ("127.0.0.1:0", ("127.0.0.1", 0)), ("[::1]:9000", ("::1", 9000)),
    ("0.0.0.0:8020", ("0.0.0.0", 8020)),
])
def test_a_listen_address_is_host_and_port(text, address):
    assert listen_address(text) == address


@pytest.mark.parametrize(("args", "message"), [
    (["run", "--ui", "80x"], "'80x' is not a whole number"),
    (["run", "--ui", "127.0.0.1:70000"], "70000 is not a TCP port"),
    (["ui", "--listen", "host:"], "'' is not a whole number"),
])
def test_a_bad_address_is_refused_by_argparse(capsys, args, message):
    with pytest.raises(SystemExit) as done:
        main(args)
    assert done.value.code == 2 and message in capsys.readouterr().err


def test_run_refuses_a_taken_field_view_address_before_starting_anything(taken, capsys):
    assert main(["run", "--ui", f"127.0.0.1:{taken}", "--duration", "1"]) == 2
    out = capsys.readouterr().out
    assert f"mi20 run: 127.0.0.1:{taken} (the field view) is in use" in out
    assert "Summary" not in out  # nothing ran


def test_ui_refuses_a_taken_address_and_a_link_on_any_port(taken, system_file, tmp_path,
                                                          capsys):
    fixed = tmp_path / "fixed.toml"
    fixed.write_text(system_file.read_text().replace("tcp://127.0.0.1:0", "tcp://127.0.0.1:1"))
    assert main(["ui", "--config", str(fixed), "--listen", f"127.0.0.1:{taken}"]) == 2
    assert f"127.0.0.1:{taken} is in use" in capsys.readouterr().out
    assert main(["ui", "--config", str(system_file)]) == 2
    assert "links.camera" not in (out := capsys.readouterr().out) and \
        "is any free port: give the port the running system bound" in out


def test_ui_with_no_system_running_says_so_and_exits_1(system_file, tmp_path, capsys,
                                                       monkeypatch):
    quiet = tmp_path / "quiet.toml"  # links where nothing runs (a port no one holds)
    free = socket.socket()
    free.bind(("127.0.0.1", 0))
    port = free.getsockname()[1]
    free.close()
    quiet.write_text(system_file.read_text().replace("tcp://127.0.0.1:0",
                                                     f"tcp://127.0.0.1:{port}"))
    from mi20.services.cli import ui

    served, printed = threading.Event(), ui.Console.print

    def watched(self, *args, **kwargs):  # Ctrl-C once it says where it serves
        printed(self, *args, **kwargs)
        if args and "field view is at" in str(args[0]):
            served.set()
    monkeypatch.setattr(ui.Console, "print", watched)
    finished = threading.Event()

    def press_ctrl_c():
        if served.wait(30) and not finished.is_set():
            os.kill(os.getpid(), signal.SIGINT)
    user = threading.Thread(target=press_ctrl_c)
    user.start()
    try:
        code = main(["ui", "--config", str(quiet), "--listen", "127.0.0.1:0"])
    finally:
        finished.set()
        served.set()
        user.join()
    assert code == 1
    out = capsys.readouterr().out
    assert f"none came from tcp://127.0.0.1:{port} (is the system running?)" in out


def test_ctrl_c_while_compiling_the_kernels_stops_the_command_cleanly(monkeypatch, capsys):
    from mi20.services.cli import prepare

    def interrupted(_config):
        raise KeyboardInterrupt
    monkeypatch.setattr(prepare, "warm_up", interrupted)
    assert main(["run", "--duration", "1"]) == 130
    assert "mi20 run: interrupted while compiling the estimator's kernels; nothing was " \
           "started" in capsys.readouterr().out


def test_run_with_its_page_port_taken_says_one_thing_and_exits_2(taken, tmp_path, capsys):
    """Another mi20 holds both the field view's port and the control link: the field view
    is what stops it, said first and alone (not 'running without the control link')."""
    with socket.socket() as control:
        control.bind(("127.0.0.1", 0))
        control.listen()
        system = tmp_path / "system.toml"
        system.write_text(f'[links]\ncontrol = "tcp://127.0.0.1:{control.getsockname()[1]}"\n')
        assert main(["run", "--config", str(system), "--ui", f"127.0.0.1:{taken}",
                     "--duration", "1"]) == 2
    [line] = capsys.readouterr().out.splitlines()
    assert line.startswith(f"mi20 run: 127.0.0.1:{taken} (the field view) is in use")
    assert "--ui another port" in line


@pytest.mark.parametrize("terminal", [False, True])
def test_status_with_nothing_running_says_so_in_its_first_line(terminal, tmp_path, capsys,
                                                               monkeypatch):
    import re

    if terminal:
        monkeypatch.setenv("FORCE_COLOR", "1")  # a terminal, as rich sees it
    system = tmp_path / "system.toml"
    system.write_text('[links]\nworld = "ipc://' + str(tmp_path / "nobody") + '"\ntruth = ""\n')
    assert main(["status", "--config", str(system), "--wait", "0.2"]) == 1
    said = capsys.readouterr()
    out = re.sub(r"\x1b\[[0-9;?]*[A-Za-z]|\r", "", said.out)
    assert out.startswith("mi20 status: no world state on ipc://") and out.count("\n") == 1
    # while it waited, stderr said on what and how long, before any wait (issue 20)
    err = re.sub(r"\x1b\[[0-9;?]*[A-Za-z]|\r", "", said.err)
    assert err == (f"mi20 status: watching ipc://{tmp_path / 'nobody'} (world states) for up "
                   "to 0.2 s for the first\n")


def test_status_stopped_before_any_world_state_says_so_not_that_it_waited_in_vain(tmp_path):
    """Ctrl-C two seconds into a 30 s wait: it said 'no world state ... in 30 s' and exit 1;
    it stopped as asked, before anything came (exit 0, as launch)."""
    import subprocess
    import sys

    system = tmp_path / "system.toml"
    system.write_text('[links]\nworld = "ipc://' + str(tmp_path / "nobody") + '"\ntruth = ""\n')
    status = subprocess.Popen([sys.executable, "-m", "mi20.services.cli", "status", "--config",
                               str(system), "--wait", "30"], stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True)
    try:
        assert status.stderr.readline().startswith("mi20 status: watching ipc://")
        status.send_signal(signal.SIGINT)
        out, _ = status.communicate(timeout=20)
    finally:
        status.kill()
    assert status.returncode == 0
    assert out.startswith("mi20 status: stopped after ") and "before any world state" in out
    assert "in 30 s" not in out
