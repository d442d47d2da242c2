"""The field view in a real browser (Debian's headless Chromium, driven by selenium through
chromium-driver) against a running all-in-one system and a replayed log: what the page
draws is where the world states put the robots, clicking two robots swaps their ids in the
estimator, dragging one sets its pose, the button re-identifies all by the start rule, and
a log plays, pauses and seeks with its contacts drawn."""

import math
import os
import queue
import re
import signal
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from mi20.services.system.replay import read_log, replay

CHROMIUM, DRIVER = Path("/usr/bin/chromium"), Path("/usr/bin/chromedriver")
#: As root, on a machine with no internet: no sandbox, no background connections.
FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--disable-dev-shm-usage", "--window-size=1400,1000")
ROBOT_BLUE = (66, 165, 245)  # a seen own robot's fill (field.js)
WAIT = 60.0  # s for anything the page or the system should do


@pytest.fixture
def browser(tmp_path):
    """Chromium under selenium; skipped where Debian's chromium is not installed, unless
    MI20_BROWSER_TESTS=required (as .ci/run sets), where that is a failure."""
    if not (CHROMIUM.exists() and DRIVER.exists()):
        message = "Debian's chromium and chromium-driver are not installed"
        if os.environ.get("MI20_BROWSER_TESTS") == "required":
            pytest.fail(message)
        pytest.skip(message + " (apt-get install chromium chromium-driver)")
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = str(CHROMIUM)
    for flag in FLAGS:
        options.add_argument(flag)
    options.add_argument(f"--user-data-dir={tmp_path / 'chromium'}")
    driver = webdriver.Chrome(options=options, service=Service(str(DRIVER)))
    driver.set_script_timeout(WAIT)
    try:
        yield driver
    finally:
        driver.quit()


class Mi20:
    """An mi20 command as a process, its output read line by line as it comes."""

    def __init__(self, *args: str) -> None:
        self.process = subprocess.Popen(
            [sys.executable, "-m", "mi20.services.cli", *args], stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT, text=True, env={**os.environ, "COLUMNS": "200"})
        self.lines: queue.Queue[str | None] = queue.Queue()
        self.output: list[str] = []
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self) -> None:
        for line in self.process.stdout:
            self.output.append(line)
            self.lines.put(line)
        self.lines.put(None)

    def url(self) -> str:
        """The field view's address, once the command prints it."""
        while True:
            try:
                line = self.lines.get(timeout=WAIT)
            except queue.Empty:
                pytest.fail(f"no field view address in {WAIT:g} s:\n{''.join(self.output)}")
            if line is None:
                pytest.fail(f"it ended before serving the field view:\n{''.join(self.output)}")
            found = re.search(r"field view is at (http://\S+/)", line)
            if found:
                return found.group(1)

    def interrupt(self) -> int:
        """Ctrl-C, and its exit code."""
        self.process.send_signal(signal.SIGINT)
        try:
            return self.process.wait(timeout=WAIT)
        except subprocess.TimeoutExpired:
            self.process.kill()
            pytest.fail(f"no exit within {WAIT:g} s of Ctrl-C:\n{''.join(self.output)}")

    def kill(self) -> None:
        if self.process.poll() is None:
            self.process.kill()
            self.process.wait()


def _until(driver, script: str, what: str, *args):
    """Wait for the page's ``script`` to return something true; that value."""
    from selenium.common.exceptions import TimeoutException
    from selenium.webdriver.support.ui import WebDriverWait

    try:
        return WebDriverWait(driver, WAIT, poll_frequency=0.05).until(
            lambda d: d.execute_script(script, *args))
    except TimeoutException:
        pytest.fail(f"the page never showed {what}")


def _drawn_own(driver) -> dict:
    """The own robots of the page's last draw, by id, with the colour painted where the
    test's own reckoning puts each (the canvas's centre, y up, the page's scale), read in
    the same turn of the page's loop as the draw itself."""
    return driver.execute_script("""
        const v = window.mi20, canvas = document.getElementById('field');
        const ctx = canvas.getContext('2d');
        const out = {frame: v.drawnFrame, robots: {}};
        for (const r of v.drawn.filter((r) => r.team === 'own')) {
          const px = canvas.width / 2 + r.x * v.scale, py = canvas.height / 2 - r.y * v.scale;
          // beside the centre, off the heading line (the robots face along x here)
          const rgba = ctx.getImageData(Math.round(px), Math.round(py) + 5, 1, 1).data;
          out.robots[r.id] = {x: r.x, y: r.y, px: r.px, py: r.py, expected: [px, py],
                              colour: [rgba[0], rgba[1], rgba[2]]};
        }
        return out;""")


