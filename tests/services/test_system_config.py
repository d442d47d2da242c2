"""The system configuration: goto targets from TOML, each error naming the file and key."""

import math

import pytest

from mi20.estimator.settings import ConfigError
from mi20.services.system.config import load_system
from mi20.team.decision import Decision, Target

TARGETS = """
[decision]
policy = "goto"
[[decision.targets]]
id = 1
x = -0.7
y = -0.6
[[decision.targets]]
id = 3
x = 0.25
y = 0.5
"""


def test_goto_targets_come_from_the_file(tmp_path):
    path = tmp_path / "system.toml"
    path.write_text(TARGETS)
    system, estimator = load_system(path)
    assert system.decision.targets == (Target(1, -0.7, -0.6), Target(3, 0.25, 0.5))
    assert system.decision.points == {1: (-0.7, -0.6), 3: (0.25, 0.5)}
    decision = Decision(system.decision, estimator.robot.wheel_base)
    assert decision.config.policy == "goto"
    assert decision.controller.wheel_base == estimator.robot.wheel_base


@pytest.mark.parametrize(("change", "message"), [
    (("x = 0.25", "x = 1.2"), "decision.targets[1].x: 1.2 m is off the field"),
    (("y = -0.6", "y = -0.89"), "decision.targets[0].y: -0.89 m is off the field"),
    (("id = 3", "id = 1"), "decision.targets[1].id: robot 1 already has a target"),
    (("id = 3", "id = 5"), "decision.targets[1].id: robot 5 is not one of the 4 own robots"),
    (("id = 3", 'id = "three"'), "decision.targets[1].id: expected int, got str"),
    (("x = 0.25", "z = 0.25"), "decision.targets[1].z: unknown key"),
    (("x = 0.25\n", ""), "decision.targets[1].x: missing"),
])
def test_a_bad_target_is_named(tmp_path, change, message):
    path = tmp_path / "system.toml"
    path.write_text(TARGETS.replace(*change))
    with pytest.raises(ConfigError) as caught:
        load_system(path)
    assert str(path) in str(caught.value)
    assert message in str(caught.value)


def test_targets_must_be_an_array_of_tables(tmp_path):
    path = tmp_path / "system.toml"
    path.write_text('[decision]\ntargets = 3\n')
    with pytest.raises(ConfigError, match=r"decision\.targets: expected an array, got int 3"):
        load_system(path)


def test_the_autoreid_decision_and_latency_tables_are_the_core_s_settings(tmp_path):
    from mi20.runtime.autoreid import AutoReidConfig
    from mi20.runtime.compensation import LatencyConfig
    from mi20.team.decision import DecisionConfig

    path = tmp_path / "system.toml"
    path.write_text("[autoreid]\nenabled = true\nwindow = 1.5\nmin_samples = 6\n"
                    "[decision]\npolicy = \"hold\"\nwiggle = true\nwiggle_turn = 0.4\n"
                    "[latency]\ncompensate = true\ncamera = 0.04\n")
    system, _ = load_system(path)
    assert system.latency == LatencyConfig(camera=0.04, compensate=True)
    assert system.autoreid == AutoReidConfig(enabled=True, window=1.5, min_samples=6)
    assert system.decision == DecisionConfig("hold", wiggle=True, wiggle_turn=0.4)
    assert system.decision.wiggle_settings().turn == 0.4


def test_the_truth_link_may_be_left_out_but_no_other(tmp_path):
    path = tmp_path / "system.toml"
    path.write_text('[links]\ntruth = ""\n')
    assert load_system(path)[0].links.truth == ""
    path.write_text('[links]\nworld = ""\n')
    with pytest.raises(ConfigError, match=r"links\.world: '' is not a tcp://"):
        load_system(path)


