"""End-to-end latency, camera frame out of the simulated field to its radio frame into the
mock dongle, both stamped in the simulator's process: all-in-one (inproc links) and
networked (five processes). Behind ``mi20 bench --pipeline``."""

from __future__ import annotations

import json
import socket
import tempfile
from pathlib import Path

from mi20.config import EstimatorConfig
from mi20.services.system.all_in_one import run_all_in_one
from mi20.services.system.config import DecisionSettings, SimSettings, SystemConfig, load_system
from mi20.services.system.supervisor import launch


async def measure_all_in_one(config: EstimatorConfig, seconds: float) -> list[float]:
    system = SystemConfig(decision=DecisionSettings("hold", probe=True),
                          sim=SimSettings(camera_rate=60.0, own=5, opponents=5))
    summary = await run_all_in_one(config, seconds, None, system)
    return summary.latencies


async def measure_networked(config: EstimatorConfig, seconds: float) -> list[float]:
    with tempfile.TemporaryDirectory() as folder:
        ports = []
        for _ in range(6):
            with socket.socket() as probe:
                probe.bind(("127.0.0.1", 0))
                ports.append(probe.getsockname()[1])
        log = Path(folder) / "latencies.json"
        estimator_file = Path(folder) / "estimator.toml"
        estimator_file.write_text(f'[field]\nsize = "{config.field.size}"\n')
        path = Path(folder) / "system.toml"
        path.write_text(f"""estimator = "estimator.toml"
[links]
camera = "tcp://127.0.0.1:{ports[0]}"
vision = "tcp://127.0.0.1:{ports[1]}"
world = "tcp://127.0.0.1:{ports[2]}"
wheels = "tcp://127.0.0.1:{ports[3]}"
truth = "tcp://127.0.0.1:{ports[4]}"
[radio]
port = "socket://127.0.0.1:{ports[5]}"
dongle_port = {ports[5]}
[decision]
policy = "hold"
probe = true
[sim]
camera_rate = 60.0
own = 5
opponents = 5
latency_log = "{log}"
""")
        system, _ = load_system(path)
        await launch(path, system, seconds)  # counted from the first world state
        return json.loads(log.read_text()) if log.exists() else []
