"""Measuring automatic re-identification on the evaluation's recorded runs: the estimator
with the swap detector (``mi20.runtime.autoreid``) in place of the evaluation's re-identification
from the truth. Each run has a swap injected (own robots 1 and 2 exchange ids a second
in); the result is how long the detector takes to put them back, counted both in seconds
and in seconds of distinctive motion (frames in which the two robots, neither in a
collision, were told to move differently: without it no detector can tell them apart),
and every re-identification
it makes that does not put crossed ids right (a false one). Runs are recorded open-loop,
each robot driven by its own plan, on a world unlike the estimator's model."""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

from mi20.collision.correction import CollisionMode
from mi20.estimator.gating import GatingMethod
from mi20.estimator.loop import Estimator
from mi20.estimator.settings import EstimatorConfig
from mi20.evaluation.paper import Variant, _prepare, variant_config
from mi20.evaluation.swaps import swapped_ids
from mi20.runtime.autoreid import AutoReidSettings, SwapDetector
from mi20.sim.recording import record
from mi20.sim.scenarios import SCENARIOS

#: When the swap is injected (s into the run), and which two own robots exchange ids.
INJECT_AT = 1.0
INJECTED = (1, 2)
VARIANT = Variant(CollisionMode.FULL, GatingMethod.GLOBAL)


@dataclass(frozen=True, slots=True)
class AutoReidRun:
    """One run. ``repaired_after`` (s after the injection) and ``motion_before_repair``
    (s of distinctive motion by then) are None if the swap was never repaired;
    ``distinctive`` (s) is all the distinctive motion after the injection."""

    scenario: str
    seed: int
    repaired_after: float | None
    motion_before_repair: float | None
    distinctive: float
    false_reidentifications: int


def run(scenario: str, seed: int, base: EstimatorConfig | None = None,
        settings: AutoReidSettings | None = None) -> AutoReidRun:
    """One recorded run of ``scenario`` with a swap injected and the detector on."""
    base = base or EstimatorConfig()
    settings = settings or AutoReidSettings()
    detector = SwapDetector(settings)
    recording = record(SCENARIOS[scenario], seed)
    estimator = Estimator(variant_config(base, SCENARIOS[scenario].field_size, VARIANT),
                          recording.own_start)
    frames = _prepare(recording, base.robot.wheel_base)
    period = (frames[-1].frame.timestamp - frames[0].frame.timestamp) / max(len(frames) - 1, 1)
    # the commands of the last frames, enough for the longest lag; each lag's, by frames back
    back = [max(0, round(lag / period)) for lag in settings.lags]
    recent: deque = deque(maxlen=max(back) + 1)
    injected = all(i in recording.own_start for i in INJECTED)
    injected_at = repaired_after = motion_at_repair = None
    distinctive, false = 0.0, 0
    for f in frames:
        now = f.frame.timestamp
        world = estimator.step(f.frame, f.controls)
        recent.append(f.controls)
        if injected and injected_at is None and now - frames[0].frame.timestamp >= INJECT_AT:
            estimator.swap(*INJECTED)  # the ids are crossed from the next frame on
            detector.forget()
            injected_at = now
            continue
        at_lags = [recent[max(0, len(recent) - 1 - k)] for k in back]
        lagged = at_lags[0]  # at the shortest lag: whether the two were told apart
        free = {r.id for r in world.own if not r.collided}  # driven, not pushed
        if injected_at is not None and all(i in lagged and i in free for i in INJECTED) \
                and detector.distinct(lagged[INJECTED[0]], lagged[INJECTED[1]]):
            distinctive += period
        poses = {r.id: r.pose for r in world.own}
        crossed = bool(swapped_ids(f.truth, poses))
        found = detector.observe(world, at_lags)
        if found is None:
            continue
        estimator.swap(found.first, found.second)
        detector.forget()
        poses[found.first], poses[found.second] = poses[found.second], poses[found.first]
        if crossed and not swapped_ids(f.truth, poses):  # put right
            if injected_at is not None and repaired_after is None:
                repaired_after, motion_at_repair = now - injected_at, distinctive
        else:
            false += 1  # the ids were right, or this swap did not put them right
    return AutoReidRun(scenario, seed, repaired_after, motion_at_repair, distinctive, false)