def test_the_starting_rows_fit_the_field_or_the_config_says_which_key(tmp_path):
    estimator = tmp_path / "small.toml"
    estimator.write_text('[field]\nsize = "3x3"\n')
    path = tmp_path / "system.toml"
    path.write_text(f'estimator = "{estimator.name}"\n[sim]\nown = 9\n')
    system, _ = load_system(path)  # five rows fit a 3x3 field
    assert len(system.sim.own_start()) == 9
    path.write_text(f'estimator = "{estimator.name}"\n[sim]\nown = 11\n')
    with pytest.raises(ConfigError, match=r"sim\.own: the robots do not fit on a 1.5 x 1.3"):
        load_system(path)
    path.write_text(f'estimator = "{estimator.name}"\n[sim]\nown = 9\nopponents = 11\n')
    with pytest.raises(ConfigError, match=r"sim\.own: so many robots would start on top"):
        load_system(path)


def test_a_full_game_starts_on_the_5x5_field_with_every_robot_apart(tmp_path):
    path = tmp_path / "system.toml"
    path.write_text("[sim]\nown = 11\nopponents = 11\n")
    system, estimator = load_system(path)
    field_ = estimator.field.build()
    poses = [*system.sim.own_start().values(), *system.sim.opponents_start(field_).values()]
    assert len(poses) == 22
    assert min(math.dist((a.x, a.y), (b.x, b.y))
               for k, a in enumerate(poses) for b in poses[k + 1:]) > 0.106


def test_a_bad_estimator_file_is_named_with_the_key_that_points_to_it(tmp_path):
    path = tmp_path / "system.toml"
    path.write_text('estimator = "nope.toml"\n')
    with pytest.raises(ConfigError, match=r"system\.toml: estimator: .*nope\.toml: cannot read"):
        load_system(path)


@pytest.mark.parametrize(("radio", "message"), [
    ('port = "loop://"', "radio.port: 'loop://' is not supported: use a device path"),
    ('port = ""', "radio.port: is empty"),
    ("baudrate = 0", "radio.baudrate: must be positive"),
])
def test_a_radio_port_the_broadcaster_cannot_drive_is_refused_at_load(tmp_path, radio, message):
    path = tmp_path / "system.toml"
    path.write_text(f"[radio]\n{radio}\n")
    with pytest.raises(ConfigError) as caught:
        load_system(path)
    assert str(path) in str(caught.value) and message in str(caught.value)
    assert "socket://" in str(caught.value) or "loop" not in radio  # it says what works


def test_the_radio_s_baud_rate_is_read(tmp_path):
    path = tmp_path / "system.toml"
    path.write_text('[radio]\nport = "/dev/ttyUSB0"\nbaudrate = 57600\n')
    system, _ = load_system(path)
    assert (system.radio.port, system.radio.baudrate) == ("/dev/ttyUSB0", 57600)


def _load(tmp_path, text):
    path = tmp_path / "system.toml"
    path.write_text(text)
    return load_system(path)[0]


def test_start_poses_come_from_the_file_and_the_rule_decides(tmp_path):
    from mi20.geometry import Pose

    system = _load(tmp_path, '[start]\nrule = "poses"\n[[start.own]]\nid = 7\nx = 0.5\n'
                             'y = -0.25\ntheta = 1.5\n')
    assert system.start_poses() == {7: Pose(0.5, -0.25, 1.5)}
    line = _load(tmp_path, '[start]\nrule = "left-to-right"\nrobots = 3\n')
    assert line.start_poses() is None and line.start_robots == 3
    assert _load(tmp_path, '[start]\nrule = "left-to-right"\n').start_robots == 4  # sim.own
    assert _load(tmp_path, "").start_poses() == _load(tmp_path, "").sim.own_start()


