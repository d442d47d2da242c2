"""The simulated overhead camera: noisy, anonymous, shuffled detections as MI20's vision gives
them, the truth kept beside each frame (``docs/notes/simulation.md``, "The camera")."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mi20.geometry import Pose
from mi20.sim.physics import BallTruth, RobotTruth, SimField, Team
from mi20.world import BallDetection, VisionFrame


@dataclass(frozen=True, slots=True)
class CameraConfig:
    """How the camera sees.

    Attributes
    ----------
    rate : float
        Frames per second.
    position_noise, heading_noise : float
        Standard deviations of a detection's position (m) and heading (rad).
    latency : float
        How long after it is taken a frame is delivered (s).
    drop_rate, miss_rate : float
        Probabilities of dropping a whole frame and of missing one detection.
    ball_noise : float or None
        Standard deviation of the ball's detected position (m); None: ``position_noise``.
    ball_hidden_within : float
        The ball goes undetected while its centre lies within this distance (m) of a
        robot's centre (hidden beside or under it); 0: never.
    """

    rate: float = 30.0
    position_noise: float = 0.0015
    heading_noise: float = math.radians(1.0)
    latency: float = 0.0
    drop_rate: float = 0.0
    miss_rate: float = 0.0
    ball_noise: float | None = None
    ball_hidden_within: float = 0.0

    def __post_init__(self) -> None:
        if not self.rate > 0:
            raise ValueError("rate must be positive")
        if self.position_noise < 0 or self.heading_noise < 0 or self.latency < 0:
            raise ValueError("noise and latency cannot be negative")
        if not (0.0 <= self.drop_rate < 1.0 and 0.0 <= self.miss_rate < 1.0):
            raise ValueError("drop_rate and miss_rate must lie in [0, 1)")
        if (self.ball_noise is not None and self.ball_noise < 0) or self.ball_hidden_within < 0:
            raise ValueError("ball_noise and ball_hidden_within cannot be negative")


@dataclass(frozen=True, slots=True)
class CameraFrame:
    """A frame as vision delivers it, and the truth behind it.

    ``own_ids[k]`` is the true id of ``frame.own[k]`` (likewise ``opponent_ids``);
    ``delivered_at`` is when the frame reaches the vision receiver (taken + latency).
    """

    frame: VisionFrame
    delivered_at: float
    robots: tuple[RobotTruth, ...]
    ball: BallTruth | None
    own_ids: tuple[int, ...]
    opponent_ids: tuple[int, ...]


class Camera:
    """Takes pictures of a simulated field; deterministic for a given random generator."""

    def __init__(self, config: CameraConfig, rng: np.random.Generator) -> None:
        self.config = config
        self.rng = rng
        self.frames_taken = 0

    @property
    def period(self) -> float:
        """Time between frames (s)."""
        return 1.0 / self.config.rate

    def capture(self, sim: SimField, robots: list[RobotTruth] | None = None) -> CameraFrame | None:
        """One frame of the field as it is now.

        Parameters
        ----------
        sim : SimField
            The field to take.
        robots : list of RobotTruth, optional
            Its robots' truth, if already at hand (``sim.robots()`` otherwise).

        Returns
        -------
        CameraFrame or None
            The frame and its truth, or None if this frame is dropped.
        """
        number = self.frames_taken
        self.frames_taken += 1
        truth = tuple(sim.robots() if robots is None else robots)
        ball = sim.ball()
        # the noise is drawn for every robot whether or not the frame is dropped or the robot
        # missed (the shuffles that follow do depend on that); all modes share one recording
        rng, miss_rate = self.rng, self.config.miss_rate
        dropped = rng.random() < self.config.drop_rate
        noisy = [(r, self._noisy(r.pose), rng.random() < miss_rate) for r in truth]
        sigma = self.config.ball_noise
        ball_noise = rng.normal(0.0, self.config.position_noise if sigma is None else sigma, 2)
        ball_missed = rng.random() < miss_rate
        if dropped:
            return None
        own = [(r.id, pose) for r, pose, missed in noisy if r.team is Team.OWN and not missed]
        opponents = [(r.id, pose) for r, pose, missed in noisy
                     if r.team is Team.OPPONENT and not missed]
        # in place, the same draws and order as ``[own[k] for k in rng.permutation(n)]``
        rng.shuffle(own)
        rng.shuffle(opponents)
        balls = ()
        if ball is not None and not ball_missed and not self.hides_ball(ball, truth):
            balls = (BallDetection(ball.x + ball_noise[0], ball.y + ball_noise[1]),)
        frame = VisionFrame(
            timestamp=sim.time,
            own=tuple(p for _, p in own),
            opponents=tuple(p for _, p in opponents),
            balls=balls,
            frame_number=number,
        )
        return CameraFrame(frame, sim.time + self.config.latency, truth, ball,
                           tuple(i for i, _ in own), tuple(i for i, _ in opponents))

    def hides_ball(self, ball: BallTruth, robots: tuple[RobotTruth, ...]) -> bool:
        """Whether a robot hides the ball from the camera: its centre within
        ``ball_hidden_within`` of the ball's."""
        within = self.config.ball_hidden_within
        return within > 0 and any(math.hypot(r.pose.x - ball.x, r.pose.y - ball.y) < within
                                  for r in robots)

    def _noisy(self, pose: Pose) -> Pose:
        """``pose`` as detected: position and heading noise added, the heading wrapped. The
        three standard normals are those ``normal(0, sigma)`` drew one call each (x and y,
        then the heading), scaled as it scales them."""
        cfg = self.config
        x, y, heading = self.rng.standard_normal(3).tolist()
        position = cfg.position_noise
        return Pose(pose.x + position * x, pose.y + position * y,
                    math.remainder(pose.theta + cfg.heading_noise * heading, math.tau))
