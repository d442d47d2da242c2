"""The all-in-one system on the simulated field: real services, in-process links, a real
radio byte stream over socket:// to the mock dongle."""

import json
import math

import pytest
from processes import TARGETS

from mi20.estimator.settings import EstimatorConfig
from mi20.services.cli import main
from mi20.services.latency import STAGES
from mi20.services.system.all_in_one import run_all_in_one
from mi20.services.system.config import SimServiceConfig, SystemConfig
from mi20.team.decision import DecisionConfig

#: The simulated field as it was before the game: own robots alone, no ball (nothing but
#: our commands moves them).
ALONE = SimServiceConfig(opponents=0, ball=False)


@pytest.mark.asyncio
async def test_the_robots_collide_keep_their_ids_and_are_stopped_at_the_end():
    seen = []
    system = SystemConfig(decision=DecisionConfig("collide"), sim=ALONE)
    summary = await run_all_in_one(EstimatorConfig(), duration=3.0, show=seen.append,
                                   system=system)
    # the estimator predicts with the commands: it hears every one the broadcaster does
    # (an inproc subscriber that connected before its publisher bound once heard none)
    estimator, radio = seen[-1].estimator, seen[-1].radio
    assert estimator.wheels.received > 30
    assert estimator.wheels.received >= radio.wheels.received - 2
    assert summary.frames > 60  # about 30 frames/s reached the estimator
    assert summary.corrected_frames > 5  # the pairs met and pushed
    assert summary.swaps == 0
    # each command at once, and a tick between two (the radio's period is half the
    # camera's): robots go no longer than a period without a frame
    assert summary.rf_frames > 1.3 * radio.wheels.received
    assert summary.robots_stopped
    # every stage saw nearly every frame, each later than the one before it
    p50 = [summary.stages[name].percentiles()[0] for name in STAGES]
    assert all(len(summary.stages[name].samples) > 50 for name in STAGES)
    assert p50 == sorted(p50) and 0 < p50[0] < 0.05


@pytest.mark.asyncio
async def test_by_default_a_game_is_played_and_the_summary_tells_it_true(tmp_path):
    """The default: four own robots play the ball against four opponents the simulated
    field drives. The ball is in the world states, robots touch it and it rolls; the
    summary's score is the one the true ball makes, counted again from the truth of every
    frame in the recorded log, and its ball figures are the world states'."""
    from mi20.field import Field
    from mi20.services.system.replay import read_log, replay
    from mi20.team.play import Score

    seen = []
    path = tmp_path / "game.log"
    summary = await run_all_in_one(EstimatorConfig(), duration=5.0, show=seen.append,
                                   record=path)
    state = seen[-1]
    assert summary.swaps == 0 and summary.robots_stopped
    assert summary.ball_touched > 10 and summary.ball_moved > 0.5  # pushed, and it rolls
    last = state.estimator.last
    assert last.ball is not None and len(last.opponents) == 4
    truth = replay(read_log(path), keep=True).truth  # the log has the ball's truth
    balls = [truth[number].ball for number in sorted(truth)]
    # every frame's, but in the referee's hand for a second after a goal
    goals = summary.score.own + summary.score.opponents
    assert len(truth) >= summary.checked_frames and balls[0] is not None
    assert sum(ball is None for ball in balls) <= 31 * goals
    again, field_ = Score(), Field.named("5x5")
    for ball in balls:
        if ball is not None:
            again.take(field_, ball.x, ball.y, 0.02135)
    assert str(summary.score) == str(again) == str(state.watch.score)
    assert 0 < summary.ball_seen <= summary.frames
    assert summary.ball_error is not None and summary.ball_error == state.watch.ball_error()
    assert summary.ball_error[0] < 0.01  # the estimate follows the ball live (p50 < 1 cm)


