"""Automatic re-identification on the evaluation's recorded runs: a swap injected, repaired
by the swap detector from commanded motion alone, and the false re-identifications
(docs/notes/evaluation.md, "Automatic re-identification")."""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence
from dataclasses import asdict, dataclass

from mi20.collision.correction import CollisionMode
from mi20.estimator.gating import GatingMethod
from mi20.estimator.loop import Estimator
from mi20.estimator.settings import EstimatorConfig
from mi20.evaluation.base import Verdict, median
from mi20.evaluation.paper import Variant, _prepare, variant_config
from mi20.evaluation.swaps import swapped_ids
from mi20.runtime.autoreid import AutoReidConfig, SwapDetector
from mi20.sim.recording import record
from mi20.sim.scenarios import SCENARIOS

#: When the swap is injected (s into the run), and which two own robots exchange ids.
INJECT_AT = 1.0
INJECTED = (1, 2)
VARIANT = Variant(CollisionMode.FULL, GatingMethod.GLOBAL)
#: The goal: every swap repaired within this much distinctive motion (s), none falsely. A run
#: with this much of it after the injection had the time to be repaired in.
QUICK_MOTION = 1.0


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
        settings: AutoReidConfig | None = None) -> AutoReidRun:
    """One recorded run of ``scenario`` with a swap injected and the detector on.

    Parameters
    ----------
    scenario : str
        A scenario's name (``mi20.sim.scenarios.SCENARIOS``).
    seed : int
        Seeds the recorded run.
    base : EstimatorConfig, optional
        The estimator's configuration (default: built-in).
    settings : AutoReidConfig, optional
        The swap detector's settings (default: built-in).

    Returns
    -------
    AutoReidRun
        When the injected swap was repaired, the motion it took, and the false ones.
    """
    base = base or EstimatorConfig()
    settings = settings or AutoReidConfig()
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


@dataclass(frozen=True, slots=True)
class AutoReidRow:
    """One scenario over its runs: the repairs, how quick, and the false ones (times in s)."""

    scenario: str
    runs: int
    repaired: int
    within_1s_of_motion: int  # repaired within ``QUICK_MOTION`` of distinctive motion
    repair_median_s: float  # after the injection
    distinctive_median_s: float  # all the distinctive motion after the injection
    with_1s_of_motion: int  # runs with at least ``QUICK_MOTION`` of it
    of_them_repaired_within_1s: int
    false: int


@dataclass(frozen=True, slots=True)
class AutoReidSummary:
    """A row per scenario, in the order of the scenarios."""

    rows: tuple[AutoReidRow, ...]

    def as_dict(self) -> dict:
        """The summary as autoreid.json has it."""
        return {"rows": [asdict(r) for r in self.rows]}


@dataclass(frozen=True, slots=True)
class AutoReidEvaluation:
    """``runs`` seeds of each scenario, from ``seed`` on, each with a swap injected.

    Attributes
    ----------
    config : EstimatorConfig
        The estimator's configuration.
    scenarios : tuple of str
        The scenarios' names, in the order of the rows.
    runs : int
        Runs per scenario.
    seed : int
        The first run's seed; the others follow it.
    """

    config: EstimatorConfig
    scenarios: tuple[str, ...]
    runs: int
    seed: int = 0

    def jobs(self) -> list[tuple[str, int]]:
        """(scenario, seed) for every run, scenario by scenario."""
        return [(name, self.seed + k) for name in self.scenarios for k in range(self.runs)]

    def run(self, job: tuple[str, int]) -> AutoReidRun:
        """One scenario's run with a swap injected (module-level ``run``)."""
        scenario, seed = job
        return run(scenario, seed, self.config)

    def summarise(self, results: Sequence[AutoReidRun]) -> AutoReidSummary:
        """A row per scenario, in the order the results come in."""
        by_scenario: dict[str, list[AutoReidRun]] = {}
        for r in results:
            by_scenario.setdefault(r.scenario, []).append(r)
        return AutoReidSummary(tuple(_row(name, runs) for name, runs in by_scenario.items()))

    def judge(self, summary: AutoReidSummary) -> Verdict:
        """Met if every run was repaired within ``QUICK_MOTION`` of motion, and none falsely."""
        rows = summary.rows
        total = sum(r.runs for r in rows)
        quick = sum(r.within_1s_of_motion for r in rows)
        false = sum(r.false for r in rows)
        moving = sum(r.with_1s_of_motion for r in rows)
        moving_quick = sum(r.of_them_repaired_within_1s for r in rows)
        return Verdict(quick == total and false == 0,
                       f"repaired within {QUICK_MOTION:g} s of motion in {quick} of {total} "
                       f"runs; {false} false re-identifications. Of the {moving} runs with at "
                       f"least {QUICK_MOTION:g} s of free distinctive motion, {moving_quick} "
                       "were repaired within it")


def _row(scenario: str, runs: list[AutoReidRun]) -> AutoReidRow:
    """One scenario's row from its runs."""
    repairs = [r for r in runs if r.repaired_after is not None]
    quick = [r for r in repairs if r.motion_before_repair <= QUICK_MOTION]
    moving = [r for r in runs if r.distinctive >= QUICK_MOTION]  # the time to be repaired in
    return AutoReidRow(
        scenario, len(runs), len(repairs), len(quick),
        median([r.repaired_after for r in repairs]), median([r.distinctive for r in runs]),
        len(moving),
        sum(1 for r in moving if r.motion_before_repair is not None
            and r.motion_before_repair <= QUICK_MOTION),
        sum(r.false_reidentifications for r in runs))
