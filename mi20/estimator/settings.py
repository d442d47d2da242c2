"""Estimator configuration: frozen dataclasses, loaded from TOML with unknown keys rejected.

Each section is the settings object of the module that uses it; this file only composes them
and reads TOML (``from_mapping`` reads the system file too). Every error names the file and
the key's dotted path.

Names, in every layer: the dataclass a TOML table maps to is ``<Table>Config``
(``[collision]``: ``CollisionConfig``, ``[autoreid]``: ``AutoReidConfig``, ``[radio]``:
``RadioConfig``), a whole file's ``<File>Config`` (``EstimatorConfig``, ``SystemConfig``),
defined once, by the module that uses it: no layer mirrors another's. Settings that code
builds are ``*Config`` too (``WiggleConfig``, ``CameraConfig``); nothing is ``*Settings``.
Exceptions: a table of a model's parameters is the model, named for what it models
(``[drive]``: ``DriveModel``, ``[robot_noise]``: ``RobotNoise``); the system file's ``[sim]``
is ``SimServiceConfig``, beside the simulated physics' ``mi20.sim.physics.SimConfig``; an
entry of an array of tables is named for one entry (``Target``, ``StartPose``).
"""

from __future__ import annotations

import dataclasses
import enum
import math
import tomllib
import types
import typing
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeVar

from mi20.checks import InvalidSetting, require, require_positive
from mi20.collision.correction import CollisionConfig
from mi20.estimator.ball_events import BallEventsConfig
from mi20.estimator.filters import BallNoise, FilterConfig, RobotNoise
from mi20.estimator.gating import GatingConfig
from mi20.estimator.motion import BallModel, DriveModel
from mi20.estimator.trust import TrustConfig
from mi20.field import FIELD_SIZES, Field
from mi20.geometry import MIROSOT_HALF_SIDE, MIROSOT_WHEEL_BASE, Box

T = TypeVar("T")


class ConfigError(ValueError):
    """A configuration file or value that cannot be used; the message names file and key."""


@dataclass(frozen=True, slots=True)
class FieldConfig:
    """Field by MiroSoT size name; any of its dimensions (m) may be set for a custom field:
    ``length``, ``width``, ``goal_width``, ``goal_depth`` (0: closed ends, no goals) and
    ``corner`` (the corner triangles' legs; 0: square corners)."""

    size: str = "5x5"
    length: float | None = None
    width: float | None = None
    goal_width: float | None = None
    goal_depth: float | None = None
    corner: float | None = None

    def __post_init__(self) -> None:
        known = ", ".join(FIELD_SIZES)
        require(self.size in FIELD_SIZES, "size", f"{self.size!r} is not one of {known}")
        for name in ("length", "width"):
            value = getattr(self, name)
            require(value is None or value > 0, name, "must be positive")
        for name in ("goal_width", "goal_depth", "corner"):
            value = getattr(self, name)
            require(value is None or value >= 0, name, "cannot be negative")
        try:
            self.build()
        except ValueError as exc:
            raise InvalidSetting("size", f"with these dimensions: {exc}") from None

    def build(self) -> Field:
        """The field: the named size with the dimensions set here in place of its own."""
        named = FIELD_SIZES[self.size]
        values = {name: getattr(named, name) if getattr(self, name) is None
                  else getattr(self, name)
                  for name in ("length", "width", "goal_width", "goal_depth", "corner")}
        return Field(**values)


@dataclass(frozen=True, slots=True)
class RobotConfig:
    """Own robots' body: half sides (m), mass (kg) and wheel base (m)."""

    half_length: float = MIROSOT_HALF_SIDE
    half_width: float = MIROSOT_HALF_SIDE
    mass: float = 0.5
    wheel_base: float = MIROSOT_WHEEL_BASE

    def __post_init__(self) -> None:
        require_positive(self)

    @property
    def box(self) -> Box:
        """The robot's footprint, for the collision correction."""
        return Box(self.half_length, self.half_width)


@dataclass(frozen=True, slots=True)
class TrackingConfig:
    """Own robots are reported lost after ``lost_after`` s unseen; opponent tracks dropped
    after ``opponent_timeout`` s; opponents are taken to weigh ``opponent_mass`` kg."""

    lost_after: float = 0.5
    opponent_timeout: float = 0.5
    opponent_mass: float = 0.5

    def __post_init__(self) -> None:
        require_positive(self)


@dataclass(frozen=True, slots=True)
class EstimatorConfig:
    """Everything the estimator needs; the defaults are a MiroSoT 5x5 game."""

    field: FieldConfig = dataclasses.field(default_factory=FieldConfig)
    robot: RobotConfig = dataclasses.field(default_factory=RobotConfig)
    drive: DriveModel = dataclasses.field(default_factory=DriveModel)
    ball: BallModel = dataclasses.field(default_factory=BallModel)
    robot_noise: RobotNoise = dataclasses.field(default_factory=RobotNoise)
    ball_noise: BallNoise = dataclasses.field(default_factory=BallNoise)
    collision: CollisionConfig = dataclasses.field(default_factory=CollisionConfig)
    filter: FilterConfig = dataclasses.field(default_factory=FilterConfig)
    gating: GatingConfig = dataclasses.field(default_factory=GatingConfig)
    tracking: TrackingConfig = dataclasses.field(default_factory=TrackingConfig)
    trust: TrustConfig = dataclasses.field(default_factory=TrustConfig)
    ball_events: BallEventsConfig = dataclasses.field(default_factory=BallEventsConfig)

    def __post_init__(self) -> None:
        field_ = self.field.build()
        robot = self.robot.box
        if 2 * robot.bounding_radius >= min(field_.length, field_.width):
            raise InvalidSetting("robot", "does not fit on the field")


