"""Ids in doubt (every robot was lost and came back off the start rule) are shown where
the operator looks: the estimator's status line and the status table."""

import zmq.asyncio
from rich.console import Console

from mi20.estimator.settings import EstimatorConfig
from mi20.geometry import Pose
from mi20.services.cli.run import world_table
from mi20.services.nodes.estimator import EstimatorService
from mi20.world import VisionFrame

START = {1: Pose(-0.5, 0.0, 0.0), 2: Pose(0.5, 0.0, 0.0)}


def _lost_and_back_elsewhere(session):
    session.track(VisionFrame(0.0, own=tuple(START.values())), 0.0)
    t = 0.05
    while t < 1.0:  # no own robot in view: every one lost
        session.track(VisionFrame(t), t)
        t += 0.05
    return session.track(VisionFrame(t, own=(Pose(-0.5, 0.6, 0.0), Pose(0.5, 0.6, 0.0))), t)


def test_the_status_line_and_the_table_say_which_ids_are_in_doubt():
    context = zmq.asyncio.Context()
    node = EstimatorService(context, "inproc://doubt-vision", "inproc://doubt-wheels",
                            "inproc://doubt-world", EstimatorConfig(), dict(START))
    try:
        world = _lost_and_back_elsewhere(node.session)
        assert world.in_doubt == (1, 2)
        assert "ids of robots 1, 2 in doubt (all were lost and came back off the start " \
               "rule: mi20 assign)" in node.report()
        console = Console(width=120, record=True)
        console.print(world_table(world, {}, set(), "status"))
        rows = [line for line in console.export_text().splitlines() if "doubt" in line]
        assert len(rows) == 2
        node.session.reidentify(by_rule=False, poses=((1, Pose(-0.5, 0.6, 0.0)),
                                                      (2, Pose(0.5, 0.6, 0.0))))
        assert "doubt" not in node.report()
    finally:  # its links never connected (no peer bound): closed, the context ends clean
        for link in node.links:
            link.close()
        context.destroy(linger=0)
