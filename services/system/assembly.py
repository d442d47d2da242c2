"""Building the system's nodes from its configuration: one function for every way of
running them (all in one process, one per process, or a single one by hand)."""

from __future__ import annotations

import zmq.asyncio

from mi20.config import EstimatorConfig
from mi20.services.nodes import (
    DecisionService,
    EstimatorService,
    Node,
    RadioService,
    SimService,
    VisionService,
)
from mi20.services.system.config import SystemConfig
from mi20.sim.camera import CameraConfig


def build(module: str, context: zmq.asyncio.Context, system: SystemConfig,
          estimator: EstimatorConfig, dongle_port: int | None = None) -> Node:
    """The node of one module. ``dongle_port`` overrides the simulator's mock dongle port
    (0: any free one, for a system in one process)."""
    links, radio, sim = system.links, system.radio, system.sim
    own = sim.own_start()
    if module == "sim":
        field_ = estimator.field.build()
        return SimService(context, links.camera, field_, own, sim.opponents_start(field_),
                          CameraConfig(rate=sim.camera_rate), truth_url=links.truth or None,
                          dongle=(radio.dongle_host,
                                  radio.dongle_port if dongle_port is None else dongle_port),
                          latency_log=sim.latency_log or None)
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
