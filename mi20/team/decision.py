"""The decision stub: turns the world state into wheel commands (pure, no I/O); with a
wiggle, robots whose ids are in doubt turn in place to show who they are (``mi20.team.wiggle``).

Policies: ``play`` (the default: the team plays the ball, one robot pushing it at the
opponents' goal and the others spread behind it, ``mi20.team.play``), ``hold`` (stand
still), ``goto`` (each robot to its own point), ``chase`` (every robot at the ball),
``collide`` (robots in pairs drive at each other and push, the scripted collision scenario
that shows the estimator keeping IDs) and ``circle`` (every robot drives a small circle
where it is: always moving, never meeting, for watchdog tests).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from mi20.checks import InvalidSetting, require
from mi20.field import Field
from mi20.geometry import MIROSOT_WHEEL_BASE
from mi20.team.control import DriveController, Wheels
from mi20.team.play import ATTACK, Aim, PlayConfig, Unstick, aims
from mi20.team.wiggle import Wiggle, WiggleConfig
from mi20.world import RobotState, Visibility, WorldState

POLICIES = ("play", "hold", "goto", "chase", "collide", "circle")
#: A robot id no robot has: its "left wheel" carries the frame number, in thousandths, so the
#: pipeline benchmark can tell which camera frame a radio frame answers.
PROBE_ID = 250
PROBE_MODULUS = 20000


@dataclass(frozen=True, slots=True)
class Target:
    """Where ``goto`` sends one own robot: its radio id and a point on the field (m)."""

    id: int
    x: float
    y: float


@dataclass(frozen=True, slots=True)
class DecisionConfig:
    """The decision stub's settings: the ``[decision]`` table of a system file.

    Attributes
    ----------
    policy : str
        One of ``POLICIES``.
    speed : float
        Driving speed (m/s), at most 3.
    probe : bool
        Add ``PROBE_ID``'s command carrying the frame number (``mi20 bench --pipeline``).
    targets : tuple of Target
        ``goto``'s targets, one per robot at most; a robot without one holds still.
    wiggle : bool
        Robots whose ids are in doubt (all at the start, one found after it was lost) turn
        in place in turn (``mi20.team.wiggle``).
    wiggle_rate : float
        Their turn rate (rad/s).
    wiggle_turn : float
        How long each turn lasts (s), left and then right.
    wiggle_rest : float
        How long they stand still after each turn (s).
    """

    policy: str = "play"
    speed: float = 1.5
    probe: bool = False
    targets: tuple[Target, ...] = ()
    wiggle: bool = False
    wiggle_rate: float = 5.0
    wiggle_turn: float = 0.3
    wiggle_rest: float = 0.15

    def __post_init__(self) -> None:
        require(self.policy in POLICIES, "policy", f"{self.policy!r} is not one of "
                + ", ".join(POLICIES))
        require(0 < self.speed <= 3.0, "speed", "must be more than 0 and at most 3 m/s")
        seen: set[int] = set()
        for k, target in enumerate(self.targets):
            require(target.id not in seen, f"targets[{k}].id",
                    f"robot {target.id} already has a target")
            seen.add(target.id)
        self.wiggle_settings()  # InvalidSetting for a bad wiggle_ value

    def wiggle_settings(self) -> WiggleConfig:
        """The wiggle's settings from the ``wiggle_`` keys (the others at their defaults)."""
        try:
            return WiggleConfig(self.wiggle_rate, self.wiggle_turn, self.wiggle_rest)
        except InvalidSetting as exc:
            raise InvalidSetting(f"wiggle_{exc.key}", exc.message) from None

    @property
    def points(self) -> dict[int, tuple[float, float]]:
        """``goto``'s points (m) by robot id."""
        return {t.id: (t.x, t.y) for t in self.targets}


