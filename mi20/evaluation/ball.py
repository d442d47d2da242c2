"""The ball evaluation: the estimator's ball against the truth on the ball scenarios, beside
the same estimator with ball-robot contact off, in the same run (``docs/evaluation.md``,
"The ball suite")."""

from __future__ import annotations

import dataclasses
import math
import statistics
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from mi20.estimator.loop import Estimator
from mi20.estimator.settings import EstimatorConfig, FieldConfig
from mi20.evaluation import ballmetrics as m
from mi20.evaluation import criterion
from mi20.evaluation.base import Verdict
from mi20.evaluation.paper import _prepare
from mi20.evaluation.swaps import swapped_ids
from mi20.sim.physics import Team
from mi20.sim.recording import Recording, record
from mi20.sim.scenarios import SCENARIOS
from mi20.world import BallVisibility, RobotRef, WorldState

#: The two rows of a scenario: the estimator as configured, and the reference, the same
#: with ``[ball] robots = false`` (no ball-robot contact).
MI20, REFERENCE = "mi20", "reference"
VARIANTS = (MI20, REFERENCE)


def variant_config(base: EstimatorConfig, field_size: str, variant: str) -> EstimatorConfig:
    """The base configuration on the scenario's field; the reference's ball without
    ball-robot contact. Whatever ball a scenario draws, the estimator keeps its own."""
    config = dataclasses.replace(base, field=FieldConfig(size=field_size))
    if variant == REFERENCE:
        config = dataclasses.replace(config, ball=dataclasses.replace(config.ball,
                                                                      robots=False))
    return config


@dataclass(frozen=True, slots=True)
class BallRun:
    """One run in one variant: the errors (m, m/s) each measure pools, and the counts."""

    scenario: str
    seed: int
    variant: str
    frames: int
    position: tuple[float, ...]  # every frame with an estimate
    contact_position: tuple[float, ...]  # frames within CONTACT_WINDOW after a contact
    contact_velocity: tuple[float, ...]
    ahead: tuple[float, ...]  # the estimator's prediction of a frame from the one before
    contact_ahead: tuple[float, ...]
    occluded: tuple[float, ...]  # frames with the ball undetected near a robot
    lost: int  # frames without an estimate or with it lost, after the ball was first seen
    kicks: int  # true kicks by a kicker
    kicks_within_2: int  # of them, reported within 2 frames
    kick_delays: tuple[int, ...]  # of those reported at all (KICK_MATCH_FRAMES)
    detections: int  # kicks reported
    false_detections: int  # matched to no true kick (kicker or push)
    true_pushes: int  # robots driving into the ball (a kick the VSS way)
    possession_right: int  # frames whose possessor is the true one (or none as none)
    swaps: int  # frames with an own id swapped (re-identified from the truth after each)
    world: dict | None = None


def evaluate(recording: Recording, variant: str, base: EstimatorConfig,
             prepared: list | None = None) -> BallRun:
    """Run the estimator over a recording in one variant and measure its ball.

    Parameters
    ----------
    recording : Recording
        One recorded run of a ball scenario.
    variant : str
        ``MI20`` or ``REFERENCE``.
    base : EstimatorConfig
        The configuration the variant changes.
    prepared : list, optional
        ``paper._prepare(recording, base.robot.wheel_base)``, made once for both variants.
    """
    scenario = SCENARIOS[recording.scenario]
    config = variant_config(base, scenario.field_size, variant)
    estimator = Estimator(config, recording.own_start)
    priors = _priors(estimator)
    frames = prepared if prepared is not None else _prepare(recording, base.robot.wheel_base)
    rate = recording.world.camera.rate
    touches = [t for t, robots in recording.ball_touches if robots]
    times = [f.frame.timestamp for f in frames]
    in_window = m.after_contact(times, touches)
    radius = recording.world.ball.radius
    sizes = {key: (cfg.length, cfg.width) for key, cfg in recording.world.robots.items()}
    out = {k: [] for k in ("position", "contact_position", "contact_velocity", "ahead",
                           "contact_ahead", "occluded")}
    lost = right = swaps = 0
    seen_once = False
    reported: list[int] = []
    previous = None  # (frame number, estimate state column) of the last frame
    for f, recorded, windowed in zip(frames, recording.frames, in_window, strict=True):
        world = estimator.process(f.frame, f.controls).world
        truth = recorded.camera.ball
        number = f.frame.frame_number
        reported += [number] * len(world.kicks)
        seen_once = seen_once or bool(f.frame.balls)
        est = world.ball
        if est is None or est.visibility is BallVisibility.LOST:
            lost += seen_once
        prior = priors[-1] if priors else None
        if previous == number - 1 and truth is not None and prior is not None:
            error = math.hypot(prior[0] - truth.x, prior[1] - truth.y)
            out["ahead"].append(error)
            if windowed:
                out["contact_ahead"].append(error)
        previous = None
        if est is not None and truth is not None:
            previous = number
            position = math.hypot(est.x - truth.x, est.y - truth.y)
            out["position"].append(position)
            if windowed:
                out["contact_position"].append(position)
                out["contact_velocity"].append(math.hypot(est.vx - truth.vx,
                                                          est.vy - truth.vy))
            if not f.frame.balls and _near_robot(truth, recorded.camera.robots):
                out["occluded"].append(position)
        if truth is not None:
            right += _possession_right(world, truth, recorded.camera.robots, sizes, radius)
        if f.truth and swapped_ids(f.truth, {r.id: r.pose for r in world.own}):
            swaps += 1
            estimator.reidentify(f.truth)
    kicks = recording.kicks
    match = m.match_kicks([m.first_frame_after(k.t, rate) for k in kicks], reported)
    kicker = [d for k, d in zip(kicks, match.delays, strict=True) if k.kind == "kicker"]
    return BallRun(
        recording.scenario, recording.seed, variant, len(frames),
        **{k: tuple(v) for k, v in out.items()}, lost=lost, kicks=len(kicker),
        kicks_within_2=sum(1 for d in kicker if d is not None and d <= 2),
        kick_delays=tuple(d for d in kicker if d is not None), detections=len(reported),
        false_detections=sum(1 for j in match.matched if j is None),
        true_pushes=sum(1 for k in kicks if k.kind == "push"), possession_right=right,
        swaps=swaps, world=recording.world.as_dict())


