"""A standard tracker beside mi20's estimator, on the same anonymous detections: Stone Soup
(docs/evaluation.md, "A standard tracker beside ours").

Stone Soup is configured as its tutorials take it for point targets: a constant-velocity
transition model, a Kalman predictor and updater with a linear-Gaussian measurement of
(x, y), a Mahalanobis distance hypothesiser, global nearest neighbour by 2-D assignment, a
multi-measurement initiator (a track confirmed by its second detection) and a deleter after
``lost_after`` unseen; driven frame by frame by its ``MultiTargetTracker``, one for the own
robots and one for the opponents. It is an optional extra (``pip install -e '.[peers]'``),
imported on first use.

Own ids as mi20 gets its own: at the start, each own robot's start pose takes the nearest
track; after a swap or a lost id the ids are taken again from the truth, as the evaluation
re-identifies mi20's estimator. The swaps, MP, CLEAR-MOT and IDF1 are then counted as for
mi20 (``mi20.evaluation.paper.evaluate``).
"""

from __future__ import annotations

import datetime
import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment

from mi20.estimator.settings import EstimatorConfig
from mi20.evaluation.mot import MotScores
from mi20.evaluation.paper import (
    Collision,
    Spread,
    Track,
    _collisions,
    _Frame,
    _frame_ms,
    _typical,
    mot_counts,
)
from mi20.evaluation.swaps import nearest
from mi20.geometry import Pose

#: The peers ``mi20 eval --peer`` knows.
PEERS = ("stonesoup",)
#: The constant-velocity model's noise diffusion coefficient (m^2/s^3), as tuned on the hard
#: suite (docs/evaluation.md, "Tuning the peer").
DEFAULT_NOISE = 100.0
#: Tracks beyond this distance (m) of a robot are not given its id.
REACH = 0.1
#: The own ids are taken from the start poses in this many first frames (the initiator
#: confirms a track on its second detection).
START_FRAMES = 3
#: How to install the peer, said when it is missing.
INSTALL = "pip install -e '.[peers]'"

_EPOCH = datetime.datetime(2000, 1, 1)


@dataclass(frozen=True, slots=True)
class PeerOptions:
    """A standard tracker run beside the estimator (``mi20 eval --peer``): its name and
    its process noise (m^2/s^3)."""

    name: str = "stonesoup"
    noise: float = DEFAULT_NOISE


class PeerMissing(ImportError):
    """The peer's library is not installed."""


def require(name: str = "stonesoup") -> None:
    """Raise ``PeerMissing`` (saying how to install it) if the peer cannot be imported."""
    if name not in PEERS:
        raise ValueError(f"unknown peer {name!r}: one of {', '.join(PEERS)}")
    try:
        import stonesoup.tracker.simple  # noqa: F401
    except ImportError as exc:
        raise PeerMissing(f"the peer {name} needs Stone Soup: {INSTALL}") from exc


@dataclass(frozen=True, slots=True)
class PeerTrack:
    """A peer track in one frame: its id (numbered as tracks appear), where it is (m) and
    where it was predicted before this frame's detection (None for a new track)."""

    id: int
    x: float
    y: float
    predicted: tuple[float, float] | None