def read_toml(path: str | Path) -> dict[str, Any]:
    """A TOML file's tables; ConfigError (naming the file) if it cannot be read or parsed."""
    path = Path(path)
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read: {exc.strerror or exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: not valid TOML: {exc}") from None


def load_config(path: str | Path) -> EstimatorConfig:
    """Read an estimator configuration from a TOML file."""
    return from_mapping(EstimatorConfig, read_toml(path), source=str(path))


def from_mapping(cls: type[T], data: Mapping[str, Any], source: str, prefix: str = "") -> T:
    """Build the dataclass ``cls`` from a mapping, checking every key and type.

    Parameters
    ----------
    cls : type
        A settings dataclass (its fields annotated, nested dataclasses as tables).
    data : mapping
        Its values, as TOML reads them.
    source : str
        Where they came from (a file name), for the messages.
    prefix : str
        The dotted path of ``data`` within the source.

    Raises
    ------
    ConfigError
        For an unknown or missing key, a value of the wrong type or one the settings
        refuse, naming the source and the key's dotted path.
    """
    if not isinstance(data, Mapping):
        raise ConfigError(f"{source}: {prefix or '(top level)'}: expected a table")
    hints = typing.get_type_hints(cls)
    known = {f.name for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
    for key in data:
        if key not in known:
            where = f"{prefix}.{key}" if prefix else key
            allowed = ", ".join(sorted(known))
            raise ConfigError(f"{source}: {where}: unknown key (known here: {allowed})")
    for f in dataclasses.fields(cls):  # type: ignore[arg-type]
        required = (f.default is dataclasses.MISSING
                    and f.default_factory is dataclasses.MISSING)
        if required and f.name not in data:
            where = f"{prefix}.{f.name}" if prefix else f.name
            raise ConfigError(f"{source}: {where}: missing")
    values = {}
    for key, raw in data.items():
        where = f"{prefix}.{key}" if prefix else key
        values[key] = _convert(hints[key], raw, source, where)
    try:
        return cls(**values)
    except InvalidSetting as exc:
        where = f"{prefix}.{exc.key}" if prefix else exc.key
        raise ConfigError(f"{source}: {where}: {exc.message}") from None
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"{source}: {prefix or '(top level)'}: {exc}") from None


def _convert(kind: Any, raw: Any, source: str, where: str) -> Any:
    """One value checked against its annotated type."""
    if dataclasses.is_dataclass(kind):
        return from_mapping(kind, raw, source, where)
    if typing.get_origin(kind) is tuple:  # tuple[X, ...]: a TOML array, each item checked
        if not isinstance(raw, list):
            raise ConfigError(f"{source}: {where}: expected an array, got "
                              f"{type(raw).__name__} {raw!r}")
        args = typing.get_args(kind)
        if len(args) != 2 or args[1] is not Ellipsis:
            raise TypeError(f"{where}: only tuple[X, ...] settings can be read, not {kind}")
        item = args[0]
        return tuple(_convert(item, value, source, f"{where}[{k}]")
                     for k, value in enumerate(raw))
    options = typing.get_args(kind) if isinstance(kind, types.UnionType) else (kind,)
    if raw is None and type(None) in options:
        return None
    for option in options:
        if option is type(None):
            continue
        if isinstance(option, type) and issubclass(option, enum.Enum):
            try:
                return option(raw)
            except ValueError:
                choices = ", ".join(repr(m.value) for m in option)
                raise ConfigError(
                    f"{source}: {where}: {raw!r} is not one of {choices}"
                ) from None
        if option is float and isinstance(raw, int | float) and not isinstance(raw, bool):
            if not math.isfinite(raw):
                raise ConfigError(f"{source}: {where}: must be a finite number")
            return float(raw)
        if option is int and isinstance(raw, int) and not isinstance(raw, bool):
            return raw
        if option in (str, bool) and isinstance(raw, option):
            return raw
    names = " or ".join(getattr(o, "__name__", str(o)) for o in options if o is not type(None))
    raise ConfigError(f"{source}: {where}: expected {names}, got {type(raw).__name__} {raw!r}")


def to_mapping(settings: Any) -> Any:
    """A settings dataclass as plain data (maps, lists, numbers, strings), which
    ``from_mapping`` reads back to an equal object: for recording the configuration a game
    was played with."""
    if dataclasses.is_dataclass(settings):
        return {f.name: to_mapping(getattr(settings, f.name))
                for f in dataclasses.fields(settings)}
    if isinstance(settings, enum.Enum):
        return settings.value
    if isinstance(settings, tuple | list):
        return [to_mapping(item) for item in settings]
    return settings