def _click(driver, px: float, py: float) -> None:
    """A click at canvas pixel (px, py) (selenium's offsets are from the element's centre)."""
    from selenium.webdriver.common.action_chains import ActionChains

    canvas = driver.find_element("id", "field")
    ActionChains(driver).move_to_element_with_offset(
        canvas, round(px - canvas.size["width"] / 2),
        round(py - canvas.size["height"] / 2)).click().perform()


def _answer(driver, count: int) -> dict:
    """The server's ``count``-th answer to the page's requests."""
    return _until(driver, "return window.mi20.answers.length >= arguments[0] && "
                          "window.mi20.answers[arguments[0] - 1]", f"answer {count}", count)


@pytest.mark.timeout(300)
def test_the_live_field_is_drawn_where_the_estimator_says_and_steers_its_ids(browser,
                                                                            tmp_path):
    from selenium.webdriver.common.action_chains import ActionChains

    config = tmp_path / "system.toml"
    # the own robots standing on a field of their own (no game to push them off their spots)
    config.write_text('[decision]\npolicy = "hold"\n[links]\ncontrol = "inproc://control"\n'
                      '[sim]\nopponents = 0\nball = false\n')
    log = tmp_path / "game.log"
    run = Mi20("run", "--config", str(config), "--duration", "240", "--ui", "127.0.0.1:0",
               "--record", str(log))
    try:
        browser.get(run.url())
        _until(browser, "return window.mi20.drawn.filter((r) => r.team === 'own').length "
                        "=== 4 && window.mi20.frame.truth", "four own robots and the truth")
        assert browser.find_element("id", "mode").text == "live"
        first = _drawn_own(browser)
        robots = first["robots"]
        assert sorted(robots) == ["1", "2", "3", "4"]
        for robot in robots.values():  # painted, and said to be, where the pose puts it
            assert all(abs(c - b) <= 2 for c, b in zip(robot["colour"], ROBOT_BLUE,
                                                       strict=True)), robot
            assert math.dist((robot["px"], robot["py"]), robot["expected"]) < 0.5, robot
        scale = browser.execute_script("return window.mi20.scale")
        width = browser.execute_script("return document.getElementById('field').width")
        assert 0.8 * width < scale * (2.2 + 2 * 0.15) <= width  # the 5x5 field, to scale

        # click robot 1, then robot 2: their ids swap in the estimator
        _click(browser, robots["1"]["px"], robots["1"]["py"])
        _click(browser, robots["2"]["px"], robots["2"]["py"])
        swapped = _answer(browser, 1)
        assert swapped["ok"] and swapped["detail"].startswith("swapped robots 1 and 2"), \
            swapped
        _until(browser, """const own = window.mi20.drawn.filter((r) => r.team === 'own');
            const one = own.find((r) => r.id === 1), two = own.find((r) => r.id === 2);
            return one && two && Math.hypot(one.px - arguments[0], one.py - arguments[1]) < 3
                && Math.hypot(two.px - arguments[2], two.py - arguments[3]) < 3""",
               "robot 1 drawn where robot 2 was", robots["2"]["px"], robots["2"]["py"],
               robots["1"]["px"], robots["1"]["py"])
        _until(browser, "return Number(document.getElementById('swaps').textContent) >= 2",
               "the panel counting both ids swapped against the truth")

        # drag robot 3 by 60 px to the right and 40 up: it is set there
        three = robots["3"]
        canvas = browser.find_element("id", "field")
        ActionChains(browser).move_to_element_with_offset(
            canvas, round(three["px"] - canvas.size["width"] / 2),
            round(three["py"] - canvas.size["height"] / 2)).click_and_hold() \
            .move_by_offset(20, -10).move_by_offset(40, -30).release().perform()
        placed = _answer(browser, 2)
        drop = browser.execute_script("return window.mi20.toField(arguments[0], arguments[1])",
                                      round(three["px"]) + 60, round(three["py"]) - 40)
        found = re.search(r"set robot 3 to \((\S+), (\S+), ", placed["detail"])
        assert placed["ok"] and found, placed
        assert math.dist(drop, (float(found[1]), float(found[2]))) < 2 / scale

        # re-identify all by the start rule: the robots still stand on their start spots
        browser.find_element("id", "reidentify").click()
        ruled = _answer(browser, 3)
        assert ruled["ok"] and ruled["detail"].startswith("by the start rule, set robot 1"), \
            ruled
        _until(browser, """const own = window.mi20.drawn.filter((r) => r.team === 'own');
            return own.length === 4 && own.every((r) => {
              const was = arguments[0][String(r.id)];
              return Math.hypot(r.px - was.px, r.py - was.py) < 3; })""",
               "every id back on its robot", robots)
        shot = tmp_path / "field-view.png"
        assert browser.save_screenshot(str(shot))
        assert shot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and shot.stat().st_size > 10_000
        if os.environ.get("MI20_SCREENSHOTS"):
            Path(os.environ["MI20_SCREENSHOTS"], shot.name).write_bytes(shot.read_bytes())
        assert run.interrupt() == 0, "".join(run.output)
    finally:
        run.kill()

    # the recording: the page's three requests, and its first frame as drawn
    result = replay(read_log(log), keep=True)
    assert result.all_identical and result.controls == 3
    drawn_world = next(w for w in result.replayed if w.frame_number == first["frame"])
    for state in drawn_world.own:
        robot = robots[str(state.id)]
        assert (robot["x"], robot["y"]) == (state.pose.x, state.pose.y)
    assert result.swaps_recorded.swaps >= 2  # 1 and 2 crossed until the rule put them back
    last = result.replayed[-1]
    truth = result.truth[last.frame_number]
    for state in last.own:
        true = truth.robot(state.id).pose
        assert math.dist((state.pose.x, state.pose.y), (true.x, true.y)) < 0.03


