"""Networked mode: every module its own process, linked over loopback TCP, each bound to
port 0 (any free port) and told its peers' ports by the launcher."""

import asyncio
import socket
import sys
from pathlib import Path

import pytest
from processes import write_bound

from mi20.services.system.config import SimServiceConfig, load_system
from mi20.services.system.handshake import resolved_system
from mi20.services.system.replay import read_log, replay
from mi20.services.system.supervisor import launch

ROOT = Path(__file__).resolve().parents[2]


def test_the_shipped_system_files_load():
    for path in [ROOT / "configs" / "system.toml", *(ROOT / "configs" / "modules").glob("*.toml")]:
        system, estimator = load_system(path)
        assert system.links.camera.startswith("tcp://127.0.0.1:")
        assert estimator.field.size == "5x5"
        assert system.sim == SimServiceConfig()  # the [sim] section shows the defaults


@pytest.mark.timeout(120)
def test_five_processes_over_tcp_keep_the_ids_and_exit_cleanly(system_file):
    """Five processes launched; beside them, once they run, mi20 status watches the same
    system from outside (starting nothing) and sums up in one line, exit 0. The estimator
    records the run, and its replay is the run again, bit for bit."""
    system, _ = load_system(system_file)
    log = system_file.with_name("game.log")

    async def scenario():
        running, linked = asyncio.Event(), {}
        launched = asyncio.create_task(launch(system_file, system, duration=8.0,
                                              show=lambda _: running.set(),
                                              linked=linked.update, record=log))
        await asyncio.wait_for(running.wait(), 90.0)
        # the modules bound port 0: status finds them where launch said they are
        bound = write_bound(system_file, resolved_system(system, linked))
        status = await asyncio.create_subprocess_exec(
            sys.executable, "-m", "mi20.services.cli", "status", "--config",
            str(bound), "--duration", "2", stdout=asyncio.subprocess.PIPE,
            stderr=asyncio.subprocess.STDOUT)
        out, _ = await asyncio.wait_for(status.communicate(), 60.0)
        return await launched, status.returncode, out.decode()

    result, status_code, status_out = asyncio.run(scenario())
    assert status_code == 0, status_out
    assert status_out.strip().splitlines()[-1].startswith("mi20 status: ")
    assert "world states in" in status_out and "ID swaps against the truth" in status_out
    assert result["clean"] == 5  # every module stopped on SIGTERM with exit code 0
    assert result["frames"] > 10  # world states came through the TCP links
    assert result["swaps"] == 0
    # judged against their frames' truth: all but the few before the truth link was up
    # (a third of a second at 30 frames/s: under load its handshake comes late)
    assert result["frames"] - 10 <= result["checked"] <= result["frames"]
    assert result["corrected"] > 5  # the pairs met and pushed, seen through TCP
    assert 8.0 <= result["seconds"] < 9.5  # counted from the first world state (0.1-s polls)
    p50, p99 = result["world_latency"]  # vision receipt -> world state at the launcher
    assert 0 < p50 <= p99 < 1.0
    replayed = replay(read_log(log))
    assert replayed.error is None and replayed.states > 100 and replayed.all_identical


def test_a_module_with_a_bad_config_says_which_key(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[links]\ncamera = 'http://example'\n")
    import subprocess

    done = subprocess.run([sys.executable, "-m", "mi20.services.cli", "vision", "--config",
                           str(bad)], capture_output=True, text=True, timeout=60)
    assert done.returncode == 2
    assert "links.camera" in done.stdout + done.stderr


@pytest.mark.timeout(120)
def test_a_module_that_cannot_start_is_named_and_the_rest_are_stopped(system_file, capfd):
    """Another program holds the vision receiver's port: vision says so and exits 2, and
    launch stops the others instead of running on without it."""
    with socket.socket() as squatter:
        squatter.bind(("127.0.0.1", 0))
        squatter.listen()
        system_file.write_text(system_file.read_text().replace(
            'vision = "tcp://127.0.0.1:0"',
            f'vision = "tcp://127.0.0.1:{squatter.getsockname()[1]}"'))
        system, _ = load_system(system_file)
        result = asyncio.run(launch(system_file, system, duration=30.0))
    assert result["failed"] == ["vision"]
    assert result["frames"] == 0 and result["clean"] == 4
    err = capfd.readouterr().err
    assert "mi20 vision: cannot open its links or port" in err and "Traceback" not in err


def test_the_busy_check_names_a_held_port_and_passes_over_wildcards(system_file):
    from mi20.services.system.supervisor import busy_addresses

    assert busy_addresses(load_system(system_file)[0]) == []  # port 0: nothing to check
    with socket.socket() as holder:
        holder.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        holder.bind(("127.0.0.1", 0))
        holder.listen()
        wheels = f"tcp://127.0.0.1:{holder.getsockname()[1]}"
        system_file.write_text(system_file.read_text().replace(
            'wheels = "tcp://127.0.0.1:0"', f'wheels = "{wheels}"'))
        system, _ = load_system(system_file)
        assert busy_addresses(system) == [(wheels, "the decision module's wheels link")]
    system_file.write_text(system_file.read_text().replace(system.links.world,
                                                           "tcp://127.0.0.1:*"))
    assert busy_addresses(load_system(system_file)[0]) == []  # any port: nothing to check

