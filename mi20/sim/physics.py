"""The simulated field: a pymunk world of walls, differential-drive robots and a golf ball,
top-down and stepped at a fixed rate, no wall clock (``docs/notes/simulation.md``, "The
physics")."""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass, field
from enum import StrEnum

import pymunk
from pymunk._chipmunk import lib as _chipmunk

from mi20.checks import require_positive
from mi20.field import Field
from mi20.geometry import MIROSOT_WHEEL_BASE, Pose, Velocity, wrap_angle

#: Gravity on the floor, for friction forces (m/s^2).
GRAVITY = 9.81
# Chipmunk's C functions behind pymunk's properties, called directly on the bodies' handles:
# the motors set two values on every robot 600 times a second, the space steps 1200 times,
# and each property or ``Space.step`` costs a Python call (and a Vec2d) around the same C
# call (docs/notes/simulation.md, "Step rates")
_GET_ANGLE = _chipmunk.cpBodyGetAngle
_SET_VELOCITY = _chipmunk.cpBodySetVelocity
_SET_ANGULAR_VELOCITY = _chipmunk.cpBodySetAngularVelocity
_GET_POSITION = _chipmunk.cpBodyGetPosition
_GET_VELOCITY = _chipmunk.cpBodyGetVelocity
_GET_ANGULAR_VELOCITY = _chipmunk.cpBodyGetAngularVelocity
_ARBITER_COUNT = _chipmunk.cpArbiterGetCount
_SPACE_STEP = _chipmunk.cpSpaceStep
# the shapes' collision types, so that the ball's contacts can be told apart (and set)
_BALL, _ROBOT, _WALL = 1, 2, 3


class Team(StrEnum):
    """Which side a robot plays for: own (the estimator keeps their ids) or opponent."""

    OWN = "own"
    OPPONENT = "opponent"


@dataclass(frozen=True, slots=True)
class SimRobotConfig:
    """A MiroSoT robot: 7.5 cm cube, about 0.5 kg, two wheels, top speed about 2 m/s.

    Attributes
    ----------
    length, width : float
        Along its heading and across it (m: 7.5 x 8.0 cm when the wheels stand proud of the
        sides).
    mass : float
        Its mass (kg).
    wheel_base : float
        Distance between its wheels (m).
    top_speed : float
        A wheel's top speed (m/s).
    motor_time_constant : float
        The motors' time constant, how quickly the wheels follow a command (s).
    tyre_friction : float
        Coefficient of the tyres on the floor: it sets the largest force they transmit,
        forwards and sideways, so it limits acceleration and how hard a robot pushes or
        resists a shove.
    body_friction, elasticity : float
        Its body's against other bodies.
    command_delay : float
        How long after a command arrives the wheels act on it (s).
    """

    length: float = 0.075
    width: float = 0.075
    mass: float = 0.5
    wheel_base: float = MIROSOT_WHEEL_BASE
    top_speed: float = 2.0
    motor_time_constant: float = 0.05
    tyre_friction: float = 0.8
    body_friction: float = 0.2
    elasticity: float = 0.0
    command_delay: float = 0.0

    def __post_init__(self) -> None:
        require_positive(self, "length", "width", "mass", "wheel_base", "top_speed",
                         "motor_time_constant", "tyre_friction")
        if not (self.body_friction >= 0 and 0 <= self.elasticity <= 1
                and self.command_delay >= 0):
            raise ValueError("body_friction and command_delay cannot be negative, "
                             "elasticity must lie in [0, 1]")


