"""Scripted scenes with known truth, for tests and the demonstration (no physics engine).

``head_on`` is the paper's failure case: two own robots drive at each other, meet, and keep
pushing with their motors while standing still. Vision reports them anonymously, in random
order, with Gaussian noise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mi20.estimator.motion import Control
from mi20.geometry import MIROSOT_HALF_SIDE, Pose
from mi20.world import VisionFrame


@dataclass(frozen=True, slots=True)
class VisionNoise:
    """Standard deviations of vision's errors: position (m) and heading (rad)."""

    position: float = 0.0015
    heading: float = math.radians(1.0)


@dataclass(frozen=True, slots=True)
class ScriptedFrame:
    """A vision frame with the truth behind it and the controls sent before it."""

    frame: VisionFrame
    truth: dict[int, Pose]
    controls: dict[int, Control]


def head_on(
    speed: float = 2.0,
    fps: float = 30.0,
    acceleration: float = 6.0,
    half_length: float = MIROSOT_HALF_SIDE,
    lateral_offset: float = 0.0,
    noise: VisionNoise | None = None,
    seed: int = 0,
) -> list[ScriptedFrame]:
    """Robots 1 (from the left, heading 0) and 2 (from the right, heading pi) start at rest
    far enough apart to speed up to ``speed``, touch, and push against each other standing
    still for 0.6 s more.

    Parameters
    ----------
    speed : float
        Each robot's top speed (m/s).
    fps : float
        Vision's frame rate (frames/s).
    acceleration : float
        Each robot's acceleration up to ``speed`` (m/s^2).
    half_length : float
        Half a robot's side (m): they touch at twice this apart.
    lateral_offset : float
        How far (m) the robots' lines of travel lie apart (0: dead centre).
    noise : VisionNoise, optional
        Vision's errors (default: ``VisionNoise()``).
    seed : int
        Seeds vision's noise, its order and where in a frame the contact falls.

    Returns
    -------
    list of ScriptedFrame
        One per vision frame.

    Raises
    ------
    ValueError
        If ``speed``, ``acceleration`` or ``half_length`` is not positive.
    """
    if not (speed > 0 and acceleration > 0 and half_length > 0):
        raise ValueError("speed, acceleration and half_length must be positive")
    noise = noise or VisionNoise()
    rng = np.random.default_rng(seed)
    start_gap = max(1.0, speed * speed / acceleration + 0.3)
    duration = (start_gap / 2) / speed + speed / (2 * acceleration) + 0.6
    start = half_length + start_gap / 2
    phase = rng.uniform(0.0, 1.0 / fps)  # where within a frame the contact falls
    controls = {1: Control(speed, 0.0), 2: Control(speed, 0.0)}
    frames = []
    for k in range(int(duration * fps) + 1):
        t = phase + k / fps
        travelled = min(_run_up(t, speed, acceleration), start_gap / 2)
        truth = {
            1: Pose(-start + travelled, lateral_offset / 2, 0.0),
            2: Pose(start - travelled, -lateral_offset / 2, math.pi),
        }
        frames.append(ScriptedFrame(observe(t, k, truth, noise, rng), truth, controls))
    return frames


def _run_up(t: float, speed: float, acceleration: float) -> float:
    """Distance covered from rest after t seconds, accelerating up to a top speed."""
    t_top = speed / acceleration
    if t <= t_top:
        return acceleration * t * t / 2
    return speed * t_top / 2 + speed * (t - t_top)


def observe(
    t: float, number: int, truth: dict[int, Pose], noise: VisionNoise, rng: np.random.Generator
) -> VisionFrame:
    """What vision reports of the truth: noisy, anonymous, shuffled.

    Parameters
    ----------
    t : float
        The frame's timestamp (s).
    number : int
        The frame's number.
    truth : dict of int to Pose
        The true poses by robot id.
    noise : VisionNoise
        Vision's errors.
    rng : numpy.random.Generator
        Draws the noise, then the order.

    Returns
    -------
    VisionFrame
    """
    seen = [
        Pose(
            p.x + rng.normal(0.0, noise.position),
            p.y + rng.normal(0.0, noise.position),
            p.theta + rng.normal(0.0, noise.heading),
        )
        for p in truth.values()
    ]
    order = rng.permutation(len(seen))
    return VisionFrame(timestamp=t, own=tuple(seen[i] for i in order), frame_number=number)
