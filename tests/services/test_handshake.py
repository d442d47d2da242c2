"""The two-phase start-up of modules bound to port 0: what each says it bound, what the
supervisor answers, and a module started by hand that cannot know a peer's port."""

import asyncio
import signal
import subprocess
import sys

import pytest

from mi20.services.system.config import SystemConfig, load_system
from mi20.services.system.handshake import (
    HandshakeError,
    addresses_line,
    any_port,
    bound_line,
    parse_addresses,
    parse_bound,
    resolve,
    resolved_system,
)

BOUND = {
    "sim": {"truth": "tcp://127.0.0.1:40005", "dongle": "socket://127.0.0.1:40006"},
    "vision": {"camera": "tcp://127.0.0.1:40001", "vision": "tcp://127.0.0.1:40002"},
    "estimator": {"world": "tcp://127.0.0.1:40003"},
    "decision": {"wheels": "tcp://127.0.0.1:40004"},
    "rf": {},
}


def test_any_port_is_port_0_or_zeromq_s_star():
    assert any_port("tcp://127.0.0.1:0") and any_port("tcp://127.0.0.1:*")
    assert any_port("socket://127.0.0.1:0")
    assert not any_port("tcp://127.0.0.1:5600") and not any_port("inproc://world")
    assert not any_port("/dev/ttyUSB0")


def test_a_bound_line_reads_back_and_other_lines_are_not_one():
    line = bound_line("vision", BOUND["vision"])
    assert line.startswith("mi20 vision bound: ")
    assert parse_bound("vision", line) == BOUND["vision"]
    assert parse_bound("estimator", line) is None  # another module's line
    assert parse_bound("vision", "mi20 vision: 3 in, 3 out, 0 errors") is None
    with pytest.raises(HandshakeError):
        parse_bound("vision", 'mi20 vision bound: ["tcp://127.0.0.1:1"]')


def test_every_link_is_resolved_to_its_binder_s_port_and_the_radio_to_the_dongle():
    system = SystemConfig()  # the radio port is the simulator's dongle (5610)
    zero = resolved_system(system, {})  # nothing bound yet: the system as it was
    assert zero == system
    addresses = resolve(system, BOUND)
    assert addresses == {"truth": "tcp://127.0.0.1:40005", "camera": "tcp://127.0.0.1:40001",
                         "vision": "tcp://127.0.0.1:40002", "world": "tcp://127.0.0.1:40003",
                         "wheels": "tcp://127.0.0.1:40004",
                         "dongle": "socket://127.0.0.1:40006",
                         "radio": "socket://127.0.0.1:40006"}
    bound = resolved_system(system, addresses)
    assert bound.links.world == "tcp://127.0.0.1:40003"
    assert (bound.radio.port, bound.radio.dongle_port) == ("socket://127.0.0.1:40006", 40006)


def test_a_radio_that_is_not_the_dongle_keeps_its_port(tmp_path):
    path = tmp_path / "system.toml"
    path.write_text('[radio]\nport = "/dev/ttyUSB0"\n')
    system, _ = load_system(path)
    addresses = resolve(system, BOUND)
    assert "radio" not in addresses
    assert resolved_system(system, addresses).radio.port == "/dev/ttyUSB0"


def test_the_answer_reads_back_and_nonsense_is_refused():
    assert parse_addresses(addresses_line({"world": "tcp://127.0.0.1:40003"})) == {
        "world": "tcp://127.0.0.1:40003"}
    for bad in (b"", b"not json\n", b'["tcp://127.0.0.1:1"]\n', b'{"world": 5}\n'):
        with pytest.raises(HandshakeError):
            parse_addresses(bad)


def _port_0_file(tmp_path):
    path = tmp_path / "system.toml"
    path.write_text('[links]\ncamera = "tcp://127.0.0.1:0"\nvision = "tcp://127.0.0.1:0"\n'
                    'world = "tcp://127.0.0.1:0"\nwheels = "tcp://127.0.0.1:0"\n'
                    'truth = "tcp://127.0.0.1:0"\ncontrol = "tcp://127.0.0.1:0"\n'
                    '[radio]\nport = "socket://127.0.0.1:0"\n'
                    "dongle_port = 0\n")
    return path


def test_a_module_started_by_hand_cannot_connect_to_any_port_and_says_so(tmp_path):
    path = _port_0_file(tmp_path)
    done = subprocess.run([sys.executable, "-m", "mi20.services.cli", "decision", "--config",
                           str(path)], capture_output=True, text=True, timeout=60)
    assert done.returncode == 2
    assert done.stderr.strip() == (
        f"mi20 decision: {path}: links.world: tcp://127.0.0.1:0 is any free port, which "
        "only mi20 launch can resolve (it asks the module that binds it); started by hand, "
        "give the peer's real port")


def test_mi20_status_cannot_watch_any_port_and_says_where_to_look(tmp_path):
    path = _port_0_file(tmp_path)
    done = subprocess.run([sys.executable, "-m", "mi20.services.cli", "status", "--config",
                           str(path), "--wait", "1"], capture_output=True, text=True,
                          timeout=60)
    assert done.returncode == 2
    assert f"mi20 status: {path}: links.world: tcp://127.0.0.1:0 is any free port" in \
        done.stdout and "'linked' line" in done.stdout


def test_a_module_told_nothing_by_its_supervisor_ends_with_one_line(tmp_path):
    """Standard input closed before the addresses came: one line, exit 2, no traceback."""
    path = _port_0_file(tmp_path)
    done = subprocess.run([sys.executable, "-m", "mi20.services.cli", "estimator",
                           "--config", str(path), "--handshake"], input="",
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 2, done.stderr
    assert parse_bound("estimator", done.stdout.strip())["world"].startswith(
        "tcp://127.0.0.1:")
    assert "closed standard input before sending the peers' addresses" in done.stderr
    assert "Traceback" not in done.stderr


@pytest.mark.asyncio
async def test_sigterm_while_waiting_for_the_peers_stops_it_cleanly(tmp_path):
    path = _port_0_file(tmp_path)
    process = await asyncio.create_subprocess_exec(
        sys.executable, "-m", "mi20.services.cli", "vision", "--config", str(path),
        "--handshake", stdin=asyncio.subprocess.PIPE, stdout=asyncio.subprocess.PIPE,
        stderr=asyncio.subprocess.PIPE)
    try:
        line = await asyncio.wait_for(process.stdout.readline(), 60.0)
        assert parse_bound("vision", line.decode().strip()) is not None  # waiting now
        process.send_signal(signal.SIGTERM)
        _, err = await asyncio.wait_for(process.communicate(), 10.0)
    finally:
        if process.returncode is None:
            process.kill()
            await process.wait()
    assert process.returncode == 0, err.decode()
