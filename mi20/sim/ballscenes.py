"""How the ball scenarios' robots meet the ball: a seed's random generator and the field in,
a setup out (``docs/evaluation.md``, "The ball suite").

A ball rolling into a robot's side, a robot at full speed into the ball, a push along a
curve, the ball squeezed, hidden, crossed by a crowd, and kicked at goal.
"""

from __future__ import annotations

import math

import numpy as np

from mi20.field import Field
from mi20.geometry import Pose
from mi20.sim.physics import SimBallConfig, SimRobotConfig, Team
from mi20.sim.plans import KickPlan, Plan, Setup, along, converge, own
from mi20.team.control import Wheels

#: Where the ball rests against a robot's front: its centre this far ahead of the robot's
#: (m: half a robot, the ball's radius and 1 mm).
AT_FRONT = SimRobotConfig().length / 2 + SimBallConfig().radius + 0.001
#: A robot's top speed in these scenes (m/s).
FULL_SPEED = 2.0


def _spot(rng: np.random.Generator, reach: float = 0.3) -> tuple[float, float]:
    """A point near the centre (m)."""
    return rng.uniform(-reach, reach), rng.uniform(-reach * 0.7, reach * 0.7)


def _rolling(rng: np.random.Generator, target: tuple[float, float], heading: float,
             distance: float, speed: float) -> tuple[tuple[float, float], tuple[float, float]]:
    """A ball starting ``distance`` short of ``target`` along ``heading``, rolling at it at
    ``speed``: its start (m) and velocity (m/s)."""
    start = along(target, heading, -distance)
    return start, (speed * math.cos(heading), speed * math.sin(heading))


def shot_at_robot(rng: np.random.Generator, field_: Field) -> Setup:
    """A ball rolls at 1-2.5 m/s into a robot's side; the robot stands still or drives on
    along its heading at 0.2-0.6 m/s."""
    centre, heading = _spot(rng), rng.uniform(0.0, math.tau)
    driving = rng.random() < 0.5
    speed = rng.uniform(0.2, 0.6) if driving else 0.0
    shot_speed, distance = rng.uniform(1.0, 2.5), rng.uniform(0.35, 0.6)
    arrive = distance / shot_speed
    # aim at where the robot's side will be, a little off its middle
    hit = along(centre, heading, speed * max(0.0, arrive - 0.1) + rng.uniform(-0.02, 0.02))
    side = heading + (math.pi / 2 if rng.random() < 0.5 else -math.pi / 2)
    ball, velocity = _rolling(rng, hit, side + math.pi + rng.uniform(-0.4, 0.4), distance,
                              shot_speed)
    plan = Plan(Pose(*centre, heading), along(centre, heading, 1.0), speed, 0.0,
                2.0 if driving else 0.0)
    return Setup({(Team.OWN, 1): plan}, ball=ball, duration=arrive + 0.9,
                 ball_velocity=velocity)


def robot_hits_ball(rng: np.random.Generator, field_: Field) -> Setup:
    """A robot at full speed into a still or slowly rolling ball, then braking, reversing
    or following through."""
    meet_at, heading = _spot(rng, 0.25), rng.uniform(0.0, math.tau)
    setup = converge(rng, field_, meet_at, [heading], [FULL_SPEED], own(1), lead=0.55,
                     push=0.0, jitter=0.05)
    plan = setup.plans[(Team.OWN, 1)]
    meet = plan.stop  # when it reaches the meeting point
    ball, velocity = meet_at, (0.0, 0.0)
    if rng.random() < 0.5:  # rolling slowly towards the robot or away from it, to meet it
        direction = heading + rng.uniform(-0.5, 0.5) + (math.pi if rng.random() < 0.5 else 0)
        speed = rng.uniform(0.1, 0.4)
        velocity = (speed * math.cos(direction), speed * math.sin(direction))
        ball = (meet_at[0] - velocity[0] * meet, meet_at[1] - velocity[1] * meet)
    end = rng.integers(3)  # 0 brake, 1 reverse, 2 follow through
    after = meet + rng.uniform(0.05, 0.2)
    if end == 2:
        plan = Plan(plan.start, plan.through, plan.speed, plan.go, after + 0.4)
    else:
        then = (after + 0.5, Wheels(-1.0, -1.0)) if end == 1 else None
        plan = Plan(plan.start, plan.through, plan.speed, plan.go, after, then=then)
    return Setup({(Team.OWN, 1): plan}, ball=ball, duration=after + 0.9,
                 ball_velocity=velocity)


