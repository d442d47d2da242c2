"""How each scenario's robots meet: a seed's random generator and the field in, a setup out.

The paper's three (``docs/design/estimator.md`` section 6) and ours: robots that do not do
what they were told, because they are pushed backwards against their wheels, squeezed,
pinned to a wall, shoved while turning on the spot, or pushed into a goal.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from mi20.field import Field
from mi20.geometry import Pose
from mi20.sim.physics import Team
from mi20.sim.plans import Plan, Setup, along, converge, own, room
from mi20.team.control import Wheels

#: Robots of light and heavy builds (kg), for heavy-light.
LIGHT, HEAVY = 0.3, 0.8


def center(rng: np.random.Generator, field_: Field) -> Setup:
    """Three robots meet near the centre at 0.7-1.9 m/s (the paper's case 1)."""
    meet = (rng.uniform(-0.2, 0.2), rng.uniform(-0.15, 0.15))
    base = rng.uniform(0.0, math.tau)
    headings = [base + k * math.tau / 3 + rng.uniform(-0.6, 0.6) for k in range(3)]
    # heading of travel points *into* the meeting point: robots come from opposite sides
    speeds = list(rng.uniform(0.7, 1.9, 3))
    return converge(rng, field_, meet, headings, speeds, own(3))


def bottom(rng: np.random.Generator, field_: Field) -> Setup:
    """Two robots meet near the bottom wall (case 2)."""
    meet = (rng.uniform(-0.5, 0.5), -field_.width / 2 + rng.uniform(0.06, 0.15))
    # both come down towards the wall, from the left and from the right
    headings = [-rng.uniform(0.1, 0.8), math.pi + rng.uniform(0.1, 0.8)]
    speeds = list(rng.uniform(0.8, 2.0, 2))
    return converge(rng, field_, meet, headings, speeds, own(2))


def side(rng: np.random.Generator, field_: Field) -> Setup:
    """Two robots meet at the side of the 7x7 field (case 3), where its goal is."""
    meet = (field_.length / 2 - rng.uniform(0.06, 0.15), rng.uniform(-0.5, 0.5))
    # one from below, one from above, both heading out towards the side wall
    headings = [rng.uniform(0.6, 1.5), -rng.uniform(0.6, 1.5)]
    speeds = list(rng.uniform(0.8, 2.0, 2))
    return converge(rng, field_, meet, headings, speeds, own(2))


def fast(rng: np.random.Generator, field_: Field) -> Setup:
    """Two robots at 2 m/s each, closing at up to 4 m/s."""
    meet = (rng.uniform(-0.3, 0.3), rng.uniform(-0.2, 0.2))
    first = rng.uniform(0.0, math.tau)
    headings = [first, first + math.pi + rng.uniform(-0.5, 0.5)]
    return converge(rng, field_, meet, headings, [2.0, 2.0], own(2), lead=0.7)


def scrum(rng: np.random.Generator, field_: Field) -> Setup:
    """Five own and five opponent robots converge on the ball and push."""
    ball = (rng.uniform(-0.3, 0.3), rng.uniform(-0.2, 0.2))
    # own robots come from the left half, opponents from the right half
    ours = [rng.uniform(-math.pi / 2.5, math.pi / 2.5) for _ in range(5)]
    theirs = [math.pi + rng.uniform(-math.pi / 2.5, math.pi / 2.5) for _ in range(5)]
    keys = own(5) + [(Team.OPPONENT, k) for k in range(1, 6)]
    setup = converge(rng, field_, ball, ours + theirs, list(rng.uniform(1.0, 2.0, 10)), keys,
                     lead=0.8, push=1.2, jitter=0.25)
    return replace(setup, ball=ball)


def _middle(rng: np.random.Generator, reach: float = 0.3) -> tuple[float, float]:
    """A meeting point near the centre, within ``reach`` along x and 0.7 of it along y (m)."""
    return rng.uniform(-reach, reach), rng.uniform(-reach * 0.7, reach * 0.7)


def two_push_one(rng: np.random.Generator, field_: Field) -> Setup:
    """Two robots side by side drive into a third that drives at them: it goes backwards
    against its own wheels."""
    meet, h = _middle(rng), rng.uniform(0.0, math.tau)
    victim_speed, pusher_speed = rng.uniform(1.0, 2.0), rng.uniform(1.5, 2.0)
    arrive, push = 0.5, 1.3
    run = min(0.9 * victim_speed * arrive, room(field_, *meet, h))
    plans = {(Team.OWN, 1): Plan(Pose(*along(meet, h, -run), h), along(meet, h, 0.8),
                                 victim_speed, 0.0, arrive + push)}
    back = h + math.pi
    pusher_run = min(0.9 * pusher_speed * arrive, room(field_, *meet, back))
    for k, offset in ((2, 0.05), (3, -0.05)):
        start = along(meet, back, -pusher_run, offset)
        plans[(Team.OWN, k)] = Plan(Pose(*start, back), along(start, back, 1.5),
                                    pusher_speed, 0.0, arrive + push)
    return Setup(plans, duration=arrive + push + 0.4)


def line_of_three(rng: np.random.Generator, field_: Field) -> Setup:
    """Three in a row: the outer two drive at each other and squeeze the middle one, which
    tries to drive out sideways."""
    meet, h = _middle(rng), rng.uniform(0.0, math.tau)
    speeds = rng.uniform(1.2, 2.0, 2)
    gap = rng.uniform(0.25, 0.35)
    arrive, push = gap / speeds.min() + 0.1, 1.3
    plans = {}
    for k, (heading, speed) in enumerate(((h, speeds[0]), (h + math.pi, speeds[1])), start=1):
        start = along(meet, heading, -gap)
        plans[(Team.OWN, k)] = Plan(Pose(*start, heading), along(meet, heading, 0.8), speed,
                                    0.0, arrive + push)
    out = h + math.pi / 2 + rng.uniform(-0.4, 0.4)
    plans[(Team.OWN, 3)] = Plan(Pose(*meet, out), along(meet, out, 0.8),
                                rng.uniform(0.4, 0.9), arrive - 0.15, arrive + push)
    return Setup(plans, duration=arrive + push + 0.4)


def pinned(rng: np.random.Generator, field_: Field) -> Setup:
    """One robot drives along a wall; another comes at it and pins it to the wall, pushing,
    while it is still told to drive on along it."""
    hy = field_.width / 2
    direction = 1.0 if rng.random() < 0.5 else -1.0
    wall_side = -1.0 if rng.random() < 0.5 else 1.0  # bottom or top wall
    x0 = rng.uniform(-0.6, 0.0) * direction
    y_runner = wall_side * (hy - 0.0375 - rng.uniform(0.002, 0.01))
    runner_speed, pusher_speed = rng.uniform(0.6, 1.5), rng.uniform(1.2, 2.0)
    heading = 0.0 if direction > 0 else math.pi
    arrive, push = 0.45, 1.3
    plans = {(Team.OWN, 1): Plan(Pose(x0, y_runner, heading),
                                 (x0 + direction * 1.2, y_runner), runner_speed, 0.0,
                                 arrive + push)}
    hit_x = x0 + direction * (runner_speed * (arrive - 0.05) + rng.uniform(-0.03, 0.03))
    down = wall_side * math.pi / 2 + rng.uniform(-0.3, 0.3)  # towards the wall
    start = along((hit_x, y_runner), down, -min(0.35, pusher_speed * arrive))
    plans[(Team.OWN, 2)] = Plan(Pose(*start, down), along(start, down, 1.0), pusher_speed,
                                0.0, arrive + push)
    return Setup(plans, duration=arrive + push + 0.4)


def spin_contact(rng: np.random.Generator, field_: Field) -> Setup:
    """One robot turns on the spot while another drives into it and keeps pushing; a third
    comes from the other side and holds it, so the push does not just carry it away."""
    meet, h = _middle(rng), rng.uniform(0.0, math.tau)
    spin = rng.uniform(0.2, 0.6) * (1.0 if rng.random() < 0.5 else -1.0)  # 6-18 rad/s
    arrive, push = 0.5, 1.4
    plans = {(Team.OWN, 1): Plan(Pose(*meet, rng.uniform(-math.pi, math.pi)), go=0.0,
                                 stop=arrive + push, wheels=Wheels(-spin, spin))}
    for k, heading, speed in ((2, h, rng.uniform(1.6, 2.0)),
                              (3, h + math.pi + rng.uniform(-0.3, 0.3), rng.uniform(0.8, 1.4))):
        start = along(meet, heading, -min(0.9 * speed * arrive, room(field_, *meet, heading)),
                      rng.uniform(-0.01, 0.01))
        plans[(Team.OWN, k)] = Plan(Pose(*start, heading), along(meet, heading, 0.8), speed,
                                    0.0, arrive + push)
    return Setup(plans, duration=arrive + push + 0.4)


def heavy_light(rng: np.random.Generator, field_: Field) -> Setup:
    """Four robots meet near the centre: two light (0.3 kg) and two heavy (0.8 kg)."""
    meet = (rng.uniform(-0.2, 0.2), rng.uniform(-0.15, 0.15))
    base = rng.uniform(0.0, math.tau)
    headings = [base + k * math.tau / 4 + rng.uniform(-0.4, 0.4) for k in range(4)]
    setup = converge(rng, field_, meet, headings, list(rng.uniform(0.8, 2.0, 4)), own(4),
                     push=1.2)
    masses = {(Team.OWN, k): {"mass": LIGHT if k % 2 else HEAVY} for k in range(1, 5)}
    return replace(setup, pinned=masses)


def into_goal(rng: np.random.Generator, field_: Field) -> Setup:
    """Robots push each other into a goal's mouth: one backs out of it, driving out, while
    another pushes it in and a third joins from the side."""
    end = 1.0 if rng.random() < 0.5 else -1.0
    hx = field_.length / 2
    y_keeper = rng.uniform(-0.08, 0.08)
    into = 0.0 if end > 0 else math.pi
    keeper = (end * (hx - rng.uniform(0.09, 0.14)), y_keeper)
    arrive, push = 0.45, 1.4
    plans = {(Team.OWN, 1): Plan(Pose(*keeper, into + math.pi),
                                 along(keeper, into + math.pi, 1.0), rng.uniform(0.3, 0.8),
                                 0.0, arrive + push)}
    speed = rng.uniform(1.5, 2.0)
    start = along(keeper, into, -min(0.35, speed * arrive), rng.uniform(-0.02, 0.02))
    plans[(Team.OWN, 2)] = Plan(Pose(*start, into), along(keeper, into, 0.6), speed, 0.0,
                                arrive + push)
    slant = into + (1.0 if rng.random() < 0.5 else -1.0) * rng.uniform(0.4, 0.9)
    side_speed = rng.uniform(1.0, 1.8)
    aim = along(keeper, into, -0.09)
    start = along(aim, slant, -min(0.35, side_speed * (arrive + 0.1)))
    plans[(Team.OWN, 3)] = Plan(Pose(*start, slant), along(aim, slant, 0.5), side_speed, 0.0,
                                arrive + push)
    return Setup(plans, duration=arrive + push + 0.4)


def line_of_four(rng: np.random.Generator, field_: Field) -> Setup:
    """Four in a row, all heading the same way: the rear ones drive hard, the front one
    backs up, and the line is pushed together."""
    meet, h = _middle(rng, 0.25), rng.uniform(0.0, math.tau)
    speeds = (rng.uniform(1.8, 2.0), rng.uniform(1.0, 1.5), rng.uniform(0.5, 1.0))
    plans = {}
    for k, offset in enumerate((-0.15, -0.05, 0.05), start=1):
        start = along(meet, h, offset, rng.uniform(-0.01, 0.01))
        plans[(Team.OWN, k)] = Plan(Pose(*start, h), along(start, h, 1.5), speeds[k - 1],
                                    0.0, 1.8)
    back = rng.uniform(1.0, 1.8)
    plans[(Team.OWN, 4)] = Plan(Pose(*along(meet, h, 0.15), h), go=0.0, stop=1.8,
                                wheels=Wheels(-back, -back))
    return Setup(plans, duration=2.2)