@pytest.mark.asyncio
async def test_the_robots_reach_the_targets_the_config_gives():
    system = SystemConfig(decision=DecisionConfig("goto", speed=1.0, targets=TARGETS),
                          sim=ALONE)
    summary = await run_all_in_one(EstimatorConfig(), duration=4.0, system=system)
    for target in TARGETS:
        at = summary.truth[target.id]
        assert math.dist((at.x, at.y), (target.x, target.y)) < 0.02, target
    assert summary.swaps == 0 and summary.robots_stopped


def test_mi20_run_ends_with_a_summary_and_exit_code_0(capsys, monkeypatch):
    monkeypatch.setenv("COLUMNS", "400")  # the summary's row on one line, to be read back
    assert main(["run", "--duration", "1.5"]) == 0
    out = capsys.readouterr().out
    assert "Summary" in out and "ID swaps" in out
    assert "ms since vision receipt" in out
    lines = out[out.index("Summary"):].splitlines()
    header = [cell.strip() for cell in lines[2].split("┃")[1:-1]]
    row = dict(zip(header, (cell.strip() for cell in lines[4].split("│")[1:-1]), strict=True))
    assert int(row["vision frames"]) > 30
    assert row["world states checked"] == row["vision frames"]  # every one, against its truth


def test_mi20_run_takes_a_system_file(tmp_path, capsys):
    path = tmp_path / "system.toml"
    path.write_text('[decision]\npolicy = "hold"\n[sim]\nown = 2\ncamera_rate = 60.0\n')
    assert main(["run", "--duration", "1.0", "--config", str(path)]) == 0
    path.write_text('[decision]\npolicy = "sprint"\n')
    assert main(["run", "--duration", "1.0", "--config", str(path)]) == 2
    assert "decision.policy: 'sprint' is not one of" in capsys.readouterr().out


@pytest.mark.parametrize(("identity", "rule"), [("anonymous", "layout"),
                                              ("vision", "layout"), ("vision", "vision")])
@pytest.mark.asyncio
async def test_on_two_ssl_vision_cameras_the_pairs_push_and_keep_their_ids(identity, rule):
    """The simulated field's two cameras send SSL-Vision packets over multicast on
    loopback; the pairs meet on the cameras' seam, where both see them. With the start
    rule ``vision``, the ids come from the first frame's labels."""
    from mi20.services.system.config import StartConfig, VisionConfig

    system = SystemConfig(vision=VisionConfig(source="ssl-vision", port=0,
                                                identity=identity),
                          sim=SimServiceConfig(cameras=2, overlap=0.2),
                          start=StartConfig(rule=rule))
    summary = await run_all_in_one(EstimatorConfig(), duration=3.0, system=system)
    assert summary.frames > 60 and summary.corrected_frames > 5
    assert summary.swaps == 0 and summary.robots_stopped
    # the game's ball came through SSL-Vision's packets, and the estimate follows it
    assert summary.ball_error is not None and summary.ball_error[0] < 0.01


@pytest.mark.asyncio
async def test_the_ball_comes_through_firasim_s_frames_too():
    """The simulated field speaking FIRASim (its frames on a multicast group, its command
    port on UDP), the default game on it: the ball is in the frames, and estimated."""
    from mi20.services.system.config import RadioConfig, VisionConfig

    system = SystemConfig(vision=VisionConfig(source="firasim", firasim_port=0),
                          radio=RadioConfig(port="firasim://127.0.0.1:0", dongle_port=0))
    summary = await run_all_in_one(EstimatorConfig(), duration=3.0, system=system)
    assert summary.frames > 60 and summary.ball_touched > 0 and summary.robots_stopped
    assert summary.ball_error is not None and summary.ball_error[0] < 0.01


