"""Strict TOML configuration: defaults, overrides, and errors that name file and key."""

from pathlib import Path

import pytest

from mi20.collision.correction import CollisionMode
from mi20.estimator.gating import GatingMethod
from mi20.estimator.settings import ConfigError, EstimatorConfig, load_config

CONFIGS = Path(__file__).resolve().parents[3] / "configs"


def _write(tmp_path, text):
    path = tmp_path / "estimator.toml"
    path.write_text(text)
    return path


def test_the_shipped_file_is_the_defaults():
    assert load_config(CONFIGS / "estimator.toml") == EstimatorConfig()


def test_the_shipped_file_writes_out_every_key():
    """Every section and key of the configuration appears in the shipped file (optional
    overrides as comments), so that a user reading it sees every setting there is."""
    import dataclasses
    import re

    text = (CONFIGS / "estimator.toml").read_text()
    sections = {m.group(1): m.start() for m in re.finditer(r"^\[(\w+)\]", text, re.M)}
    order = [*sorted(sections.values()), len(text)]
    missing = []
    for section in dataclasses.fields(EstimatorConfig):
        if section.name not in sections:
            missing.append(f"[{section.name}]")
            continue
        start = sections[section.name]
        body = text[start:order[order.index(start) + 1]]
        for key in dataclasses.fields(section.default_factory()):
            if not re.search(rf"^#?\s*{key.name}\s*=", body, re.M):
                missing.append(f"{section.name}.{key.name}")
    assert not missing, f"not in configs/estimator.toml: {missing}"


def test_an_empty_file_gives_the_defaults(tmp_path):
    assert load_config(_write(tmp_path, "")) == EstimatorConfig()


def test_values_override_the_defaults(tmp_path):
    config = load_config(_write(tmp_path, """
[field]
size = "7x7"
[collision]
mode = "no-physics"
restitution = 0
[gating]
method = "global"
"""))
    assert config.field.build().length == 2.80
    assert config.collision.mode is CollisionMode.NO_PHYSICS
    assert config.collision.restitution == 0.0
    assert config.gating.method is GatingMethod.GLOBAL


def test_a_custom_field(tmp_path):
    config = load_config(_write(tmp_path, "[field]\nlength = 4.0\nwidth = 3.0\n"))
    field = config.field.build()
    assert (field.length, field.width) == (4.0, 3.0)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("[gating]\nmetod = 'global'\n", "gating.metod: unknown key"),
        ("[colision]\nmode = 'off'\n", "colision: unknown key"),
        ("[collision]\nmode = 'fast'\n", "collision.mode: 'fast' is not one of"),
        ("[robot]\nmass = 'heavy'\n", "robot.mass: expected float, got str"),
        ("[collision]\nwalls = 1\n", "collision.walls: expected bool"),
        ("[collision]\nrestitution = 1.5\n", "collision.restitution: must lie in [0, 1]"),
        ("[field]\nsize = '9x9'\n", "field.size: '9x9' is not one of 3x3, 5x5, 7x7"),
        ("[field]\nlength = 0.0\n", "field.length: must be positive"),
        ("[robot]\nmass = -0.5\n", "robot.mass: must be positive"),
        ("[robot]\nhalf_length = 2.0\n", "robot: does not fit on the field"),
        ("[gating]\nthreshold = 0.5\n", "gating.max_threshold: must be at least threshold"),
        ("robot = 3\n", "robot: expected a table"),
        ("[robot_noise]\nposition = nan\n", "robot_noise.position: must be a finite number"),
        ("[gating\n", "not valid TOML"),
    ],
)
def test_errors_name_the_file_and_the_key(tmp_path, text, message):
    path = _write(tmp_path, text)
    with pytest.raises(ConfigError) as raised:
        load_config(path)
    assert str(raised.value).startswith(f"{path}: ")
    assert message in str(raised.value)


def test_a_missing_file(tmp_path):
    with pytest.raises(ConfigError, match="cannot read"):
        load_config(tmp_path / "nope.toml")
