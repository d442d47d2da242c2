"""The simulated field's SSL-Vision cameras with faults, by hand."""

import pytest

from mi20.checks import InvalidSetting
from mi20.geometry import Pose
from mi20.runtime.cameras import CameraFault, SslCameras
from mi20.world import BallDetection, VisionFrame


def frame(number: int, t: float) -> VisionFrame:
    # one own robot in camera 0's strip alone, one on the seam, the ball in camera 1's
    return VisionFrame(t, (Pose(-0.8, 0.0, 0.0), Pose(0.05, 0.2, 1.0)), (),
                       (BallDetection(0.6, 0.1),), number)


def test_healthy_cameras_split_the_frame_on_unix_time():
    cameras = SslCameras(2, 0.2, 2.2, epoch=1000.0)
    packets = cameras.capture(frame(4, 2.0), t_sent=1002.004)
    assert [p.delay for p in packets] == [0.0, 0.0]
    assert [(p.frame.camera_id, p.frame.frame_number, p.frame.t_capture, p.frame.t_sent)
            for p in packets] == [(0, 4, 1002.0, 1002.004), (1, 4, 1002.0, 1002.004)]
    assert [len(p.frame.blue) for p in packets] == [2, 1]  # the seam robot in both


def test_a_shifted_camera_moves_every_detection_and_ball():
    fault = CameraFault(1, shift_x=0.03, shift_y=-0.01)
    packets = SslCameras(2, 0.2, 2.2, faults=[fault]).capture(frame(0, 0.0), 0.0)
    (robot,) = packets[1].frame.blue
    assert (robot.x, robot.y) == pytest.approx((0.08, 0.19))
    assert packets[1].frame.balls[0][:2] == pytest.approx((0.63, 0.09))
    assert packets[0].frame.blue[1].x == 0.05  # the other camera as it was


def test_a_late_camera_sends_later_and_says_so():
    packets = SslCameras(2, 0.2, 2.2, faults=[CameraFault(0, lag=0.02)]).capture(
        frame(0, 1.0), 1.004)
    assert packets[0].delay == 0.02 and packets[0].frame.t_sent == pytest.approx(1.024)
    assert packets[0].frame.t_capture == 1.0 and packets[1].delay == 0.0


def test_a_camera_at_half_its_rate_sends_every_other_capture_numbered_on():
    cameras = SslCameras(2, 0.2, 2.2, faults=[CameraFault(1, every=2)])
    sent = [[p.frame.camera_id for p in cameras.capture(frame(k, k / 30), 0.0)]
            for k in range(4)]
    assert sent == [[0, 1], [0], [0, 1], [0]]
    assert cameras.capture(frame(6, 0.2), 0.0)[1].frame.frame_number == 3


def test_a_drifting_clock_stamps_both_times_ahead():
    fault = CameraFault(0, clock_offset=0.01, clock_drift=0.002)
    (packet, _) = SslCameras(2, 0.2, 2.2, faults=[fault], epoch=100.0).capture(
        frame(0, 5.0), 105.004)
    # 10 ms plus 2 ms/s for 5 s of field time
    assert packet.frame.t_capture == pytest.approx(105.02)
    assert packet.frame.t_sent == pytest.approx(105.024)


@pytest.mark.parametrize(("fields", "key"), [({"camera": 8}, "camera"),
                                             ({"shift_y": 0.6}, "shift_y"),
                                             ({"lag": -0.1}, "lag"), ({"every": 0}, "every"),
                                             ({"clock_drift": 0.2}, "clock_drift")])
def test_a_bad_fault_names_its_key(fields, key):
    with pytest.raises(InvalidSetting) as caught:
        CameraFault(**{"camera": 0, **fields})
    assert caught.value.key == key
