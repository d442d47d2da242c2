"""Recording a run and replaying it: bit for bit with the recorded settings, the
differences with others, and a cut or bad log replayed up to its fault."""

import asyncio
import dataclasses
import gzip
import os
import signal

import pytest

from mi20.collision.correction import CollisionMode
from mi20.estimator.gating import GatingMethod
from mi20.estimator.settings import EstimatorConfig
from mi20.protocol import ssl_log
from mi20.services.cli import main
from mi20.services.system.all_in_one import run_all_in_one
from mi20.services.system.config import SimServiceConfig, SystemConfig
from mi20.services.system.replay import read_log, replay
from mi20.team.decision import DecisionConfig

#: The recorded run's settings: the paper's nearest gating, under which uncorrected pushes
#: go wrong by more than a centimetre (the default, global, recovers more of them).
NEAREST = dataclasses.replace(EstimatorConfig(), gating=dataclasses.replace(
    EstimatorConfig().gating, method=GatingMethod.NEAREST))


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """Three seconds of the pairs pushing, all in one process, recorded compressed."""
    path = tmp_path_factory.mktemp("log") / "game.log.gz"
    pairs = SystemConfig(decision=DecisionConfig("collide"),
                         sim=SimServiceConfig(opponents=0, ball=False))
    summary = asyncio.run(run_all_in_one(NEAREST, duration=3.0, system=pairs, record=path))
    assert summary.corrected_frames > 5  # the pairs met
    return path


def test_the_log_holds_the_run_in_the_league_s_container(recorded):
    data = gzip.decompress(recorded.read_bytes())
    kinds = [r.type for r in ssl_log.read(data)]
    assert data.startswith(ssl_log.HEADER) and kinds[0] == ssl_log.MI20_META
    for kind in (ssl_log.MI20_VISION, ssl_log.MI20_WHEELS, ssl_log.MI20_WORLD,
                 ssl_log.MI20_TRUTH):
        assert kinds.count(kind) > 30, ssl_log.NAMES[kind]


def test_with_the_recorded_settings_every_world_state_is_identical_bit_for_bit(recorded):
    result = replay(read_log(recorded))
    assert result.error is None and result.recorded_config == NEAREST
    assert result.states > 60 and result.commands > 30 and result.all_identical
    assert result.swaps_recorded.swaps == result.swaps_replayed.swaps == 0


def test_with_other_settings_the_differences_are_counted(recorded):
    base = NEAREST
    off = dataclasses.replace(base, collision=dataclasses.replace(base.collision,
                                                                  mode=CollisionMode.OFF))
    result = replay(read_log(recorded), off)
    assert result.identical < result.states
    assert max(result.position_differences) > 0.01  # the uncorrected pushes go wrong
    assert result.truths > 60