class Decision:
    """One policy applied to each world state.

    Parameters
    ----------
    config : DecisionConfig
        The policy, speed, targets and wiggle.
    wheel_base : float
        The robots' (m), from the estimator's configuration: it turns a turn rate into
        wheel speeds.
    controller : DriveController, optional
        The steering; by default one for this wheel base.
    wiggle : WiggleConfig, optional
        The wiggle's settings in place of the ones ``config`` builds (for evaluations that
        vary the others); the wiggle runs only with ``config.wiggle``.
    field_ : Field, optional
        The field ``play`` plays on (its goals and walls); the 5 v 5 field by default.
    """

    def __init__(self, config: DecisionConfig, wheel_base: float = MIROSOT_WHEEL_BASE,
                 controller: DriveController | None = None,
                 wiggle: WiggleConfig | None = None, field_: Field | None = None) -> None:
        self.config = config
        self.field = field_ or Field.named("5x5")
        self.play = PlayConfig()
        self.unstick = Unstick()
        self.controller = controller or DriveController(wheel_base=wheel_base)
        self.points = config.points
        self.wiggle = (Wiggle(wiggle or config.wiggle_settings(), wheel_base) if config.wiggle
                       else None)

    def wheels(self, world: WorldState) -> dict[int, Wheels]:
        """Wheel commands for every own robot of ``world``.

        With latency compensation (``world.ahead``) the robots are taken where they will be
        when these commands act.

        Returns
        -------
        dict of int to Wheels
            By robot id; lost robots are told to stop; with ``probe``, ``PROBE_ID`` too.
        """
        out = {}
        robots = sorted(world.ahead.own if world.ahead is not None else world.own,
                        key=lambda r: r.id)
        plays = self._plays(world, robots) if self.config.policy == "play" else {}
        for k, robot in enumerate(robots):
            if robot.visibility is Visibility.LOST:
                out[robot.id] = Wheels.stop()
                continue
            if self.config.policy == "circle":  # wheels at 0.8 and 1.2 of the speed
                out[robot.id] = Wheels(0.8 * self.config.speed, 1.2 * self.config.speed)
                continue
            if self.config.policy == "play":
                aim = plays.get(robot.id)
                out[robot.id] = (Wheels.stop() if aim is None else self.unstick.wheels(
                    robot.id, robot.pose, world.timestamp, self.controller.towards(
                        robot.pose, aim.x, aim.y, self.config.speed, arrive=aim.arrive)))
                continue
            target = self._target(world, robots, k)
            out[robot.id] = (Wheels.stop() if target is None else self.controller.towards(
                robot.pose, *target, self.config.speed, arrive=self.config.policy == "goto"))
        if self.wiggle is not None:  # a robot showing who it is turns instead
            out = self.wiggle.apply(world, out)
        if self.config.probe:
            out[PROBE_ID] = Wheels((world.frame_number % PROBE_MODULUS) / 1000.0, 0.0)
        return out

    def _plays(self, world: WorldState, robots: list[RobotState]) -> dict[int, Aim]:
        """``play``'s aims for the robots not lost; none before the ball was ever seen."""
        if world.ball is None:
            return {}
        playing = [(r.id, r.pose) for r in robots if r.visibility is not Visibility.LOST]
        return aims(playing, (world.ball.x, world.ball.y), self.field, ATTACK["own"],
                    self.play)

    def _target(self, world: WorldState, robots: list[RobotState],
                k: int) -> tuple[float, float] | None:
        """Where the policy sends ``robots[k]`` (m); None: it holds still."""
        policy, robot = self.config.policy, robots[k]
        if policy == "goto":
            return self.points.get(robot.id)
        if policy == "chase":
            return None if world.ball is None else (world.ball.x, world.ball.y)
        if policy == "collide":
            partner = robots[k ^ 1] if (k ^ 1) < len(robots) else None
            if partner is None:
                return None
            # drive through the partner: aim beyond it, so the pair meets and keeps pushing
            dx, dy = partner.pose.x - robot.pose.x, partner.pose.y - robot.pose.y
            gap = math.hypot(dx, dy) or 1.0
            return partner.pose.x + 0.3 * dx / gap, partner.pose.y + 0.3 * dy / gap
        return None