@dataclass(frozen=True, slots=True)
class SimBallConfig:
    """A golf ball: 42.7 mm, 46 g, rolling to a stop at ``rolling_deceleration`` m/s^2.

    Its bounce off a body is pymunk's product of the two shapes' ``elasticity`` (and
    friction, the ball's 0.1 times the other's), unless a pair is set here: ``robot_restitution``
    and ``robot_friction`` off a robot, ``wall_restitution`` and ``wall_friction`` off a wall
    (None: the product), set on each contact (pymunk's ``pre_solve``), so that a run can draw
    them apart from the robots' own elasticity.
    """

    radius: float = 0.02135
    mass: float = 0.046
    rolling_deceleration: float = 0.4
    elasticity: float = 0.6
    robot_restitution: float | None = None
    robot_friction: float | None = None
    wall_restitution: float | None = None
    wall_friction: float | None = None

    def __post_init__(self) -> None:
        require_positive(self, "radius", "mass", "rolling_deceleration", "elasticity")
        for name in ("robot_restitution", "robot_friction", "wall_restitution",
                     "wall_friction"):
            value = getattr(self, name)
            if value is not None and not value >= 0:
                raise ValueError(f"{name} cannot be negative")


@dataclass(frozen=True, slots=True)
class SimConfig:
    """The physics world: ``physics_rate`` steps per second (at least 500), the motors and
    tyres updated every ``control_steps`` steps (``docs/notes/simulation.md``, "Step
    rates"), the walls' ``wall_elasticity``, and the robots' and ball's defaults."""

    physics_rate: float = 1200.0
    control_steps: int = 2
    wall_elasticity: float = 0.3
    robot: SimRobotConfig = field(default_factory=SimRobotConfig)
    ball: SimBallConfig = field(default_factory=SimBallConfig)

    def __post_init__(self) -> None:
        if self.physics_rate < 500.0:
            raise ValueError("physics_rate must be at least 500 steps per second")
        if self.control_steps < 1:
            raise ValueError("control_steps must be at least 1")


@dataclass(frozen=True, slots=True)
class RobotTruth:
    """Where a simulated robot really is and how it really moves."""

    team: Team
    id: int
    pose: Pose
    velocity: Velocity


@dataclass(frozen=True, slots=True)
class BallTruth:
    """Where the simulated ball really is (m) and how fast it rolls (m/s)."""

    x: float
    y: float
    vx: float
    vy: float


@dataclass(slots=True)
class _Robot:
    """A robot's pymunk bodies, its wheels' state and the commands on their way to them."""

    team: Team
    id: int
    config: SimRobotConfig
    body: pymunk.Body
    ground: pymunk.Body
    shape: pymunk.Poly
    lag: float  # how far the wheels close on their command in one control step
    top_speed: float = 0.0  # the config's, at hand
    turn: float = 0.0  # 1 / wheel base
    left: float = 0.0  # wheel speeds now (m/s)
    right: float = 0.0
    command: tuple[float, float] = (0.0, 0.0)  # the one the wheels act on, within top speed
    resting: bool = False  # wheels and ground body at exactly zero: nothing to drive
    pending: deque[tuple[float, tuple[float, float]]] = field(default_factory=deque)
    body_c: object = None  # the bodies' Chipmunk handles, for its functions
    ground_c: object = None


