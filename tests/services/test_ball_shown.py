"""The ball where the operator looks: how it was seen, who holds it and the kicks so far,
in the estimator's status line and in the status table of mi20 launch and mi20 status."""

import zmq.asyncio
from rich.console import Console

from mi20.estimator.settings import EstimatorConfig
from mi20.geometry import Pose
from mi20.services.cli.launch import status_table
from mi20.services.nodes.base import ball_line
from mi20.services.nodes.estimator import EstimatorService
from mi20.services.system.observer import Watch
from mi20.world import BallDetection, VisionFrame

ROBOT = Pose(0.0, 0.0, 0.0)
DT = 1 / 60
FRONT = 0.0375 + 0.02135


def _frames():
    """The ball at robot 1's front, then kicked off it at 2 m/s (0.3 of a frame after
    frame 30), then out of sight."""
    for k in range(60):
        s = max(k * DT - 30.3 * DT, 0.0)
        x = FRONT + 0.005 + 2.0 * s - 0.2 * s * s
        yield VisionFrame(k * DT, own=(ROBOT,), balls=(BallDetection(x, 0.0),) if k < 50 else (),
                          frame_number=k)


def test_the_status_line_and_the_table_show_the_ball_its_holder_and_the_kicks():
    context = zmq.asyncio.Context()
    node = EstimatorService(context, "inproc://ball-vision", "inproc://ball-wheels",
                            "inproc://ball-world", EstimatorConfig(), {1: ROBOT})
    watch = Watch()
    try:
        lines = []
        for frame in _frames():
            world = node.session.track(frame, frame.timestamp)
            watch.take_world(world)
            lines.append(node.report())
        assert "ball seen, held by own 1, 0 kicks" in lines[10]
        assert "ball seen, held by none, 1 kicks" in lines[45]
        assert "ball coasting, held by none, 1 kicks" in lines[55]
        assert watch.kicks == 1 and watch.kick.robot.id == 1
        console = Console(width=160, record=True)
        console.print(status_table(watch, "status"))
        assert "ball coasting, held by none, 1 kicks" in console.export_text()
    finally:  # its links never connected (no peer bound): closed, the context ends clean
        for link in node.links:
            link.close()
        context.destroy(linger=0)


def test_a_ball_never_seen_is_said_so():
    assert ball_line(None, 0) == "ball never seen, 0 kicks"