def dribble(rng: np.random.Generator, field_: Field) -> Setup:
    """A robot with the ball at its front pushes it along a curve at 0.3-0.8 m/s."""
    centre, heading = _spot(rng, 0.2), rng.uniform(0.0, math.tau)
    speed, turn = rng.uniform(0.3, 0.8), rng.uniform(0.05, 0.15) * (1 if rng.random() < 0.5
                                                                      else -1)
    plan = Plan(Pose(*centre, heading), go=0.2, stop=1.7,
                wheels=Wheels(speed - turn, speed + turn))
    return Setup({(Team.OWN, 1): plan}, ball=along(centre, heading, AT_FRONT), duration=2.0)


def pinch(rng: np.random.Generator, field_: Field) -> Setup:
    """The ball squeezed between two robots driving at each other, or between a robot and a
    wall, at 0.5-1.5 m/s."""
    if rng.random() < 0.5:
        ball, heading = _spot(rng, 0.25), rng.uniform(0.0, math.tau)
        plans = {}
        for k, h in ((1, heading), (2, heading + math.pi + rng.uniform(-0.2, 0.2))):
            start = along(ball, h, -rng.uniform(0.2, 0.3))
            plans[(Team.OWN, k)] = Plan(Pose(*start, h), along(ball, h, 0.5),
                                        rng.uniform(0.5, 1.5), 0.0, 1.3)
        return Setup(plans, ball=ball, duration=1.8)
    hy = field_.width / 2
    wall_side = 1.0 if rng.random() < 0.5 else -1.0
    ball = (rng.uniform(-0.5, 0.5), wall_side * (hy - SimBallConfig().radius
                                                 - rng.uniform(0.01, 0.05)))
    down = wall_side * math.pi / 2 + rng.uniform(-0.3, 0.3)
    start = along(ball, down, -rng.uniform(0.2, 0.3))
    plan = Plan(Pose(*start, down), along(ball, down, 0.5), rng.uniform(0.5, 1.5), 0.0, 1.3)
    return Setup({(Team.OWN, 1): plan}, ball=ball, duration=1.8)


def crowd(rng: np.random.Generator, field_: Field) -> Setup:
    """Three own and three opponent robots cross a rolling ball's path at 0.8-1.8 m/s."""
    start = (rng.uniform(-0.7, -0.5), rng.uniform(-0.25, 0.25))
    direction, speed = rng.uniform(-0.3, 0.3), rng.uniform(1.2, 2.0)
    plans = {}
    keys = own(3) + [(Team.OPPONENT, k) for k in range(1, 4)]
    for key in keys:
        distance = rng.uniform(0.25, 0.9)
        cross = along(start, direction, distance)
        when = distance / speed + rng.uniform(-0.2, 0.2)
        heading = direction + (math.pi / 2 if rng.random() < 0.5 else -math.pi / 2) \
            + rng.uniform(-0.5, 0.5)
        plans.update(converge(rng, field_, cross, [heading], [rng.uniform(0.8, 1.8)], [key],
                              lead=max(0.3, when), push=0.4, jitter=0.0).plans)
    velocity = (speed * math.cos(direction), speed * math.sin(direction))
    return Setup(plans, ball=start, duration=1.8, ball_velocity=velocity)


def kick(rng: np.random.Generator, field_: Field) -> Setup:
    """A robot (own or opponent) drives up to the ball at 0.2-0.45 m/s, from 5-15 cm
    behind it, and shoots at the goal it faces at 1-3 m/s as soon as the ball lies at its
    front; two other robots stand by."""
    team = Team.OWN if rng.random() < 0.5 else Team.OPPONENT
    goal_x = field_.length / 2 if team is Team.OWN else -field_.length / 2
    x = rng.uniform(-0.5, 0.3) * (1 if team is Team.OWN else -1)
    y = rng.uniform(-0.4, 0.4)
    heading = math.atan2(rng.uniform(-0.15, 0.15) - y, goal_x - x)
    approach, gap = rng.uniform(0.2, 0.45), rng.uniform(0.05, 0.15)
    ball = along((x, y), heading, AT_FRONT + gap)
    t = 0.15 + gap / approach  # about when the front reaches the ball
    kicker = Plan(Pose(x, y, heading), along((x, y), heading, 1.0), approach, 0.0, t + 0.6)
    plans = {(team, 1): kicker}
    other = Team.OPPONENT if team is Team.OWN else Team.OWN
    for k in (1, 2):  # standing by, off the line of the shot
        spot = along((x, y), heading, rng.uniform(0.3, 0.8), (1 if k == 1 else -1)
                     * rng.uniform(0.2, 0.35))
        plans[(other, k)] = Plan(Pose(*spot, rng.uniform(0.0, math.tau)))
    return Setup(plans, ball=ball, duration=t + 1.4,
                 kicks=(KickPlan((team, 1), t - 0.1, rng.uniform(1.0, 3.0), t + 0.6),))
