"""The cameras' health: every figure on a hand-computed case, each problem flagged and the
others not, the warnings rate-limited, and the invariants of the offsets' solution."""

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from mi20.checks import InvalidSetting
from mi20.runtime.camera_health import (
    CameraHealth,
    HealthConfig,
    envelope,
    envelope_slope,
    median_abs_deviation,
    relative_offsets,
    status_line,
    summary,
)

EPOCH = 1.8e9


def feed(health: CameraHealth, cameras: dict[int, dict], seconds: float = 1.0,
         rate: float = 30.0) -> None:
    """Frames of every camera at ``rate`` for ``seconds``; per camera (all optional):
    ``every`` (one capture in every), ``latency`` (t_sent - t_capture), ``clock`` (s its
    clock is ahead), ``drift`` (s/s), ``skip`` (frame numbers never sent)."""
    for k in range(round(seconds * rate)):
        t = k / rate
        for camera, fault in cameras.items():
            if k % fault.get("every", 1) or k in fault.get("skip", ()):
                continue
            ahead = fault.get("clock", 0.0) + fault.get("drift", 0.0) * t
            latency = fault.get("latency", 0.004)
            health.frame(camera, k // fault.get("every", 1), EPOCH + t + ahead,
                         EPOCH + t + latency + ahead, EPOCH + t + latency + 0.001)
    health.update()


def problems(health: CameraHealth) -> dict[int, tuple[str, ...]]:
    return {s.camera: s.problems for s in health.statuses() if s.flagged}


def test_the_figures_of_one_camera_by_hand():
    health = CameraHealth()
    # captures at 0, 0.03, 0.07, 0.10, 0.14 s: intervals 0.03, 0.04, 0.03, 0.04
    for number, (t, latency) in enumerate([(0.0, 0.004), (0.03, 0.006), (0.07, 0.004),
                                            (0.10, 0.005), (0.14, 0.004)]):
        health.frame(0, number if number < 3 else number + 2, EPOCH + t, EPOCH + t + latency)
    health.update()
    (status,) = health.statuses()
    # Unix times near 1.8e9 s resolve 0.24 us: the figures to a microsecond
    assert status.rate == pytest.approx(4 / 0.14, rel=1e-5)  # 4 intervals in 0.14 s
    assert status.jitter == pytest.approx(0.005, abs=1e-6)  # intervals 0.035 +- 0.005
    assert status.latency == pytest.approx(0.004, abs=1e-6)  # median of 4, 6, 4, 5, 4 ms
    assert status.dropped == 2  # numbers 0, 1, 2, then 5: 3 and 4 missing
    assert status.clock_offset is None and status.offset is None  # no receipt, no overlap
    assert "drops" in status.problems  # 2 missing of 7: more than a tenth


def test_helpers_by_hand():
    assert median_abs_deviation([1.0, 2.0, 3.0, 4.0, 100.0]) == 1.0  # |.-3|: 2 1 0 1 97
    # the 0.9 quantile of 0..10: 9; linear between neighbours: of 0, 10, 20 it is 18
    assert envelope([float(k) for k in range(11)]) == pytest.approx(9.0)
    assert envelope([0.0, 10.0, 20.0]) == pytest.approx(18.0)
    # a line y = 1 + 2x, with every other point read late (y 5 lower): its slope, 2
    line = [(x / 10, 1 + 2 * x / 10 - (5 if x % 2 else 0)) for x in range(40)]
    assert envelope_slope(line) == pytest.approx(2.0, rel=0.05)
    assert envelope_slope([(0.0, 1.0), (1.0, 3.0), (2.0, 5.0), (3.0, 7.0)]) == \
        pytest.approx(2.0)
    assert envelope_slope([(1.0, 1.0), (1.0, 3.0)]) == 0.0
    # four cameras in a row, camera 1 3 cm off in x: it carries it all
    offsets = relative_offsets({(0, 1): (0.03, 0.0), (1, 2): (-0.03, 0.0),
                                (2, 3): (0.0, 0.0)})
    assert offsets[1] == pytest.approx((0.03, 0.0))
    assert all(offsets[c] == pytest.approx((0.0, 0.0), abs=1e-12) for c in (0, 2, 3))
    # two cameras: which is off is unknown, each carries half
    two = relative_offsets({(0, 1): (0.0, -0.03)})
    assert two[0] == pytest.approx((0.0, 0.015)) and two[1] == pytest.approx((0.0, -0.015))


