"""The SSL-Vision cameras' health where the operator sees it: a line per camera in the
status (red when flagged), on the page's camera panel, and nowhere without a report."""

import asyncio

import pytest
from rich.console import Console

from mi20.geometry import Pose, Velocity
from mi20.protocol.messages import CameraReport
from mi20.runtime.camera_health import CameraStatus
from mi20.services.cli.launch import status_table
from mi20.services.cli.run import camera_lines
from mi20.services.system.observer import Watch
from mi20.services.web.feeds import LiveFeed
from mi20.world import RobotState, Visibility, WorldState

HEALTHY = CameraStatus(0, 60.0, 60.0, 0.0004, 0.004, 0, 0, (0.0, 0.0), 0.001, 0.0, 0.0)
SHIFTED = CameraStatus(1, 60.0, 60.0, 0.0004, 0.004, 0, 0, (0.03, 0.0), 0.001, 0.0, 0.0,
                       ("offset",))
REPORT = CameraReport(1.8e9, (HEALTHY, SHIFTED))


def _world() -> WorldState:
    pose = Pose(0.1, 0.2, 0.0)
    robot = RobotState(1, pose, Velocity(0.0, 0.0, 0.0), Visibility.SEEN, False, pose, pose)
    return WorldState(1.0, 3, (robot,), (), None, 0)


def test_the_status_shows_a_line_per_camera_the_flagged_one_red():
    watch = Watch()
    assert camera_lines(watch) == []  # no report: no camera lines
    watch.take_cameras(REPORT)
    lines = camera_lines(watch)
    assert lines[0] == ("camera 0: 60.0/60.0 frames/s, jitter 0.4 ms, latency 4.0 ms, "
                        "0 dropped, 0 late, offset 0.0 cm (spread 0.1), clock +0.0 ms, "
                        "drift +0.00 ms/s")
    assert lines[1].startswith("[red]camera 1:") and lines[1].endswith("offset 3.0 cm "
                                                                       "(spread 0.1), clock "
                                                                       "+0.0 ms, drift +0.00 "
                                                                       "ms/s: offset[/]")
    watch.take_world(_world())
    console = Console(width=200, record=True, color_system="truecolor")
    console.print(status_table(watch, "status"))
    text = console.export_text(clear=False)
    assert "camera 0: 60.0/60.0" in text and "camera 1: 60.0/60.0" in text
    styled = console.export_text(styles=True)
    assert "\x1b[31mcamera 1:" in styled and "\x1b[31mcamera 0:" not in styled


@pytest.mark.asyncio
async def test_the_page_gets_the_cameras_of_the_latest_report():
    watch = Watch()
    feed = LiveFeed(None, "tcp://127.0.0.1:1", watch=watch)
    watch.take_world(_world())
    await feed.catch_up()
    assert feed.latest()["cameras"] is None  # no camera reports: the panel stays hidden
    watch.take_cameras(REPORT)
    await asyncio.wait_for(feed.catch_up(), 1.0)
    cameras = feed.latest()["cameras"]
    assert [(c["camera"], c["problems"]) for c in cameras] == [(0, []), (1, ["offset"])]
    assert cameras[1]["line"].startswith("camera 1: 60.0/60.0 frames/s")
