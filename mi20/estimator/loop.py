"""The MI20 state estimator: predict, correct for collisions, gate, update.

The loop of the paper's figure 3 (``docs/design/estimator.md``, section 2).

Pure: it takes each vision frame and the latest controls and returns the world state; time
comes only from the frames' timestamps. The estimator keeps the filters (one bank per kind of
robot, and the ball's) and the tracks; everything about one frame travels from stage to stage
as a value (``Prediction``, ``Corrected``, ``Association``), so each stage can be timed or
inspected on its own and ``process`` is the one loop everything runs.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from mi20 import jit
from mi20.collision import ball_contact
from mi20.collision.ball_contact import BallContactModel, BallHit
from mi20.collision.correction import (
    MAX_CONTACT_RECORDS,
    NO_WALLS,
    CollisionMode,
    FrameBodies,
    Solver,
    WallBodies,
    contact_solver,
    inverse,
)
from mi20.estimator import ball_shadow
from mi20.estimator.ball_events import BallEvents
from mi20.estimator.banks import BatchedBank, FilterBank, Shape, make_bank, rows_of
from mi20.estimator.gating import (
    GlobalGating,
    Pairs,
    assigned_rows,
    distances,
    gating_for,
    global_assignment,
    inverses,
)
from mi20.estimator.motion import Control, WallLines
from mi20.estimator.settings import EstimatorConfig
from mi20.estimator.tracks import LOST, SEEN, VISIBILITY, Tracks
from mi20.estimator.trust import Models
from mi20.geometry import Pose, Velocity, moment_of_inertia
from mi20.world import (
    BallState,
    BallVisibility,
    RobotRef,
    RobotState,
    Visibility,
    VisionFrame,
    WorldState,
)

Clock = Callable[[], int]
STAGES = ("predict", "correct", "associate", "update")
#: No driven robot's models (trust prior, the two models' states and covariances): empty
_NO_MODELS = (np.zeros(0), np.zeros((0, 3)), np.zeros((0, 3, 3)), np.zeros((0, 3)),
              np.zeros((0, 3, 3)))
_BALL_ROW = np.zeros(1, dtype=np.int64)  # the ball bank's one row, as the banks take rows
_NO_PAIRS = np.zeros((0, 2), dtype=np.int64)
_NO_BALL = np.zeros((0, 2))
_NO_MOVES, _NO_INVERSES = np.zeros((0, 3)), np.zeros((0, 3, 3))


@dataclass(frozen=True, slots=True)
class Prediction:
    """The time update of one frame: its time and step (s), per kind the poses each robot
    started from and was predicted to (rows of the banks, (n, 3)), and the own robots'
    two models."""

    time: float
    dt: float
    own_last: np.ndarray
    own_predicted: np.ndarray
    opponent_last: np.ndarray
    opponent_predicted: np.ndarray
    models: Models | None = None
    # the poses before and after of every robot, own rows first (the four above are their
    # views), when the compiled stages made them: what ``_frame_kernels`` takes
    both: tuple[np.ndarray, np.ndarray] | None = None


@dataclass(frozen=True, slots=True)
class Corrected:
    """The collision correction of one frame: corrected poses per kind (n, 3), which robots a
    contact changed, the contacts resolved and whether the solver's budget ran out."""

    own: np.ndarray
    own_collided: np.ndarray
    opponents: np.ndarray
    opponents_collided: np.ndarray
    contacts: int = 0
    budget_hit: bool = False
    own_moved: np.ndarray | None = None  # per bank row: how far the correction moved it
    opponents_moved: np.ndarray | None = None
    points: tuple[tuple[float, float], ...] = ()  # where the contacts touched (m)


@dataclass(slots=True)
class Association:
    """Which detection went to which track: (track row, detection index) pairs, and the
    frame's detections as rows (k, 3) of x, y, theta, built once for the frame."""

    own: Pairs = field(default_factory=list)
    opponents: Pairs = field(default_factory=list)
    new_opponents: list[int] = field(default_factory=list)
    ball: int | None = None
    ball_found: bool = False  # the ball was lost: its filter starts afresh at ``ball``
    unmatched_own: int = 0
    own_detections: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    opponent_detections: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    # ``own`` and ``opponents`` as arrays (k, 2) sorted by row, when the compiled gating
    # made them: what the compiled update takes
    arrays: tuple[np.ndarray, np.ndarray] | None = None


@dataclass(frozen=True, slots=True)
class Updated:
    """What the measurement update did to the opponent tracks: the rows of this frame's
    prediction that were kept (in their new order), and how many tracks were born after."""

    kept_opponents: np.ndarray
    born: int


@dataclass(frozen=True, slots=True)
class FrameResult:
    """Everything one frame produced, and (given a clock) each stage's duration (ns)."""

    world: WorldState
    prediction: Prediction
    corrected: Corrected
    association: Association
    stage_ns: tuple[int, ...] = ()