@pytest.mark.parametrize(("text", "problem"), [
    ('[start]\nrule = "random"\n', "start.rule: 'random' is not one of layout, poses"),
    ('[start]\nrule = "poses"\n', "start.own: rule 'poses' needs [[start.own]] entries"),
    ('[start]\nrule = "poses"\n[[start.own]]\nid = 1\nx = 0.0\ny = 0.0\n'
     '[[start.own]]\nid = 1\nx = 0.5\ny = 0.0\n', "start.own[1].id: robot 1 is listed twice"),
    ('[start]\nrule = "poses"\n[[start.own]]\nid = 1\nx = 9.0\ny = 0.0\n',
     "start.own[0].x: 9.0 m is off the field"),
    ('[start]\nrule = "poses"\n[[start.own]]\nid = 1\nx = 0.0\ny = 0.0\n'
     '[[start.own]]\nid = 2\nx = 0.01\ny = 0.0\n', "robots 1 and 2 would stand on top"),
    ('[start]\nrule = "vision"\n', "start.rule: 'vision' takes the ids the vision system"),
    ('[vision]\nsource = "webcam"\n', "vision.source: 'webcam' is not one of mi20, ssl-vision"),
    ('[vision]\ngroup = "10.0.0.1"\n', "vision.group: '10.0.0.1' is not an IPv4 multicast"),
    ('[vision]\ninterface = "eth0"\n', "vision.interface: 'eth0' is not the IPv4 address"),
    ('[vision]\ninterface = "0.0.0.0"\n', "vision.interface: '0.0.0.0' is not the IPv4"),
    ('[tracker]\ninterface = "192.0.2.77"\n',
     "tracker.interface: 192.0.2.77 is not the address of an interface of this host"),
    ('[vision]\nown = "red"\n', "vision.own: 'red' is not blue or yellow"),
    ('[vision]\nidentity = "pattern"\n',
     "vision.identity: 'pattern' is not one of anonymous, vision"),
    ('[tracker]\nport = 0\n', "tracker.port: must be the port the tracker's clients"),
    ('[sim]\ncameras = 9\n', "sim.cameras: must be 1 to 8 cameras"),
    ('[autoreid]\nratio = 2.0\n', "autoreid.ratio: must lie in (0, 1)"),
    ('[autoreid]\nwindw = 1.0\n', "autoreid.windw: unknown key (known here: enabled, lag"),
    ('[autoreid]\nturn_scale = 0.0\n', "autoreid.turn_scale: must be positive"),
    ('[decision]\npolicyy = "hold"\n', "decision.policyy: unknown key (known here: policy"),
    ('[decision]\nwheel_base = 0.07\n', "decision.wheel_base: unknown key"),
    ('[decision]\nspeed = 3.5\n', "decision.speed: must be more than 0 and at most 3 m/s"),
    ('[decision]\nwiggle_rate = 30.0\n', "decision.wiggle_rate: must be more than 0 and at"),
    ('[decision]\nwiggle_rest = -1.0\n', "decision.wiggle_rest: must lie in [0, 2] s"),
    ('[latency]\ncamera = -0.01\n', "latency.camera: must lie in [0, 1] s"),
    ('[latency]\ncommand = 1.5\n', "latency.command: must lie in [0, 1] s"),
    ('[latency]\ncompensated = true\n', "latency.compensated: unknown key (known here: "
     "camera, camera_from_clock, command, compensate)"),
    ('[vision]\nmax_overlap_offset = 0.0\n', "vision.max_overlap_offset: must be positive"),
    ('[vision]\nflagged_weight = 1.5\n', "vision.flagged_weight: must lie in (0, 1]"),
    ('[vision]\ncamera_rate = -30.0\n', "vision.camera_rate: must be 0 (the cameras' median)"),
    ('[sim]\ncameras = 2\n[[sim.faults]]\ncamera = 2\n',
     "sim.faults[0].camera: camera 2 is not one of the 2 cameras"),
    ('[sim]\ncameras = 3\n[[sim.faults]]\ncamera = 1\nshift_x = 0.9\n',
     "sim.faults[0].shift_x: must lie within ±0.5 m"),
    ('[sim]\ncameras = 3\n[[sim.faults]]\ncamera = 1\n[[sim.faults]]\ncamera = 1\n',
     "sim.faults: one entry per camera"),
])
def test_start_vision_and_tracker_errors_name_the_file_and_key(tmp_path, text, problem):
    path = tmp_path / "system.toml"
    path.write_text(text)
    with pytest.raises(ConfigError) as caught:
        load_system(path)
    assert str(caught.value).startswith(f"{path}: ")
    assert problem in str(caught.value)


