"""The merge of several cameras with their health: the weighted fusion by hand, healthy
cameras merged exactly as blind fusion merges them, and a clock offset taken off."""

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mi20.geometry import Pose
from mi20.runtime.merge import (
    CameraMerger,
    Detection,
    MergeConfig,
    average,
    fuse,
    split_into_cameras,
)
from mi20.world import VisionFrame

EPOCH = 1.8e9


def test_a_camera_weighted_down_pulls_the_fused_robot_less():
    members = [(0, Detection(0.5, 0.0, 0.0, 0.9)), (1, Detection(0.53, 0.0, 0.0, 0.9))]
    assert average(members).x == pytest.approx(0.515)
    # weights 0.9 and 0.9 * 0.1: (0.9 * 0.5 + 0.09 * 0.53) / 0.99
    assert average(members, {1: 0.1}).x == pytest.approx((0.45 + 0.0477) / 0.99)
    assert fuse(members, 0.05, False, {1: 0.1})[0].x == pytest.approx((0.45 + 0.0477) / 0.99)
    assert average(members[:1], {0: 0.1}) == members[0][1]  # one camera: as it saw it


@settings(max_examples=25, deadline=None)
@given(st.lists(st.tuples(st.floats(-1.05, 1.05), st.floats(-0.85, 0.85)), min_size=1,
                max_size=6), st.integers(1, 4), st.lists(st.floats(0, 0.0004), min_size=24,
                                                          max_size=24))
def test_healthy_cameras_are_merged_exactly_as_blind_fusion_merges_them(robots, cameras,
                                                                       jitter):
    merged = {}
    for heed in (False, True):
        merger = CameraMerger(MergeConfig(heed_health=heed))
        out = []
        for k in range(24):
            t = k / 60
            frame = VisionFrame(EPOCH + t, tuple(Pose(x + 0.01 * k, y, 0.0) for x, y in robots),
                                (), (), k)
            for camera in split_into_cameras(frame, "blue", cameras, 0.2, 2.2, EPOCH + t):
                out += merger.add(camera, EPOCH + t + 0.002 + jitter[k])
        merged[heed] = out + merger.flush()
    assert merged[True] == merged[False]


def test_a_camera_s_clock_offset_is_taken_off_before_merging():
    """Camera 1 stamps its times 20 ms ahead: blind fusion merges its frame with the next
    capture's; heeding the health, each capture is one frame at its own time."""
    results = {}
    for heed in (False, True):
        merger = CameraMerger(MergeConfig(heed_health=heed))
        out = []
        for k in range(60):
            t = EPOCH + k / 60
            frame = VisionFrame(t, (Pose(-0.5 + 0.02 * k, 0.0, 0.0),), (), (), k)
            for camera in split_into_cameras(frame, "blue", 3, 0.2, 2.2, t + 0.004):
                ahead = 0.02 if camera.camera_id == 1 else 0.0
                camera = type(camera)(camera.camera_id, camera.frame_number,
                                      camera.t_capture + ahead, camera.t_sent + ahead,
                                      camera.blue, camera.yellow, camera.balls)
                out += merger.add(camera, t + 0.005)
        results[heed] = out
    def capture(frame: VisionFrame) -> int:
        return round((frame.timestamp - EPOCH) * 60)

    late = [f for f in results[True] if f.timestamp > EPOCH + 0.5]  # after the estimate
    assert [capture(f) for f in late] == list(range(capture(late[0]), 60))  # one each
    assert all(f.timestamp == pytest.approx(EPOCH + capture(f) / 60, abs=1e-6) for f in late)
    assert all(len(f.own) == 1 and f.own[0].x == pytest.approx(-0.5 + 0.02 * capture(f))
               for f in late)
    blind = [f for f in results[False] if f.timestamp > EPOCH + 0.5]
    assert len(blind) > len(late) or any(
        f.own and abs(f.own[0].x - (-0.5 + 0.02 * capture(f))) > 0.005 for f in blind)


def test_a_capture_waits_for_a_camera_known_to_lag():
    """Camera 1 sends 20 ms after the others at 60 frames/s: blind, the next capture's
    frames close each capture before its frame comes (late, its robot missing); heeding
    the health, the capture waits for it once it is found lagging, in order."""
    seen = {}
    for heed in (False, True):
        merger = CameraMerger(MergeConfig(heed_health=heed))
        packets = []
        for k in range(60):
            t = EPOCH + k / 60
            frame = VisionFrame(t, (Pose(0.0, 0.0, 0.0),), (), (), k)  # camera 1's alone
            for camera in split_into_cameras(frame, "blue", 3, 0.1, 2.2, t + 0.004):
                lag = 0.02 if camera.camera_id == 1 else 0.0
                camera = type(camera)(camera.camera_id, k, camera.t_capture,
                                      camera.t_sent + lag, camera.blue)
                packets.append((t + 0.004 + lag, camera))
        out = []
        for now, camera in sorted(packets, key=lambda p: p[0]):
            out += merger.add(camera, now)
        out += merger.flush()
        # once found lagging, up to the last capture (which nothing later closes)
        seen[heed] = [f for f in out if EPOCH + 0.5 < f.timestamp < EPOCH + 58.5 / 60]
        times = [f.timestamp for f in out]
        assert times == sorted(times)  # in order, every one
    assert all(not f.own for f in seen[False])
    assert all(len(f.own) == 1 for f in seen[True]) and len(seen[True]) == 28