class Estimator:
    """Keeps every own robot's ID through collisions, tracks opponents and the ball."""

    def __init__(self, config: EstimatorConfig, own: Mapping[int, Pose]) -> None:
        """An estimator for one game; its backend and gating method are picked here, once.

        Parameters
        ----------
        config : EstimatorConfig
        own : mapping of int to Pose
            Each own robot's ID and its initial pose (as the paper's user interface took
            them); the first frame assigns the detections to them.
        """
        for robot_id in own:
            if not isinstance(robot_id, int) or isinstance(robot_id, bool):
                raise TypeError(f"own robot ids must be integers, got {robot_id!r}")
        self.config = config
        self.field = config.field.build()
        self.walls = self.field.walls
        self.time: float | None = None
        self._match = gating_for(config.gating)  # the gating method, chosen once
        backend, shape = config.filter.backend, Shape.robot(config.robot_noise)
        self.own_bank: FilterBank = make_bank(backend, shape)
        self.own = Tracks()
        for robot_id, pose in sorted(own.items()):
            self.own_bank.add(np.array([pose.x, pose.y, pose.theta]))
            self.own.add(robot_id, config.gating.threshold, trust=config.trust.initial)
        self.opponent_bank: FilterBank = make_bank(backend, shape)
        self.opponents = Tracks()
        self.ball_bank: FilterBank = make_bank(backend, Shape.ball(config.ball_noise))
        self.ball_seen = False
        self.ball_last_seen = math.nan  # when a detection last updated the ball (s)
        # this frame's ball contacts with the robot each touched (docs/notes/ball.md)
        self.ball_contacts: tuple[tuple[RobotRef, BallHit], ...] = ()
        self.extra_ball_detections = 0  # ball detections not taken (a hand, a second ball)
        self._ball_start: np.ndarray | None = None  # the ball at the frame's start
        self._ball_shadow: RobotRef | None = None  # the robot hiding the unseen ball
        self._ball_held = False  # the unseen ball was moved onto a robot's reach since seen
        self._next_opponent = 0
        self._trusting = config.collision.mode is CollisionMode.FULL
        self._correcting = config.collision.mode is not CollisionMode.OFF
        self._collision_noise = config.robot_noise.collision  # built once: a property
        box = config.robot.box
        self._own_inverse = (inverse(config.robot.mass),
                             inverse(moment_of_inertia(config.robot.mass, box)))
        mass = config.tracking.opponent_mass
        self._opponent_inverse = (inverse(mass), inverse(moment_of_inertia(mass, box)))
        self._body_cache: dict[tuple[int, int], tuple[np.ndarray, ...]] = {}
        self._wall_bodies = WallBodies.of(self.walls)
        self._contact_solver = contact_solver(config.collision)  # chosen once, used every frame
        self._wall_lines = WallLines.of(self.walls)
        # one compiled call a stage (_frame_kernels) when every bank is a batched one; the
        # correction's too when its solver is the islands one
        self._fused = all(isinstance(bank, BatchedBank) for bank in (
            self.own_bank, self.opponent_bank, self.ball_bank))
        self._fused_correct = self._fused and self._correcting \
            and config.collision.solver is Solver.ISLANDS
        if self._fused_correct:
            self._solver_walls = (self._wall_bodies if config.collision.walls
                                  else NO_WALLS).arrays()
            self._solver_model = self._contact_solver.model
            self._solver_limits = self._contact_solver.limits
            self._records = np.empty((MAX_CONTACT_RECORDS, 7))
        self._drive_parameters = config.drive.parameters
        ball = config.ball
        self._ball_model = (ball.rolling_deceleration, ball.radius, ball.wall_restitution)
        self._ball_robots, self._ball_reach = ball.robots, box.bounding_radius
        self._ball_contact = BallContactModel(
            ball.radius, ball.rolling_deceleration, ball.robot_restitution,
            ball.robot_friction, box.half_length, box.half_width, config.collision.substeps,
            ball.wall_restitution)
        # the chi-square gate of the ball's 2-d innovation: -2 ln(1 - p) exactly
        self._ball_gate = -2.0 * math.log1p(-config.gating.probability)
        lines = self._wall_lines
        self._lines = (lines.start, lines.inward, lines.direction, lines.length)
        self._ball_walls = ball_contact.wall_rows(self._lines)
        trust, gating = config.trust, config.gating
        self._trust_rates = (trust.lose_rate, trust.regain_rate)
        self._trust_bounds = (trust.floor, trust.ceiling)
        self._gate_growth = (gating.threshold, gating.growth, gating.max_threshold)
        self._fused_gating = self._fused and isinstance(self._match, GlobalGating)
        self._no_models = _NO_MODELS
        self.ball_events = BallEvents(config.ball_events, box, ball, self._wall_lines)

    def reidentify(self, own: Mapping[int, Pose]) -> None:
        """Start the given own robots afresh at these poses (the user interface's
        re-identification after an ID swap); the others keep their tracks."""
        for robot_id, pose in own.items():
            if robot_id not in self.own.ids:
                continue
            k = self.own.row_of(robot_id)
            self.own_bank.reset(k, np.array([pose.x, pose.y, pose.theta]))
            self.own.threshold[k] = self.config.gating.threshold
            self.own.trust[k] = self.config.trust.initial
            self.own.state[k] = SEEN
            self.own.last_seen[k] = self.time if self.time is not None else math.nan

    def swap(self, first: int, second: int) -> None:
        """Exchange two own robots' ids (an ID swap repaired: each track keeps its filter,
        the label moves to the robot it belongs to). KeyError for an id not tracked."""
        for robot_id in (first, second):
            if robot_id not in self.own.ids:
                raise KeyError(robot_id)
        a, b = self.own.row_of(first), self.own.row_of(second)
        self.own.ids[a], self.own.ids[b] = second, first
        order = np.array(sorted(range(len(self.own)), key=lambda k: self.own.ids[k]))
        self.own_bank.keep(order)  # rows stay sorted by id, as world states list them
        self.own.keep(order)

    # -- the loop -----------------------------------------------------------------------
    def step(self, frame: VisionFrame, controls: Mapping[int, Control] | None = None) -> WorldState:
        """Process one vision frame with the controls last sent to the own robots."""
        return self.process(frame, controls).world

    def process(self, frame: VisionFrame, controls: Mapping[int, Control] | None = None,
                clock: Clock | None = None) -> FrameResult:
        """The four stages on one frame: predict, correct, associate, update.

        Parameters
        ----------
        frame : VisionFrame
            The frame, its timestamp (s) after the previous one's.
        controls : mapping of int to Control, optional
            The commands last sent to the own robots, by ID.
        clock : callable returning int, optional
            A clock in ns (e.g. ``time.perf_counter_ns``, given by the caller: the core
            reads no clock); with it each stage is timed.

        Returns
        -------
        FrameResult
            The world state and every stage's value.
        """
        jit.switch_if_offered()  # compiled kernels loaded in the background go in here
        marks = [clock()] if clock else []
        prediction = self.predict(frame.timestamp, controls or {})
        marks += [clock()] if clock else []
        corrected = self.correct(prediction)
        marks += [clock()] if clock else []
        association = self.associate(frame, corrected)
        marks += [clock()] if clock else []
        updated = self.update(frame, association, prediction.models)
        self._ball_shadow = self._hide_ball() if association.ball is None else None
        world = self.world_state(frame, prediction, corrected, association, updated)
        self._ball_events(world, frame, association)
        marks += [clock()] if clock else []
        stages = tuple(b - a for a, b in itertools.pairwise(marks))
        return FrameResult(world, prediction, corrected, association, stages)

    def predict(self, now: float, controls: Mapping[int, Control]) -> Prediction:
        """Time update of every filter to the frame's timestamp.

        Own robots with a command (and not lost) are driven by it, in ``full`` mode mixed
        with constant velocity by their trust; the others move at constant velocity.

        Parameters
        ----------
        now : float
            The frame's timestamp (s), after the previous one's (else ValueError).
        controls : mapping of int to Control
            The own robots' commands, by ID.
        """
        if self.time is not None and not now > self.time:
            raise ValueError(f"frame timestamp {now!r} is not after the previous {self.time!r}")
        for robot_id, control in controls.items():
            if not isinstance(control, Control):
                raise TypeError(f"control of robot {robot_id} must be a Control, "
                                f"got {type(control).__name__}")
        dt = 0.0 if self.time is None else now - self.time
        self.time = now
        self.ball_contacts = ()
        self._ball_start = self.ball_bank.x[0].copy() \
            if dt > 0.0 and self._ball_robots and len(self.ball_bank) else None
        if dt > 0.0 and self._fused:
            return self._predict_fused(now, dt, controls)
        own_last = self.own_bank.x[:, :3].copy()
        opponent_last = self.opponent_bank.x[:, :3].copy()
        models = None
        if dt > 0.0:
            driven, commands, coasting = self._by_command(controls)
            if not driven:
                pass
            elif self._trusting:
                models = self._predict_driven(rows_of(driven), np.array(commands, dtype=float),
                                              dt)
            else:  # the paper's ways: its estimator trusted every command
                self.own_bank.predict_drive(rows_of(driven), np.array(commands, dtype=float),
                                            dt, self.config.drive)
            if coasting:
                self.own_bank.predict_constant(rows_of(coasting), dt)
            if len(self.opponents):
                self.opponent_bank.predict_constant(np.arange(len(self.opponents)), dt)
            if len(self.ball_bank):
                self.ball_bank.predict_ball(dt, self.config.ball, self._wall_lines)
        return Prediction(now, dt, own_last, self.own_bank.x[:, :3].copy(),
                          opponent_last, self.opponent_bank.x[:, :3].copy(), models)

    def _by_command(self, controls: Mapping[int, Control]
                    ) -> tuple[list[int], list[tuple[float, float]], list[int]]:
        """The own rows driven by a command (not lost), their (v, omega), and the rows that
        coast at constant velocity."""
        driven, commands, coasting = [], [], []
        for k, (robot_id, code) in enumerate(zip(self.own.ids, self.own.state.tolist(),
                                                 strict=True)):
            control = controls.get(robot_id)
            if control is not None and code != LOST:
                driven.append(k)
                commands.append((control.v, control.omega))
            else:
                coasting.append(k)
        return driven, commands, coasting

    def _predict_fused(self, now: float, dt: float, controls: Mapping[int, Control]
                       ) -> Prediction:
        """``predict`` of batched banks, in one compiled call (``_frame_kernels``)."""
        driven, commands, coasting = self._by_command(controls)
        own, opponents, ball = self.own_bank, self.opponent_bank, self.ball_bank
        n, k = len(own), len(driven)
        total = n + len(opponents)
        last, predicted = np.empty((total, 3)), np.empty((total, 3))
        trusting = self._trusting and k > 0
        models = (np.empty(k), np.empty((k, 3)), np.empty((k, 3, 3)), np.empty((k, 3)),
                  np.empty((k, 3, 3))) if trusting else self._no_models
        rows = rows_of(driven)
        import mi20.estimator._frame_kernels as frame_kernels  # compiled on first use

        frame_kernels.predict_frame(
            own.x, own.P, self.own.trust, rows,
            np.array(commands, dtype=float).reshape(-1, 2), rows_of(coasting), trusting, dt,
            self._drive_parameters, self._trust_rates, own._process(dt),
            own.shape.measurement, opponents.x, opponents.P, ball.x, ball.P,
            self._ball_model, self._lines, ball._process(dt), last, predicted, models)
        return Prediction(now, dt, last[:n], predicted[:n], last[n:], predicted[n:],
                          Models(rows, *models) if trusting else None, (last, predicted))

    def _predict_driven(self, rows: np.ndarray, commands: np.ndarray, dt: float) -> Models:
        """Robots with a command, predicted by both models and mixed by their trust: in
        ``full`` mode a correction built on a command is a hypothesis weighed against the
        measured motion (``docs/notes/estimator.md``, "Trust")."""
        prior = self.config.trust.drift(self.own.trust, rows, dt)
        drive, drive_s, constant, constant_s = self.own_bank.predict_mixed(
            rows, commands, prior, dt, self.config.drive)
        return Models(rows, prior, drive, drive_s, constant, constant_s)

    def correct(self, prediction: Prediction) -> Corrected:
        """Collision correction of the predictions: robots against robots and walls, then
        (``[ball] robots``) the ball against the robots as corrected."""
        corrected = self._correct_robots(prediction)
        if self._ball_start is None:
            return corrected
        return self._correct_ball(prediction, corrected)

    def _correct_ball(self, prediction: Prediction, corrected: Corrected) -> Corrected:
        """The ball's prediction redone among the robots, moving from their poses at the
        frame's start to their corrected ones (``mi20.collision.ball_contact``); the ball
        left as predicted when none is near its path. Its contacts count in the frame's."""
        rows = self.own.active.nonzero()[0]
        start, dt = self._ball_start, prediction.dt
        radius, reach = self._ball_contact.radius, self._ball_reach
        own_start, own_end = (prediction.own_last, corrected.own) if len(rows) == len(
            self.own) else (prediction.own_last[rows], corrected.own[rows])
        near_own = ball_contact.near(start, dt, own_start, own_end, radius, reach)
        near_opponents = ball_contact.near(start, dt, prediction.opponent_last,
                                           corrected.opponents, radius, reach)
        if not near_own and not near_opponents:
            return corrected
        own_start, own_end = own_start.tolist(), own_end.tolist()
        opponent_start, opponent_end = (prediction.opponent_last.tolist(),
                                        corrected.opponents.tolist())
        starts = [own_start[k] for k in near_own] + [opponent_start[k] for k in near_opponents]
        ends = [own_end[k] for k in near_own] + [opponent_end[k] for k in near_opponents]
        bank = self.ball_bank
        path = ball_contact.advance(start, bank.x[0], dt, starts, ends, self._ball_contact,
                                    self._ball_walls)
        if not path.hits and not path.pushed:
            return corrected
        P = ball_contact.contact_covariance(bank.P[0], path.hits, dt,
                                            self.config.ball.restitution_spread)
        bank.set(_BALL_ROW, path.state[None], P[None])
        if not path.hits:
            return corrected
        own_ids, opponent_ids = self.own.ids, self.opponents.ids
        n_own, row_ids = len(near_own), rows.tolist()
        self.ball_contacts = tuple(
            (RobotRef("own", own_ids[row_ids[near_own[hit.robot]]]) if hit.robot < n_own
             else RobotRef("opponent", opponent_ids[near_opponents[hit.robot - n_own]]), hit)
            for hit in path.hits)
        c = corrected
        return Corrected(c.own, c.own_collided, c.opponents, c.opponents_collided,
                         c.contacts + len(path.hits), c.budget_hit or path.budget_hit,
                         c.own_moved, c.opponents_moved,
                         c.points + tuple(hit.point for hit in path.hits))

    def _correct_robots(self, prediction: Prediction) -> Corrected:
        """Collision correction of the robots' predictions (against robots and walls)."""
        if self._fused_correct and prediction.both is not None:  # made by _predict_fused
            own_rows = self.own.active.nonzero()[0]
            if len(own_rows) + len(self.opponents):
                return self._correct_fused(prediction, own_rows)
        own_collided = np.zeros(len(self.own), dtype=bool)
        opponents_collided = np.zeros(len(self.opponents), dtype=bool)
        own_rows = self.own.active.nonzero()[0]
        n_own, n_opp = len(own_rows), len(self.opponents)
        if not self._correcting or prediction.dt <= 0.0 or n_own + n_opp == 0:
            return Corrected(prediction.own_predicted, own_collided,
                             prediction.opponent_predicted, opponents_collided)
        bodies = self._bodies(prediction, own_rows)
        result = self._contact_solver(bodies, prediction.dt, self._wall_bodies)
        if not result.collided.any():
            return Corrected(prediction.own_predicted, own_collided,
                             prediction.opponent_predicted, opponents_collided,
                             result.resolved, result.budget_hit)
        own, opponents = prediction.own_predicted.copy(), prediction.opponent_predicted.copy()
        own_moved, opponents_moved = np.zeros(own.shape), np.zeros(opponents.shape)
        noise = self._collision_noise
        for bank, rows, offset, poses, collided, moved in (
                (self.own_bank, own_rows, 0, own, own_collided, own_moved),
                (self.opponent_bank, np.arange(n_opp), n_own, opponents, opponents_collided,
                 opponents_moved)):
            hit = result.collided[offset:offset + len(rows)].nonzero()[0]
            if not len(hit):
                continue
            changed = rows[hit]
            before = bank.x[changed, :3]
            bank.apply_correction(changed, result.pose[offset + hit],
                                  result.velocity[offset + hit], noise)
            after = bank.x[changed, :3]
            poses[changed] = after
            step = after - before
            step[:, 2] = np.arctan2(np.sin(step[:, 2]), np.cos(step[:, 2]))
            moved[changed] = step
            collided[changed] = True
        points = tuple(map(tuple, result.records[:, 3:5].tolist()))
        return Corrected(own, own_collided, opponents, opponents_collided, result.resolved,
                         result.budget_hit, own_moved, opponents_moved, points)

    def _correct_fused(self, prediction: Prediction, own_rows: np.ndarray) -> Corrected:
        """``correct`` of batched banks by the islands solver, in one compiled call
        (``_frame_kernels``)."""
        n_own = len(self.own)
        total = n_own + len(self.opponents)
        corrected, moved = np.empty((total, 3)), np.empty((total, 3))
        collided = np.zeros(total, dtype=bool)
        own, opponents = self.own_bank, self.opponent_bank
        import mi20.estimator._frame_kernels as frame_kernels

        resolved, budget_hit, hit, kept = frame_kernels.correct_frame(
            own.x, own.P, own_rows, opponents.x, opponents.P, *prediction.both,
            self._body_arrays(len(own_rows), len(self.opponents)), self._solver_walls,
            prediction.dt, self._solver_model, self._solver_limits, self._collision_noise,
            corrected, collided, moved, self._records)
        if not hit:
            return Corrected(prediction.own_predicted, collided[:n_own],
                             prediction.opponent_predicted, collided[n_own:], int(resolved),
                             bool(budget_hit))
        moved[:, 2] = np.arctan2(np.sin(moved[:, 2]), np.cos(moved[:, 2]))
        points = tuple(map(tuple, self._records[:kept, 3:5].tolist()))
        return Corrected(corrected[:n_own], collided[:n_own], corrected[n_own:],
                         collided[n_own:], int(resolved), bool(budget_hit), moved[:n_own],
                         moved[n_own:], points)

    def _body_arrays(self, n_own: int, n_opp: int) -> tuple[np.ndarray, ...]:
        """The robots' half sizes, inverse masses and inertias, own ones first: built once
        for each count of each kind."""
        key = (n_own, n_opp)
        if key not in self._body_cache:
            box, rows = self.config.robot.box, [self._own_inverse] * n_own \
                + [self._opponent_inverse] * n_opp
            inverse_ = np.array(rows, dtype=float).reshape(-1, 2)
            self._body_cache[key] = (np.full(n_own + n_opp, box.half_length),
                                     np.full(n_own + n_opp, box.half_width),
                                     inverse_[:, 0].copy(), inverse_[:, 1].copy())
        return self._body_cache[key]

    def _bodies(self, prediction: Prediction, own_rows: np.ndarray) -> FrameBodies:
        """The robots taking part in the correction: active own robots, then opponents."""
        n_own = len(own_rows)
        half_l, half_w, inv_m, inv_i = self._body_arrays(n_own, len(self.opponents))
        every = n_own == len(self.own)  # the usual case: no own robot lost, no rows to pick
        own_last = prediction.own_last if every else prediction.own_last[own_rows]
        own_pred = prediction.own_predicted if every else prediction.own_predicted[own_rows]
        own_velocity = self.own_bank.x[:, 3:] if every else self.own_bank.x[own_rows, 3:]
        return FrameBodies(
            half_l, half_w, inv_m, inv_i,
            np.concatenate((own_last, prediction.opponent_last)),
            np.concatenate((own_pred, prediction.opponent_predicted)),
            np.concatenate((own_velocity, self.opponent_bank.x[:, 3:])))

    def associate(self, frame: VisionFrame, corrected: Corrected | None = None) -> Association:
        """Gate the anonymous detections against the (corrected) predictions.

        Detections a vision system labelled with a tracked id (``frame.own_ids``) go to that
        robot; the rest are matched as anonymous ones, with the robots left. The ball takes
        the likeliest detection under its filter (``_associate_ball``).

        Parameters
        ----------
        frame : VisionFrame
        corrected : Corrected, optional
            This frame's collision correction: how far it moved each robot.
        """
        own, opponents = _detections(frame.own), _detections(frame.opponents)
        if self._fused_gating and not frame.own_ids and not self.own.never_seen:
            result = self._associate_fused(own, opponents, corrected)
        else:
            result = self._associate_robots(frame, own, opponents, corrected)
        if frame.balls:
            result.ball, result.ball_found = self._associate_ball(frame)
            self.extra_ball_detections += len(frame.balls) - (result.ball is not None)
        return result

    def _associate_ball(self, frame: VisionFrame) -> tuple[int | None, bool]:
        """The ball's detection, and whether it finds a lost ball again.

        A lone detection is taken, gate or not (a kick or a bounce the model did not see
        coming leaves any gate; there is one ball). Of several, a tracked ball takes the
        one of least Mahalanobis distance under its filter if it lies within the
        chi-square gate, else none: the ball does not jump to a hand or a second ball. A
        ball never seen, or lost, is found by the detection nearest its last estimate,
        anywhere. The others are counted (``extra_ball_detections``)."""
        balls = frame.balls
        if not len(self.ball_bank):
            return 0, False
        x = self.ball_bank.x[0]
        if self._ball_lost():
            return min(range(len(balls)), key=lambda k: math.hypot(
                balls[k].x - x[0], balls[k].y - x[1])), True
        if len(balls) == 1:
            return 0, False
        z, s_inv = self.ball_bank.innovation(_BALL_ROW)
        r = np.array([(b.x, b.y) for b in balls]) - z[0]
        d2 = np.einsum("ki,ij,kj->k", r, s_inv[0], r)
        best = int(np.argmin(d2))
        return (best if d2[best] <= self._ball_gate else None), False

    def _ball_lost(self) -> bool:
        """Whether the ball has gone unseen for longer than ``[ball] lost_after``."""
        return not self.time - self.ball_last_seen <= self.config.ball.lost_after

    def _hide_ball(self) -> RobotRef | None:
        """With ball-robot contact on, an unseen ball held in the shadow of the robot that
        may hide it (``ball_shadow.hide``): own robots not lost and opponent tracks, as
        updated this frame. The robot hiding it, or None."""
        bank = self.ball_bank
        if not self._ball_robots or not len(bank) or self.time is None:
            return None
        active = self.own.active
        robots = np.concatenate((self.own_bank.x[active], self.opponent_bank.x))
        ball = bank.x[0].copy()
        box, model = self.config.robot.box, self.config.ball
        if self._ball_shadow is None:
            self._ball_held = False  # seen (or in the open) last frame: a new hiding
        shadow = ball_shadow.hide(ball, bank.P[0], robots, model.occlusion_distance,
                                  self._ball_gate, (box.half_length, box.half_width,
                                                    model.radius, model.occlusion_margin),
                                  slide=not self._ball_held)
        if shadow is None:
            return None
        if shadow.moved:
            self._ball_held = True
            # the walls win: a robot's front that reaches past a wall (the estimated box
            # overlapping it) leaves no room there, and the ball held on it stays inside,
            # moving along the wall with the robot (its speed across the wall gone)
            ball_contact.hold_inside(ball, self._ball_contact.radius, self._ball_walls)
            bank.set(_BALL_ROW, ball[None], bank.P[0][None])
        n_own = int(active.sum())
        if shadow.robot < n_own:
            return RobotRef("own", self.own.ids[int(active.nonzero()[0][shadow.robot])])
        return RobotRef("opponent", self.opponents.ids[shadow.robot - n_own])

    def _hiding(self, x: np.ndarray) -> RobotRef | None:
        """The robot whose centre is nearest the ball within ``[ball] occlusion_distance``,
        if any: the one that may hide it."""
        best, reach = None, self.config.ball.occlusion_distance
        for tracks, bank, team in ((self.own, self.own_bank, "own"),
                                   (self.opponents, self.opponent_bank, "opponent")):
            if not len(tracks):
                continue
            gaps = np.hypot(bank.x[:, 0] - x[0], bank.x[:, 1] - x[1])
            gaps[~tracks.active] = math.inf
            k = int(np.argmin(gaps))
            if gaps[k] <= reach:
                best, reach = RobotRef(team, tracks.ids[k]), gaps[k]
        return best

    def _associate_fused(self, own: np.ndarray, opponents: np.ndarray,
                         corrected: Corrected | None) -> Association:
        """``associate``'s robots by global gating of batched banks: both kinds' costs in
        one compiled call (two and the inverses in a frame the correction moved a robot),
        then scipy's assignment of each (``gating.assigned_rows``): the anonymous detections
        against the live own robots, then the opponents; lost robots take what is left as
        in ``_anonymous``."""
        result = Association(own_detections=own, opponent_detections=opponents)
        bank, opponent_bank = self.own_bank, self.opponent_bank
        live = (self.own.state != LOST).nonzero()[0]
        n_opp, r = len(self.opponents), bank.shape.measurement
        own_moved = opp_moved = _NO_MOVES
        hypotheses, s_inv = (False, False), _NO_INVERSES
        import mi20.estimator._frame_kernels as frame_kernels

        if corrected is not None and corrected.own_moved is not None:
            own_moved, opp_moved = corrected.own_moved, corrected.opponents_moved
            covariances = np.empty((len(live) + n_opp, 3, 3))
            hypotheses = frame_kernels.hypothesis_covariances(
                bank.P, live, own_moved, opponent_bank.P, opp_moved, r, covariances)
            if hypotheses[0] or hypotheses[1]:
                s_inv = inverses(covariances)
        gate = self._match
        own_costs, own_admissible, opp_costs, opp_admissible = frame_kernels.associate_frame(
            bank.x, bank.P, live, self.own.threshold, own, own_moved, opponent_bank.x,
            opponent_bank.P, self.opponents.threshold, opponents, opp_moved, hypotheses,
            s_inv, r, gate.chi2_gate, gate.partial)
        own_pairs = assigned_rows(own_costs, own_admissible, live)
        opponent_pairs = assigned_rows(opp_costs, opp_admissible, np.arange(n_opp))
        own_count, count = len(own_pairs), len(own_pairs) + len(opponent_pairs)
        result.own = list(map(tuple, own_pairs.tolist()))
        result.opponents = list(map(tuple, opponent_pairs.tolist()))
        if len(live) < len(self.own) and own_count < len(own):  # lost robots: as _anonymous
            lost = (self.own.state == LOST).nonzero()[0]
            leftovers = self._unclaimed(own, {k for _, k in result.own}, live)
            if leftovers:
                result.own += self._closest_overall(self.own_bank, lost, own, leftovers)
        if len(result.own) == own_count:
            result.arrays = (own_pairs, opponent_pairs)
        result.unmatched_own = len(own) - len(result.own)
        if count - own_count < len(opponents):
            taken = set(opponent_pairs[:, 1].tolist())
            result.new_opponents = [k for k in range(len(opponents)) if k not in taken]
        return result

    def _associate_robots(self, frame: VisionFrame, own: np.ndarray, opponents: np.ndarray,
                          corrected: Corrected | None) -> Association:
        """``associate``'s robots, by the configured gating, labels and all."""
        result = Association(own_detections=own, opponent_detections=opponents)
        if frame.own_ids:
            labelled = self._labelled(frame.own_ids, own)
            claimed = dict(labelled)
            taken = {k for _, k in labelled}
            rows = np.array([r for r in range(len(self.own)) if r not in claimed], dtype=int)
            free = [k for k in range(len(own)) if k not in taken]
            result.own = labelled + self._anonymous(own, free, rows, corrected)
        else:  # anonymous, the usual case: every detection against every track
            result.own = self._anonymous(own, None, np.arange(len(self.own)), corrected)
        result.unmatched_own = len(own) - len(result.own)
        result.opponents = self._gate(self.opponent_bank, self.opponents,
                                      np.arange(len(self.opponents)), opponents,
                                      corrected.opponents_moved if corrected else None)
        if len(result.opponents) < len(opponents):
            taken = {k for _, k in result.opponents}
            result.new_opponents = [k for k in range(len(opponents)) if k not in taken]
        return result

    def _labelled(self, ids: tuple[int | None, ...], detections: np.ndarray) -> Pairs:
        """(track row, detection) for each detection labelled with a tracked id (the first
        one, if two carry the same). A live robot's label is believed only within the
        largest gate of its prediction: a vision system's patterns can be mixed up too, and
        such a detection is matched by place instead."""
        pairs, rows = [], set()
        reach = self.config.gating.max_threshold
        for k, robot_id in enumerate(ids):
            if robot_id is None or robot_id not in self.own.ids:
                continue
            row = self.own.row_of(robot_id)
            if row in rows:
                continue
            if not self.own.never_seen and self.own.active[row] and math.dist(
                    self.own_bank.x[row, :2], detections[k, :2]) > reach:
                continue
            rows.add(row)
            pairs.append((row, k))
        return pairs

    def _anonymous(self, own: np.ndarray, free: list[int] | None, rows: np.ndarray,
                   corrected: Corrected | None) -> Pairs:
        """Match the detections ``free`` (indices into ``own``; None: all) with the tracks
        ``rows`` by place: the closest overall on the first frame, else gated against the
        (corrected) predictions, lost robots taking only what no live one could claim."""
        if free is None:
            free, subset = range(len(own)), own
        else:
            subset = own[free]
        if not len(free) or not len(rows):
            return []
        if self.own.never_seen:
            return [(r, free[k]) for r, k in
                    self._closest_overall(self.own_bank, rows, subset, range(len(free)))]
        active = self.own.active[rows]
        live, lost = rows[active], rows[~active]
        moved = corrected.own_moved if corrected is not None else None
        pairs = self._gate(self.own_bank, self.own, live, subset, moved)
        if len(lost) and len(pairs) < len(free):
            taken = {k for _, k in pairs}
            leftovers = self._unclaimed(subset, taken, live)
            if leftovers:
                pairs += self._closest_overall(self.own_bank, lost, subset, leftovers)
        return [(r, free[k]) for r, k in pairs]

    def _unclaimed(self, detections: np.ndarray, taken: set[int], live: np.ndarray) -> list[int]:
        """Detections no live robot took and none could still claim: a live robot shoved
        beyond its gate this frame leaves its detection within ``max_threshold`` of its
        prediction, and that one is kept from the lost robots."""
        free = [k for k in range(len(detections)) if k not in taken]
        if not free or not len(live):
            return free
        near = distances(self.own_bank.x[live, :2], detections[free, :2]) \
            < self.config.gating.max_threshold
        return [k for k, claimed in zip(free, near.any(axis=0), strict=True) if not claimed]

    @staticmethod
    def _closest_overall(bank: FilterBank, rows, detections: np.ndarray, usable) -> Pairs:
        """The closest overall match, at any distance: for the first frame (the initial
        poses may be rough) and for lost robots, which may reappear anywhere; they only
        ever get detections that no live robot claimed."""
        rows, usable = list(rows), list(usable)
        if not rows or not usable:
            return []
        costs = distances(bank.x[rows, :2], detections[usable, :2])
        pairs = global_assignment(costs, np.ones_like(costs, dtype=bool))
        return [(rows[i], usable[k]) for i, k in pairs]

    def _gate(self, bank: FilterBank, tracks: Tracks, rows: np.ndarray,
              detections: np.ndarray, moved: np.ndarray | None = None) -> Pairs:
        """Match the given tracks with the detections by the configured ``gating.Gating``:
        (track row, detection index) pairs. ``moved`` (per bank row) is how far the collision
        correction moved each robot."""
        if not len(rows) or not len(detections):
            return []
        pairs = self._match(bank, rows, detections, tracks.threshold[rows], moved)
        row_ids = rows.tolist()
        return [(row_ids[i], k) for i, k in pairs]

    def update(self, frame: VisionFrame, association: Association,
               models: Models | None = None) -> Updated:
        """Measurement update of matched filters; the others coast, get lost or are dropped.

        The trust of each robot with a command follows how well each model predicted it.

        Parameters
        ----------
        frame : VisionFrame
        association : Association
            Which detection went to which track.
        models : Models, optional
            The own robots' two predictions (``full`` mode).

        Returns
        -------
        Updated
            The opponent rows kept, and how many tracks were born.
        """
        now = frame.timestamp
        if self._fused:
            return self._update_fused(frame, association, models)
        gating, tracking = self.config.gating, self.config.tracking
        matched = dict(association.own)
        order = sorted(matched)
        rows = rows_of(order)
        measured = association.own_detections[[matched[k] for k in order]]
        self.own_bank.update(rows, measured)
        if models is not None:
            self.config.trust.posterior(self.own.trust, models, rows, measured)
        newly_lost, _ = self.own.bookkeep(rows, now, gating, tracking.lost_after, drop=False)
        if len(newly_lost):
            self.own_bank.halt(newly_lost)
        updated = self._update_opponents(frame, association, now)
        self.ball_seen = association.ball is not None
        if association.ball is not None:
            seen = frame.balls[association.ball]
            if not len(self.ball_bank) or association.ball_found:
                self._ball_afresh(seen.x, seen.y)
            else:
                self.ball_bank.update(_BALL_ROW, np.array([[seen.x, seen.y]]))
            self.ball_last_seen = now
        return updated

    def _ball_afresh(self, x: float, y: float) -> None:
        """A ball filter started at this detection: the first, or one found again."""
        if len(self.ball_bank):
            self.ball_bank.reset(0, np.array([x, y]))
        else:
            self.ball_bank.add(np.array([x, y]))
        if self._ball_robots:  # a ball first seen at a robot driving it moves with it
            active = self.own.active
            robots = np.concatenate((self.own_bank.x[active], self.opponent_bank.x))
            box = self.config.robot.box
            velocity = ball_shadow.emerging(x, y, robots, self.config.ball.occlusion_distance,
                                            (box.half_length, box.half_width))
            if velocity != (0.0, 0.0):
                state = self.ball_bank.x[0].copy()
                state[2:] = velocity
                self.ball_bank.set(_BALL_ROW, state[None], self.ball_bank.P[0][None])

    def _update_fused(self, frame: VisionFrame, association: Association,
                      models: Models | None) -> Updated:
        """``update`` of batched banks, in one compiled call (``_frame_kernels``); tracks
        dropped and born, and a first ball, after it."""
        now = frame.timestamp
        own, opponents, ball = self.own_bank, self.opponent_bank, self.ball_bank
        tracks, opponent_tracks = self.own, self.opponents
        ball_z = _NO_BALL
        seen = None if association.ball is None else frame.balls[association.ball]
        if seen is not None and len(ball) and not association.ball_found:
            ball_z = np.array([[seen.x, seen.y]])
        kept = np.empty(len(opponent_tracks), dtype=np.int64)
        tracking = self.config.tracking
        import mi20.estimator._frame_kernels as frame_kernels

        own_pairs, opponent_pairs = association.arrays or (_pairs(association.own),
                                                           _pairs(association.opponents))
        count = frame_kernels.update_frame(
            own.x, own.P, own_pairs, association.own_detections,
            own.shape.measurement, (tracks.state, tracks.last_seen, tracks.threshold),
            tracking.lost_after, tracks.trust,
            self._no_models if models is None else (models.prior, models.drive,
                                                    models.drive_s, models.constant,
                                                    models.constant_s),
            _BALL_ROW[:0] if models is None else models.rows, self._trust_bounds,
            opponents.x, opponents.P, opponent_pairs,
            association.opponent_detections, (opponent_tracks.state,
                                              opponent_tracks.last_seen,
                                              opponent_tracks.threshold),
            tracking.opponent_timeout, ball.x, ball.P, ball_z, ball.shape.measurement, now,
            self._gate_growth, kept)
        kept = kept[:count]
        if count < len(opponent_tracks):
            opponents.keep(kept)
            opponent_tracks.keep(kept)
        self._born(frame, association, now)
        self.ball_seen = seen is not None
        if seen is not None:
            if not len(ball) or association.ball_found:
                self._ball_afresh(seen.x, seen.y)
            self.ball_last_seen = now
        return Updated(kept, len(association.new_opponents))

    def _born(self, frame: VisionFrame, association: Association, now: float) -> None:
        """A new opponent track for each detection no track took."""
        for k in association.new_opponents:
            pose = frame.opponents[k]
            self.opponent_bank.add(np.array([pose.x, pose.y, pose.theta]))
            self.opponents.add(self._next_opponent, self.config.gating.threshold, now)
            self._next_opponent += 1

    def _update_opponents(self, frame: VisionFrame, association: Association,
                          now: float) -> Updated:
        """The opponents' update: matched tracks measured, stale ones dropped, new born."""
        gating, tracking = self.config.gating, self.config.tracking
        tracks = self.opponents
        matched = dict(association.opponents)
        order = sorted(matched)
        rows = rows_of(order)
        self.opponent_bank.update(rows, association.opponent_detections[[matched[k]
                                                                          for k in order]])
        _, kept = tracks.bookkeep(rows, now, gating, tracking.opponent_timeout, drop=True)
        if len(kept) < len(tracks):
            self.opponent_bank.keep(kept)
            tracks.keep(kept)
        self._born(frame, association, now)
        return Updated(kept, len(association.new_opponents))

    def _ball_events(self, world: WorldState, frame: VisionFrame,
                     association: Association) -> None:
        """Possession and kicks (``mi20.estimator.ball_events``), set on the slots of the
        world state just built, before anyone has it."""
        taken = None if association.ball is None else frame.balls[association.ball]
        holder, kicks = self.ball_events.update(world.timestamp, taken, world.ball,
                                                world.own, world.opponents)
        if holder is not None:
            _set_possession(world, holder)
        if kicks:
            _set_kicks(world, kicks)

    def world_state(self, frame: VisionFrame, prediction: Prediction, corrected: Corrected,
                    association: Association, updated: Updated) -> WorldState:
        """The estimate after this frame, for the decision module."""
        ball = None
        if len(self.ball_bank):
            x, y, vx, vy = self.ball_bank.x[0].tolist()
            hidden_by, visibility = None, BallVisibility.SEEN
            if not self.ball_seen:
                # a ball held in a robot's shadow stays occluded however long it is hidden
                lost = self._ball_shadow is None and self._ball_lost()
                hidden_by = None if lost else self._ball_shadow if self._ball_robots \
                    else self._hiding(self.ball_bank.x[0])
                visibility = BallVisibility.LOST if lost else BallVisibility.COASTING \
                    if hidden_by is None else BallVisibility.OCCLUDED
            ball = BallState(x, y, vx, vy, visibility, hidden_by)
        own = _report(self.own, self.own_bank.x, prediction.own_predicted, corrected.own,
                      corrected.own_collided)
        kept = updated.kept_opponents
        predicted, poses, collided = (prediction.opponent_predicted, corrected.opponents,
                                      corrected.opponents_collided)
        if len(kept) < len(predicted):  # some were dropped (kept: the others, in order)
            predicted, poses, collided = predicted[kept], poses[kept], collided[kept]
        opponents = _report(self.opponents, self.opponent_bank.x, predicted, poses, collided,
                            fresh_from=len(kept))
        return _world(frame.timestamp, frame.frame_number, own, opponents, ball,
                      corrected.contacts, association.unmatched_own, corrected.budget_hit,
                      corrected.points)


