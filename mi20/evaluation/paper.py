"""The paper's evaluation: ID swaps and positional errors of the estimator on recorded runs,
counted as the paper counted them (docs/notes/evaluation.md, "The paper's evaluation").
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from mi20.collision.correction import CollisionMode
from mi20.estimator.gating import GatingMethod
from mi20.estimator.loop import Clock, Estimator
from mi20.estimator.motion import Control
from mi20.estimator.settings import EstimatorConfig, FieldConfig
from mi20.evaluation import criterion
from mi20.evaluation.base import Verdict
from mi20.evaluation.mot import MotRun, MotScores
from mi20.evaluation.swaps import nearest, truth_points
from mi20.geometry import Pose
from mi20.sim.physics import Team
from mi20.sim.recording import Recording, record
from mi20.sim.scenarios import SCENARIOS
from mi20.world import RobotState, Visibility, VisionFrame

if TYPE_CHECKING:  # the peer's module imports this one
    from mi20.evaluation.peer import PeerOptions, PeerResult, PeerRow

#: A robot counts as moving (for "typical" errors) above this true speed (m/s) ...
MOVING_SPEED = 0.3
#: ... and as away from a collision this many frames before and after one.
COLLISION_MARGIN = 5


@dataclass(frozen=True, slots=True)
class Variant:
    """One way of running the estimator: collision correction mode and gating."""

    mode: CollisionMode
    gating: GatingMethod


ALL_VARIANTS = tuple(Variant(m, g) for m in CollisionMode for g in GatingMethod)


@dataclass(frozen=True, slots=True)
class Collision:
    """Positional errors (m) over the frames of one robot's collision."""

    frames: int
    peak_mp: float
    peak_mc: float
    avg_mp: float
    avg_mc: float


@dataclass(frozen=True, slots=True)
class RunResult:
    """One recorded run through one variant. ``trace`` holds, per own robot id, the frames'
    (frame number, MP, MC, in contact) when asked for (for plots)."""

    scenario: str
    seed: int
    variant: Variant
    swaps: int
    collisions: tuple[Collision, ...]
    typical_mp: tuple[float, ...]
    trace: dict[int, tuple[tuple[int, float, float, bool], ...]] | None = None
    lost_while_seen: int = 0  # frames in which a robot the camera saw had a lost track
    worst_correct_ms: float = math.nan  # the slowest frame's correction, when timed
    world: dict | None = None  # the run's world as drawn (``World.as_dict``)
    mot_own: dict[str, float] | None = None  # ``MotRun.counts`` of the own robots' ids
    mot_opponents: dict[str, float] | None = None  # ... and of the opponents' tracks
    frame_ns: tuple[int, int] = (0, 0)  # when timed: the frames' time in ``process`` (ns),
    # and the frames


def variant_config(base: EstimatorConfig, field_size: str, variant: Variant) -> EstimatorConfig:
    """The base configuration on the scenario's field, in the variant's mode and gating:
    whatever world a scenario draws, the estimator is told only the field and its robots."""
    return dataclasses.replace(
        base,
        field=FieldConfig(size=field_size),
        collision=dataclasses.replace(base.collision, mode=variant.mode),
        gating=dataclasses.replace(base.gating, method=variant.gating),
    )


@dataclass(frozen=True, slots=True)
class _Frame:
    """What the evaluation needs of one recorded frame, the same in every variant: the
    controls as the estimator's wheel base turns the commands into them, the true poses
    (and as the swap test searches them), which own robots touch another, and each seen
    robot's detection and true speed."""

    frame: VisionFrame
    controls: dict[int, Control]
    truth: dict[int, Pose]
    touching: frozenset[int]
    seen: dict[int, tuple[float, float, float, bool]]  # id: (detected x, y, true speed,
    # touching another): what a frame's errors need, looked up once per robot
    points: list[tuple[int, float, float]]  # ``swaps.truth_points(truth)``
    own_truth: tuple[tuple[int, ...], np.ndarray]  # the true robots' ids and (x, y) rows,
    opponent_truth: tuple[tuple[int, ...], np.ndarray]  # as CLEAR-MOT takes them


