"""A game on the simulated field: its opponents play the ball (``mi20.team.play``, at our
goal), and a goal is counted and puts the ball back on the centre spot."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from mi20.sim.physics import RobotTruth, SimField, Team
from mi20.team.control import DriveController
from mi20.team.play import ATTACK, PlayConfig, Score, Unstick, aims

#: How far apart (m) the candidate spots of a kick-off are, along the centre line, when a
#: robot stands on the centre spot.
SPOT_STEP = 0.1
#: How long (s) the ball is off the field after a goal, in the referee's hand, before it is
#: put down on the centre spot.
KICK_OFF_PAUSE = 1.0
#: Where the ball waits meanwhile (m from the field's edge, beyond the walls' boxes).
OFF_FIELD = 1.0


@dataclass(slots=True)
class Match:
    """The other team and the referee of a simulated field with a ball.

    ``step`` is called once a camera frame, with the robots' truth: the opponents are
    driven on it (they are the simulator's, not ours: they see the truth, not an
    estimate); ``referee`` then counts a goal once the ball is fully inside a goal mouth,
    takes the ball off the field for ``pause`` seconds (the referee's hand: out of the
    camera's sight, ``in_play`` false, the opponents standing) and puts it down on the
    centre spot at rest (the nearest free spot on the centre line, if a robot stands
    there). The robots are not placed again: an operator's hand would do that at a real
    kick-off, and the estimator would take the jump for robots changing places; the game
    just plays on from the centre.
    """

    sim: SimField
    speed: float = 1.5
    play: PlayConfig = field(default_factory=PlayConfig)
    score: Score = field(default_factory=Score)
    pause: float = KICK_OFF_PAUSE
    back_at: float | None = None  # when the ball off the field comes back (s, sim time)
    controller: DriveController = field(init=False)
    unstick: Unstick = field(default_factory=Unstick)

    def __post_init__(self) -> None:
        self.controller = DriveController(wheel_base=self.sim.config.robot.wheel_base)

    def step(self, robots: list[RobotTruth]) -> None:
        """Drive the opponents at the ball, and on, at our goal; stop them while the ball is
        off the field."""
        ball = self.sim.ball()
        if ball is None:
            return
        team = [(r.id, r.pose) for r in robots if r.team is Team.OPPONENT]
        if not self.in_play:
            for robot_id, _ in team:
                self.sim.command(Team.OPPONENT, robot_id, 0.0, 0.0)
            return
        for robot_id, aim in aims(team, (ball.x, ball.y), self.sim.field,
                                  ATTACK["opponent"], self.play).items():
            pose = next(p for i, p in team if i == robot_id)
            wheels = self.unstick.wheels(robot_id, pose, self.sim.time, self.controller.towards(
                pose, aim.x, aim.y, self.speed, aim.arrive))
            self.sim.command(Team.OPPONENT, robot_id, wheels.left, wheels.right)

    @property
    def in_play(self) -> bool:
        """Whether the ball is on the field (not in the referee's hand after a goal)."""
        return self.back_at is None

    def referee(self, robots: list[RobotTruth]) -> str | None:
        """The team that scored now (``"own"``, ``"opponent"``), the ball then taken off the
        field; or None. A ball off the field long enough is put down on the centre line."""
        ball = self.sim.ball()
        if ball is None:
            return None
        if not self.in_play:
            if self.sim.time >= self.back_at - 1e-9:
                self.sim.place_ball(*self.kick_off_spot(robots))
                self.back_at = None
            return None
        scored = self.score.take(self.sim.field, ball.x, ball.y, self.sim.config.ball.radius)
        if scored is not None:
            self.score.take(self.sim.field, 0.0, 0.0, 0.0)  # the ball has left the goal
            if self.pause > 0:
                self.sim.place_ball(0.0, self.sim.field.width / 2 + OFF_FIELD)
                self.back_at = self.sim.time + self.pause
            else:
                self.sim.place_ball(*self.kick_off_spot(robots))
        return scored

    def kick_off_spot(self, robots: list[RobotTruth]) -> tuple[float, float]:
        """The centre spot, or the nearest point of the centre line that no robot stands
        on (the ball put down on a robot would be thrown off it)."""
        cfg = self.sim.config
        clear = math.hypot(cfg.robot.length, cfg.robot.width) / 2 + cfg.ball.radius + 0.01
        limit = self.sim.field.width / 2 - clear
        k = 0
        while SPOT_STEP * k <= limit:
            for y in ((0.0,) if k == 0 else (SPOT_STEP * k, -SPOT_STEP * k)):
                if all(math.hypot(r.pose.x, r.pose.y - y) > clear for r in robots):
                    return 0.0, y
            k += 1
        return 0.0, 0.0  # the centre line full of robots: the centre spot all the same
