"""Compiling the estimator's kernels before a run needs them, by a short scripted scene: a
run that met numba's first compilation on its first frames would stall (design:
``docs/notes/runtime.md``)."""

from __future__ import annotations

from mi20.estimator.loop import Estimator
from mi20.estimator.motion import Control
from mi20.estimator.settings import EstimatorConfig
from mi20.geometry import Pose
from mi20.world import BallDetection, VisionFrame

FRAMES = 20
RATE = 30.0  # frames/s


def warm_up(config: EstimatorConfig) -> int:
    """Run the estimator of ``config`` through the scene.

    Parameters
    ----------
    config : EstimatorConfig
        The configuration whose compiled paths to take.

    Returns
    -------
    int
        The frames in which it corrected a collision (the contact solver's paths compile
        only on one).
    """
    estimator = Estimator(config, {1: Pose(-0.2, 0.0, 0.0), 2: Pose(0.2, 0.0, 3.14159)})
    push = {1: Control(1.0, 0.0), 2: Control(1.0, 0.0)}  # both ahead: they meet and push
    half = config.robot.half_length
    corrected = 0
    for k in range(FRAMES):
        t = k / RATE
        gap = max(0.2 - t * 1.0, half)  # they close at 1 m/s each, then stand pushing
        # the ball rolls past the opponent's side, 7 cm from its centre: the ball's contact
        # search (``_ball_kernels.first_hit``) runs
        frame = VisionFrame(t, own=(Pose(-gap, 0.0, 0.0), Pose(gap, 0.0, 3.14159)),
                            opponents=(Pose(0.0, 0.4, 1.57),),
                            balls=(BallDetection(0.3 * t - 0.1, 0.33),), frame_number=k)
        world = estimator.step(frame, push)
        corrected += any(r.collided for r in world.own)
    return corrected
