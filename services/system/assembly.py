"""Building the system's nodes from its configuration: one function for every way of
running them (all in one process, one per process, or a single one by hand)."""

from __future__ import annotations

import zmq.asyncio

from mi20.estimator.settings import EstimatorConfig
from mi20.protocol.ssl_tracker import TrackerSource
from mi20.protocol.ssl_vision import MergeConfig
from mi20.services.multicast import Group
from mi20.services.nodes import (
    DecisionService,
    EstimatorService,
    Node,
    RadioService,
    SimService,
    VisionService,
)
from mi20.services.nodes.league_vision import FiraSimVisionService, SslVisionService
from mi20.services.nodes.sim import FiraSimCamera, FiraSimPort, SslVisionCamera
from mi20.services.recorder import Recorder
from mi20.services.system.config import SystemConfig
from mi20.sim.camera import CameraConfig


def build(module: str, context: zmq.asyncio.Context, system: SystemConfig,
          estimator: EstimatorConfig, dongle_port: int | None = None,
          recorder: Recorder | None = None) -> Node:
    """The node of one module. ``dongle_port`` overrides the simulator's mock dongle port
    (0: any free one, for a system in one process); the estimator logs its run to
    ``recorder``."""
    links, radio, sim, vision = system.links, system.radio, system.sim, system.vision
    own = sim.own_start()
    ssl_group = Group(vision.group, vision.port, vision.interface)
    fira_group = Group(vision.firasim_group, vision.firasim_port, vision.interface)
    yellow = vision.own == "yellow"
    if module == "sim":
        field_ = estimator.field.build()
        camera = (SslVisionCamera(ssl_group, sim.cameras, sim.overlap, vision.own,
                                  faults=sim.faults)
                  if vision.source == "ssl-vision" else None)
        fira = ((FiraSimCamera(fira_group, vision.own),
                 FiraSimPort(yellow, radio.firasim_wheel_radius))
                if vision.source == "firasim" else None)
        return SimService(context, links.camera, field_, own, sim.opponents_start(field_),
                          CameraConfig(rate=sim.camera_rate), truth_url=links.truth or None,
                          dongle=(radio.dongle_host,
                                  radio.dongle_port if dongle_port is None else dongle_port),
                          latency_log=sim.latency_log or None, ssl_vision_camera=camera,
                          firasim_ends=fira, ball=sim.ball, opponents_speed=system.decision.speed)
    if module == "vision":
        if vision.source == "ssl-vision":
            return SslVisionService(context, ssl_group, links.vision, MergeConfig(
                vision.own, vision.merge_window, vision.fuse_radius,
                by_id=vision.identity == "vision", health=vision.camera_health(),
                heed_health=vision.heed_health))
        if vision.source == "firasim":
            return FiraSimVisionService(context, fira_group, links.vision, vision.own,
                                        vision.noise, vision.noise_theta,
                                        with_ids=vision.identity == "vision")
        return VisionService(context, links.camera, links.vision)
    if module == "estimator":
        tracker = system.tracker
        publish = ((Group(tracker.group, tracker.port, tracker.interface),
                    TrackerSource.new(vision.own)) if tracker.publish else None)
        compensation = system.latency if system.latency.compensate else None
        return EstimatorService(context, links.vision, links.wheels, links.world, estimator,
                                system.start_poses(), publish, links.control or None,
                                system.start_robots, compensation,
                                from_ids=system.start.rule == "vision", recorder=recorder,
                                autoreid=system.autoreid if system.autoreid.enabled else None)
    if module == "decision":
        return DecisionService(context, links.world, links.wheels, system.decision,
                               estimator.robot.wheel_base, estimator.field.build())
    if module == "rf":
        return RadioService(context, links.wheels, radio.port, radio.period, radio.stale_after,
                            radio.baudrate, yellow, radio.firasim_wheel_radius)
    raise ValueError(f"unknown module {module!r}")
