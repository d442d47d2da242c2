"""The field view's camera panel in a real browser (headless Chromium, as the field view's
other browser tests): ``mi20 run`` on loopback with three SSL-Vision cameras, the middle
one's calibration 3 cm off, shows that camera's line red and the others not."""

import pytest
from test_field_view_browser import Mi20, _until, browser  # noqa: F401  (the fixture)


@pytest.mark.timeout(300)
def test_the_camera_panel_shows_a_shifted_camera_red(browser, tmp_path):  # noqa: F811
    config = tmp_path / "system.toml"
    # the own robots stand at x = +-0.45 m: in the overlaps of cameras 0 and 1, 1 and 2;
    # the clock judged loosely (50 ms): the three cameras share one process, which a loaded
    # machine schedules late by up to 10 ms, and the panel's offset is what is tested here
    config.write_text('[links]\ncontrol = "inproc://control"\nworld = "inproc://world"\n'
                      'truth = "inproc://truth"\nvision = "inproc://vision"\n'
                      '[decision]\npolicy = "hold"\n'
                      '[vision]\nsource = "ssl-vision"\nport = 0\nmax_clock_offset = 0.05\n'
                      '[sim]\nopponents = 0\nball = false\ncameras = 3\n'
                      '[[sim.faults]]\ncamera = 1\nshift_x = 0.03\n')
    run = Mi20("run", "--config", str(config), "--duration", "120", "--ui", "127.0.0.1:0")
    try:
        browser.get(run.url())
        lines = _until(browser, """
            const items = [...document.querySelectorAll('#camera-lines li')];
            const one = items.find((li) => li.dataset.camera === '1');
            return !document.getElementById('cameras').hidden && items.length === 3
                && one && one.className === 'bad'
                && items.map((li) => [li.dataset.camera, li.className, li.textContent]);""",
                       "camera 1 flagged in the camera panel")
        assert [(camera, kind) for camera, kind, _ in lines] == [
            ("0", "ok"), ("1", "bad"), ("2", "ok")], [text for _, _, text in lines]
        text = lines[1][2]
        assert "offset 3.0 cm" in text and text.endswith(": offset"), text
        red = browser.execute_script("return getComputedStyle(document.querySelector("
                                     "'#camera-lines li.bad')).color")
        assert red == "rgb(229, 115, 115)"  # field.css's .bad
    finally:
        assert run.interrupt() == 0, "".join(run.output)
        run.kill()