def _prepare(recording: Recording, wheel_base: float) -> list[_Frame]:
    """Each recorded frame as every variant reads it (``wheel_base`` in m)."""
    out = []
    for recorded in recording.frames:
        camera = recorded.camera
        truth = {r.id: r for r in camera.robots if r.team is Team.OWN}
        touching = frozenset(key[1] for pair in recorded.contacts for key in pair
                             if key[0] is Team.OWN)
        seen = {}
        for rid, p in zip(camera.own_ids, camera.frame.own, strict=True):
            v = truth[rid].velocity
            seen[rid] = (p.x, p.y, math.hypot(v.vx, v.vy), rid in touching)
        poses = {rid: r.pose for rid, r in truth.items()}
        opponents = [r for r in camera.robots if r.team is Team.OPPONENT]
        out.append(_Frame(
            camera.frame,
            {rid: Control.from_wheels(w.left, w.right, wheel_base)
             for rid, w in recorded.wheels.items()},
            poses, touching, seen, truth_points(poses),
            (tuple(poses), np.array([(p.x, p.y) for p in poses.values()]).reshape(-1, 2)),
            (tuple(r.id for r in opponents),
             np.array([(r.pose.x, r.pose.y) for r in opponents]).reshape(-1, 2))))
    return out


#: A track as CLEAR-MOT takes it: (id, x, y).
Track = tuple[int, float, float]


def mot_counts(truth: Sequence[tuple[tuple[int, ...], np.ndarray]],
               tracks: Sequence[Sequence[Track]],
               cache: dict | None = None) -> dict[str, float] | None:
    """``MotRun.counts`` of a run's tracks against its truth, frame by frame; frames with
    neither a true robot nor a track are left out (no robot of that team on the field).
    ``cache`` keeps the counts by the tracks: a job's variants share its truth, and those
    with the same tracks (the same ids at the same places in every frame) get the same
    counts without motmetrics going through them again."""
    key = tuple(tuple(frame) for frame in tracks)
    if cache is not None and key in cache:
        return cache[key]
    run = MotRun()
    for (ids, xy), frame in zip(truth, key, strict=True):
        if ids or frame:
            run.update(ids, xy, [t[0] for t in frame],
                       np.array([t[1:] for t in frame]).reshape(-1, 2))
    counts = run.counts()
    if cache is not None:
        cache[key] = counts
    return counts


def evaluate(recording: Recording, variant: Variant, base: EstimatorConfig,
             keep_trace: bool = False, clock: Clock | None = None,
             prepared: list[_Frame] | None = None, world: dict | None = None,
             mot_cache: dict | None = None, metrics: bool = True) -> RunResult:
    """Run the estimator over a recording; count swaps and collect positional errors.

    Parameters
    ----------
    recording : Recording
        One recorded run of a scenario.
    variant : Variant
        The collision mode and gating to run the estimator in.
    base : EstimatorConfig
        The configuration the variant changes (``variant_config``).
    keep_trace : bool
        Keep every frame's errors per robot in ``RunResult.trace`` (for plots).
    clock : Clock, optional
        A clock in ns: each frame's correction is timed and the slowest kept.
    prepared : list of _Frame, optional
        ``_prepare(recording, base.robot.wheel_base)``, when made once for all variants.
    world : dict, optional
        ``recording.world.as_dict()``, likewise.
    mot_cache : dict, optional
        Shared by the variants of a job: a cache per team (``mot_counts``).
    metrics : bool
        Compute CLEAR-MOT and IDF1 (``RunResult.mot_own``, ``mot_opponents``; else None).

    Returns
    -------
    RunResult
    """
    field_size = SCENARIOS[recording.scenario].field_size
    estimator = Estimator(variant_config(base, field_size, variant), recording.own_start)
    swaps = lost_while_seen = worst_correct = spent = 0  # spent: ns in ``process``
    errors: dict[int, list[tuple[int, float, float, bool, float]]] = {
        rid: [] for rid in recording.own_start
    }
    frames = prepared if prepared is not None else _prepare(recording, base.robot.wheel_base)
    lost, hypot = Visibility.LOST, math.hypot
    own_tracks: list[list[Track]] = []
    opponent_tracks: list[list[Track]] = []
    for f in frames:
        result, ns = _process(estimator, f, clock)
        if clock is not None:
            spent += ns
            worst_correct = max(worst_correct, result.stage_ns[1])
        number, seen_now, points, swapped = f.frame.frame_number, f.seen, f.points, False
        own_tracks.append(_tracked(result.world.own))
        opponent_tracks.append(_tracked(result.world.opponents))
        for robot in result.world.own:
            rid = robot.id
            if not swapped and points:  # the swap test (``swaps.swapped_ids``) in this pass
                pose = robot.pose
                swapped = nearest(points, pose.x, pose.y) != rid
            seen = seen_now.get(rid)
            if seen is None:
                continue  # missed by the camera: no measurement to compare with
            if robot.visibility is lost:
                lost_while_seen += 1
            x, y, speed, touching = seen
            p, c = robot.predicted, robot.corrected
            errors[rid].append((number, hypot(x - p.x, y - p.y), hypot(x - c.x, y - c.y),
                                touching, speed))
        if swapped:
            swaps += 1
            estimator.reidentify(f.truth)
    collisions, typical = [], []
    for series in errors.values():
        collisions += _collisions(series)
        typical += _typical(series)
    trace = None
    if keep_trace:
        trace = {rid: tuple(s[:4] for s in series) for rid, series in errors.items()}
    return RunResult(recording.scenario, recording.seed, variant, swaps, tuple(collisions),
                     tuple(typical), trace, lost_while_seen,
                     worst_correct / 1e6 if clock is not None else math.nan,
                     recording.world.as_dict() if world is None else world,
                     *(_both_counts(frames, own_tracks, opponent_tracks, mot_cache)
                       if metrics else (None, None)),
                     (spent, len(frames)) if clock is not None else (0, 0))


