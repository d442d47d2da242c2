"""The field view of a networked system: ``mi20 launch`` serving it beside its status, and
``mi20 ui`` started on its own against the running modules, both fed over TCP, the second
swapping two ids through the estimator's control link; Ctrl-C ends ``mi20 ui`` cleanly."""

import asyncio
import json
import os
import re
import signal
import sys

import aiohttp
import pytest
from page_socket import next_message
from processes import write_bound

from mi20.services.system.config import load_system
from mi20.services.system.handshake import resolved_system
from mi20.services.system.supervisor import launch


async def _frame_with_truth(url: str) -> dict:
    async with aiohttp.ClientSession() as session, session.ws_connect(url + "ws") as ws:
        field = await next_message(ws, "field", 30.0)
        assert field["mode"] == "live" and field["control"]
        frame = await next_message(ws, "frame", 30.0)
        while frame["truth"] is None:
            frame = await next_message(ws, "frame", 30.0)
        return frame


@pytest.mark.timeout(240)
def test_launch_serves_the_field_view_and_mi20_ui_steers_the_running_system(system_file):
    # robots that hold still on a field without a ball, whose opponents stand still: the
    # swap is then judged by where they stand (with the ball, the opponents play it and may
    # shove an own robot between the frames compared)
    system_file.write_text(system_file.read_text()
                           + '[decision]\npolicy = "hold"\n[sim]\nball = false\n')
    system, _ = load_system(system_file)

    async def scenario():
        linked, running, served = {}, asyncio.Event(), []
        launched = asyncio.create_task(launch(
            system_file, system, duration=120.0, show=lambda _: running.set(),
            startup_timeout=120.0, linked=linked.update, ui=("127.0.0.1", 0),
            announce=served.append))
        await asyncio.wait_for(running.wait(), 120.0)
        assert served and served[0].startswith("http://127.0.0.1:")
        from_launch = await _frame_with_truth(served[0])
        bound = write_bound(system_file, resolved_system(system, linked))
        ui = await asyncio.create_subprocess_exec(
            sys.executable, "-m", "mi20.services.cli", "ui", "--config", str(bound),
            "--listen", "127.0.0.1:0", stdout=asyncio.subprocess.PIPE,
            stderr=asyncio.subprocess.STDOUT, env={**os.environ, "COLUMNS": "200"})
        try:
            line = (await asyncio.wait_for(ui.stdout.readline(), 60.0)).decode()
            url = re.search(r"field view is at (http://\S+/)", line)
            assert url, line
            frame = await _frame_with_truth(url[1])
            async with aiohttp.ClientSession() as session, \
                    session.ws_connect(url[1] + "ws") as ws:
                await ws.send_str(json.dumps({"type": "swap", "ids": [2, 3]}))
                swapped = await next_message(ws, "answer", 30.0)
                await ws.send_str(json.dumps({"type": "swap", "ids": [2, 9]}))
                refused = await next_message(ws, "answer", 30.0)
                before = {r["id"]: (r["x"], r["y"]) for r in frame["own"]}
                after = await next_message(ws, "frame", 30.0)
                while after["frame_number"] <= int(swapped["detail"].rsplit(" ", 1)[1][:-1]):
                    after = await next_message(ws, "frame", 30.0)
            ui.send_signal(signal.SIGINT)
            rest = (await asyncio.wait_for(ui.stdout.read(), 30.0)).decode()
            code = await asyncio.wait_for(ui.wait(), 30.0)
        finally:
            if ui.returncode is None:
                ui.kill()
                await ui.wait()
            signal.raise_signal(signal.SIGINT)  # Ctrl-C: launch stops its modules in order
            result = await asyncio.wait_for(launched, 60.0)
        return from_launch, frame, swapped, refused, before, after, code, rest, result

    from_launch, frame, swapped, refused, before, after, code, rest, result = \
        asyncio.run(scenario())
    assert [r["id"] for r in from_launch["own"]] == [1, 2, 3, 4]
    assert set(from_launch["figures"]["latency"]) == {"estimator", "decision"}
    assert from_launch["figures"]["latency"]["estimator"] is not None
    assert len(frame["truth"]["own"]) == 4
    assert swapped["ok"] and swapped["detail"].startswith("swapped robots 2 and 3"), swapped
    assert not refused["ok"] and "robot 9 is not tracked" in refused["detail"]
    # the robots hold still: the robot now called 2 stands where 3 stood
    now = {r["id"]: (r["x"], r["y"]) for r in after["own"]}
    assert abs(now[2][0] - before[3][0]) < 0.02 and abs(now[2][1] - before[3][1]) < 0.02
    assert code == 0 and re.search(r"mi20 ui: stopped; \d+ world states shown", rest), rest
    assert result["clean"] == 5 and result["view_error"] is None