def _priors(estimator: Estimator) -> list:
    """The ball as the estimator predicts each frame, before the frame's detection updates
    it: its ball filter's position when the frame's association begins (after the time
    update and the correction; ``Estimator.process``), one per frame (None without a ball),
    noted by the estimator's ``associate`` wrapped on this one instance. From the previous
    frame's estimate this is the one-frame-ahead prediction by the estimator's own model:
    rolling and the walls, and ball-robot contact where the estimator models it."""
    priors = []
    associate = estimator.associate

    def noting(frame, corrected):
        bank = estimator.ball_bank
        priors.append(tuple(bank.x[0, :2].tolist()) if len(bank) else None)
        return associate(frame, corrected)

    estimator.associate = noting
    return priors


def _near_robot(ball, robots) -> bool:
    """Whether the true ball lies within ``OCCLUDED_NEAR`` of a true robot's centre."""
    return any(math.hypot(r.pose.x - ball.x, r.pose.y - ball.y) < m.OCCLUDED_NEAR
               for r in robots)


def _possession_right(world: WorldState, ball, robots, sizes, radius: float) -> bool:
    """Whether the world's possessor is the true one (``ballmetrics.holder``): an own robot
    by its id, an opponent by its track lying nearest the true possessor; none as none."""
    true = m.holder((ball.x, ball.y), ((( r.team, r.id), r.pose, *sizes[(r.team, r.id)])
                                       for r in robots), radius)
    said: RobotRef | None = world.possession
    if true is None or said is None:
        return true is None and said is None
    team, rid = true
    if said.team != str(team):
        return False
    if team is Team.OWN:
        return said.id == rid
    track = next((o for o in world.opponents if o.id == said.id), None)
    if track is None:
        return False
    nearest = min((r for r in robots if r.team is Team.OPPONENT),
                  key=lambda r: math.hypot(r.pose.x - track.pose.x, r.pose.y - track.pose.y))
    return nearest.id == rid


def run_job(scenario: str, seed: int, base: EstimatorConfig) -> list[BallRun]:
    """Record one run of a ball scenario and measure it in both variants (a worker's job)."""
    recording = record(SCENARIOS[scenario], seed)
    prepared = _prepare(recording, base.robot.wheel_base)
    return [evaluate(recording, v, base, prepared) for v in VARIANTS]


@dataclass(frozen=True, slots=True)
class BallRow:
    """One line of the ball table: a scenario in one variant over all its runs (errors in
    mm and mm/s; nan where no frame was measured)."""

    scenario: str
    variant: str
    runs: int
    frames: int
    position_rmse_mm: float
    contact_position_p95_mm: float
    contact_velocity_p95_mm_s: float
    ahead_p95_mm: float
    contact_ahead_p95_mm: float
    occluded_p95_mm: float
    occluded_frames: int
    contact_frames: int
    lost_frames: int
    kicks: int
    kick_recall_2: float  # of the true kicks, reported within 2 frames
    kick_precision: float  # of the reported kicks, matched to a true one
    kick_delay_median: float  # frames
    runs_with_false_kick: int  # runs with no true kick (of either kind) that reported one
    possession_right: float  # share of the frames
    runs_with_swap: int

    def as_dict(self) -> dict:
        """The row as results.json has it (None for nan)."""
        return {f.name: (None if isinstance(v, float) and math.isnan(v)
                         else round(v, 4) if isinstance(v, float) else v)
                for f in dataclasses.fields(self) for v in (getattr(self, f.name),)}