@pytest.mark.parametrize("enabled", [False, True])
@pytest.mark.asyncio
async def test_ids_swapped_at_the_start_are_repaired_by_commanded_motion(enabled):
    """Robots 1 and 2 start with each other's ids; driven to their own targets, each goes
    the other's way until the detector sees the tracks move as the other was told, and
    swaps them back: then every robot reaches its own target."""
    from mi20.runtime.autoreid import AutoReidConfig
    from mi20.services.system.config import StartConfig, StartPose

    layout = SystemConfig().sim.own_start()
    crossed = {1: 2, 2: 1}
    poses = tuple(StartPose(i, layout[crossed.get(i, i)].x, layout[crossed.get(i, i)].y,
                            layout[crossed.get(i, i)].theta) for i in layout)
    system = SystemConfig(decision=DecisionConfig("goto", speed=1.0, targets=TARGETS),
                          sim=ALONE, start=StartConfig(rule="poses", own=poses),
                          autoreid=AutoReidConfig(enabled=enabled))
    seen = []
    summary = await run_all_in_one(EstimatorConfig(), duration=5.0, show=seen.append,
                                   system=system)
    missed = [t.id for t in TARGETS
              if math.dist((summary.truth[t.id].x, summary.truth[t.id].y), (t.x, t.y)) > 0.02]
    repairs = seen[-1].estimator.session.auto_swaps
    if enabled:
        assert repairs == 1 and missed == []
    else:
        assert repairs == 0 and missed == [1, 2]  # the detector is what repaired it


@pytest.mark.parametrize("wiggle", [False, True])
@pytest.mark.asyncio
async def test_robots_standing_still_show_who_they_are_by_a_wiggle(wiggle):
    """Robots 1 and 2 start with each other's ids and are told to hold still: no motion
    tells them apart, unless the decision module asks each in turn for a turn in place;
    then the detector swaps them back within the first robot's wiggle."""
    from mi20.runtime.autoreid import AutoReidConfig
    from mi20.services.system.config import StartConfig, StartPose

    layout = SystemConfig().sim.own_start()
    crossed = {1: 2, 2: 1}
    poses = tuple(StartPose(i, layout[crossed.get(i, i)].x, layout[crossed.get(i, i)].y,
                            layout[crossed.get(i, i)].theta) for i in layout)
    system = SystemConfig(decision=DecisionConfig("hold", wiggle=wiggle), sim=ALONE,
                          start=StartConfig(rule="poses", own=poses),
                          autoreid=AutoReidConfig(enabled=True))
    seen = []
    summary = await run_all_in_one(EstimatorConfig(), duration=3.0, show=seen.append,
                                   system=system)
    state = seen[-1]
    final = {r.id: r.pose for r in state.estimator.last.own}
    right = all(math.dist((final[i].x, final[i].y), (p.x, p.y)) < 0.03
                for i, p in summary.truth.items())
    assert state.estimator.session.auto_swaps == (1 if wiggle else 0)
    assert right is wiggle  # held still, the crossed ids stay crossed
    assert summary.robots_stopped


def test_mi20_run_says_that_it_leaves_the_file_s_radio_port_alone(tmp_path, capsys):
    path = tmp_path / "system.toml"
    path.write_text('[radio]\nport = "/dev/ttyUSB0"\n[sim]\nown = 2\n')
    assert main(["run", "--duration", "1.0", "--config", str(path)]) == 0
    first = capsys.readouterr().out.splitlines()[0]
    assert first == (f"mi20 run: {path}: radio.port = '/dev/ttyUSB0' is not used here: mi20 "
                     "run drives the simulated field's mock dongle; mi20 launch and mi20 rf "
                     "open that port")
    path.write_text('[sim]\nown = 2\n')  # the mock dongle's own port: nothing to say
    assert main(["run", "--duration", "1.0", "--config", str(path)]) == 0
    assert "radio.port" not in capsys.readouterr().out


def test_mi20_run_s_live_table_keeps_each_phrase_on_one_line_at_160_columns(capsys,
                                                                         monkeypatch):
    monkeypatch.setenv("COLUMNS", "160")
    assert main(["run", "--duration", "1.0"]) == 0
    lines = capsys.readouterr().out.splitlines()
    # the live table's last frame: its title and the caption's radio line, each whole
    assert any(line.strip().startswith("mi20 all-in-one: ")
               and line.rstrip().endswith("ID swaps, score 0:0 (own:opponents)")
               for line in lines), lines
    assert any(line.strip().startswith("radio socket://")
               and line.rstrip().endswith("estimator errors 0") for line in lines), lines