def _tracked(robots: Iterable[RobotState]) -> list[Track]:
    """The robots' tracks as CLEAR-MOT takes them, a lost one left out (its pose is not to
    be trusted)."""
    lost = Visibility.LOST
    return [(r.id, r.pose.x, r.pose.y) for r in robots if r.visibility is not lost]


def _process(estimator: Estimator, f: _Frame, clock: Clock | None):
    """The estimator's answer to a frame, and the time it took (ns; 0 untimed)."""
    if clock is None:
        return estimator.process(f.frame, f.controls, clock), 0
    start = clock()
    result = estimator.process(f.frame, f.controls, clock)
    return result, clock() - start


def _both_counts(frames: Sequence[_Frame], own: Sequence[Sequence[Track]],
                 opponents: Sequence[Sequence[Track]], cache: dict | None):
    """``mot_counts`` of the own robots' tracks and of the opponents', each team with its
    own cache in ``cache``."""
    def team(name: str) -> dict | None:
        return None if cache is None else cache.setdefault(name, {})

    return (mot_counts([f.own_truth for f in frames], own, team("own")),
            mot_counts([f.opponent_truth for f in frames], opponents, team("opponents")))


def _collisions(series: list[tuple[int, float, float, bool, float]]) -> list[Collision]:
    """Runs of consecutive frames in contact, each one collision."""
    out, current = [], []
    for sample in [*series, (-1, 0.0, 0.0, False, 0.0)]:
        if sample[3]:
            current.append(sample)
        elif current:
            mp = [s[1] for s in current]
            mc = [s[2] for s in current]
            out.append(Collision(len(current), max(mp), max(mc), float(np.mean(mp)),
                                 float(np.mean(mc))))
            current = []
    return out


def _typical(series: list[tuple[int, float, float, bool, float]]) -> list[float]:
    """MP of frames where the robot moves and no collision is near."""
    near = {s[0] + d for s in series if s[3]
            for d in range(-COLLISION_MARGIN, COLLISION_MARGIN + 1)}
    return [mp for number, mp, _, touching, speed in series
            if speed > MOVING_SPEED and not touching and number not in near]


#: The variant sets this process has run a job of untimed: compiled code loads on a kernel's
#: first call in a process (130-200 ms), which is start-up, not a frame's work. Once per
#: process, not per scenario: a later scenario's first run is as fast as its second
#: (docs/notes/evaluation.md, "Where `mi20 eval --suite all`'s time goes").
_WARMED: set[tuple[tuple[Variant, ...], PeerOptions | None]] = set()


def run_job(scenario: str, seed: int, variants: Sequence[Variant], base: EstimatorConfig,
            keep_trace: bool = False, clock: Clock | None = None,
            peer: PeerOptions | None = None, metrics: bool = True) -> list:
    """Record one run of a scenario and evaluate it in every variant (one worker's job).
    Timed (``clock``), a process's first job is first run once untimed, so that the times
    are of frames, not of the compiled code loading; its results are the same either way.

    Parameters
    ----------
    scenario : str
        A scenario's name (``mi20.sim.scenarios.SCENARIOS``).
    seed : int
        Seeds the recorded run.
    variants : sequence of Variant
        The ways to run the estimator over the same recording.
    base : EstimatorConfig
        The configuration each variant changes.
    keep_trace, clock
        As for ``evaluate``.
    peer : PeerOptions, optional
        A standard tracker to run over the same frames too (``mi20.evaluation.peer``).
    metrics : bool
        As for ``evaluate``.

    Returns
    -------
    list of RunResult
        One per variant, in the order of ``variants``; with a peer, its ``PeerResult``
        after them.
    """
    recording = record(SCENARIOS[scenario], seed)
    prepared = _prepare(recording, base.robot.wheel_base)
    world = recording.world.as_dict()  # one dict for the variants: pickled once with them
    cache: dict = {}  # the variants' CLEAR-MOT counts by their tracks (``mot_counts``)
    key = (tuple(variants), peer)
    if clock is not None and key not in _WARMED:
        for variant in variants:
            evaluate(recording, variant, base, prepared=prepared, world=world, mot_cache=cache,
                     metrics=metrics)
        if peer is not None:  # its code's first call imports the rest of its library
            from mi20.evaluation.peer import warm_up

            warm_up(base, peer)
        _WARMED.add(key)
    results: list = [evaluate(recording, v, base, keep_trace, clock, prepared, world, cache,
                              metrics) for v in variants]
    if peer is not None:
        results.append(_run_peer(recording, prepared, base, peer, clock))
    return results


