"""Named collision scenarios on the simulated field, each randomised from a seed, and suites:
the paper's three (``docs/design/estimator.md`` section 6) and ours, each also ``-mm``,
mismatched (``docs/notes/simulation.md``, "Scenarios")."""

from __future__ import annotations

import math
import zlib
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from mi20.collision.sat import penetration
from mi20.field import Field
from mi20.geometry import Box
from mi20.sim import ballscenes, scenes
from mi20.sim.plans import Setup
from mi20.sim.worlds import BallRanges, Span, WorldRanges

#: No two robots start closer than boxes this big (m, half sides: 7.5 x 8 cm and 5 mm).
_START_BOX = Box(0.0425, 0.045)
#: The suffix of a scenario's mismatched variant.
MISMATCHED_SUFFIX = "-mm"


@dataclass(frozen=True, slots=True)
class Scenario:
    """A named scenario: its field, how a seed turns into a setup, and its worlds.

    Attributes
    ----------
    name : str
        Its name, with ``-mm`` for a mismatched variant.
    field_size : str
        The MiroSoT size, as ``Field.named`` takes it.
    description : str
        A line for the evaluation's tables.
    build : callable
        Turns a random generator and the field into a setup (``mi20.sim.scenes``).
    world : WorldRanges
        What each run's robots and camera are drawn from.
    hard : bool
        Whether it must defeat the estimator without correction in some runs.
    """

    name: str
    field_size: str
    description: str
    build: Callable[[np.random.Generator, Field], Setup]
    world: WorldRanges = field(default_factory=WorldRanges)
    hard: bool = False

    @property
    def field(self) -> Field:
        """The field of its size."""
        return Field.named(self.field_size)

    @property
    def mismatched(self) -> bool:
        """Whether this is a ``-mm`` variant."""
        return self.name.endswith(MISMATCHED_SUFFIX)

    def setup(self, seed: int) -> Setup:
        """The setup for one run: drawn again (from the same generator, so still determined
        by the seed) until no two robots start on top of each other."""
        rng = np.random.default_rng([seed, _stable_hash(self.base_name)])
        for _ in range(1000):
            setup = self.build(rng, self.field)
            starts = [p.start for p in setup.plans.values()]
            if all(penetration(_START_BOX, a, _START_BOX, b) is None
                   for k, a in enumerate(starts) for b in starts[k + 1:]):
                return setup
        raise RuntimeError(f"{self.name}: no setup without overlapping robots for seed {seed}")

    @property
    def base_name(self) -> str:
        """The name without the mismatched suffix: both variants set up the same runs."""
        return self.name.removesuffix(MISMATCHED_SUFFIX)

    def world_rng(self, seed: int) -> np.random.Generator:
        """The random generator of a run's world, apart from its setup's."""
        return np.random.default_rng([seed, _stable_hash(self.name), 2])

    @property
    def has_ball(self) -> bool:
        """Whether it is a ball scenario (``mi20.evaluation.ball`` evaluates it)."""
        return self.world.ball is not None

    def with_mismatch(self) -> Scenario:
        """This scenario's mismatched variant."""
        what = "robots, camera and ball" if self.has_ball else "robots and camera"
        return replace(self, name=self.name + MISMATCHED_SUFFIX,
                       description=f"{self.description}; {what} mismatched",
                       world=self.world.mismatched(), hard=not self.has_ball)


def _stable_hash(text: str) -> int:
    """A hash of ``text`` that is the same in every process (``hash()`` of a str is not)."""
    return zlib.crc32(text.encode())