@pytest.mark.parametrize("columns", [80, 160])
def test_mi20_run_s_live_table_on_a_terminal_wraps_at_words_never_crops(columns, capsys,
                                                                      monkeypatch):
    import re

    monkeypatch.setenv("FORCE_COLOR", "1")  # a terminal, as rich sees it
    monkeypatch.setenv("COLUMNS", str(columns))
    assert main(["run", "--duration", "1.0"]) == 0
    shown = re.sub(r"\x1b\[[0-9;?]*[A-Za-z]", "", capsys.readouterr().out)
    title = r"frames with a corrected collision, \d+ ID swaps"
    radio = "vision errors 0, estimator errors 0"
    words = " ".join(shown.split())  # the live frames, each line at most COLUMNS wide
    assert re.search(title, words) and radio in words  # nothing cropped
    if columns == 160:  # room for each phrase on a line of its own: not wrapped inside
        assert re.search(title, shown) and radio in shown


def _recorded(path):
    """The world states a recorded run published, and its truth by frame number."""
    from mi20.protocol import ssl_log
    from mi20.protocol.messages import decode
    from mi20.services.system.replay import read_log

    worlds, truths = [], {}
    for record in ssl_log.read(read_log(path)):
        if record.type == ssl_log.MI20_WORLD:
            worlds.append(decode(record.data))
        elif record.type == ssl_log.MI20_TRUTH:
            truth = decode(record.data)
            truths[truth.frame_number] = {r.id: r.pose for r in truth.own}
    return worlds, truths


@pytest.mark.asyncio
async def test_every_world_state_is_counted_and_checked_and_the_page_ends_on_the_summary(
        tmp_path):
    """The summary's collisions and swaps are a count over every world state the estimator
    published (each judged against its own frame's truth), and the field view's last frame
    shows the same figures: the page and the summary share one counter. Robots 1 and 2
    start with each other's ids, so there are swaps to count."""
    import asyncio

    import aiohttp
    from page_socket import next_message

    from mi20.evaluation.swaps import SwapCounter
    from mi20.services.system.config import StartConfig, StartPose

    layout = SystemConfig().sim.own_start()
    crossed = {1: 2, 2: 1}
    poses = tuple(StartPose(i, layout[crossed.get(i, i)].x, layout[crossed.get(i, i)].y,
                            layout[crossed.get(i, i)].theta) for i in layout)
    system = SystemConfig(start=StartConfig(rule="poses", own=poses))
    url: asyncio.Future = asyncio.get_running_loop().create_future()

    async def page() -> dict:
        """The page's frames until the view closes: the last one."""
        async with aiohttp.ClientSession() as session, \
                session.ws_connect(await url + "ws") as ws:
            last = await next_message(ws, "frame", timeout=60.0)
            async for message in ws:
                if message.type == aiohttp.WSMsgType.TEXT and '"frame"' in message.data:
                    last = json.loads(message.data)
            return last

    watching = asyncio.create_task(page())
    summary = await run_all_in_one(EstimatorConfig(), 3.0, system=system,
                                   record=tmp_path / "run.log", ui=("127.0.0.1", 0),
                                   announce=url.set_result)
    last = await asyncio.wait_for(watching, 10.0)
    worlds, truths = _recorded(tmp_path / "run.log")
    swaps = SwapCounter()
    for world in worlds:
        swaps.update(truths[world.frame_number], {r.id: r.pose for r in world.own})
    assert summary.frames == len(worlds) > 60
    assert summary.checked_frames == len(worlds)  # every one had its frame's truth
    assert summary.corrected_frames == sum(any(r.collided for r in w.own) for w in worlds)
    assert summary.corrected_frames > 5
    assert summary.swaps == swaps.swaps >= 2
    figures = last["figures"]
    assert (figures["frames"], figures["corrected"], figures["swaps"]) == \
        (summary.frames, summary.corrected_frames, summary.swaps)