def _run_peer(recording: Recording, prepared: list[_Frame], base: EstimatorConfig,
              peer: PeerOptions, clock: Clock | None) -> PeerResult:
    """The peer's ``PeerResult`` of a recording (its module imported on first use: it
    imports this one, and Stone Soup)."""
    from mi20.evaluation.peer import evaluate_peer

    return evaluate_peer(recording.scenario, recording.seed, recording.own_start, prepared,
                         base, peer.noise, clock)


@dataclass(frozen=True, slots=True)
class Spread:
    """Mean and standard deviation, in cm."""

    mean: float
    std: float

    @classmethod
    def of(cls, values_m: Iterable[float]) -> Spread:
        """The spread of ``values_m`` (m) in cm; nan for none."""
        values = np.asarray(list(values_m), dtype=float) * 100.0
        if values.size == 0:
            return cls(math.nan, math.nan)
        return cls(float(values.mean()), float(values.std()))

    def as_dict(self) -> dict[str, float | None]:
        """Mean and std rounded to 4 decimals, None for nan (as results.json has them)."""
        return {k: (None if math.isnan(v) else round(v, 4))
                for k, v in (("mean", self.mean), ("std", self.std))}


@dataclass(frozen=True, slots=True)
class Row:
    """One line of the results: a scenario in one variant over all its runs."""

    scenario: str
    mode: CollisionMode
    gating: GatingMethod
    runs: int
    swaps: int
    runs_with_swap: int
    collisions: int
    runs_with_lost_track: int
    typical_mp_cm: Spread
    peak_mp_cm: Spread
    peak_mc_cm: Spread
    avg_mp_cm: Spread
    avg_mc_cm: Spread
    worst_correct_ms: float = math.nan  # the slowest frame's correction over all runs
    mot_own: MotScores | None = None  # CLEAR-MOT and IDF1 of the own robots' ids
    mot_opponents: MotScores | None = None  # ... of the opponents' tracks (None: none)
    frame_ms: float = math.nan  # a frame's mean time in the estimator, when timed

    def as_dict(self) -> dict:
        """The row as results.json has it."""
        out = {}
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if isinstance(value, float):
                out[f.name] = None if math.isnan(value) else round(value, 4)
                continue
            out[f.name] = value.as_dict() if isinstance(value, Spread | MotScores) else (
                str(value) if isinstance(value, CollisionMode | GatingMethod) else value)
        return out


def summarise(results: Iterable[RunResult]) -> list[Row]:
    """Rows per (scenario, variant), in scenario then variant order."""
    groups: dict[tuple[str, Variant], list[RunResult]] = {}
    for r in results:
        groups.setdefault((r.scenario, r.variant), []).append(r)
    rows = []
    order = {v: k for k, v in enumerate(ALL_VARIANTS)}
    for (scenario, variant), runs in sorted(groups.items(),
                                            key=lambda kv: (kv[0][0], order[kv[0][1]])):
        collisions = [c for r in runs for c in r.collisions]
        rows.append(Row(
            scenario, variant.mode, variant.gating, len(runs),
            sum(r.swaps for r in runs), sum(1 for r in runs if r.swaps), len(collisions),
            sum(1 for r in runs if r.lost_while_seen),
            Spread.of(v for r in runs for v in r.typical_mp),
            Spread.of(c.peak_mp for c in collisions), Spread.of(c.peak_mc for c in collisions),
            Spread.of(c.avg_mp for c in collisions), Spread.of(c.avg_mc for c in collisions),
            max((r.worst_correct_ms for r in runs), default=math.nan),
            MotScores.of(r.mot_own for r in runs), MotScores.of(r.mot_opponents for r in runs),
            _frame_ms(r.frame_ns for r in runs),
        ))
    return rows


