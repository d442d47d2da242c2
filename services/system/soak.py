"""The soak test behind ``mi20 soak``: the all-in-one system with 11 own and 11 opponent
robots at 100 frames/s for minutes on end, watched window by window for memory growth,
latency and frames lost."""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from mi20.estimator.settings import EstimatorConfig
from mi20.evaluation import soak as goals
from mi20.services.system.all_in_one import AllInOne, Summary, run_all_in_one
from mi20.services.system.config import SimServiceConfig, SystemConfig
from mi20.team.decision import DecisionConfig


def soak_system(rate: float = 100.0) -> tuple[SystemConfig, EstimatorConfig]:
    """11 own robots pushing in facing pairs and 11 opponents standing still (no ball: the
    soak's figures stay those of the same work), on the large field, the decision module
    carrying frame numbers for the latency probe."""
    system = SystemConfig(decision=DecisionConfig("collide", probe=True),
                          sim=SimServiceConfig(camera_rate=rate, own=11, opponents=11,
                                               ball=False))
    config = EstimatorConfig()
    config = dataclasses.replace(config, field=dataclasses.replace(config.field, size="7x7"))
    return system, config


def resident_mb() -> float:
    """This process's resident memory (MB), from /proc."""
    with open("/proc/self/statm") as statm:
        pages = int(statm.read().split()[1])
    return pages * os.sysconf("SC_PAGE_SIZE") / 1e6


def _cpu_seconds() -> float:
    """This process's CPU time so far (user and system, s)."""
    times = os.times()
    return times.user + times.system


@dataclass(slots=True)
class Window:
    """One window of the soak: its latencies (camera frame to radio frame) and frames."""

    start: float  # s since the start
    end: float
    frames: int  # world states in it
    lost: int  # camera frames in it the estimator never answered
    p50_ms: float
    p99_ms: float
    resident_mb: float  # at its end
    cpu_ms: float  # this process's CPU time per world state (ms): the work a frame costs
    contacts: float  # robot contacts in a world state, on average over the looks taken


@dataclass(slots=True)
class SoakReport:
    seconds: float
    windows: list[Window]
    memory: list[tuple[float, float]]  # (s since the start, resident MB), in order
    lost: int
    camera_frames: int
    summary: Summary

    @property
    def growth_mb_per_h(self) -> float:
        """Resident memory growth fitted after the warm-up (NaN if too few samples)."""
        return goals.memory_growth(self.memory)[0]

    def judgements(self) -> list[goals.Judgement]:
        """Each goal judged (``mi20.evaluation.soak``), or said not judged and why; the
        radio and the robots' stop at the end, which every run judges."""
        out = [goals.judge_memory(self.memory), goals.judge_lost(self.lost, self.camera_frames),
               goals.judge_steadiness([(w.end - w.start, w.p99_ms) for w in self.windows])]
        if self.summary.radio_failure:
            out.append(goals.Judgement("radio", False, self.summary.radio_failure))
        if not self.summary.robots_stopped:
            out.append(goals.Judgement("stop", False, "the robots were not stopped at the end"))
        return out


class _Watcher:
    """Called after each world state: closes windows, samples memory, counts lost frames
    by frame number (the estimator's link conflates: a frame it skipped never shows)."""

    def __init__(self, window: float, on_window: Callable[[Window], None] | None) -> None:
        self.window = window
        self.on_window = on_window
        self.windows: list[Window] = []
        self.memory: list[tuple[float, float]] = []  # (s, MB)
        self.latencies: list[float] = []  # of the open window (s)
        self.first_number: int | None = None
        self.window_start = 0.0
        self.answered_before = 0  # world states before the open window
        self.lost_before = 0
        self.next_sample = 0.0
        self.lost = 0
        self.cpu_before = _cpu_seconds()
        self.contacts: list[int] = []  # of the open window, one per look

    def __call__(self, state: AllInOne) -> None:
        dongle = state.sim.dongle
        self.latencies += dongle.latencies
        dongle.latencies = []  # the soak keeps its windows' figures, not every sample
        world, answered = state.estimator.last, state.estimator.counters.frames
        self.contacts.append(world.contacts)
        if self.first_number is None:
            self.first_number = world.frame_number - answered + 1
        # every frame number up to the last answered one came from the camera
        self.lost = world.frame_number - self.first_number + 1 - answered
        if state.elapsed >= self.next_sample:
            self.memory.append((state.elapsed, resident_mb()))
            self.next_sample = state.elapsed + min(10.0, self.window / 5)
        if state.elapsed - self.window_start >= self.window:
            self.close(state.elapsed, answered)

    def close(self, now: float, answered: int) -> None:
        latencies = np.array(self.latencies) * 1000.0
        p50, p99 = (np.percentile(latencies, [50, 99]) if latencies.size
                    else (math.nan, math.nan))
        frames, cpu = answered - self.answered_before, _cpu_seconds()
        window = Window(self.window_start, now, frames, self.lost - self.lost_before,
                        float(p50), float(p99), resident_mb(),
                        1000.0 * (cpu - self.cpu_before) / max(frames, 1),
                        float(np.mean(self.contacts)) if self.contacts else 0.0)
        self.cpu_before, self.contacts = cpu, []
        self.windows.append(window)
        self.memory.append((now, window.resident_mb))
        self.latencies = []
        self.window_start, self.answered_before, self.lost_before = now, answered, self.lost
        if self.on_window is not None:
            self.on_window(window)


async def soak(minutes: float, window: float = 300.0, rate: float = 100.0,
               on_window: Callable[[Window], None] | None = None,
               on_frame: Callable[[AllInOne], None] | None = None) -> SoakReport:
    """Run the soak for ``minutes``, reporting each ``window`` (s) as it closes."""
    system, config = soak_system(rate)
    watcher = _Watcher(window, on_window)

    def show(state: AllInOne) -> None:
        watcher(state)
        if on_frame is not None:
            on_frame(state)

    summary = await run_all_in_one(config, minutes * 60.0, show, system)
    if summary.frames > watcher.answered_before:  # the last, partial window
        watcher.close(summary.seconds, summary.frames)
    return SoakReport(summary.seconds, watcher.windows, watcher.memory, watcher.lost,
                      summary.frames + watcher.lost, summary)