def _pairs(pairs: Pairs) -> np.ndarray:
    """(row, detection) pairs as an array (k, 2), sorted by row."""
    return np.array(sorted(pairs), dtype=np.int64).reshape(-1, 2) if pairs else _NO_PAIRS


def _detections(poses: Sequence[Pose]) -> np.ndarray:
    """Poses as rows (k, 3) of x, y, theta."""
    return np.array([(p.x, p.y, p.theta) for p in poses], dtype=float).reshape(-1, 3)


def _report(tracks: Tracks, states: np.ndarray, predicted: np.ndarray, corrected: np.ndarray,
            collided: np.ndarray, fresh_from: int | None = None) -> tuple[RobotState, ...]:
    """Every track's state for the world state; tracks from ``fresh_from`` on were born this
    frame: they have no prediction, their detection stands for it. The objects are built
    as ``_pose``, ``_velocity`` and ``_robot`` build them, written out in the loop (a call
    each would cost a world state of 5v5 some 40 calls)."""
    out = []
    fresh_from = len(tracks) if fresh_from is None else fresh_from
    rows, before, after = states.tolist(), predicted.tolist(), corrected.tolist()
    hit = collided.tolist()
    new, pose_x, pose_y, pose_theta = _new, _pose_x, _pose_y, _pose_theta
    for k, (track_id, code) in enumerate(zip(tracks.ids, tracks.state.tolist(), strict=True)):
        x, y, theta, vx, vy, omega = rows[k]
        pose = new(Pose)
        pose_x(pose, x)
        pose_y(pose, y)
        pose_theta(pose, theta)
        velocity = new(Velocity)
        _vel_x(velocity, vx)
        _vel_y(velocity, vy)
        _vel_omega(velocity, omega)
        if k >= fresh_from:
            collided_k, predicted_pose = False, pose
            corrected_pose = pose
        else:
            collided_k = hit[k]
            px, py, ptheta = before[k]
            predicted_pose = new(Pose)
            pose_x(predicted_pose, px)
            pose_y(predicted_pose, py)
            pose_theta(predicted_pose, ptheta)
            if collided_k:
                cx, cy, ctheta = after[k]
                corrected_pose = new(Pose)
                pose_x(corrected_pose, cx)
                pose_y(corrected_pose, cy)
                pose_theta(corrected_pose, ctheta)
            else:
                corrected_pose = predicted_pose
        state = new(RobotState)
        _state_id(state, track_id)
        _state_pose(state, pose)
        _state_velocity(state, velocity)
        _state_visibility(state, VISIBILITY[code])
        _state_collided(state, collided_k)
        _state_predicted(state, predicted_pose)
        _state_corrected(state, corrected_pose)
        out.append(state)
    return tuple(out)