@given(st.lists(st.tuples(st.floats(-0.1, 0.1), st.floats(-0.1, 0.1)), min_size=2,
                max_size=6))
def test_offsets_of_a_chain_reproduce_its_differences_and_the_median_camera_has_none(true):
    pairs = {(k, k + 1): (true[k + 1][0] - true[k][0], true[k + 1][1] - true[k][1])
             for k in range(len(true) - 1)}
    solved = relative_offsets(pairs)
    for (a, b), (dx, dy) in pairs.items():
        assert solved[b][0] - solved[a][0] == pytest.approx(dx, abs=1e-9)
        assert solved[b][1] - solved[a][1] == pytest.approx(dy, abs=1e-9)
    for axis in (0, 1):
        values = sorted(o[axis] for o in solved.values())
        n = len(values)
        middle = values[n // 2] if n % 2 else (values[n // 2 - 1] + values[n // 2]) / 2
        assert middle == pytest.approx(0.0, abs=1e-9)


def test_healthy_cameras_are_not_flagged():
    health = CameraHealth()
    feed(health, {0: {}, 1: {}, 2: {}, 3: {}}, seconds=2.0)
    assert problems(health) == {}
    assert all(health.clock_offset(c) == 0.0 and health.weight(c) == 1.0 for c in range(4))
    assert summary(health.statuses()) == "all 4 healthy"


@pytest.mark.parametrize(("fault", "problem"), [
    ({"every": 2}, "rate"),
    ({"latency": 0.024}, "lag"),
    ({"clock": 0.01}, "clock"),
    ({"drift": 0.005}, "drift"),
    ({"skip": range(30, 60, 3)}, "drops"),  # a third of the last second's
])
def test_each_fault_is_flagged_on_its_camera_alone_within_2_s(fault, problem):
    health = CameraHealth()
    feed(health, {0: {}, 1: fault, 2: {}, 3: {}}, seconds=2.0)
    assert problem in problems(health).get(1, ())
    assert set(problems(health)) == {1}


def test_the_clock_offset_is_measured_against_the_others_and_applied_past_the_deadband():
    health = CameraHealth()
    feed(health, {0: {}, 1: {"clock": 0.01}, 2: {"clock": 0.0005}, 3: {}})
    status = {s.camera: s for s in health.statuses()}
    # against the median of the four (0, 10, 0.5, 0 ms): 0.25 ms
    assert status[1].clock_offset == pytest.approx(0.00975, abs=1e-6)
    assert health.clock_offset(1) == pytest.approx(0.00975, abs=1e-6)
    assert status[2].clock_offset == pytest.approx(0.00025, abs=1e-6)
    assert health.clock_offset(2) == 0.0  # within the 1 ms deadband: left alone
    assert health.clock_offset(7) == 0.0  # a camera never heard


def test_a_drifting_clock_is_carried_to_now_by_its_drift():
    health = CameraHealth()
    feed(health, {0: {}, 1: {"drift": 0.005}, 2: {}}, seconds=2.0)
    status = {s.camera: s for s in health.statuses()}
    assert status[1].drift == pytest.approx(0.005, rel=1e-4)
    # at the last capture, t = 59/30 s: 5 ms/s times that
    assert status[1].clock_offset == pytest.approx(0.005 * 59 / 30, abs=1e-6)


def test_a_camera_off_its_calibration_is_flagged_and_weighted_down():
    health = CameraHealth(HealthConfig(flagged_weight=0.25))
    feed(health, {0: {}, 1: {}, 2: {}})
    for _ in range(10):
        health.overlap([(0, 0.5, 0.0), (1, 0.53, 0.0)])  # camera 1 3 cm to +x
        health.overlap([(2, -0.5, 0.1), (1, -0.47, 0.1)])
    health.update()
    assert problems(health) == {1: ("offset",)}
    status = {s.camera: s for s in health.statuses()}
    assert status[1].offset == pytest.approx((0.03, 0.0))
    assert status[1].spread == pytest.approx(0.0, abs=1e-12)
    assert health.weight(1) == 0.25 and health.weight(0) == 1.0
    assert "offset 3.0 cm" in status_line(status[1])


def test_two_cameras_apart_are_both_flagged_as_an_overlap_and_neither_weighted_down():
    health = CameraHealth()
    feed(health, {0: {}, 1: {}})
    for _ in range(10):
        health.overlap([(1, 0.53, 0.0), (0, 0.5, 0.0)])
    health.update()
    assert problems(health) == {0: ("overlap",), 1: ("overlap",)}
    assert health.weight(0) == health.weight(1) == 1.0


def test_too_few_overlaps_judge_nothing():
    health = CameraHealth()
    feed(health, {0: {}, 1: {}, 2: {}})
    for _ in range(9):  # min_samples is 10
        health.overlap([(0, 0.5, 0.0), (1, 0.6, 0.0)])
    health.update()
    assert problems(health) == {}


def test_late_frames_are_flagged_for_a_window():
    health = CameraHealth()
    feed(health, {0: {}, 1: {}})
    health.late(1, EPOCH + 0.9)
    health.update()
    assert problems(health) == {1: ("late",)}
    assert {s.camera: s.late for s in health.statuses()} == {0: 0, 1: 1}


def test_a_problem_is_warned_of_as_it_starts_and_again_only_after_warn_every():
    health = CameraHealth(HealthConfig(warn_every=10.0))
    health.late(1, 0.0)
    health.frame(1, 0, 0.0, 0.0)
    health.update()
    first = health.warnings(now=100.0)
    assert first == ["camera 1: frames arriving after their capture was merged"]
    assert health.warnings(now=101.0) == []  # still on: said once
    health.frame(1, 1, 5.0, 5.0)  # the late frame left the window: cleared
    health.update()
    assert health.warnings(now=102.0) == []
    health.late(1, 5.0)  # back, 5 s after the warning: not yet again
    health.update()
    assert health.warnings(now=105.0) == []
    health.frame(1, 2, 10.0, 10.0)
    health.update()
    health.warnings(now=106.0)  # cleared
    health.late(1, 10.0)
    health.update()
    assert health.warnings(now=111.0) == first  # back, 11 s after: warned again


@pytest.mark.parametrize(("key", "value"), [("max_offset", 0.0), ("flagged_weight", 0.0),
                                            ("rate_tolerance", 1.0), ("min_samples", 1),
                                            ("nominal_rate", -1.0)])
def test_a_bad_setting_names_its_key(key, value):
    with pytest.raises(InvalidSetting) as caught:
        HealthConfig(**{key: value})
    assert caught.value.key == key


def test_a_status_line_says_what_is_not_measured():
    health = CameraHealth()
    health.frame(3, 0, EPOCH, EPOCH)
    health.update()
    (status,) = health.statuses()
    line = status_line(status)
    assert line.startswith("camera 3: -/- frames/s") and "offset - cm" in line
    assert not math.isnan(status.latency)


def test_a_lagging_camera_s_lag_is_its_latency_above_the_others_median():
    health = CameraHealth()
    feed(health, {0: {}, 1: {"latency": 0.024}, 2: {"latency": 0.006}})
    # the others' median: 4 and 6 ms, 5 ms; 24 - 5 = 19 ms
    assert health.lag(1) == pytest.approx(0.019, abs=1e-6)
    assert health.lag(0) == health.lag(2) == 0.0  # within max_lag: not lagging


def test_frame_numbers_that_go_back_are_a_restart_not_a_gap():
    health = CameraHealth()
    for number, t in [(500, 0.0), (501, 0.03), (0, 0.06), (1, 0.09), (3, 0.12)]:
        health.frame(0, number, EPOCH + t, EPOCH + t)
    health.update()
    assert health.statuses()[0].dropped == 1  # only 2, after the restart


def test_packets_read_late_do_not_make_a_camera_s_clock_look_off():
    """Camera 0 is always read first; the others wait behind it, 6 ms in most captures (as
    a busy process reads them), at once in one capture in five: no clock is off."""
    health = CameraHealth()
    for k in range(60):
        t = EPOCH + k / 30
        for camera in range(3):
            waited = 0.006 * camera * (k % 5 != 0)
            health.frame(camera, k, t, t + 0.004, t + 0.005 + waited)
    health.update()
    assert problems(health) == {}
    assert all(abs(health.clock_offset(c)) < 0.001 for c in range(3))
