"""Pre-collision correction and collision response for all robots of one frame: the API.

Each robot moves uniformly from its last state to its prediction; the walls (``Field.walls``)
are bodies of infinite mass. Two solvers take the same frame:

- ``islands`` (the default, ``mi20.collision.islands``): contact islands solved in time-of-impact
  sub-steps with sequential impulses, a fixed budget of work per frame;
- ``events`` (``mi20.collision.events``): every contact of the frame resolved one at a time,
  earliest first, until none is left: unbounded in a pile-up, kept as the reference it was
  measured against.

Both start from ``mi20.collision.broad_phase`` and end with the static separation of
``mi20.collision.separation``. ``contact_solver`` chooses one from the settings, once: the
``ContactSolver`` every frame is then given to.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from enum import StrEnum
from typing import Protocol

import numpy as np

from mi20.checks import require
from mi20.field import Wall
from mi20.geometry import Box, Pose, Vector, Velocity, moment_of_inertia


class CollisionMode(StrEnum):
    """How the estimator handles physically impossible predictions (the paper's three ways)."""

    FULL = "full"
    NO_PHYSICS = "no-physics"
    OFF = "off"


class Solver(StrEnum):
    """Which contact solver corrects a frame."""

    ISLANDS = "islands"
    EVENTS = "events"


@dataclass(frozen=True, slots=True)
class CollisionConfig:
    """Parameters of the correction; robots within ``skin`` (m) of each other touch.

    ``substeps`` (contact times per island and frame) and ``iterations`` (impulse passes per
    contact time) bound the ``islands`` solver; ``events_per_robot`` and ``impulses_per_pair``
    the ``events`` one; ``separation_passes`` both solvers' static separation.
    """

    mode: CollisionMode = CollisionMode.FULL
    solver: Solver = Solver.ISLANDS
    restitution: float = 0.05
    wall_restitution: float = 0.3
    walls: bool = True
    refinements: int = 2
    skin: float = 1e-10
    substeps: int = 8
    iterations: int = 8
    separation_passes: int = 20
    events_per_robot: int = 16
    impulses_per_pair: int = 12

    def __post_init__(self) -> None:
        object.__setattr__(self, "mode", CollisionMode(self.mode))
        object.__setattr__(self, "solver", Solver(self.solver))
        for name in ("restitution", "wall_restitution"):
            require(0.0 <= getattr(self, name) <= 1.0, name, "must lie in [0, 1]")
        require(self.refinements >= 0, "refinements", "cannot be negative")
        for name in ("substeps", "iterations", "separation_passes", "events_per_robot",
                     "impulses_per_pair"):
            require(getattr(self, name) >= 1, name, "must be at least 1")
        require(0.0 <= self.skin < 1e-6, "skin", "must lie in [0, 1e-6) m")


@dataclass(frozen=True, slots=True)
class MovingBody:
    """A robot during one frame: from its last state to its (uncorrected) prediction."""

    box: Box
    mass: float
    last: Pose
    pred: Pose
    velocity: Velocity


@dataclass(frozen=True, slots=True)
class ContactEvent:
    """One resolved contact: bodies ``a`` and ``b`` (None for a wall) at fraction t, with the
    contact point and the normal (unit, from b towards a)."""

    a: int
    b: int | None
    t: float
    point: Vector
    normal: Vector


@dataclass(frozen=True, slots=True)
class CorrectedBody:
    """A robot's corrected prediction, and whether a contact changed it this frame."""

    pose: Pose
    velocity: Velocity
    collided: bool


@dataclass(frozen=True, slots=True)
class Correction:
    """Result of one frame's correction, in the order the bodies were given: ``resolved``
    contacts (impulses and separations), and whether a solver's budget ran out."""

    bodies: tuple[CorrectedBody, ...]
    contacts: tuple[ContactEvent, ...]
    resolved: int = 0
    budget_hit: bool = False


@dataclass(frozen=True, slots=True)
class FrameBodies:
    """The robots of one frame as arrays (n,) and (n, 3): what the solvers work on. The
    inverse mass and inertia are 0 for a robot of infinite mass."""

    half_length: np.ndarray
    half_width: np.ndarray
    inverse_mass: np.ndarray
    inverse_inertia: np.ndarray
    last: np.ndarray
    pred: np.ndarray
    velocity: np.ndarray

    @classmethod
    def of(cls, bodies: Sequence[MovingBody]) -> FrameBodies:
        def rows(values) -> np.ndarray:
            return np.array(values, dtype=float).reshape(-1, 3)

        return cls(np.array([b.box.half_length for b in bodies], dtype=float),
                   np.array([b.box.half_width for b in bodies], dtype=float),
                   np.array([inverse(b.mass) for b in bodies], dtype=float),
                   np.array([inverse(moment_of_inertia(b.mass, b.box)) for b in bodies],
                            dtype=float),
                   rows([(b.last.x, b.last.y, b.last.theta) for b in bodies]),
                   rows([(b.pred.x, b.pred.y, b.pred.theta) for b in bodies]),
                   rows([(b.velocity.vx, b.velocity.vy, b.velocity.omega) for b in bodies]))

    def arrays(self) -> tuple[np.ndarray, ...]:
        """The arrays in the order the solvers' kernels take them."""
        return (self.half_length, self.half_width, self.inverse_mass, self.inverse_inertia,
                self.last, self.pred, self.velocity)


def inverse(value: float) -> float:
    """1 / value, and 0 for an infinite mass or inertia."""
    return 0.0 if math.isinf(value) else 1.0 / value


@dataclass(frozen=True, slots=True)
class FrameCorrection:
    """A solver's answer for ``FrameBodies``: corrected poses and velocities (n, 3), which
    robots a contact changed, the contacts as records (k, 7: a, b (-1 for a wall), t, point
    x, y, normal x, y), how many contacts were resolved and whether a budget ran out."""

    pose: np.ndarray
    velocity: np.ndarray
    collided: np.ndarray
    records: np.ndarray
    resolved: int
    budget_hit: bool


#: Contact records kept per frame (all are counted in ``resolved``).
MAX_CONTACT_RECORDS = 256


@dataclass(frozen=True, slots=True)
class WallBodies:
    """The walls' boxes as the solvers take them (built once per field): half sizes (m,)
    and poses (m, 3)."""

    half_length: np.ndarray
    half_width: np.ndarray
    pose: np.ndarray

    @classmethod
    def of(cls, walls: Sequence[Wall]) -> WallBodies:
        return cls(np.array([w.box.half_length for w in walls], dtype=float),
                   np.array([w.box.half_width for w in walls], dtype=float),
                   np.array([(w.pose.x, w.pose.y, w.pose.theta) for w in walls],
                            dtype=float).reshape(-1, 3))

    def arrays(self) -> tuple[np.ndarray, ...]:
        """The arrays in the order the solvers' kernels take them."""
        return self.half_length, self.half_width, self.pose


NO_WALLS = WallBodies.of(())


class SolveFrame(Protocol):
    """A solver's kernel, ``solve_frame`` of ``mi20.collision.islands`` or ``events``: the
    robots' and the walls' arrays (``FrameBodies.arrays``, ``WallBodies.arrays``), the step
    (s), the contact model and the budget in; pose, velocity, collided, records, resolved and
    budget hit out."""

    def __call__(self, robots: tuple[np.ndarray, ...], walls: tuple[np.ndarray, ...],
                 dt: float, model: tuple, limits: tuple[int, int, int, int]) -> tuple: ...


class ContactSolver(Protocol):
    """What corrects the contacts of one frame: made once from the settings
    (``contact_solver``), then called on every frame."""

    def __call__(self, bodies: FrameBodies, dt: float, walls: WallBodies) -> FrameCorrection: ...


def uncorrected(bodies: FrameBodies, dt: float = 0.0, walls: WallBodies = NO_WALLS
                ) -> FrameCorrection:
    """The frame as predicted: what the solver of mode ``off`` (and any of an empty frame)
    answers."""
    n = bodies.last.shape[0]
    return FrameCorrection(bodies.pred.copy(), bodies.velocity.copy(), np.zeros(n, dtype=bool),
                           np.zeros((0, 7)), 0, False)


@dataclass(frozen=True, slots=True)
class KernelSolver:
    """A contact solver: its kernel with the contact model and budget of the settings, fixed
    when it is made.

    Parameters
    ----------
    solve_frame : SolveFrame
        The kernel.
    model : tuple
        ``(physics, restitution, wall_restitution, refinements, skin)``.
    limits : tuple of int
        The kernel's budget and the contact records kept (``MAX_CONTACT_RECORDS``).
    walls : bool
        Whether the walls take part (``CollisionConfig.walls``).
    """

    solve_frame: SolveFrame
    model: tuple[bool, float, float, int, float]
    limits: tuple[int, int, int, int]
    walls: bool = True

    def __call__(self, bodies: FrameBodies, dt: float, walls: WallBodies) -> FrameCorrection:
        if bodies.last.shape[0] == 0:
            return uncorrected(bodies)
        if not self.walls:
            walls = NO_WALLS
        pose, velocity, collided, records, resolved, budget_hit = self.solve_frame(
            bodies.arrays(), walls.arrays(), dt, self.model, self.limits)
        return FrameCorrection(pose, velocity, collided, records, int(resolved),
                               bool(budget_hit))


def contact_solver(settings: CollisionConfig) -> ContactSolver:
    """The contact solver the settings choose, with their contact model and budget.

    The one place a solver is chosen: ``uncorrected`` in mode ``off``, else the kernel of
    ``settings.solver``. Its module is imported here, so processes that never correct a
    frame never load numba.
    """
    if settings.mode is CollisionMode.OFF:
        return uncorrected
    model = (settings.mode is CollisionMode.FULL, settings.restitution,
             settings.wall_restitution, settings.refinements, settings.skin)
    if settings.solver is Solver.EVENTS:
        from mi20.collision import events

        return KernelSolver(events.solve_frame, model,
                            (settings.events_per_robot, settings.impulses_per_pair,
                             settings.separation_passes, MAX_CONTACT_RECORDS), settings.walls)
    from mi20.collision import islands

    return KernelSolver(islands.solve_frame, model,
                        (settings.substeps, settings.iterations, settings.separation_passes,
                         MAX_CONTACT_RECORDS), settings.walls)


def correct_frame(bodies: FrameBodies, dt: float, settings: CollisionConfig,
                  walls: WallBodies | Sequence[Wall] = NO_WALLS) -> FrameCorrection:
    """Correct every prediction for robots overlapping each other or the walls.

    The solver is made from the settings on every call; a caller correcting many frames
    makes it once instead (``contact_solver``), as the estimator does.

    Parameters
    ----------
    bodies : FrameBodies
        The robots of the frame, n of them.
    dt : float
        The frame's step (s).
    settings : CollisionConfig
        Mode, solver, contact model and budget.
    walls : WallBodies or sequence of Wall
        The field's walls (ignored when ``settings.walls`` is False).

    Returns
    -------
    FrameCorrection
        Corrected poses and velocities (n, 3), in the order the robots were given.
    """
    if not isinstance(walls, WallBodies):
        walls = WallBodies.of(walls)
    return contact_solver(settings)(bodies, dt, walls)


def correct(bodies: Sequence[MovingBody], dt: float, settings: CollisionConfig,
            walls: Sequence[Wall] = ()) -> Correction:
    """``correct_frame`` for robots given one by one: the readable form, for tests and tools."""
    result = correct_frame(FrameBodies.of(bodies), dt, settings, walls)
    out = tuple(CorrectedBody(Pose(*map(float, p)), Velocity(*map(float, v)), bool(c))
                for p, v, c in zip(result.pose, result.velocity, result.collided, strict=True))
    contacts = tuple(
        ContactEvent(int(a), None if b < 0 else int(b), float(t), (float(px), float(py)),
                     (float(nx), float(ny)))
        for a, b, t, px, py, nx, ny in result.records)
    return Correction(out, contacts, result.resolved, result.budget_hit)
