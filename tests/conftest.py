"""Shared test settings: hypothesis profiles and the reference collision cases (a copy of
shared/design/collision-cases.json in tests/data, so that a clone tests on its own)."""

import json
import os
import socket
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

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


def _free_ports(n):
    """n TCP ports free on loopback now (the modules bind them by number)."""
    sockets = [socket.socket() for _ in range(n)]
    for s in sockets:
        s.bind(("127.0.0.1", 0))
    ports = [s.getsockname()[1] for s in sockets]
    for s in sockets:
        s.close()
    return ports


@pytest.fixture
def system_file(tmp_path):
    """A system file for the networked modules, every link and the dongle on free ports."""
    camera, vision, world, wheels, truth, dongle = _free_ports(6)
    path = tmp_path / "system.toml"
    path.write_text(f"""
estimator = "{ROOT / 'configs' / 'estimator.toml'}"
[links]
camera = "tcp://127.0.0.1:{camera}"
vision = "tcp://127.0.0.1:{vision}"
world = "tcp://127.0.0.1:{world}"
wheels = "tcp://127.0.0.1:{wheels}"
truth = "tcp://127.0.0.1:{truth}"
[radio]
port = "socket://127.0.0.1:{dongle}"
dongle_port = {dongle}
""")
    return path