class StoneSoupTracker:
    """Stone Soup's multi-target tracker for one team, fed a frame at a time.

    Parameters
    ----------
    noise : float
        The constant-velocity model's noise diffusion coefficient per axis (m^2/s^3).
    position : float
        The detections' standard deviation (m), as the estimator is told.
    speed : float
        A new track's velocity standard deviation (m/s).
    lost_steps : int
        Frames without a detection after which a track is deleted.
    """

    def __init__(self, noise: float, position: float, speed: float, lost_steps: int) -> None:
        from stonesoup.dataassociator.neighbour import GNNWith2DAssignment
        from stonesoup.deleter.time import UpdateTimeStepsDeleter
        from stonesoup.hypothesiser.distance import DistanceHypothesiser
        from stonesoup.initiator.simple import MultiMeasurementInitiator
        from stonesoup.measures import Mahalanobis
        from stonesoup.models.measurement.linear import LinearGaussian
        from stonesoup.models.transition.linear import (
            CombinedLinearGaussianTransitionModel,
            ConstantVelocity,
        )
        from stonesoup.predictor.kalman import KalmanPredictor
        from stonesoup.tracker.simple import MultiTargetTracker
        from stonesoup.types.detection import Detection
        from stonesoup.types.state import GaussianState
        from stonesoup.updater.kalman import KalmanUpdater

        transition = CombinedLinearGaussianTransitionModel(
            [ConstantVelocity(noise), ConstantVelocity(noise)])  # state (x, vx, y, vy)
        self.measurement = LinearGaussian(ndim_state=4, mapping=(0, 2),
                                          noise_covar=np.diag([position ** 2] * 2))
        predictor, updater = KalmanPredictor(transition), KalmanUpdater(self.measurement)
        hypothesiser = DistanceHypothesiser(predictor, updater, measure=Mahalanobis(),
                                            missed_distance=3)
        prior = GaussianState(np.zeros((4, 1)),
                              np.diag([position ** 2, speed ** 2, position ** 2, speed ** 2]))
        initiator = MultiMeasurementInitiator(
            prior, UpdateTimeStepsDeleter(2), GNNWith2DAssignment(hypothesiser), updater,
            self.measurement, min_points=2)
        self.tracker = MultiTargetTracker(initiator, UpdateTimeStepsDeleter(lost_steps), None,
                                          GNNWith2DAssignment(hypothesiser), updater)
        self._detection = Detection
        self._numbers: dict[str, int] = {}

    @classmethod
    def for_config(cls, config: EstimatorConfig, noise: float = DEFAULT_NOISE,
                   rate: float = 30.0) -> StoneSoupTracker:
        """As a user would set it from the estimator's own settings: its detection noise,
        new tracks' speed, and its ``lost_after`` in frames at the camera's nominal rate."""
        return cls(noise, config.robot_noise.position, config.robot_noise.initial_speed,
                   max(1, round(config.tracking.lost_after * rate)))

    def step(self, t: float, detections: Sequence[Pose]) -> list[PeerTrack]:
        """The tracks after this frame's detections (taken at ``t`` s)."""
        from stonesoup.types.update import Update

        when = _EPOCH + datetime.timedelta(seconds=t)
        measurement, detection = self.measurement, self._detection
        frame = {detection(np.array([[p.x], [p.y]]), timestamp=when,
                           measurement_model=measurement) for p in detections}
        _, tracks = self.tracker.update_tracker(when, frame)
        out = []
        for track in tracks:
            number = self._numbers.setdefault(track.id, len(self._numbers))
            state = track.state
            predicted = None
            if isinstance(state, Update):
                prediction = state.hypothesis.prediction
                if prediction is not None and len(track) > 1:
                    predicted = (float(prediction.state_vector[0, 0]),
                                 float(prediction.state_vector[2, 0]))
            else:  # no detection: the prediction is the state
                predicted = (float(state.state_vector[0, 0]), float(state.state_vector[2, 0]))
            out.append(PeerTrack(number, float(state.state_vector[0, 0]),
                                 float(state.state_vector[2, 0]), predicted))
        return sorted(out, key=lambda p: p.id)


def assign(ids: dict[int, int], targets: Mapping[int, tuple[float, float]],
           tracks: Sequence[PeerTrack]) -> None:
    """Give each robot of ``targets`` (id: where it is) without a track in ``ids`` (track:
    robot id) the nearest free track within ``REACH``, one track each (the least total
    distance)."""
    taken = set(ids.values())
    robots = [rid for rid in targets if rid not in taken]
    free = [t for t in tracks if t.id not in ids]
    if not robots or not free:
        return
    cost = np.array([[math.hypot(t.x - targets[r][0], t.y - targets[r][1]) for t in free]
                     for r in robots])
    for i, j in zip(*linear_sum_assignment(cost), strict=True):
        if cost[i, j] <= REACH:
            ids[free[j].id] = robots[i]


def warm_up(config: EstimatorConfig, options: PeerOptions) -> None:
    """Two frames of one robot through a peer tracker: what Stone Soup imports on its first
    frames is then loaded, not timed with a run's frames."""
    tracker = StoneSoupTracker.for_config(config, options.noise)
    for t in (0.0, 1 / 30, 2 / 30):
        tracker.step(t, [Pose(0.0, 0.0, 0.0)])


@dataclass(frozen=True, slots=True)
class PeerResult:
    """One recorded run through the peer, counted as ``paper.RunResult`` is (MC does not
    apply: the peer corrects nothing)."""

    scenario: str
    seed: int
    swaps: int
    collisions: tuple[Collision, ...]
    typical_mp: tuple[float, ...]
    lost_while_seen: int
    mot_own: dict[str, float] | None
    mot_opponents: dict[str, float] | None
    frame_ns: tuple[int, int] = (0, 0)  # when timed: the frames' time in the trackers (ns),
    # and the frames


#: A clock in ns.
Clock = Callable[[], int]


