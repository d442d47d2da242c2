"""The ``play`` policy: a team goes for the ball and pushes it at the other goal, one robot
on the ball and the others spread behind it; the same for both teams (the simulated
field's opponents play it too), and the score it is all for.

Own robots attack the goal at +x, the opponents the goal at -x (``ATTACK``). Where each
robot is sent (``aims``), from the robots' poses and the ball's position:

- the striker, the robot nearest the ball: behind the ball on the line ball -> goal (a
  cone opening backwards from the ball), it drives through the ball, aiming
  ``through`` beyond it; elsewhere behind the ball, it goes to the point ``behind`` the
  ball on that line (slowing to arrive there; there, if that point had to be kept off a
  wall, it pushes the ball from where it stands); level with the ball or ahead of it, to
  a point beside it first, so that it does not push the ball the wrong way;
- the robot nearest its own goal of the others: in front of that goal, level with the
  ball (within the goal's mouth);
- the rest: behind the ball, ``support`` away, alternately above and below it (and
  further out for more robots), the lowest robot taking the lowest point, so that their
  ways there do not cross.

Every point is kept ``margin`` off the walls (the striker's ``striker_margin``: it must get
behind a ball on a wall). Robots jammed, against each other or a wall, back off for a
moment (``Unstick``: the one piece of memory, kept by whoever drives them).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

from mi20.checks import require_positive
from mi20.field import Field
from mi20.geometry import Pose
from mi20.team.control import Wheels

#: Which way each team attacks along x: own robots at the goal at +x, opponents at -x.
ATTACK = {"own": 1.0, "opponent": -1.0}


@dataclass(frozen=True, slots=True)
class PlayConfig:
    """The ``play`` policy's distances (m).

    Attributes
    ----------
    behind : float
        Where the striker lines up behind the ball (centre to centre).
    through : float
        How far beyond the ball it aims while pushing.
    beside : float
        How far to the side of the ball it goes round it when level or ahead.
    cone : float
        The push cone: behind the ball, within ``cone_width + cone * distance behind`` of
        the line ball -> goal, the striker pushes.
    cone_width : float
        The cone's half width at the ball.
    support : float
        How far the supporting robots keep from the ball.
    margin : float
        How far every point keeps off the walls (a robot's centre).
    striker_margin : float
        The same for the striker's points, nearer: it must get behind a ball on a wall.
    settled : float
        The striker within this of the point behind the ball, but not in the cone (the
        point was kept off a wall): it pushes the ball from where it stands.
    """

    behind: float = 0.1
    through: float = 0.4
    beside: float = 0.15
    cone: float = 0.2
    cone_width: float = 0.04
    support: float = 0.35
    margin: float = 0.08
    striker_margin: float = 0.05
    settled: float = 0.03

    def __post_init__(self) -> None:
        require_positive(self)


@dataclass(frozen=True, slots=True)
class Aim:
    """Where one robot is sent (m), and whether it slows to stop there (``arrive``) or
    drives through it."""

    x: float
    y: float
    arrive: bool


def goal_of(field_: Field, attack: float) -> tuple[float, float]:
    """The centre of the goal line a team attacking along ``attack`` (+1 or -1) shoots at."""
    return attack * field_.length / 2, 0.0


def aims(robots: Sequence[tuple[int, Pose]], ball: tuple[float, float], field_: Field,
         attack: float, config: PlayConfig = PlayConfig()) -> dict[int, Aim]:
    """Where ``play`` sends each robot of a team attacking along ``attack`` (+1: the goal
    at +x), by id; the roles as the module says. Ties go to the lower id."""
    if not robots:
        return {}
    bx, by = ball
    ranked = sorted(robots, key=lambda r: (math.hypot(r[1].x - bx, r[1].y - by), r[0]))
    striker_id, striker = ranked[0]
    out = {striker_id: striker_aim(striker, ball, field_, attack, config)}
    rest = sorted(ranked[1:], key=lambda r: r[0])
    if rest:
        home = -attack * field_.length / 2
        keeper = min(rest, key=lambda r: (abs(r[1].x - home), r[0]))
        mouth = max(0.0, field_.goal_width / 2 - config.margin)
        out[keeper[0]] = _inside(field_, home + attack * (config.margin + 0.12),
                                 max(-mouth, min(mouth, by)), config.margin, True)
        others = [r for r in rest if r[0] != keeper[0]]
        spots = []
        for k in range(len(others)):  # alternately above and below the ball, further out
            reach = config.support * (1 + k // 2) * (1.0 if k % 2 == 0 else -1.0)
            spots.append(_inside(field_, bx - attack * config.support, by + reach,
                                 config.margin, True))
        # lowest robot to lowest spot, and so on: their ways to them do not cross
        by_height = sorted(others, key=lambda r: (r[1].y, r[0]))
        for (robot_id, _), spot in zip(by_height, sorted(spots, key=lambda a: a.y),
                                       strict=True):
            out[robot_id] = spot
    return out


def striker_aim(pose: Pose, ball: tuple[float, float], field_: Field, attack: float,
                config: PlayConfig = PlayConfig()) -> Aim:
    """Where the robot on the ball goes: through it, behind it, or round it."""
    bx, by = ball
    gx, gy = goal_of(field_, attack)
    dx, dy = gx - bx, gy - by
    norm = math.hypot(dx, dy) or 1.0
    ux, uy = dx / norm, dy / norm  # ball -> goal
    rx, ry = pose.x - bx, pose.y - by
    along = rx * ux + ry * uy  # negative: behind the ball
    across = ux * ry - uy * rx  # signed distance from the line ball -> goal
    if along < -config.cone_width / 2 and abs(across) <= config.cone_width - config.cone * along:
        return _inside(field_, bx + config.through * ux, by + config.through * uy,
                       config.striker_margin, False)
    if along < -config.cone_width / 2:
        aim = _inside(field_, bx - config.behind * ux, by - config.behind * uy,
                      config.striker_margin, True)
        if math.hypot(pose.x - aim.x, pose.y - aim.y) > config.settled:
            return aim
        # there, and still not in the cone (the point behind the ball was off the field,
        # the ball against a wall): push the ball from where it stands
        rx, ry = -rx, -ry
        reach = math.hypot(rx, ry) or 1.0
        return _inside(field_, bx + config.through * rx / reach,
                       by + config.through * ry / reach, config.striker_margin, False)
    side = 1.0 if across >= 0 else -1.0
    ways = [(bx - config.behind / 2 * ux - turn * config.beside * uy,
             by - config.behind / 2 * uy + turn * config.beside * ux) for turn in (side, -side)]
    # round the ball on the robot's side, unless a wall is nearer there
    px, py = ways[0] if (field_.clearance(*ways[0]) >= config.striker_margin
                         or field_.clearance(*ways[0]) >= field_.clearance(*ways[1])) else ways[1]
    return _inside(field_, px, py, config.striker_margin, False)


@dataclass(slots=True)
class Unstick:
    """Robots jammed (against each other or a wall, each in the other's way) back off: a
    robot told to drive that has not moved ``progress`` m in ``patience`` s reverses,
    turning, for ``backing`` s. Time is the caller's (s)."""

    patience: float = 1.0
    progress: float = 0.02
    backing: float = 0.4
    speed: float = 0.5  # m/s backwards
    _anchor: dict[int, tuple[float, float, float]] = field(default_factory=dict)
    _until: dict[int, float] = field(default_factory=dict)

    def wheels(self, robot_id: int, pose: Pose, now: float, wanted: Wheels) -> Wheels:
        """``wanted``, or the wheels backing the robot off."""
        if now < self._until.get(robot_id, -math.inf):
            return Wheels(-self.speed, -0.5 * self.speed)
        anchor = self._anchor.get(robot_id)
        if (anchor is None or wanted == Wheels.stop()
                or math.hypot(pose.x - anchor[1], pose.y - anchor[2]) > self.progress):
            self._anchor[robot_id] = (now, pose.x, pose.y)
            return wanted
        if now - anchor[0] > self.patience:
            self._until[robot_id] = now + self.backing
            self._anchor[robot_id] = (now + self.backing, pose.x, pose.y)
            return Wheels(-self.speed, -0.5 * self.speed)
        return wanted


def _inside(field_: Field, x: float, y: float, margin: float, arrive: bool) -> Aim:
    """A point kept ``margin`` off the walls (of the field's box; its corners' cuts are
    shorter than ``margin`` is wide)."""
    hx, hy = field_.length / 2 - margin, field_.width / 2 - margin
    return Aim(max(-hx, min(hx, x)), max(-hy, min(hy, y)), arrive)


@dataclass(slots=True)
class Score:
    """Goals per team, counted from the ball's true position: a goal when the ball has
    come fully inside a goal mouth (the goal at +x is the opponents': own scores there),
    once until it leaves the goal again."""

    own: int = 0
    opponents: int = 0
    _in_goal: bool = field(default=False, repr=False)

    def take(self, field_: Field, x: float, y: float, radius: float) -> str | None:
        """The team that scored with the ball here (``"own"``, ``"opponent"``), or None."""
        side = field_.goal_at(x, y, radius)
        entered = side != 0 and not self._in_goal
        self._in_goal = side != 0
        if not entered:
            return None
        if side > 0:
            self.own += 1
            return "own"
        self.opponents += 1
        return "opponent"

    def __str__(self) -> str:
        return f"{self.own}:{self.opponents}"
