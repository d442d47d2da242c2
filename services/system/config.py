"""Configuration of the networked system: where each link lives, the radio, the decision
policy, and which estimator configuration to use. One TOML file serves every module (each
reads what it needs); configs/ holds one per module and one for the whole set. A table the
core uses is the core's own dataclass (``[decision]``, ``[autoreid]``, ``[latency]``); the
others belong to the shells and are defined here (naming: ``mi20.estimator.settings``)."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

from mi20.checks import InvalidSetting, require
from mi20.estimator.settings import (
    ConfigError,
    EstimatorConfig,
    from_mapping,
    load_config,
    read_toml,
)
from mi20.field import Field
from mi20.geometry import Pose
from mi20.runtime.autoreid import AutoReidConfig
from mi20.runtime.camera_health import HealthConfig
from mi20.runtime.cameras import CameraFault
from mi20.runtime.compensation import LatencyConfig
from mi20.runtime.start import RULES, overlapping
from mi20.services.multicast import is_ipv4, is_local_interface, is_multicast
from mi20.services.nodes.radio_port import port_url_problem
from mi20.services.security import is_loopback, missing_keys
from mi20.services.web.access import token_problem
from mi20.team.decision import DecisionConfig

MODULES = ("sim", "vision", "estimator", "decision", "rf")
LINK_KEYS = ("camera", "vision", "world", "wheels", "truth", "control")


@dataclass(frozen=True, slots=True)
class LinksConfig:
    """ZeroMQ URLs of the links. Publishers bind, except cameras, which connect to the
    vision receiver's ``camera`` address. ``truth`` may be '' (the simulator publishes no
    truth; status tools then have none to compare with). ``control`` is where the
    estimator answers re-identification requests (``mi20 assign``)."""

    camera: str = "tcp://127.0.0.1:5601"
    vision: str = "tcp://127.0.0.1:5602"
    world: str = "tcp://127.0.0.1:5603"
    wheels: str = "tcp://127.0.0.1:5604"
    truth: str = "tcp://127.0.0.1:5605"
    control: str = "tcp://127.0.0.1:5606"

    def __post_init__(self) -> None:
        for name in LINK_KEYS:
            url = getattr(self, name)
            if name == "truth" and url == "":
                continue  # no truth link: nothing outside the simulator needs it
            require(url.startswith(("tcp://", "inproc://", "ipc://")), name,
                    f"{url!r} is not a tcp://, ipc:// or inproc:// URL")


    def by_key(self) -> dict[str, str]:
        """The links that exist, by their ``[links]`` key."""
        return {name: getattr(self, name) for name in LINK_KEYS if getattr(self, name)}


@dataclass(frozen=True, slots=True)
class SecurityConfig:
    """``keys``: the folder of the modules' CURVE key pairs (``mi20 keys``), relative to the
    system file; '' for none, which is allowed only while every link stays on this host."""

    keys: str = ""


@dataclass(frozen=True, slots=True)
class RadioConfig:
    """The serial port the broadcaster opens (a device path, or ``socket://`` to the mock
    dongle, which listens on ``dongle_host:dongle_port``) at ``baudrate``, its tick and its
    watchdog; or ``firasim://HOST:PORT``, FIRASim's command port (the simulated field
    playing FIRASim listens there on ``dongle_host:dongle_port``)."""

    port: str = "socket://127.0.0.1:5610"
    baudrate: int = 115200
    dongle_host: str = "127.0.0.1"
    dongle_port: int = 5610
    period: float = 1 / 60
    stale_after: float = 0.1
    firasim_wheel_radius: float = 0.02  # m: wheel speeds to FIRASim's rad/s (firasim://)

    def __post_init__(self) -> None:
        require(self.firasim_wheel_radius > 0, "firasim_wheel_radius", "must be positive")
        problem = port_url_problem(self.port)
        require(problem is None, "port", problem or "")
        require(self.baudrate > 0, "baudrate", "must be positive")
        require(0 <= self.dongle_port < 65536, "dongle_port",
                "must be a TCP port (0: any free one, under mi20 launch)")
        require(self.period > 0, "period", "must be positive")
        require(self.stale_after > 0, "stale_after", "must be positive")


@dataclass(frozen=True, slots=True)
class SimServiceConfig:
    """The simulated field as hardware: camera rate (frames/s), own robots (2, 4 or more,
    started in facing pairs), opponents started in a row along the bottom wall, the ball
    (``ball``: on the centre spot, the opponents playing it at our goal and a goal putting
    it back; without it the opponents stand still), a file to write the pipeline latencies
    to on shutdown ('' for none), and, when the vision source is SSL-Vision, how many
    cameras it has, how far (m) each sees into its neighbours' and what is wrong with
    them (``[[sim.faults]]``: ``mi20.runtime.cameras.CameraFault``)."""

    camera_rate: float = 30.0
    own: int = 4
    opponents: int = 4
    ball: bool = True
    latency_log: str = ""
    cameras: int = 1  # speaking SSL-Vision: cameras side by side along the field
    overlap: float = 0.2  # m each camera sees into its neighbour's strip
    faults: tuple[CameraFault, ...] = ()  # speaking SSL-Vision: faults injected

    def __post_init__(self) -> None:
        require(0 < self.camera_rate <= 200, "camera_rate", "must lie in (0, 200] frames/s")
        require(1 <= self.cameras <= 8, "cameras", "must be 1 to 8 cameras")
        for k, fault in enumerate(self.faults):
            require(fault.camera < self.cameras, f"faults[{k}].camera",
                    f"camera {fault.camera} is not one of the {self.cameras} cameras "
                    "(from 0)")
        faulty = [f.camera for f in self.faults]
        require(len(set(faulty)) == len(faulty), "faults", "one entry per camera")
        require(self.overlap >= 0, "overlap", "must be 0 m or more")
        require(1 <= self.own <= 11, "own", "must be 1 to 11 robots")
        require(0 <= self.opponents <= 11, "opponents", "must be 0 to 11 robots")

    def own_start(self) -> dict[int, Pose]:
        """Own robots 1..n in facing pairs 0.9 m apart, the rows 0.25 m apart about the
        centre line: how the operator places them; the estimator is given the same poses."""
        rows = math.ceil(self.own / 2)
        out = {}
        for k in range(self.own):
            side = -1.0 if k % 2 == 0 else 1.0
            y = 0.25 * (k // 2 - (rows - 1) / 2)
            out[k + 1] = Pose(0.45 * side, y, 0.0 if side < 0 else math.pi)
        return out

    def opponents_start(self, field_: Field) -> dict[int, Pose]:
        """Opponents standing in a row 0.1 m from the bottom wall, spread along it."""
        span = field_.length / 2 - 0.15
        n = self.opponents
        return {k + 1: Pose(-span + 2 * span * k / (n - 1) if n > 1 else 0.0,
                            -field_.width / 2 + 0.1, math.pi / 2) for k in range(n)}


def _multicast(address: str, port: int, interface: str) -> None:
    """InvalidSetting naming the key if these make no multicast group on an interface."""
    require(is_multicast(address), "group", f"{address!r} is not an IPv4 multicast group "
            "(224.0.0.0 to 239.255.255.255)")
    require(0 <= port < 65536, "port", "must be a UDP port (0: any free one)")
    require(is_ipv4(interface) and interface != "0.0.0.0", "interface",
            f"{interface!r} is not the IPv4 address of an interface of this host "
            "(127.0.0.1: this host only)")
    require(is_local_interface(interface), "interface",
            f"{interface} is not the address of an interface of this host")


#: Where the vision receiver's camera frames come from.
VISION_SOURCES = ("mi20", "ssl-vision", "firasim")
TEAM_COLOURS = ("blue", "yellow")
#: How own robots are told apart: by place alone, or by the ids the vision system gives.
IDENTITIES = ("anonymous", "vision")


@dataclass(frozen=True, slots=True)
class VisionConfig:
    """The vision receiver's source: ``mi20`` (msgpack frames on the camera link),
    ``ssl-vision`` (SSL-Vision's packets on a multicast ``group``/``port``, joined on
    ``interface``) or ``firasim`` (FIRASim's frames on ``firasim_group``/``firasim_port``,
    with Gaussian ``noise`` (m) and ``noise_theta`` (rad) added if asked). ``own`` is our
    team's colour; ``identity`` how robots are told apart: ``anonymous`` (by place alone:
    identical robots, the paper's case) or ``vision`` (the ids in the packets, where they
    name a tracked robot; the estimator still tracks and corrects collisions). Cameras'
    frames captured within ``merge_window``
    (s) are one frame; two cameras' detections within ``fuse_radius`` (m) one robot. Each
    camera's health is measured (``camera_health``): a camera whose calibration is more
    than ``max_overlap_offset`` (m) off the cameras it overlaps weighs ``flagged_weight``
    in the fusion; ``camera_rate`` is the cameras' nominal rate (0: their median);
    ``max_camera_lag`` (s) the most a camera's latency may exceed the others';
    ``max_clock_offset`` (s) the most its clock may be off theirs (the offset is taken off
    its times before merging, the camera off its calibration weighted down and a lagging
    one waited for, unless ``heed_health`` is false)."""

    source: str = "mi20"
    group: str = "224.5.23.2"
    port: int = 10006
    interface: str = "127.0.0.1"
    own: str = "blue"
    identity: str = "anonymous"
    merge_window: float = 0.008
    fuse_radius: float = 0.05
    firasim_group: str = "224.0.0.1"
    firasim_port: int = 10002
    noise: float = 0.0
    noise_theta: float = 0.0
    camera_rate: float = 0.0
    max_overlap_offset: float = 0.02
    max_camera_lag: float = 0.01
    max_clock_offset: float = 0.004
    flagged_weight: float = 0.1
    heed_health: bool = True

    def __post_init__(self) -> None:
        try:
            self.camera_health()
        except InvalidSetting as exc:
            raise InvalidSetting(_HEALTH_KEYS.get(exc.key, exc.key), exc.message) from None
        require(self.source in VISION_SOURCES, "source",
                f"{self.source!r} is not one of " + ", ".join(VISION_SOURCES))
        _multicast(self.group, self.port, self.interface)
        try:
            _multicast(self.firasim_group, self.firasim_port, self.interface)
        except InvalidSetting as exc:
            raise InvalidSetting(f"firasim_{exc.key}" if exc.key != "interface" else exc.key,
                                 exc.message) from None
        require(self.noise >= 0, "noise", "must be 0 m or more")
        require(self.noise_theta >= 0, "noise_theta", "must be 0 rad or more")
        require(self.own in TEAM_COLOURS, "own", f"{self.own!r} is not blue or yellow")
        require(self.identity in IDENTITIES, "identity", f"{self.identity!r} is not one of "
                + ", ".join(IDENTITIES))
        require(self.merge_window > 0, "merge_window", "must be positive")
        require(self.fuse_radius > 0, "fuse_radius", "must be positive")

    def camera_health(self) -> HealthConfig:
        """What a healthy camera is, by these settings (the rest the core's defaults)."""
        return HealthConfig(nominal_rate=self.camera_rate, max_offset=self.max_overlap_offset,
                            max_lag=self.max_camera_lag, max_clock_offset=self.max_clock_offset,
                            flagged_weight=self.flagged_weight)


#: ``HealthConfig``'s names of the ``[vision]`` keys it is made from.
_HEALTH_KEYS = {"nominal_rate": "camera_rate", "max_offset": "max_overlap_offset",
                "max_lag": "max_camera_lag", "max_clock_offset": "max_clock_offset",
                "flagged_weight": "flagged_weight"}


@dataclass(frozen=True, slots=True)
class TrackerConfig:
    """The estimate published as the SSL tracker protocol (``publish``), on a multicast
    ``group``/``port``, sent on ``interface`` (127.0.0.1: this host only, TTL 0)."""

    publish: bool = False
    group: str = "224.5.23.2"
    port: int = 10010
    interface: str = "127.0.0.1"

    def __post_init__(self) -> None:
        _multicast(self.group, self.port, self.interface)
        require(self.port > 0, "port", "must be the port the tracker's clients listen on")


@dataclass(frozen=True, slots=True)
class UiConfig:
    """Where the field view (``mi20 ui``, ``--ui``) serves its page: ``host`` (127.0.0.1:
    this PC only; an address of a LAN interface, or 0.0.0.0, to show it to the team) and
    ``port`` (0: any free one, printed at start). Bound beyond loopback, only a page with
    the token steers (others see the field, read-only): ``token`` ('' to make one at start,
    printed once in the page's URL; ``MI20_UI_TOKEN`` overrides it); ``require_token``
    asks for it on loopback too (``mi20.services.web.access``)."""

    host: str = "127.0.0.1"
    port: int = 8020
    token: str = ""
    require_token: bool = False

    def __post_init__(self) -> None:
        require(0 <= self.port <= 65535, "port", "must be a TCP port (0 to 65535)")
        require(bool(self.host.strip()), "host", "must name an address to listen on")
        problem = token_problem(self.token) if self.token else None
        require(problem is None, "token", problem or "")


@dataclass(frozen=True, slots=True)
class StartPose:
    """One own robot's id and where it stands at the start (m, rad)."""

    id: int
    x: float
    y: float
    theta: float = 0.0


@dataclass(frozen=True, slots=True)
class StartConfig:
    """Who is who at the start. ``rule``: ``layout`` (the simulated field's facing pairs,
    as the operator places them), ``poses`` (each ``[[start.own]]`` entry: id, x, y,
    theta), ``left-to-right`` (a kick-off line-up: ids 1 to ``robots`` from left to right
    in the first frame that shows ``robots`` own robots; 0: as many as ``sim.own``), or
    ``vision`` (the ids the vision system gives, from the first frame that labels
    ``robots`` own robots; needs ``[vision] identity = "vision"``)."""

    rule: str = "layout"
    own: tuple[StartPose, ...] = ()
    robots: int = 0

    def __post_init__(self) -> None:
        require(self.rule in RULES, "rule", f"{self.rule!r} is not one of " + ", ".join(RULES))
        require(0 <= self.robots <= 11, "robots", "must be 1 to 11 robots (0: sim.own)")
        if self.rule == "poses":
            require(bool(self.own), "own", "rule 'poses' needs [[start.own]] entries")
        seen: set[int] = set()
        for k, pose in enumerate(self.own):
            require(1 <= pose.id <= 255, f"own[{k}].id", "must be a radio id, 1 to 255")
            require(pose.id not in seen, f"own[{k}].id", f"robot {pose.id} is listed twice")
            seen.add(pose.id)


@dataclass(frozen=True, slots=True)
class SystemConfig:
    """``estimator`` is the estimator's TOML file, relative to this one ('' for defaults)."""

    links: LinksConfig = dataclasses.field(default_factory=LinksConfig)
    radio: RadioConfig = dataclasses.field(default_factory=RadioConfig)
    decision: DecisionConfig = dataclasses.field(default_factory=DecisionConfig)
    sim: SimServiceConfig = dataclasses.field(default_factory=SimServiceConfig)
    security: SecurityConfig = dataclasses.field(default_factory=SecurityConfig)
    vision: VisionConfig = dataclasses.field(default_factory=VisionConfig)
    tracker: TrackerConfig = dataclasses.field(default_factory=TrackerConfig)
    start: StartConfig = dataclasses.field(default_factory=StartConfig)
    latency: LatencyConfig = dataclasses.field(default_factory=LatencyConfig)
    autoreid: AutoReidConfig = dataclasses.field(default_factory=AutoReidConfig)
    ui: UiConfig = dataclasses.field(default_factory=UiConfig)
    estimator: str = ""

    def start_poses(self) -> dict[int, Pose] | None:
        """The own robots' ids and start poses by the start rule; None when the first
        frame decides (``left-to-right``)."""
        if self.start.rule == "poses":
            return {p.id: Pose(p.x, p.y, p.theta) for p in self.start.own}
        if self.start.rule in ("left-to-right", "vision"):
            return None
        return self.sim.own_start()

    @property
    def start_robots(self) -> int:
        """How many own robots the ``left-to-right`` rule waits for."""
        return self.start.robots or self.sim.own

    def __post_init__(self) -> None:
        require(self.start.rule != "vision" or self.vision.identity == "vision", "start.rule",
                "'vision' takes the ids the vision system gives: set [vision] identity = "
                '"vision"')
        for k, target in enumerate(self.decision.targets):
            require(1 <= target.id <= self.sim.own, f"decision.targets[{k}].id",
                    f"robot {target.id} is not one of the {self.sim.own} own robots (sim.own)")

    def check_layout(self, estimator: EstimatorConfig) -> None:
        """InvalidSetting, naming the key, if a goto target or a starting robot lies off the
        estimator's field, or robots would start on top of each other."""
        field_ = estimator.field.build()
        margin = estimator.robot.box.bounding_radius
        limits = (("x", field_.length / 2 - margin), ("y", field_.width / 2 - margin))
        for k, target in enumerate(self.decision.targets):
            for axis, limit in limits:
                value = getattr(target, axis)
                require(abs(value) <= limit, f"decision.targets[{k}].{axis}",
                        f"{value} m is off the field (a robot's centre stays within "
                        f"±{limit:.3f} m)")
        for k, start in enumerate(self.start.own):  # the same robots as the field's own
            for axis, limit in limits:
                require(abs(getattr(start, axis)) <= limit, f"start.own[{k}].{axis}",
                        f"{getattr(start, axis)} m is off the field (a robot's centre stays "
                        f"within ±{limit:.3f} m)")
        own = [(k, Pose(p.x, p.y, p.theta)) for k, p in enumerate(self.start.own)]
        crossing = overlapping(own, estimator.robot.box)  # the boxes, by the estimator's SAT
        if crossing is not None:
            first, second = (self.start.own[i] for i in crossing)
            require(False, f"start.own[{crossing[0]}]", f"robots {first.id} and {second.id} "
                    "would stand on top of each other (their boxes overlap)")
        starts = [("sim.own", p) for p in self.sim.own_start().values()]
        starts += [("sim.opponents", p) for p in self.sim.opponents_start(field_).values()]
        for key, pose in starts:
            for axis, limit in limits:
                require(abs(getattr(pose, axis)) <= limit, key,
                        f"the robots do not fit on a {field_.length} x {field_.width} m "
                        "field in their starting rows")
        for a, (key, first) in enumerate(starts):
            for _, second in starts[a + 1:]:
                require(math.dist((first.x, first.y), (second.x, second.y)) > 2 * margin, key,
                        "so many robots would start on top of each other")


def load_system(path: str | Path) -> tuple[SystemConfig, EstimatorConfig]:
    """The system configuration and the estimator configuration it names."""
    path = Path(path)
    system = from_mapping(SystemConfig, read_toml(path), source=str(path))
    try:
        estimator = (load_config(path.parent / system.estimator) if system.estimator
                     else EstimatorConfig())
    except ConfigError as exc:  # say which file sent us there
        raise ConfigError(f"{path}: estimator: {exc}") from None
    try:
        system.check_layout(estimator)
        system = _with_keys(system, path.parent)
    except InvalidSetting as exc:
        raise ConfigError(f"{path}: {exc.key}: {exc.message}") from None
    return system, estimator


def _with_keys(system: SystemConfig, folder: Path) -> SystemConfig:
    """The system with its keys folder made absolute, after checking it has every key; or,
    without keys, after checking that no link leaves this host (InvalidSetting)."""
    if not system.security.keys:
        for name, url in system.links.by_key().items():
            require(is_loopback(url), f"links.{name}",
                    f"{url} is not on this host, and links across a LAN must be "
                    "authenticated: make keys with 'mi20 keys FOLDER' and set [security] "
                    'keys = "FOLDER"')
        return system
    keys = (folder / system.security.keys).resolve()
    require(keys.is_dir(), "security.keys",
            f"{keys} is not a folder (make it with 'mi20 keys {system.security.keys}')")
    missing = missing_keys(keys)
    require(not missing, "security.keys",
            f"{keys} lacks {', '.join(missing)} (make them with 'mi20 keys')")
    return dataclasses.replace(system, security=SecurityConfig(str(keys)))