@pytest.mark.timeout(300)
def test_a_replayed_game_plays_pauses_and_seeks_to_its_contacts(browser, tmp_path):
    log = tmp_path / "push.log"
    recorded = subprocess.run([sys.executable, "-m", "mi20.services.cli", "run", "--duration",
                               "3", "--record", str(log)], capture_output=True, text=True,
                              timeout=WAIT * 2)
    assert recorded.returncode == 0, recorded.stdout + recorded.stderr
    states = replay(read_log(log), keep=True).replayed
    index, busy = next((k, w) for k, w in enumerate(states)
                       if w.contact_points and any(r.collided for r in w.own))
    show = Mi20("replay", str(log), "--ui", "127.0.0.1:0")
    try:
        browser.get(show.url())
        _until(browser, "return window.mi20.frame && window.mi20.field.mode === 'log'",
               "the log's first frame")
        assert browser.find_element("id", "playback").is_displayed()
        assert not browser.find_element("id", "control").is_displayed()
        assert browser.find_element("id", "slider").get_attribute("max") == \
            str(len(states) - 1)
        browser.execute_script("""const s = document.getElementById('slider');
            s.value = arguments[0]; s.dispatchEvent(new Event('input'));""", index)
        _until(browser, "return window.mi20.drawnFrame === arguments[0]",
               f"frame {busy.frame_number}", busy.frame_number)
        # one numbering: the slider's position counts from 1, as the frames are counted
        position = browser.find_element("id", "position").text
        assert position == f"{index + 1} of {len(states)}", position
        contacts = browser.execute_script("return window.mi20.drawnContacts")
        assert [(c["x"], c["y"]) for c in contacts] == [tuple(p) for p in busy.contact_points]
        browser.find_element("id", "show-contact").click()
        poses = browser.execute_script("return window.mi20.drawnPoses")
        expected = [(r.id, kind, getattr(r, kind).x, getattr(r, kind).y)
                    for r in busy.own if r.collided for kind in ("predicted", "corrected")]
        assert [(p["id"], p["kind"], p["x"], p["y"]) for p in poses] == expected

        browser.find_element("id", "play").click()
        _until(browser, "return window.mi20.frame.index > arguments[0] + 5", "it playing",
               index)
        browser.find_element("id", "play").click()  # now "Pause"
        _until(browser, "return window.mi20.frame.playing === false && "
                        "document.getElementById('play').textContent === 'Play'", "it paused")
        assert show.interrupt() == 0, "".join(show.output)
    finally:
        show.kill()


