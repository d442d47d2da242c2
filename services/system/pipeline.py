"""End-to-end latency, camera frame out of the simulated field to its radio frame into the
mock dongle, both stamped in the simulator's process: all-in-one (inproc links) and
networked (five processes). Behind ``mi20 bench --pipeline``."""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

from mi20.estimator.settings import EstimatorConfig
from mi20.services.system.all_in_one import run_all_in_one
from mi20.services.system.config import SimServiceConfig, SystemConfig, load_system
from mi20.services.system.supervisor import launch
from mi20.team.decision import DecisionConfig


class PipelineError(RuntimeError):
    """A measurement that produced no figures, with the reason."""


async def measure_all_in_one(config: EstimatorConfig, seconds: float) -> list[float]:
    """Latencies (s) of ``seconds`` of 5v5 at 60 frames/s with every node in this process.
    The field has no ball (both modes): the opponents stand still as the robots do, and
    every round measures the same frames (no ball game that differs from round to round)."""
    system = SystemConfig(decision=DecisionConfig("hold", probe=True),
                          sim=SimServiceConfig(camera_rate=60.0, own=5, opponents=5,
                                               ball=False))
    summary = await run_all_in_one(config, seconds, None, system)
    if not summary.latencies:
        raise PipelineError(f"no radio frame answered a camera frame in {summary.frames} "
                            f"world states; {summary.radio}")
    return summary.latencies


async def measure_networked(config: EstimatorConfig, seconds: float,
                            estimator_file: Path | None = None) -> list[float]:
    """Latencies (s) of ``seconds`` of 5v5 at 60 frames/s, the five modules as processes
    over loopback TCP, with the estimator configured by ``estimator_file`` (default: the
    built-in settings on ``config``'s field)."""
    with tempfile.TemporaryDirectory() as folder:
        log = Path(folder) / "latencies.json"
        if estimator_file is None:
            estimator_file = Path(folder) / "estimator.toml"
            estimator_file.write_text(f'[field]\nsize = "{config.field.size}"\n')
        path = Path(folder) / "system.toml"
        path.write_text(f"""estimator = "{estimator_file.resolve()}"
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
[decision]
policy = "hold"
probe = true
[sim]
camera_rate = 60.0
own = 5
opponents = 5
ball = false
latency_log = "{log}"
""")
        system, _ = load_system(path)
        # counted from the first world state; a first start compiles the estimator's
        # kernels (tens of seconds on a loaded machine), hence the long wait for it
        result = await launch(path, system, seconds, startup_timeout=90.0)
        latencies = json.loads(log.read_text()) if log.exists() else []
        if not latencies:
            raise PipelineError(_why_empty(result, log.exists()))
        return latencies


def _why_empty(result: dict, logged: bool) -> str:
    """Why a networked run gave no latencies, from the supervisor's result."""
    if result["failed"]:
        return "; ".join(f"{name} stopped before the end ({result['endings'][name]})"
                         for name in result["failed"])
    if result["frames"] == 0:
        return "no world state came within 90 s: the modules never linked up"
    if not logged:
        return (f"the simulator wrote no latency log ({', '.join(result['unclean']) or 'it'} "
                "ended badly)")
    return f"no radio frame answered a camera frame in {result['frames']} world states"