def evaluate_peer(scenario: str, seed: int, own_start: Mapping[int, Pose],
                  frames: Sequence[_Frame], config: EstimatorConfig,
                  noise: float = DEFAULT_NOISE, clock: Clock | None = None) -> PeerResult:
    """Run the peer over a recording's frames (``paper._prepare``); count as ``evaluate``."""
    own = StoneSoupTracker.for_config(config, noise)
    opponents = StoneSoupTracker.for_config(config, noise)
    ids: dict[int, int] = {}  # peer track: own id
    start = {rid: (p.x, p.y) for rid, p in own_start.items()}
    swaps = lost_while_seen = spent = 0
    errors: dict[int, list[tuple[int, float, float, bool, float]]] = {r: [] for r in start}
    own_tracks: list[list[Track]] = []
    opponent_tracks: list[list[Track]] = []
    for k, f in enumerate(frames):
        began = clock() if clock is not None else 0
        tracks = own.step(f.frame.timestamp, f.frame.own)
        theirs = opponents.step(f.frame.timestamp, f.frame.opponents)
        if clock is not None:
            spent += clock() - began
        live = {t.id for t in tracks}
        ids = {t: rid for t, rid in ids.items() if t in live}  # a deleted track's id is free
        if k < START_FRAMES:
            assign(ids, start, tracks)
        by_id = {ids[t.id]: t for t in tracks if t.id in ids}
        swapped = bool(f.points) and any(nearest(f.points, t.x, t.y) != rid
                                         for rid, t in by_id.items())
        missing = [rid for rid in f.seen if rid not in by_id]
        own_tracks.append([(ids.get(t.id, 1000 + t.id), t.x, t.y) for t in tracks])
        opponent_tracks.append([(t.id, t.x, t.y) for t in theirs])
        for rid, (x, y, speed, touching) in f.seen.items():
            t = by_id.get(rid)
            if t is not None and t.predicted is not None:
                mp = math.hypot(x - t.predicted[0], y - t.predicted[1])
                errors[rid].append((f.frame.frame_number, mp, math.nan, touching, speed))
        if k >= START_FRAMES:  # before, the tracks are still being confirmed and given ids
            lost_while_seen += len(missing)
        if swapped:
            swaps += 1
            ids.clear()
        if swapped or missing:  # re-identified from the truth, as mi20's estimator is
            assign(ids, {rid: (p.x, p.y) for rid, p in f.truth.items()}, tracks)
    collisions, typical = [], []
    for series in errors.values():
        collisions += _collisions(series)
        typical += _typical(series)
    return PeerResult(scenario, seed, swaps, tuple(collisions), tuple(typical), lost_while_seen,
                      mot_counts([f.own_truth for f in frames], own_tracks),
                      mot_counts([f.opponent_truth for f in frames], opponent_tracks),
                      (spent, len(frames)) if clock is not None else (0, 0))


@dataclass(frozen=True, slots=True)
class PeerRow:
    """The peer's line of the results for one scenario over all its runs (``paper.Row``'s
    figures where they apply)."""

    scenario: str
    peer: str
    runs: int
    swaps: int
    runs_with_swap: int
    collisions: int
    runs_with_lost_track: int
    typical_mp_cm: Spread
    peak_mp_cm: Spread
    avg_mp_cm: Spread
    mot_own: MotScores | None
    mot_opponents: MotScores | None
    frame_ms: float

    def as_dict(self) -> dict:
        """The row as results.json has it."""
        out = {}
        for name in self.__slots__:
            value = getattr(self, name)
            if isinstance(value, float):
                out[name] = None if math.isnan(value) else round(value, 4)
            elif isinstance(value, Spread | MotScores):
                out[name] = value.as_dict()
            else:
                out[name] = value
        return out


def summarise_peer(results: Iterable[PeerResult], peer: str = "stonesoup") -> list[PeerRow]:
    """One row per scenario, in the order the scenarios first come."""
    groups: dict[str, list[PeerResult]] = {}
    for r in results:
        groups.setdefault(r.scenario, []).append(r)
    rows = []
    for scenario, runs in groups.items():
        collisions = [c for r in runs for c in r.collisions]
        rows.append(PeerRow(
            scenario, peer, len(runs), sum(r.swaps for r in runs),
            sum(1 for r in runs if r.swaps), len(collisions),
            sum(1 for r in runs if r.lost_while_seen),
            Spread.of(v for r in runs for v in r.typical_mp),
            Spread.of(c.peak_mp for c in collisions), Spread.of(c.avg_mp for c in collisions),
            MotScores.of(r.mot_own for r in runs), MotScores.of(r.mot_opponents for r in runs),
            _frame_ms(r.frame_ns for r in runs)))
    return rows
