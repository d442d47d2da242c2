"""Ball detections the estimator did not take (a second ball, a hand) are counted in the
estimator's status line."""

import zmq.asyncio

from mi20.estimator.settings import EstimatorConfig
from mi20.geometry import Pose
from mi20.services.nodes.estimator import EstimatorService
from mi20.world import BallDetection, VisionFrame

START = {1: Pose(-0.5, 0.0, 0.0)}


def test_the_status_line_counts_the_ball_detections_not_taken():
    context = zmq.asyncio.Context()
    node = EstimatorService(context, "inproc://balls-vision", "inproc://balls-wheels",
                            "inproc://balls-world", EstimatorConfig(), dict(START))
    try:
        own = tuple(START.values())
        for k in range(10):
            t = k / 60
            node.session.track(VisionFrame(t, own=own, balls=(BallDetection(0.3, 0.0),)), t)
        assert "ball detections" not in node.report()
        node.session.track(VisionFrame(10 / 60, own=own, balls=(
            BallDetection(0.3, 0.0), BallDetection(0.8, 0.4))), 10 / 60)
        assert "1 ball detections not taken (a second ball, a hand)" in node.report()
    finally:  # its links never connected (no peer bound): closed, the context ends clean
        for link in node.links:
            link.close()
        context.destroy(linger=0)
