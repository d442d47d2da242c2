"""The messages behind protocol/golden/*: what each golden file must decode to."""

from mi20.geometry import Pose, Velocity
from mi20.protocol.messages import (
    CameraReport,
    Error,
    Heartbeat,
    Hello,
    Reidentified,
    Reidentify,
    WheelsMessage,
)
from mi20.protocol.radio import RadioFrame, WheelCommand
from mi20.runtime.camera_health import CameraStatus
from mi20.world import (
    Ahead,
    BallDetection,
    BallState,
    RobotState,
    Visibility,
    VisionFrame,
    WorldState,
)

_own = Pose(0.25, -0.5, 1.5)

MESSAGES = {
    # ``mi20 assign --swap 2 3`` and ``--set 2 0.25 -0.5 1.5``, and the estimator's answer
    "reidentify_swap": Reidentify(swap=(2, 3)),
    "reidentify_set": Reidentify(poses=((2, _own),)),
    # ``mi20 assign --by-rule`` and the field view's re-identify button
    "reidentify_by_rule": Reidentify(by_rule=True),
    "reidentified": Reidentified(frame_number=376, detail="swapped robots 2 and 3"),
    "hello": Hello(role="estimator", name="estimator-1"),
    "heartbeat": Heartbeat(timestamp=12.5),
    "error": Error(code="bad-field", detail="own[1].pos[0]: not a finite number"),
    "wheels": WheelsMessage(timestamp=12.5, commands=((1, 1.25, 0.75), (2, -0.5, -0.5))),
    "vision": VisionFrame(timestamp=12.5, own=(Pose(0.1, 0.2, 0.0), _own),
                          opponents=(Pose(-0.75, 0.125, 3.0),), balls=(BallDetection(0.0, 0.5),),
                          frame_number=375),
    # the same frame as the vision receiver passes it on, stamped when it came in
    "vision_received": VisionFrame(timestamp=12.5, own=(Pose(0.1, 0.2, 0.0), _own),
                                   opponents=(Pose(-0.75, 0.125, 3.0),),
                                   balls=(BallDetection(0.0, 0.5),), frame_number=375,
                                   t_received=1797170400.125),
    "world": WorldState(
        timestamp=12.5, frame_number=375,
        own=(RobotState(1, _own, Velocity(0.5, 0.0, -1.0), Visibility.SEEN, False, _own, _own),),
        opponents=(RobotState(0, Pose(-0.75, 0.125, 3.0), Velocity(0.0, 0.0, 0.0),
                              Visibility.COASTING, False, Pose(-0.75, 0.125, 3.0),
                              Pose(-0.75, 0.125, 3.0)),),
        ball=BallState(0.0, 0.5, -1.0, 0.25), contacts=0),
    # with latency compensation: robot 1 predicted 62.5 ms ahead, to when the next command acts
    "world_ahead": WorldState(
        timestamp=12.5, frame_number=377,
        own=(RobotState(1, _own, Velocity(0.5, 0.0, -1.0), Visibility.SEEN, False, _own, _own),),
        opponents=(), ball=None, contacts=0,
        ahead=Ahead(0.0625, (RobotState(1, Pose(0.28125, -0.5, 1.4375),
                                        Velocity(0.5, 0.0, -1.0), Visibility.SEEN, False,
                                        Pose(0.28125, -0.5, 1.4375),
                                        Pose(0.28125, -0.5, 1.4375)),))),
    # a frame in a pile-up: the correction resolved 37 contacts and ran out of its budget;
    # robot 1's prediction (MP) and its corrected prediction (MC), and where it touched
    "world_contacts": WorldState(
        timestamp=12.5, frame_number=376,
        own=(RobotState(1, _own, Velocity(0.5, 0.0, -1.0), Visibility.SEEN, True,
                        Pose(0.3125, -0.5, 1.5), Pose(0.25, -0.5, 1.25)),),
        opponents=(), ball=None, contacts=37, budget_hit=True,
        contact_points=((0.3125, -0.4375),)),
    # the vision receiver's report of two SSL-Vision cameras: camera 1's calibration 3 cm
    # off the other's; camera 0 newly heard, its clock not measured yet
    "cameras": CameraReport(1.8e9, (
        CameraStatus(0, 60.0, 60.0, 0.0005, 0.004, 0, 0, (-0.015, 0.0), 0.0015, None, None,
                     ("overlap",)),
        CameraStatus(1, 59.5, 60.0, 0.00075, 0.00425, 2, 1, (0.015, 0.0), 0.0015, 0.0005,
                     0.0, ("overlap",)))),
}

RADIO = RadioFrame(sequence=200, commands=(WheelCommand(1, 1.25, 0.75),
                                            WheelCommand(2, -0.5, -0.5),
                                            WheelCommand(3, 0.0, 2.0)))