_PAPER = (
    Scenario("center-5x5", "5x5", "three robots colliding near the centre (paper case 1)",
             scenes.center),
    Scenario("bottom-5x5", "5x5", "two robots colliding near the bottom wall (case 2)",
             scenes.bottom),
    Scenario("side-7x7", "7x7", "a collision at the side of the 7x7 field (case 3)",
             scenes.side),
)
_OURS = (
    Scenario("scrum-5x5", "5x5", "five own and five opponent robots converging on the ball",
             scenes.scrum),
    Scenario("fast-5x5", "5x5", "two robots at 2 m/s each: closing speeds up to 4 m/s",
             scenes.fast),
    Scenario("noisy-5x5", "5x5", "case 1 with three times the noise and 10 % dropped frames",
             scenes.center, WorldRanges(position_noise=Span(0.0045),
                                        heading_noise=Span(math.radians(3.0)),
                                        drop_rate=Span(0.10))),
    Scenario("center-5x5-60fps", "5x5", "case 1 seen at 60 frames/s", scenes.center,
             WorldRanges(camera_rate=Span(60.0))),
)
_HARD = (
    Scenario("two-push-one", "5x5", "two robots drive a third backwards against its wheels",
             scenes.two_push_one, hard=True),
    Scenario("line-of-three", "5x5", "three in a row, the middle one squeezed",
             scenes.line_of_three, hard=True),
    Scenario("pinned", "5x5", "a robot pushed into a wall while told to drive along it",
             scenes.pinned, hard=True),
    Scenario("spin-contact", "5x5",
             "a robot turning on the spot while another pushes it and a third holds it",
             scenes.spin_contact, hard=True),
    Scenario("slippery", "5x5", "the 5v5 scrum on a slippery floor (tyre friction 0.3)",
             scenes.scrum, WorldRanges(tyre_friction=Span(0.3)), hard=True),
    Scenario("heavy-light", "5x5", "robots of 0.3 and 0.8 kg colliding", scenes.heavy_light,
             hard=True),
    Scenario("into-goal", "5x5", "robots pushing each other into a goal mouth",
             scenes.into_goal, hard=True),
    Scenario("line-of-four", "5x5", "four in a row pushed together", scenes.line_of_four,
             hard=True),
)
_MISMATCHED = tuple(s.with_mismatch() for s in (*_PAPER, _OURS[0], *_HARD))
_MATCHED_BALL = WorldRanges(ball=BallRanges())
_BALL = (
    Scenario("shot-at-robot", "5x5", "a rolling ball hits a robot's side, the robot still "
             "or driving", ballscenes.shot_at_robot, _MATCHED_BALL),
    Scenario("robot-hits-ball", "5x5", "a robot at full speed into a still or slowly rolling "
             "ball, then braking, reversing or following through", ballscenes.robot_hits_ball,
             _MATCHED_BALL),
    Scenario("dribble", "5x5", "a robot pushes the ball along a curve", ballscenes.dribble,
             _MATCHED_BALL),
    Scenario("pinch", "5x5", "the ball squeezed between two robots, or a robot and a wall",
             ballscenes.pinch, _MATCHED_BALL),
    Scenario("occluded", "5x5", "as robot-hits-ball, the ball unseen within 6-8 cm of a "
             "robot", ballscenes.robot_hits_ball,
             WorldRanges(ball=BallRanges(hidden_within=Span(0.06, 0.08)))),
    Scenario("crowd", "5x5", "3 v 3 crossing a rolling ball's path, 10 % of frames dropped",
             ballscenes.crowd, WorldRanges(drop_rate=Span(0.10), ball=BallRanges())),
    Scenario("kick", "5x5", "a robot shooting at goal from the ball at 1-3 m/s",
             ballscenes.kick, _MATCHED_BALL),
)
_BALL_SUITE = tuple(x for s in _BALL for x in (s, s.with_mismatch()))

SCENARIOS: dict[str, Scenario] = {s.name: s for s in (*_PAPER, *_OURS, *_HARD, *_MISMATCHED,
                                                      *_BALL_SUITE)}

#: The paper's three scenarios, the default evaluation.
PAPER_SCENARIOS = tuple(s.name for s in _PAPER)
#: Sets of scenarios for ``mi20 eval --suite``.
SUITES: dict[str, tuple[str, ...]] = {
    "paper": PAPER_SCENARIOS,
    "hard": tuple(s.name for s in (*_OURS, *_HARD)),
    "mismatch": tuple(s.name for s in _MISMATCHED),
    "ball": tuple(s.name for s in _BALL_SUITE),
    "all": tuple(SCENARIOS),
}