class SimField:
    """The simulated field with its robots and ball, stepped at a fixed rate.

    Parameters
    ----------
    field_ : Field
        The field, whose walls become static boxes.
    own, opponents : mapping of int to Pose
        Each team's robots by id, at their start poses.
    ball : tuple of float, optional
        Where the ball starts (m); None: no ball.
    config : SimConfig, optional
        The physics; the defaults if None.
    robots : mapping of (Team, int) to SimRobotConfig, optional
        Robots whose physics differ from ``config.robot``.
    """

    def __init__(
        self,
        field_: Field,
        own: Mapping[int, Pose],
        opponents: Mapping[int, Pose] | None = None,
        ball: tuple[float, float] | None = None,
        config: SimConfig | None = None,
        robots: Mapping[tuple[Team, int], SimRobotConfig] | None = None,
    ) -> None:
        self.config = config or SimConfig()
        self._configs = dict(robots or {})
        self.field = field_
        self.time = 0.0
        self._steps = 0
        self.step_length = 1.0 / self.config.physics_rate
        self.space = pymunk.Space()
        self.space.gravity = (0.0, 0.0)
        self.space.iterations = 20
        self.space.collision_slop = 0.0002  # pymunk's default is 0.1 (units): 10 cm here
        self.space.collision_bias = 0.5**600  # push overlaps apart: half of one per 1/600 s
        self._add_walls()
        self._robots: dict[tuple[Team, int], _Robot] = {}
        for robot_id, pose in own.items():
            self._add_robot(Team.OWN, robot_id, pose)
        for robot_id, pose in (opponents or {}).items():
            self._add_robot(Team.OPPONENT, robot_id, pose)
        self._order = sorted(self._robots.items())  # own robots first, by id
        self._by_shape = {robot.shape: key for key, robot in self._robots.items()}
        # per robot touching the ball since the last call: its fastest approach (m/s)
        self._ball_touched: dict[tuple[Team, int], float] = {}
        self._ball = self._add_ball(*ball) if ball is not None else None

    # -- building -----------------------------------------------------------------------
    def _add_walls(self) -> None:
        """The field's walls (goals and corner triangles included) as static boxes: the same
        boxes the estimator's correction sees behind each edge of the boundary."""
        for wall in self.field.walls:
            corners = wall.box.corners(wall.pose)
            shape = pymunk.Poly(self.space.static_body, corners, radius=0.0)
            shape.elasticity = self.config.wall_elasticity
            shape.friction = 0.2
            shape.collision_type = _WALL
            self.space.add(shape)

    def _add_robot(self, team: Team, robot_id: int, pose: Pose) -> None:
        """A robot body pulled by its kinematic ground body through joints as strong as its
        tyres' grip (pymunk's tank recipe)."""
        cfg = self._configs.get((team, robot_id), self.config.robot)
        moment = pymunk.moment_for_box(cfg.mass, (cfg.length, cfg.width))
        body = pymunk.Body(cfg.mass, moment)
        body.position, body.angle = (pose.x, pose.y), pose.theta
        shape = pymunk.Poly.create_box(body, (cfg.length, cfg.width), 0.0)
        shape.friction, shape.elasticity = cfg.body_friction, cfg.elasticity
        shape.collision_type = _ROBOT
        ground = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        ground.position, ground.angle = body.position, body.angle
        traction = cfg.tyre_friction * cfg.mass * GRAVITY
        pivot = pymunk.PivotJoint(ground, body, (0.0, 0.0), (0.0, 0.0))
        pivot.max_bias, pivot.max_force = 0.0, traction
        gear = pymunk.GearJoint(ground, body, 0.0, 1.0)
        # turning: the same tyres, acting at half the wheel base from the centre
        gear.max_bias, gear.max_force = 0.0, traction * cfg.wheel_base / 2
        self.space.add(body, shape, ground, pivot, gear)
        lag = -math.expm1(-self.step_length * self.config.control_steps
                          / cfg.motor_time_constant)
        self._robots[(team, robot_id)] = _Robot(team, robot_id, cfg, body, ground, shape, lag,
                                                cfg.top_speed, 1.0 / cfg.wheel_base,
                                                body_c=body._body, ground_c=ground._body)

    def _add_ball(self, x: float, y: float) -> pymunk.Body:
        """The ball, held back by a pivot to the still floor as strong as its rolling
        friction."""
        cfg = self.config.ball
        body = pymunk.Body(cfg.mass, pymunk.moment_for_circle(cfg.mass, 0.0, cfg.radius))
        body.position = (x, y)
        shape = pymunk.Circle(body, cfg.radius)
        shape.elasticity, shape.friction = cfg.elasticity, 0.1
        shape.collision_type = _BALL
        rolling = pymunk.PivotJoint(self.space.static_body, body, (0.0, 0.0), (0.0, 0.0))
        rolling.max_bias, rolling.max_force = 0.0, cfg.mass * cfg.rolling_deceleration
        self.space.add(body, shape, rolling)
        self.space.on_collision(_BALL, _ROBOT, pre_solve=self._ball_on_robot)
        if cfg.wall_restitution is not None or cfg.wall_friction is not None:
            self.space.on_collision(_BALL, _WALL, pre_solve=self._ball_on_wall)
        return body

    def _ball_on_robot(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: object) -> None:
        """Each physics step the ball touches a robot: the robot noted (the contacts' truth,
        ``ball_contacts``) with its speed towards the ball's centre before this step's
        impulses (``ball_approaches``), and the pair's bounce and friction set if the ball
        has them."""
        a, b = arbiter.shapes
        robot_shape, ball_shape = (b, a) if a.collision_type == _BALL else (a, b)
        key = self._by_shape.get(robot_shape)
        if key is not None:
            body, ball = robot_shape.body, ball_shape.body
            dx, dy = ball.position.x - body.position.x, ball.position.y - body.position.y
            norm = math.hypot(dx, dy) or 1.0
            approach = (body.velocity.x * dx + body.velocity.y * dy) / norm
            self._ball_touched[key] = max(approach, self._ball_touched.get(key, -math.inf))
        cfg = self.config.ball
        if cfg.robot_restitution is not None:
            arbiter.restitution = cfg.robot_restitution
        if cfg.robot_friction is not None:
            arbiter.friction = cfg.robot_friction

    def _ball_on_wall(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: object) -> None:
        """Each physics step the ball touches a wall: the pair's bounce and friction."""
        cfg = self.config.ball
        if cfg.wall_restitution is not None:
            arbiter.restitution = cfg.wall_restitution
        if cfg.wall_friction is not None:
            arbiter.friction = cfg.wall_friction

    # -- driving ------------------------------------------------------------------------
    def command(self, team: Team, robot_id: int, v_left: float, v_right: float) -> None:
        """Set a robot's wheel velocity command (m/s), as the radio would; its wheels act on
        it after the robot's command delay."""
        robot = self._robots[(Team(team), robot_id)]
        top = robot.top_speed  # clamped here once, not at each of the motors' updates
        left, right = float(v_left), float(v_right)
        wheels = (top if left > top else -top if left < -top else left,
                  top if right > top else -top if right < -top else right)
        if robot.config.command_delay <= 0.0:
            robot.command = wheels
        else:
            robot.pending.append((self.time + robot.config.command_delay, wheels))

    def config_of(self, team: Team, robot_id: int) -> SimRobotConfig:
        """The physics of one robot."""
        return self._robots[(Team(team), robot_id)].config

    def place(self, team: Team, robot_id: int, pose: Pose) -> None:
        """Lift a robot and put it down at ``pose``, at rest (the referee's hand): its
        wheels stop, and commands still on their way are dropped."""
        robot = self._robots[(Team(team), robot_id)]
        for body in (robot.body, robot.ground):
            body.position, body.angle = (pose.x, pose.y), pose.theta
            body.velocity, body.angular_velocity = (0.0, 0.0), 0.0
        robot.left = robot.right = 0.0
        robot.command = (0.0, 0.0)
        robot.pending.clear()
        robot.resting = False
        self.space.reindex_shapes_for_body(robot.body)

    def kick_ball(self, vx: float, vy: float) -> None:
        """Give the ball a velocity (m/s), for scenarios."""
        if self._ball is not None:
            self._ball.velocity = (vx, vy)

    def place_ball(self, x: float, y: float) -> None:
        """Put the ball down at (x, y) m, at rest (a kick-off)."""
        if self._ball is not None:
            self._ball.position, self._ball.velocity = (x, y), (0.0, 0.0)
            self._ball.angular_velocity = 0.0
            self.space.reindex_shapes_for_body(self._ball)

    def advance(self, duration: float) -> None:
        """Run the physics for ``duration`` seconds in fixed steps (the last one whole)."""
        length, every = self.step_length, self.config.control_steps
        space, handle = self.space, self.space._space
        # pymunk's own step does what its Python side has queued (the checks of new bodies);
        # after that, each step is Chipmunk's alone (the space is not threaded), called on
        # the space's handle
        queued = bool(space._bodies_to_check or space._add_later or space._remove_later
                      or space._post_step_callbacks)
        for _ in range(max(0, round(duration / length))):
            if self._steps % every == 0:
                self._drive(length * every)
            if queued:
                space.step(length)
                queued = False
            else:
                _SPACE_STEP(handle, length)
            self._steps += 1
            self.time += length

    def _drive(self, span: float) -> None:
        """The motors follow their commands (the wheels close ``lag`` of the way in
        ``span``), and each ground body takes its robot's heading and wheel speeds: the
        tyres then pull the robot along, up to their grip."""
        now = self.time + 1e-12
        cos, sin = math.cos, math.sin
        for robot in self._robots.values():
            pending = robot.pending
            while pending and pending[0][0] <= now:
                robot.command = pending.popleft()[1]
            if robot.resting and robot.command == (0.0, 0.0):
                continue  # standing still (an idle opponent): setting zeros again is a no-op
            left, right = robot.command
            robot.left = wheel_l = robot.left + (left - robot.left) * robot.lag
            robot.right = wheel_r = robot.right + (right - robot.right) * robot.lag
            forward = (wheel_l + wheel_r) / 2
            angle = _GET_ANGLE(robot.body_c)
            _SET_VELOCITY(robot.ground_c, (cos(angle) * forward, sin(angle) * forward))
            _SET_ANGULAR_VELOCITY(robot.ground_c, (wheel_r - wheel_l) * robot.turn)
            robot.resting = wheel_l == 0.0 and wheel_r == 0.0

    # -- what is true -------------------------------------------------------------------
    def robots(self) -> list[RobotTruth]:
        """Every robot's true pose and velocity, own robots first, by id."""
        out = []
        for (team, robot_id), robot in self._order:
            b = robot.body_c
            p, v = _GET_POSITION(b), _GET_VELOCITY(b)
            out.append(RobotTruth(team, robot_id, Pose(p.x, p.y, wrap_angle(_GET_ANGLE(b))),
                                  Velocity(v.x, v.y, _GET_ANGULAR_VELOCITY(b))))
        return out

    def ball(self) -> BallTruth | None:
        """The ball's true position and velocity, or None on a field without one."""
        if self._ball is None:
            return None
        p, v = self._ball.position, self._ball.velocity
        return BallTruth(p.x, p.y, v.x, v.y)

    def ball_contacts(self) -> set[tuple[Team, int]]:
        """The robots that touched the ball in any physics step since the last call (from
        pymunk's collisions, so a bounce shorter than a frame is not missed)."""
        return set(self.ball_approaches())

    def ball_approaches(self) -> dict[tuple[Team, int], float]:
        """``ball_contacts`` with, per robot, its fastest speed towards the ball's centre
        (m/s; its centre's velocity along the line to the ball's) in the steps it touched
        it, each read before that step's impulses: a robot driving into the ball is counted
        at the speed it met it, not the one the collision left it with."""
        touched, self._ball_touched = self._ball_touched, {}
        return touched

    def contacts(self) -> set[tuple[tuple[Team, int], tuple[Team, int]]]:
        """Pairs of robots touching each other now (from pymunk's arbiters)."""
        by_shape, pairs = self._by_shape, set()

        def note(arbiter: pymunk.Arbiter, key: tuple[Team, int], shape: pymunk.Shape) -> None:
            a, b = arbiter.shapes
            other = by_shape.get(b if a is shape else a)
            if other is not None and _ARBITER_COUNT(arbiter._arbiter):
                pairs.add(tuple(sorted((key, other))))

        for key, robot in self._robots.items():
            robot.body.each_arbiter(note, key, robot.shape)
        return pairs

    def ball_touches(self) -> set[tuple[Team, int]]:
        """The robots touching the ball now (from pymunk's arbiters); none without a ball."""
        if self._ball is None:
            return set()
        by_shape, touching = self._by_shape, set()

        def note(arbiter: pymunk.Arbiter) -> None:
            for shape in arbiter.shapes:
                key = by_shape.get(shape)
                if key is not None and _ARBITER_COUNT(arbiter._arbiter):
                    touching.add(key)

        self._ball.each_arbiter(note)
        return touching