# Builders of the world state's frozen dataclasses that set their slots directly: the same
# objects as ``Pose(x, y, theta)`` and the like, without the per-field ``object.__setattr__``
# of a frozen dataclass's ``__init__`` (half the time; a world state holds up to 5 of them per
# robot, on every frame). They skip ``__init__``, so those classes have no ``__post_init__``
# (``tests/core/estimator/test_loop_speed.py`` holds them to it).
_new = object.__new__
_pose_x, _pose_y, _pose_theta = Pose.x.__set__, Pose.y.__set__, Pose.theta.__set__
_vel_x, _vel_y, _vel_omega = Velocity.vx.__set__, Velocity.vy.__set__, Velocity.omega.__set__
(_state_id, _state_pose, _state_velocity, _state_visibility, _state_collided, _state_predicted,
 _state_corrected) = (getattr(RobotState, name).__set__ for name in (
    "id", "pose", "velocity", "visibility", "collided", "predicted", "corrected"))
_WORLD_SLOTS = tuple(getattr(WorldState, name).__set__ for name in WorldState.__slots__)
_set_possession, _set_kicks = WorldState.possession.__set__, WorldState.kicks.__set__


def _pose(x: float, y: float, theta: float) -> Pose:
    """``Pose(x, y, theta)``, built by its slots."""
    pose = _new(Pose)
    _pose_x(pose, x)
    _pose_y(pose, y)
    _pose_theta(pose, theta)
    return pose


