"""One mi20 module as its own process: ``mi20 sim|vision|estimator|decision|rf --config FILE``.

It serves until SIGINT or SIGTERM, then shuts down cleanly (the RF broadcaster sends stop
to every robot on its way out).
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import json
import logging
import os
import signal
import sys
from pathlib import Path

import zmq
import zmq.asyncio

from mi20.config import ConfigError, EstimatorConfig
from mi20.services.modules import (
    DecisionService,
    EstimatorService,
    RadioService,
    SimService,
    VisionService,
)
from mi20.services.rf import PortUrlError
from mi20.services.system_config import MODULES, SystemConfig, load_system
from mi20.sim.camera import CameraConfig

log = logging.getLogger(__name__)

#: The environment variable that names a module's supervisor (``mi20 launch``): the module
#: runs in its own session, out of reach of the terminal's Ctrl-C, and stops by itself
#: when its supervisor is gone.
SUPERVISOR_ENV = "MI20_SUPERVISOR_PID"

HELP = {
    "sim": "the simulated field as hardware: camera frames out, radio frames in",
    "vision": "the vision receiver: camera frames in, checked vision frames out",
    "estimator": "the state estimator: vision frames and wheel commands in, world state out",
    "decision": "the decision stub: world state in, wheel commands out",
    "rf": "the RF broadcaster: wheel commands in, radio frames out on a serial port",
}


def add_parsers(commands: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    for name in MODULES:
        p = commands.add_parser(name, parents=[common], help=HELP[name],
                                description=f"Runs {HELP[name]}, until SIGINT or SIGTERM.")
        p.add_argument("--config", type=Path, default=Path("configs/system.toml"),
                       help="system TOML file (configs/system.toml)")
        p.set_defaults(handler=run, module=name, config_kind="system")


def run(args: argparse.Namespace, _config: EstimatorConfig) -> int:
    try:
        system, estimator = load_system(args.config)
    except ConfigError as exc:
        print(f"mi20 {args.module}: {exc}")
        return 2
    try:
        failure = asyncio.run(serve(args.module, system, estimator,
                                    report_every=1.0 if getattr(args, "verbose", False)
                                    else None))
    except (zmq.ZMQError, OSError) as exc:  # a link or the dongle's port is taken
        print(f"mi20 {args.module}: cannot open its links or port: {exc} (is another mi20 "
              f"{args.module} running, or another program on that port?)", file=sys.stderr)
        return 2
    except PortUrlError as exc:  # a radio port it cannot drive
        print(f"mi20 {args.module}: {exc}", file=sys.stderr)
        return 2
    if failure:
        print(f"mi20 {args.module}: {failure}", file=sys.stderr)
        return 1
    return 0


def build(module: str, context: zmq.asyncio.Context, system: SystemConfig,
          estimator: EstimatorConfig):
    """The service object for one module."""
    links, radio, sim = system.links, system.radio, system.sim
    own = sim.own_start()
    if module == "sim":
        field_ = estimator.field.build()
        return SimService(context, links.camera, field_, own,
                          sim.opponents_start(field_),
                          CameraConfig(rate=sim.camera_rate), truth_url=links.truth or None)
    if module == "vision":
        return VisionService(context, links.camera, links.vision)
    if module == "estimator":
        return EstimatorService(context, links.vision, links.wheels, links.world, estimator,
                                own)
    if module == "decision":
        return DecisionService(context, links.world, links.wheels,
                               system.decision.build(estimator.robot.wheel_base))
    if module == "rf":
        return RadioService(context, links.wheels, radio.port, radio.period, radio.stale_after,
                            radio.baudrate)
    raise ValueError(f"unknown module {module!r}")


async def serve(module: str, system: SystemConfig, estimator: EstimatorConfig,
                report_every: float | None = None) -> str | None:
    """Run one module until a signal asks it to stop; what went wrong for the whole run, if
    anything (a radio port that never opened), or None. With ``report_every`` (s; ``-v``)
    it prints a line of what it did that often, so a module started by hand or in a
    container can be watched."""
    context = zmq.asyncio.Context()
    stop = asyncio.Event()
    loop = asyncio.get_running_loop()
    for sig in (signal.SIGINT, signal.SIGTERM):
        with contextlib.suppress(NotImplementedError, RuntimeError):
            loop.add_signal_handler(sig, stop.set)
    orphaned = asyncio.create_task(_until_orphaned(stop))
    service = build(module, context, system, estimator)
    if isinstance(service, SimService):
        await service.dongle.start(system.radio.dongle_host, system.radio.dongle_port)
    task = asyncio.create_task(service.run(stop))
    log.info("%s running", module)
    reporter = asyncio.create_task(_report(module, service, report_every, stop)) \
        if report_every else None
    await stop.wait()
    if reporter is not None:
        reporter.cancel()
    if isinstance(service, RadioService):
        await asyncio.wait_for(task, 2.0)  # it sends stop to the robots on its way out
    else:
        task.cancel()
        await asyncio.gather(task, return_exceptions=True)
    if isinstance(service, SimService):
        await service.dongle.close()
        if system.sim.latency_log:
            Path(system.sim.latency_log).write_text(json.dumps(service.dongle.latencies))
    orphaned.cancel()
    context.destroy(linger=0)
    if isinstance(service, RadioService):
        return service.failure()
    return None


async def _report(module: str, service, every: float, stop: asyncio.Event) -> None:
    """A line of the module's activity every ``every`` seconds, until stopped."""
    while not stop.is_set():
        with contextlib.suppress(TimeoutError):
            await asyncio.wait_for(stop.wait(), every)
        print(f"mi20 {module}: {service.report()}", flush=True)


async def _until_orphaned(stop: asyncio.Event, every: float = 0.25) -> None:
    """Under a supervisor (``mi20 launch`` names itself in the environment), stop when it
    is gone: the module runs in its own session, so no Ctrl-C or hang-up would reach it."""
    supervisor = os.environ.get(SUPERVISOR_ENV)
    if not supervisor:
        return
    while os.getppid() == int(supervisor):
        await asyncio.sleep(every)
    log.warning("its supervisor (pid %s) is gone: stopping", supervisor)
    stop.set()