@pytest.mark.timeout(300)
def test_ids_in_doubt_are_drawn_with_a_question_mark_and_listed(browser, tmp_path):
    """A recorded game whose robots were all lost and came back off their spots: the page
    draws each id in doubt as '1?' and lists them in the panel."""
    from mi20.estimator.settings import EstimatorConfig
    from mi20.geometry import Pose
    from mi20.protocol import ssl_log
    from mi20.protocol.messages import encode
    from mi20.services.recorder import Recorder, meta_of
    from mi20.world import VisionFrame

    start = {1: Pose(-0.5, 0.0, 0.0), 2: Pose(0.5, 0.0, 0.0)}
    log = tmp_path / "lost.log"
    recorder = Recorder(log)
    recorder.write(ssl_log.MI20_META, meta_of(EstimatorConfig(), start), 0)
    elsewhere = (Pose(-0.5, 0.6, 0.0), Pose(0.5, 0.6, 0.0))
    frames = [tuple(start.values())] + [()] * 30 + [elsewhere] * 10
    for k, own in enumerate(frames):
        recorder.write(ssl_log.MI20_VISION, encode(VisionFrame(k / 30, own=own,
                                                               frame_number=k)),
                       int(k / 30 * 1e9))
    recorder.close()
    show = Mi20("replay", str(log), "--ui", "127.0.0.1:0")
    try:
        browser.get(show.url())
        _until(browser, "return window.mi20.frame && window.mi20.field.mode === 'log'",
               "the log's first frame")
        browser.execute_script("""const s = document.getElementById('slider');
            s.value = arguments[0]; s.dispatchEvent(new Event('input'));""", len(frames) - 1)
        _until(browser, "return window.mi20.drawnFrame === arguments[0]", "the last frame",
               len(frames) - 1)
        drawn = browser.execute_script("return window.mi20.drawn")
        assert {d["id"]: d["doubt"] for d in drawn if d["team"] == "own"} == {1: True, 2: True}
        assert browser.find_element("id", "doubt").text == "1, 2 (re-identify)"
        browser.execute_script("""const s = document.getElementById('slider');
            s.value = 0; s.dispatchEvent(new Event('input'));""")
        _until(browser, "return window.mi20.drawnFrame === 0", "the first frame")
        assert browser.find_element("id", "doubt").text == "none"
        # the log holds frames only, no world state to compare with: exit 1, as it says
        assert show.interrupt() == 1, "".join(show.output)
    finally:
        show.kill()


@pytest.mark.timeout(300)
def test_the_ball_s_holder_and_a_kick_s_path_are_drawn(browser, tmp_path):
    """A recorded game: the ball at robot 1's front (held: a ring around the robot), then
    kicked off it at 2 m/s (its path drawn to the predicted stop), then out of sight."""
    from mi20.estimator.settings import EstimatorConfig
    from mi20.geometry import Pose
    from mi20.protocol import ssl_log
    from mi20.protocol.messages import encode
    from mi20.services.recorder import Recorder, meta_of
    from mi20.world import BallDetection, VisionFrame

    robot, dt, front = Pose(0.0, 0.3, 0.0), 1 / 60, 0.0375 + 0.02135 + 0.005
    log = tmp_path / "kick.log"
    recorder = Recorder(log)
    recorder.write(ssl_log.MI20_META, meta_of(EstimatorConfig(), {1: robot}), 0)
    for k in range(80):
        s = max(k * dt - 30.3 * dt, 0.0)
        balls = (BallDetection(front + 2.0 * s - 0.2 * s * s, 0.3),) if k < 70 else ()
        recorder.write(ssl_log.MI20_VISION,
                       encode(VisionFrame(k * dt, own=(robot,), balls=balls, frame_number=k)),
                       int(k * dt * 1e9))
    recorder.close()
    show = Mi20("replay", str(log), "--ui", "127.0.0.1:0")

    def seek(index):
        browser.execute_script("""const s = document.getElementById('slider');
            s.value = arguments[0]; s.dispatchEvent(new Event('input'));""", index)
        _until(browser, "return window.mi20.drawnFrame === arguments[0]", f"frame {index}",
               index)

    try:
        browser.get(show.url())
        _until(browser, "return window.mi20.frame && window.mi20.field.mode === 'log'",
               "the log's first frame")
        seek(10)
        held = browser.execute_script("return window.mi20.drawnPossession")
        assert (held["team"], held["id"]) == ("own", 1)
        assert browser.execute_script("return window.mi20.drawnKick") is None
        assert browser.find_element("id", "ball").text == "seen, held by own 1"
        seek(45)
        assert browser.execute_script("return window.mi20.drawnPossession") is None
        kick = browser.execute_script("return window.mi20.drawnKick")
        assert kick["robot"] == {"team": "own", "id": 1}
        assert kick["path"][0] == pytest.approx([front, 0.3], abs=0.002)
        assert kick["path"][-1] == kick["stop"] and len(kick["path"]) >= 2
        # painted: the stop's ring in the kick's yellow
        colour = browser.execute_script("""const c = document.getElementById('field');
            const d = c.getContext('2d').getImageData(Math.round(arguments[0]) + 6,
                                                      Math.round(arguments[1]), 1, 1).data;
            return [d[0], d[1], d[2]];""", kick["px"], kick["py"])
        assert colour[0] > 200 and colour[1] > 200 and colour[2] < 120, colour
        assert browser.find_element("id", "kicks").text == "1"
        seek(75)
        drawn = browser.execute_script("return window.mi20.drawn")
        assert [d["visibility"] for d in drawn if d["team"] == "ball"] == ["coasting"]
        assert show.interrupt() == 1, "".join(show.output)  # frames only: nothing to compare
    finally:
        show.kill()