def _velocity(vx: float, vy: float, omega: float) -> Velocity:
    """``Velocity(vx, vy, omega)``, built by its slots."""
    velocity = _new(Velocity)
    _vel_x(velocity, vx)
    _vel_y(velocity, vy)
    _vel_omega(velocity, omega)
    return velocity


def _robot(robot_id: int, pose: Pose, velocity: Velocity, visibility: Visibility,
           collided: bool, predicted: Pose, corrected: Pose) -> RobotState:
    """``RobotState(...)`` of the same arguments, built by its slots."""
    state = _new(RobotState)
    _state_id(state, robot_id)
    _state_pose(state, pose)
    _state_velocity(state, velocity)
    _state_visibility(state, visibility)
    _state_collided(state, collided)
    _state_predicted(state, predicted)
    _state_corrected(state, corrected)
    return state


def _world(timestamp: float, frame_number: int, own: tuple[RobotState, ...],
           opponents: tuple[RobotState, ...], ball: BallState | None, contacts: int,
           unmatched_own: int, budget_hit: bool,
           contact_points: tuple[tuple[float, float], ...]) -> WorldState:
    """``WorldState(...)`` of these fields (the others at their defaults), built by its
    slots."""
    (set_time, set_number, set_own, set_opponents, set_ball, set_contacts, set_unmatched,
     set_received, set_budget, set_ahead, set_points, set_doubt, set_possession,
     set_kicks) = _WORLD_SLOTS
    world = _new(WorldState)
    set_time(world, timestamp)
    set_number(world, frame_number)
    set_own(world, own)
    set_opponents(world, opponents)
    set_ball(world, ball)
    set_contacts(world, contacts)
    set_unmatched(world, unmatched_own)
    set_received(world, None)
    set_budget(world, budget_hit)
    set_ahead(world, None)
    set_points(world, contact_points)
    set_doubt(world, ())
    set_possession(world, None)
    set_kicks(world, ())
    return world
