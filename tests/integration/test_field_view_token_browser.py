"""The field view's token in a real browser (headless Chromium, as in
test_field_view_browser.py), the view asking for it on loopback (``[ui] require_token``):
a page opened without the token draws the field, shows a read-only banner and cannot swap
(the page sends nothing, and what is sent anyway is refused); opened with the token in its
address, the page drops it from the address bar and swaps, and so does a second tab."""

import re

import pytest
from test_field_view_browser import Mi20, _answer, _click, _drawn_own, _until, browser

__all__ = ["browser"]  # the fixture, shared with the field view's other browser tests

OWN_DRAWN = "return window.mi20.drawn.filter((r) => r.team === 'own').length === 4"


@pytest.mark.timeout(300)
def test_a_page_without_the_token_sees_the_field_read_only_and_with_it_swaps(browser,
                                                                           tmp_path):
    config = tmp_path / "system.toml"
    config.write_text('[decision]\npolicy = "hold"\n[links]\ncontrol = "inproc://control"\n'
                      '[sim]\nopponents = 0\nball = false\n[ui]\nrequire_token = true\n')
    run = Mi20("run", "--config", str(config), "--duration", "240", "--ui", "127.0.0.1:0")
    try:
        url = run.url()
        line = next(line for line in run.output if "field view is at" in line)
        token = re.search(r"\?token=([\w-]+)", line)[1]
        assert sum(token in line for line in run.output) == 1  # said once, in that line

        browser.get(url)  # no token: the field, read-only
        _until(browser, OWN_DRAWN + " && window.mi20.readOnly", "the field, read-only")
        banner = browser.find_element("id", "read-only")
        assert banner.is_displayed() and banner.text.startswith(
            "read-only: this page was opened without the field view's token"), banner.text
        assert not browser.find_element("id", "control").is_displayed()
        robots = _drawn_own(browser)["robots"]
        _click(browser, robots["1"]["px"], robots["1"]["py"])
        _click(browser, robots["2"]["px"], robots["2"]["py"])
        assert browser.execute_script("return window.mi20.answers.length") == 0  # none sent
        browser.execute_script("window.mi20.socket.send(JSON.stringify("
                               "{type: 'swap', ids: [1, 2]}))")  # sent anyway: refused
        refused = _answer(browser, 1)
        assert not refused["ok"] and refused["detail"].startswith("refused: read-only")
        frame = browser.execute_script("return window.mi20.drawnFrame")
        _until(browser, "return window.mi20.drawnFrame > arguments[0] + 10", "10 frames more",
               frame)
        later = _drawn_own(browser)["robots"]
        for k in ("1", "2"):  # each id still on its robot
            assert abs(later[k]["px"] - robots[k]["px"]) < 3, (k, later[k], robots[k])
            assert abs(later[k]["py"] - robots[k]["py"]) < 3, (k, later[k], robots[k])

        browser.get(f"{url}?token={token}")  # with it: the address bar drops it
        _until(browser, OWN_DRAWN + " && window.mi20.field.control", "the field, steering")
        assert browser.current_url == url
        assert not browser.find_element("id", "read-only").is_displayed()
        _click(browser, robots["1"]["px"], robots["1"]["py"])
        _click(browser, robots["2"]["px"], robots["2"]["py"])
        swapped = _answer(browser, 1)
        assert swapped["ok"] and swapped["detail"].startswith("swapped robots 1 and 2"), \
            swapped
        _until(browser, """const one = window.mi20.drawn.find((r) => r.team === 'own' &&
                                                              r.id === 1);
            return one && Math.hypot(one.px - arguments[0], one.py - arguments[1]) < 3""",
               "robot 1 drawn where robot 2 was", robots["2"]["px"], robots["2"]["py"])

        browser.switch_to.new_window("tab")  # a second tab, the plain address: it steers
        browser.get(url)
        _until(browser, OWN_DRAWN + " && window.mi20.field.control", "a second tab steering")
        assert not browser.find_element("id", "read-only").is_displayed()
        assert run.interrupt() == 0, "".join(run.output)
    finally:
        run.kill()
