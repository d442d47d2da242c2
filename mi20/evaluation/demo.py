"""The scripted demonstration: the paper's head-on case through the estimator, per mode."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from mi20.collision.correction import CollisionMode
from mi20.estimator.loop import Estimator
from mi20.estimator.settings import EstimatorConfig
from mi20.evaluation.scripted import ScriptedFrame, head_on
from mi20.evaluation.swaps import swapped_ids
from mi20.world import WorldState


@dataclass(frozen=True, slots=True)
class DemoFrame:
    """One frame of a demonstration run: the truth and what the estimator made of it."""

    scripted: ScriptedFrame
    state: WorldState
    swapped: frozenset[int]


@dataclass(frozen=True, slots=True)
class DemoRun:
    """A whole run in one collision mode; ``first_swap`` is the frame number or None."""

    mode: CollisionMode
    frames: tuple[DemoFrame, ...]

    @property
    def first_swap(self) -> int | None:
        """The frame number of the first swapped frame, None if none swapped."""
        return next((f.state.frame_number for f in self.frames if f.swapped), None)

    @property
    def contact_frames(self) -> list[int]:
        """The frame numbers of the frames with a contact."""
        return [f.state.frame_number for f in self.frames if f.state.contacts]


def run_head_on(config: EstimatorConfig, mode: CollisionMode, seed: int = 0,
                speed: float = 2.0) -> DemoRun:
    """Two robots meeting head-on at ``speed`` each, through the estimator in ``mode``.

    Parameters
    ----------
    config : EstimatorConfig
        The estimator's configuration (its collision mode replaced by ``mode``).
    mode : CollisionMode
        How collisions are corrected.
    seed : int
        Seeds vision's noise and order (``scripted.head_on``).
    speed : float
        Each robot's top speed (m/s).

    Returns
    -------
    DemoRun
    """
    config = dataclasses.replace(config, collision=dataclasses.replace(config.collision, mode=mode))
    script = head_on(speed=speed, seed=seed, half_length=config.robot.half_length)
    estimator = Estimator(config, script[0].truth)
    frames = []
    for scripted in script:
        state = estimator.step(scripted.frame, scripted.controls)
        estimate = {r.id: r.pose for r in state.own}
        frames.append(DemoFrame(scripted, state, frozenset(swapped_ids(scripted.truth, estimate))))
    return DemoRun(mode, tuple(frames))