def _ratio(part: int, whole: int) -> float:
    return part / whole if whole else math.nan


def summarise(results: Iterable[BallRun]) -> list[BallRow]:
    """Rows per (scenario, variant), in the order the scenarios first come, mi20 first."""
    groups: dict[tuple[str, str], list[BallRun]] = {}
    for r in results:
        groups.setdefault((r.scenario, r.variant), []).append(r)
    rows = []
    for (scenario, variant), runs in sorted(groups.items(), key=lambda kv: (
            list(dict.fromkeys(s for s, _ in groups)).index(kv[0][0]),
            VARIANTS.index(kv[0][1]))):
        def pooled(name: str, runs=runs) -> list[float]:
            return [v for r in runs for v in getattr(r, name)]

        kicks, detections = sum(r.kicks for r in runs), sum(r.detections for r in runs)
        delays = pooled("kick_delays")
        frames = sum(r.frames for r in runs)
        rows.append(BallRow(
            scenario, variant, len(runs), frames, 1000 * m.rmse(pooled("position")),
            1000 * m.p95(pooled("contact_position")),
            1000 * m.p95(pooled("contact_velocity")), 1000 * m.p95(pooled("ahead")),
            1000 * m.p95(pooled("contact_ahead")), 1000 * m.p95(pooled("occluded")),
            len(pooled("occluded")), len(pooled("contact_position")),
            sum(r.lost for r in runs), kicks,
            _ratio(sum(r.kicks_within_2 for r in runs), kicks),
            _ratio(detections - sum(r.false_detections for r in runs), detections),
            float(statistics.median(delays)) if delays else math.nan,
            sum(1 for r in runs if r.detections and not r.kicks and not r.true_pushes),
            _ratio(sum(r.possession_right for r in runs), frames),
            sum(1 for r in runs if r.swaps)))
    return rows


@dataclass(frozen=True, slots=True)
class BallJob:
    """One recorded run of a ball scenario, measured in both variants."""

    scenario: str
    seed: int


@dataclass(frozen=True, slots=True)
class BallSummary:
    """The rows, and per run its world and swaps."""

    rows: tuple[BallRow, ...]
    runs: list[dict]


@dataclass(frozen=True, slots=True)
class BallEvaluation:
    """``runs`` seeds of each ball scenario, from ``seed`` on, mi20 beside the reference.

    Attributes
    ----------
    config : EstimatorConfig
        The estimator's configuration (mi20's row; the reference's with ball-robot contact
        off).
    scenarios : tuple of str
        The ball scenarios' names.
    runs : int
        Runs per scenario.
    seed : int
        The first run's seed; the others follow it.
    """

    config: EstimatorConfig
    scenarios: tuple[str, ...]
    runs: int
    seed: int = 0

    def jobs(self) -> list[BallJob]:
        """Every (scenario, seed), scenario by scenario."""
        return [BallJob(name, self.seed + k) for name in self.scenarios
                for k in range(self.runs)]

    def run(self, job: BallJob) -> list[BallRun]:
        """One job's run in both variants (``run_job``)."""
        return run_job(job.scenario, job.seed, self.config)

    def summarise(self, results: Sequence[list[BallRun]]) -> BallSummary:
        """The rows (``summarise``) and each run's world and swaps."""
        flat = [r for job in results for r in job]
        runs = [{"scenario": r.scenario, "seed": r.seed, "world": r.world,
                 "swaps": {v.variant: v.swaps for v in job}}
                for job in results for r in job[:1]]
        return BallSummary(tuple(summarise(flat)), runs)

    def judge(self, summary: BallSummary) -> Verdict:
        """Met if the ball's criterion holds (``criterion.judge_ball``)."""
        breaches = criterion.judge_ball(summary.rows)
        if not breaches:
            return Verdict(True, "the ball's criterion holds on every -mm ball scenario, and "
                                 "no ball scenario swaps an id.")
        scenarios = len({b.scenario for b in breaches})
        return Verdict(False, f"in {scenarios} ball scenario(s):",
                       tuple(str(b) for b in breaches))