def test_a_cut_log_replays_up_to_the_cut_and_names_its_offset(recorded, tmp_path):
    data = gzip.decompress(recorded.read_bytes())
    cut = tmp_path / "cut.log"
    cut.write_bytes(data[:len(data) // 2])
    result = replay(read_log(cut))
    assert result.error.startswith("at byte ") and "cut short" in result.error
    assert result.states > 20 and result.all_identical  # what came before replays


def test_a_tampered_world_state_is_found(recorded, tmp_path):
    records = list(ssl_log.read(gzip.decompress(recorded.read_bytes())))
    k = [r.type for r in records].index(ssl_log.MI20_WORLD, 40)
    world = records[k]
    records[k] = dataclasses.replace(world, data=world.data.replace(b"seen", b"lost", 1))
    changed = tmp_path / "changed.log"
    changed.write_bytes(ssl_log.HEADER + b"".join(ssl_log.encode(r) for r in records))
    result = replay(read_log(changed))
    assert result.identical == result.states - 1 and result.first_difference is not None


def test_mi20_replay_says_so_and_exits_by_what_it_found(recorded, tmp_path, capsys):
    assert main(["replay", str(recorded)]) == 0
    assert "world states identical to the recorded ones, bit for bit" in \
        capsys.readouterr().out
    bad = tmp_path / "bad.log"
    bad.write_bytes(b"not a log")
    assert main(["replay", str(bad)]) == 1
    assert capsys.readouterr().out.strip() == (
        f"mi20 replay: {bad}: at byte 0: 9 bytes is too short for the SSL log header")
    assert main(["replay", str(tmp_path / "missing.log")]) == 2
    other = tmp_path / "off.toml"
    other.write_text('[collision]\nmode = "off"\n')
    assert main(["replay", str(recorded), "--config", str(other)]) == 0
    assert "position difference" in capsys.readouterr().out


@pytest.mark.parametrize(("signum", "code"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_mi20_replay_cut_short_by_a_signal_says_so_and_exits_128_plus_its_number(
        recorded, signum, code, capsys, monkeypatch):
    """kill (SIGTERM) during a replay stops it as Ctrl-C does, with its own exit code, and
    the handler it had before is put back."""
    from mi20.services.cli import replay as replay_cli

    def signalled(*_args, **_kwargs):  # as kill or Ctrl-C would, from outside
        os.kill(os.getpid(), signum)
        raise AssertionError("the signal did not stop the replay")

    monkeypatch.setattr(replay_cli, "replay", signalled)
    term = signal.getsignal(signal.SIGTERM)
    assert main(["replay", str(recorded)]) == code
    assert "mi20 replay: interrupted" in capsys.readouterr().out
    assert signal.getsignal(signal.SIGTERM) is term


def test_a_log_from_before_the_lags_were_tried_replays_with_its_one_lag():
    from mi20.estimator.settings import EstimatorConfig
    from mi20.services.system.replay import _session

    raw = {"own": [[1, 0.0, 0.0, 0.0]],
           "autoreid": {"window": 1.0, "lag": 0.06, "ratio": 0.2, "min_samples": 10,
                        "min_difference": 1.0, "speed_scale": 0.1, "turn_scale": 1.0}}
    session = _session(EstimatorConfig(), raw)
    assert session.detector.settings.lags == (0.06,)


def test_the_log_records_the_settings_without_their_switches_and_replays_them():
    """The meta message holds the compensation's and the detector's settings as before
    ``compensate`` and ``enabled`` joined them (each entry is there only when used); the
    replay compensates and runs the detector with them."""
    import msgpack

    from mi20.geometry import Pose
    from mi20.runtime.autoreid import AutoReidConfig
    from mi20.runtime.compensation import LatencyConfig
    from mi20.services.recorder import meta_of
    from mi20.services.system.replay import _session

    settings = AutoReidConfig(enabled=True, window=1.5, lag=0.03, max_lag=0.09)
    compensation = LatencyConfig(camera=0.04, command=0.02, compensate=True)
    raw = msgpack.unpackb(meta_of(EstimatorConfig(), {1: Pose(0.0, 0.0, 0.0)},
                                  compensation=compensation, autoreid=settings), raw=False)
    assert "enabled" not in raw["autoreid"] and raw["autoreid"]["window"] == 1.5
    assert raw["compensation"] == {"camera": 0.04, "command": 0.02, "camera_from_clock": False}
    session = _session(EstimatorConfig(), raw)
    assert session.detector.settings == settings and session.compensation == compensation
    assert raw["autoreid"].keys() == {"window", "lag", "ratio", "max_lag", "min_samples",
                                      "min_difference", "speed_scale", "turn_scale"}


def _as_heard_on_the_links(recorded, tmp_path, change):
    """The run's log as ``mi20 record`` would have it: its meta message says ``links``, and
    each recorded world state is ``change``d (heard in another order, the estimate moves
    by millimetres: not one is identical bit for bit)."""
    import msgpack

    from mi20.protocol.messages import decode, encode

    records = list(ssl_log.read(gzip.decompress(recorded.read_bytes())))
    out = []
    for record in records:
        if record.type == ssl_log.MI20_META:
            raw = msgpack.unpackb(record.data, raw=False)
            data = msgpack.packb({**raw, "recorded_by": "links"}, use_bin_type=True,
                                 use_single_float=False)
            record = dataclasses.replace(record, data=data)
        elif record.type == ssl_log.MI20_WORLD:
            record = dataclasses.replace(record, data=encode(change(decode(record.data))))
        out.append(record)
    path = tmp_path / "links.log"
    path.write_bytes(ssl_log.HEADER + b"".join(ssl_log.encode(r) for r in out))
    return path


def _moved(world, by=0.002):
    from mi20.geometry import Pose

    return dataclasses.replace(world, own=tuple(
        dataclasses.replace(r, pose=Pose(r.pose.x + by, r.pose.y, r.pose.theta))
        for r in world.own))


def test_a_log_heard_on_the_links_that_replays_as_recorded_says_it_reproduces(
        recorded, tmp_path, capsys):
    """Not one world state identical, every one within 2 mm and every id the same: the
    replay reproduces the run, and says so with the figures (it said '0 of N identical')."""
    log = _as_heard_on_the_links(recorded, tmp_path, _moved)
    assert main(["replay", str(log)]) == 0
    out = " ".join(capsys.readouterr().out.split())
    states = replay(read_log(log)).states
    assert "identical, bit for bit │ 0 │" in out
    assert f"world states with every id on the same robot │ │ {states} of {states}" in out
    assert (f"mi20 replay: reproduces the recorded run: every id on the same robot in all "
            f"{states} world states, positions within 2.0 mm (at most 10 mm)") in out


def test_a_log_heard_on_the_links_with_ids_crossed_does_not_reproduce(
        recorded, tmp_path, capsys):
    """Robots 1 and 2 of the recorded states crossed from frame 60 on: exit 1, naming how
    many states and the first frame."""
    def crossed(world):
        if world.frame_number < 60:
            return world
        ids = {1: 2, 2: 1}
        own = sorted((dataclasses.replace(r, id=ids.get(r.id, r.id)) for r in world.own),
                     key=lambda r: r.id)
        return dataclasses.replace(world, own=tuple(own))

    log = _as_heard_on_the_links(recorded, tmp_path, crossed)
    assert main(["replay", str(log)]) == 1
    out = " ".join(capsys.readouterr().out.split())
    assert "mi20 replay: does not reproduce the recorded run: an id is on another robot in " \
        in out
    assert "world states (the first in frame 60)" in out