def _frame_ms(timed: Iterable[tuple[int, int]]) -> float:
    """The mean time of a frame (ms) over runs' (ns spent, frames); nan if none was timed."""
    spent = frames = 0
    for ns, n in timed:
        spent, frames = spent + ns, frames + n
    return spent / frames / 1e6 if frames else math.nan


def per_run(results: Iterable[RunResult]) -> list[dict]:
    """Per run, by scenario and seed: its world as drawn, and the swaps in each variant."""
    runs: dict[tuple[str, int], dict] = {}
    for r in sorted(results, key=lambda r: (r.scenario, r.seed)):
        entry = runs.setdefault((r.scenario, r.seed), {
            "scenario": r.scenario, "seed": r.seed, "world": r.world, "swaps": {}})
        entry["swaps"][f"{r.variant.mode}/{r.variant.gating}"] = r.swaps
    return list(runs.values())


@dataclass(frozen=True, slots=True)
class PaperJob:
    """One recorded run, evaluated in every variant; the first job keeps traces for plots."""

    scenario: str
    seed: int
    keep_trace: bool = False


@dataclass(frozen=True, slots=True)
class PaperSummary:
    """The rows, each run's world and swaps (``per_run``), and the traced run for plots."""

    rows: tuple[Row, ...]
    runs: list[dict]
    traced: RunResult | None
    peer_rows: tuple[PeerRow, ...] = ()  # with a peer (``mi20.evaluation.peer``)


@dataclass(frozen=True, slots=True)
class PaperEvaluation:
    """``runs`` seeds of each scenario, from ``seed`` on, in every variant of ``ALL_VARIANTS``.

    Attributes
    ----------
    config : EstimatorConfig
        The configuration each variant changes.
    scenarios : tuple of str
        The scenarios' names.
    runs : int
        Runs per scenario.
    seed : int
        The first run's seed; the others follow it.
    clock : Clock, optional
        A clock in ns to time each frame's correction with (``evaluate``).
    peer : PeerOptions, optional
        A standard tracker to run on the same frames (``mi20.evaluation.peer``).
    """

    config: EstimatorConfig
    scenarios: tuple[str, ...]
    runs: int
    seed: int = 0
    clock: Clock | None = None
    peer: PeerOptions | None = None

    def jobs(self) -> list[PaperJob]:
        """Every (scenario, seed), scenario by scenario; the first one keeps its traces."""
        pairs = [(name, self.seed + k) for name in self.scenarios for k in range(self.runs)]
        return [PaperJob(name, seed, k == 0) for k, (name, seed) in enumerate(pairs)]

    def run(self, job: PaperJob) -> list[RunResult]:
        """One job's run in every variant (``run_job``), and the peer's."""
        return run_job(job.scenario, job.seed, ALL_VARIANTS, self.config, job.keep_trace,
                       self.clock, self.peer)

    def summarise(self, results: Sequence[list[RunResult]]) -> PaperSummary:
        """The rows (``summarise``), the runs (``per_run``), the first traced run and the
        peer's rows."""
        flat = [r for job in results for r in job if isinstance(r, RunResult)]
        traced = next((r for r in flat if r.trace is not None), None)
        peer_rows: tuple = ()
        if self.peer is not None:
            from mi20.evaluation.peer import summarise_peer

            peer_rows = tuple(summarise_peer(
                (r for job in results for r in job if not isinstance(r, RunResult)),
                self.peer.name))
        return PaperSummary(tuple(summarise(flat)), per_run(flat), traced, peer_rows)

    def judge(self, summary: PaperSummary) -> Verdict:
        """Met if the criterion holds (``criterion.judge``, and with a peer
        ``criterion.judge_peer``); each breach said in a line."""
        breaches = criterion.judge(summary.rows)
        if summary.peer_rows:
            breaches += criterion.judge_peer(summary.rows, summary.peer_rows)
        if not breaches:
            if summary.peer_rows:
                return Verdict(True, "full correction with global gating swaps in no run, "
                                     "full swaps in no more runs than off, in every scenario, "
                                     "and its ID switches are no more than the peer's in any "
                                     "and at most a tenth of them over all.")
            return Verdict(True, "full correction with global gating swaps in no run, and "
                                 "full swaps in no more runs than off, in every scenario.")
        scenarios = len({b.scenario for b in breaches})
        return Verdict(False, f"in {scenarios} scenario(s):", tuple(str(b) for b in breaches))