def test_the_shipped_system_file_writes_out_every_key():
    """Every section and key of the system file appears in configs/system.toml (optional
    ones as comments), so that a user reading it sees every setting there is."""
    import dataclasses
    import re
    from pathlib import Path

    from mi20.services.system.config import SystemConfig

    text = (Path(__file__).resolve().parents[2] / "configs" / "system.toml").read_text()
    sections = {m.group(1): m.start() for m in re.finditer(r"^#?\s*\[(\w+)\]", text, re.M)}
    order = [*sorted(sections.values()), len(text)]
    missing = []
    for section in dataclasses.fields(SystemConfig):
        if section.default_factory is dataclasses.MISSING:  # a plain key, not a section
            if not re.search(rf"^{section.name}\s*=", text, re.M):
                missing.append(section.name)
            continue
        if section.name not in sections:
            missing.append(f"[{section.name}]")
            continue
        start = sections[section.name]
        body = text[start:order[order.index(start) + 1]]
        for key in dataclasses.fields(section.default_factory()):
            if not re.search(rf"^#?\s*{key.name}\s*=", body, re.M) and not re.search(
                    rf"^#?\s*\[\[{section.name}\.{key.name}\]\]", body, re.M):
                missing.append(f"{section.name}.{key.name}")
    assert not missing, f"not in configs/system.toml: {missing}"


def _pair(second: tuple[float, float, float]) -> str:
    x, y, theta = second
    return ('[start]\nrule = "poses"\n[[start.own]]\nid = 1\nx = 0.0\ny = 0.0\n'
            f'[[start.own]]\nid = 2\nx = {x}\ny = {y}\ntheta = {theta}\n')


def test_a_kick_off_line_up_10_cm_apart_is_accepted(tmp_path):
    """Side by side 10 cm apart, a 2.5 cm gap between the 7.5 cm boxes (their bounding
    circles overlap): the boxes are checked, not the circles."""
    system = _load(tmp_path, _pair((0.0, 0.10, 0.0)))
    assert sorted(system.start_poses()) == [1, 2]
    _load(tmp_path, _pair((0.10, 0.0, 0.0)))  # one behind the other, as close


@pytest.mark.parametrize("second", [(0.0, 0.07, 0.0), (0.07, 0.0, 0.0),
                                    (0.08, 0.0, math.pi / 4)])
def test_boxes_that_overlap_are_refused(tmp_path, second):
    """A 7 cm spacing overlaps 7.5 cm boxes; turned 45 degrees, a corner reaches 5.3 cm
    towards the other, into its 3.75 cm half-length at 8 cm."""
    with pytest.raises(ConfigError, match=r"start.own\[0\]: robots 1 and 2 would stand on "
                                          r"top of each other \(their boxes overlap\)"):
        _load(tmp_path, _pair(second))


def test_the_camera_health_settings_reach_the_vision_receiver_s_merge(tmp_path):
    from mi20.services.system.assembly import build

    path = tmp_path / "system.toml"
    path.write_text('[links]\nvision = "inproc://health-vision"\ntruth = ""\n'
                    '[vision]\nsource = "ssl-vision"\nport = 0\nmax_overlap_offset = 0.03\n'
                    'flagged_weight = 0.2\ncamera_rate = 60.0\nheed_health = false\n'
                    '[sim]\ncameras = 3\n[[sim.faults]]\ncamera = 1\nshift_x = 0.03\n'
                    'every = 2\n')
    system, estimator = load_system(path)
    assert [(f.camera, f.shift_x, f.every) for f in system.sim.faults] == [(1, 0.03, 2)]
    import zmq.asyncio

    context = zmq.asyncio.Context()
    try:
        vision = build("vision", context, system, estimator)
        merge = vision.merger.settings
        vision.out.close()
        assert (merge.health.max_offset, merge.health.flagged_weight,
                merge.health.nominal_rate, merge.heed_health) == (0.03, 0.2, 60.0, False)
        camera = build("sim", context, system, estimator).ssl_vision
        camera.sender.close()
        assert camera.faults == system.sim.faults
    finally:
        context.destroy(linger=0)
