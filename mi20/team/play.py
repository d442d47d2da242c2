"""The ``play`` policy: a team goes for the ball and pushes it at the other goal, one robot
on the ball and the others spread behind it; the same for both teams (the simulated
field's opponents play it too), and the score it is all for.

Own robots attack the goal at +x, the opponents the goal at -x (``ATTACK``). Where each
robot is sent (``aims``), from the robots' poses and the ball's position:

- the striker, the robot nearest the ball: behind the ball on the line ball -> goal (a
  cone opening backwards from the ball), it drives through the ball, aiming
  ``through`` beyond it; elsewhere behind the ball, it goes to the point ``behind`` the
  ball on that line (slowing to arrive there); level with the ball or ahead of it, to a
  point beside it first, so that it does not push the ball the wrong way;
- the robot nearest its own goal of the others: in front of that goal, level with the
  ball (within the goal's mouth);
- the rest: beside and behind the ball, ``support`` away, alternately on each side.

Every point is kept ``margin`` off the walls.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

from mi20.checks import require_positive
from mi20.field import Field
from mi20.geometry import Pose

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
    """

    behind: float = 0.1
    through: float = 0.25
    beside: float = 0.15
    cone: float = 0.2
    cone_width: float = 0.04
    support: float = 0.35
    margin: float = 0.08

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
        side = 1.0
        for k, (robot_id, _) in enumerate(r for r in rest if r[0] != keeper[0]):
            reach = config.support * (1 + k // 2)
            out[robot_id] = _inside(field_, bx - attack * config.support, by + side * reach,
                                    config.margin, True)
            side = -side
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
                       config.margin, False)
    if along < -config.cone_width / 2:
        return _inside(field_, bx - config.behind * ux, by - config.behind * uy,
                       config.margin, True)
    side = 1.0 if across >= 0 else -1.0
    for turn in (side, -side):  # round the ball on the robot's side, unless a wall is there
        px = bx - config.behind / 2 * ux - turn * config.beside * uy
        py = by - config.behind / 2 * uy + turn * config.beside * ux
        if field_.clearance(px, py) >= config.margin:
            break
    return _inside(field_, px, py, config.margin, False)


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
