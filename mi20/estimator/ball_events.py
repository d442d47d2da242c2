"""Possession and kicks: who holds the ball, and when a robot shot it.

Pure: fed each frame's world state and the ball detection the estimator took, time from the
frames' timestamps. ``docs/notes/ball-events.md`` gives the reasoning.

A kick is the ball *leaving a robot faster than it came and faster than the robot*: rolling,
the walls and a passive bounce off a robot never add speed to the ball, a robot driving into
it (the VSS way to kick) or a kicker does, and a push moves it only as fast as the robot.
So the test is the speed gained, measured from the detections, not the innovation against
the contact model's prediction: a contact model that predicts a robot's hit well would
otherwise hide the very kicks a VSS game is made of.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from mi20.checks import require
from mi20.estimator.motion import BallModel, WallLines
from mi20.geometry import Box
from mi20.world import BallDetection, BallState, BallVisibility, Kick, RobotRef, RobotState

#: Bounces a kick's predicted roll follows before it is taken to stop where it is.
MAX_BOUNCES = 8
#: Seconds a kick's predicted roll is followed at most (a ball that never slows down).
MAX_ROLL = 30.0
#: A kick's speed gained must also exceed this many standard deviations of the difference
#: of the two fits' speeds (the detections' noise over each fit's time span).
GAIN_SIGMAS = 3.0
#: A ball whose surface lies this near a wall (m) where a change starts is squeezed between
#: the wall and the robot: a wedge drives it out faster than the robot moves, so its speed
#: tells no kick.
PINCH_GAP = 0.01
#: A ball leaving faster than this (m/s) jumped, no robot kicked it: put back on the centre
#: spot after a goal, picked up, a second ball (the league's kicks are capped at 6.5 m/s; the
#: wire format refuses speeds over 20 m/s).
KICK_SPEED_LIMIT = 10.0
#: A detection comes out of hiding when the ball was last detected more than this many
#: frame periods before it (the shortest interval between two frames so far).
UNSEEN_PERIODS = 1.5


@dataclass(frozen=True, slots=True)
class BallEventsConfig:
    """``[ball_events]``: when a robot holds the ball, and what counts as a kick.

    Possession: the ball's surface within ``possession_distance`` (m) of a robot's front face
    (its centre in front of the face, within the face's width); it is kept until the ball
    is ``possession_hysteresis`` (m) further out, forwards or sideways.

    Kicks: the ball's motion is fitted over its last ``window`` detections (at most
    ``max_gap`` s apart); a detection more than ``gate`` standard deviations (of a detection
    with ``noise`` m of noise, and of the fit's extrapolation) from that motion starts a
    change, which the next detection confirms (else it was one noisy detection). A change
    is a kick when the ball's speed after it exceeds the speed before by ``min_speed_gain``
    (m/s), and the speed of the robot nearest the change by ``push_margin`` (m/s), that
    robot's box within ``kick_distance`` (m) of the ball's surface where it changed; with
    ``require_robot = false`` a kick with no robot near is reported too, without a kicker.
    """

    possession_distance: float = 0.02
    possession_hysteresis: float = 0.01
    kick_distance: float = 0.05
    require_robot: bool = True
    noise: float = 0.003
    gate: float = 4.0
    window: int = 6
    min_speed_gain: float = 0.5
    push_margin: float = 0.3
    max_gap: float = 0.3

    def __post_init__(self) -> None:
        for name in ("possession_distance", "possession_hysteresis", "kick_distance",
                     "min_speed_gain", "push_margin"):
            require(getattr(self, name) >= 0, name, "cannot be negative")
        for name in ("noise", "gate", "max_gap"):
            require(getattr(self, name) > 0, name, "must be positive")
        require(self.window >= 2, "window", "must be at least 2 detections")


def _local(bx: float, by: float, robot: RobotState) -> tuple[float, float]:
    """The point (bx, by) in the robot's frame: along its heading, and across it."""
    pose = robot.pose
    dx, dy = bx - pose.x, by - pose.y
    c, s = math.cos(pose.theta), math.sin(pose.theta)
    return c * dx + s * dy, c * dy - s * dx


def front_gap(bx: float, by: float, robot: RobotState, box: Box,
              radius: float) -> tuple[float, float]:
    """How far the ball's surface is in front of the robot's front face (m; negative: the
    ball's centre is less than a radius in front of it), and how far its centre is off the
    robot's axis, sideways (m)."""
    along, across = _local(bx, by, robot)
    return along - box.half_length - radius, abs(across)


def box_gap(bx: float, by: float, robot: RobotState, box: Box, radius: float) -> float:
    """The distance from the ball's surface to the robot's box (m; negative: overlapping)."""
    along, across = _local(bx, by, robot)
    return math.hypot(max(abs(along) - box.half_length, 0.0),
                      max(abs(across) - box.half_width, 0.0)) - radius


def _robots(own: Sequence[RobotState], opponents: Sequence[RobotState]):
    """(RobotRef, state) of every robot, own ones first."""
    for team, robots in (("own", own), ("opponent", opponents)):
        for robot in robots:
            yield RobotRef(team, robot.id), robot


class Possession:
    """The robot whose front holds the ball, with hysteresis (``BallEventsConfig``).

    The ball is held by a robot when its centre is in front of the robot's front face and
    within the face's width, and its surface at most ``possession_distance`` from the face;
    of several, the closest. The holder keeps it while the ball is within
    ``possession_distance + possession_hysteresis`` of its face and within
    ``half_width + possession_hysteresis`` of its axis, even if another robot is closer.
    A lost ball (or none) is held by no robot.
    """

    def __init__(self, config: BallEventsConfig, box: Box, radius: float) -> None:
        self.config, self.box, self.radius = config, box, radius
        self.holder: RobotRef | None = None
        # a robot farther than this from the ball (centre to centre) cannot hold it
        self._reach = (math.hypot(box.half_length, box.half_width) + 2 * radius
                       + config.possession_distance + config.possession_hysteresis)

    def _holds(self, bx: float, by: float, robot: RobotState, slack: float) -> float | None:
        """The ball's gap to the robot's front if the robot holds it (within ``slack``
        more than the band), else None."""
        gap, across = front_gap(bx, by, robot, self.box, self.radius)
        if -self.radius - slack <= gap <= self.config.possession_distance + slack \
                and across <= self.box.half_width + slack:
            return gap
        return None

    def update(self, ball: BallState | None, own: Sequence[RobotState],
               opponents: Sequence[RobotState]) -> RobotRef | None:
        """The holder after this frame's estimate of the ball and the robots."""
        if ball is None or ball.visibility is BallVisibility.LOST:
            self.holder = None
            return None
        bx, by, reach = ball.x, ball.y, self._reach
        holder, slack = self.holder, self.config.possession_hysteresis
        best, best_gap = None, math.inf
        for team, robots in (("own", own), ("opponent", opponents)):
            for robot in robots:  # a few comparisons each: most are too far to hold it
                pose = robot.pose
                if abs(bx - pose.x) > reach or abs(by - pose.y) > reach:
                    continue
                if holder is not None and holder.id == robot.id and holder.team == team \
                        and self._holds(bx, by, robot, slack) is not None:
                    return holder  # the holder keeps it within the wider band
                gap = self._holds(bx, by, robot, 0.0)
                if gap is not None and gap < best_gap:
                    best, best_gap = (team, robot.id), gap
        self.holder = None if best is None else RobotRef(*best)
        return self.holder


@dataclass(frozen=True, slots=True)
class Roll:
    """A ball's predicted roll: the points (t, x, y) where it starts, bounces off walls and
    stops (s from its start, m)."""

    points: tuple[tuple[float, float, float], ...]

    @property
    def stop(self) -> tuple[float, float, float]:
        """When (s after the start) and where (m) it stops."""
        return self.points[-1]


def roll(x: float, y: float, vx: float, vy: float, model: BallModel,
         walls: WallLines) -> Roll:
    """The ball from (x, y) at (vx, vy) rolled to a stop under constant deceleration
    (``model.rolling_deceleration``), reflected by the walls it meets as the estimator's
    prediction reflects it (the normal speed kept by ``wall_restitution``, each wall within
    its extent and a ball's radius beyond, so that a goal's post stops it too: it rolls
    into a goal's mouth): at most ``MAX_BOUNCES`` bounces and
    ``MAX_ROLL`` s, after which it is taken to stop where it is.

    With speed s and deceleration a it rolls s^2 / (2 a) m in s / a s if it meets no wall.
    """
    a, radius, e = model.rolling_deceleration, model.radius, model.wall_restitution
    t, points = 0.0, [(0.0, x, y)]
    walls_ = tuple(zip(walls.start.tolist(), walls.inward.tolist(),
                       walls.direction.tolist(), walls.length.tolist(), strict=True))
    for _ in range(MAX_BOUNCES + 1):
        speed = math.hypot(vx, vy)
        if speed <= 1e-9:
            break
        ux, uy = vx / speed, vy / speed
        remaining = MAX_ROLL - t
        if a > 0 and speed <= a * remaining:  # stops within the time left
            reach = speed * speed / (2 * a)
        else:
            reach = speed * remaining - a * remaining * remaining / 2
        hit, first = -1, reach
        for k, ((x0, y0), (nx, ny), (dx, dy), length) in enumerate(walls_):
            closing = -(ux * nx + uy * ny)
            if closing <= 1e-12:
                continue  # rolling along or away from this wall
            clearance = nx * (x - x0) + ny * (y - y0) - radius
            d = max(clearance, 0.0) / closing
            if d >= first:
                continue
            along = (x + d * ux - x0) * dx + (y + d * uy - y0) * dy
            if -radius <= along <= length + radius and clearance > -1e-9:
                hit, first = k, d
        left = math.sqrt(max(speed * speed - 2 * a * first, 0.0))
        dt = 2 * first / (speed + left)  # (speed - left) / a, without cancelling for small a
        x, y, t = x + first * ux, y + first * uy, t + dt
        if hit < 0 or t >= MAX_ROLL - 1e-9:
            points.append((t, x, y))
            return Roll(tuple(points))
        nx, ny = walls_[hit][1]
        vx, vy = left * ux, left * uy
        normal = vx * nx + vy * ny
        vx, vy = vx - (1.0 + e) * normal * nx, vy - (1.0 + e) * normal * ny
        points.append((t, x, y))
    if points[-1][0] != t or len(points) == 1:
        points.append((t, x, y))
    return Roll(tuple(points))


def _line(points) -> tuple[float, float, float, float, float, float]:
    """The least-squares line through points (t, x, y): mean time, mean position,
    velocity, and the sum of squared time offsets (0 for one point: no velocity)."""
    n = len(points)
    st = sx = sy = 0.0
    for t, x, y in points:
        st, sx, sy = st + t, sx + x, sy + y
    mt, mx, my = st / n, sx / n, sy / n
    stt = stx = sty = 0.0
    for t, x, y in points:
        d = t - mt
        stt, stx, sty = stt + d * d, stx + d * (x - mx), sty + d * (y - my)
    if stt <= 0.0:
        return mt, mx, my, 0.0, 0.0, 0.0
    return mt, mx, my, stx / stt, sty / stt, stt


def _off(point: tuple[float, float, float], line) -> float:
    """How far a point (t, x, y) lies from a line (``_line``) at its time."""
    t, x, y = point
    mt, mx, my, vx, vy, _ = line
    return math.hypot(x - mx - vx * (t - mt), y - my - vy * (t - mt))


class _Fit:
    """The ball's current motion: a straight line fitted (least squares) to its last
    detections, (t, x, y)."""

    def __init__(self, window: int) -> None:
        self.points: deque[tuple[float, float, float]] = deque(maxlen=window)
        self.carried: set[float] = set()  # the times of points that are no detections

    def reset(self, *points: tuple[float, float, float]) -> None:
        self.points.clear()
        self.points.extend(points)
        self.carried.clear()

    def carry(self, point: tuple[float, float, float]) -> None:
        """Add a point that is the ball's estimate, not a detection."""
        if len(self.points) == self.points.maxlen:
            self.carried.discard(self.points[0][0])
        self.points.append(point)
        self.carried.add(point[0])

    def speed(self) -> float:
        """The speed of the motion before a change: the line's, or that of its detections
        alone if faster (a hidden ball's estimate, held in a robot's shadow or bounced by
        the contact model, may stand still where the ball rolled on)."""
        _, _, _, vx, vy, _ = self.line()
        seen = [p for p in self.points if p[0] not in self.carried]
        speed = math.hypot(vx, vy)
        if len(seen) >= 2 and len(seen) < len(self.points):
            _, _, _, svx, svy, _ = _line(seen)
            speed = max(speed, math.hypot(svx, svy))
        return speed

    def line(self) -> tuple[float, float, float, float, float, float]:
        """Mean time, mean position, velocity and sum of squared time offsets."""
        return _line(self.points)

    def miss(self, t: float, x: float, y: float, gate: float, noise: float) -> bool:
        """Whether (x, y) at t lies beyond ``gate`` standard deviations of the line's
        extrapolation (a detection's noise and the fit's own)."""
        mt, mx, my, vx, vy, stt = self.line()
        n = len(self.points)
        spread = 1.0 + 1.0 / n + (t - mt) ** 2 / stt
        px, py = mx + vx * (t - mt), my + vy * (t - mt)
        return (x - px) ** 2 + (y - py) ** 2 > (gate * noise) ** 2 * spread


class KickDetector:
    """Kicks, from the ball's detections and the robots' states, frame by frame.

    Each frame (``update``) takes the frame's time, the ball detection the estimator took
    (if any), the ball's estimate and the robots. The ball's motion is a line fitted to its
    last detections; a detection beyond the gate of that line starts a change, and the next
    detection confirms it if it is beyond the gate too (one noisy detection is not a
    change). At a confirmed change (``BallEventsConfig``):

    - the new motion's detections are these two, and the old fit's last one or two where
      they lie nearer the line of the new ones than the old (a kick just before a frame);
    - the *start* is where the line fitted to the new detections meets the old motion:
      the time t0 (between the last old and the first new detection) where the two lines
      come closest, and the old motion's position then;
    - the speed after it is the new line's, rolled back to t0 under the rolling
      deceleration; the speed before, the old line's;
    - it is a kick if the speed gained is at least ``min_speed_gain`` (and ``GAIN_SIGMAS``
      standard deviations of the two speeds' difference), the ball leaves
      faster than the nearest robot (its fastest over the frames around t0) by
      ``push_margin``, and that robot's box is within ``kick_distance`` of the ball's
      surface at the start (or, with ``require_robot = false``, no robot is, and the kick
      has no kicker).

    While the ball is occluded (hidden beside a robot), the ball's estimate takes the
    detections' place in the fit: a kick out of hiding is told against the motion the
    contact model gave the hidden ball, its t0 no earlier than the last frame it was hidden.
    The speed before is the fit's, or that of its detections alone if faster (``_Fit.speed``).
    A ball squeezed out between its robot and a wall (``PINCH_GAP``) is no kick.

    ``Kick.t`` is t0 on the frames' clock (the estimated moment of the hit, not the frame
    it was detected on); the kick is reported once, on the frame of the second new
    detection: one frame after the kick when the first frame after it already shows the
    ball off its old motion, two when that frame is still within the gate. Out of hiding
    (the ball undetected for more than ``UNSEEN_PERIODS`` frame periods: hidden, or
    frames dropped) the first detection beyond the gate is reported at once when a lower
    bound of the ball's speed since it was last placed passes the same tests
    (``_unhidden``); the second then refines the kick that rolls (``rolling``) without
    reporting it again. Its stop is the ball's roll from the start (``roll``: rolling
    deceleration and wall bounces).
    """

    def __init__(self, config: BallEventsConfig, box: Box, model: BallModel,
                 walls: WallLines) -> None:
        self.config, self.box, self.model, self.walls = config, box, model, walls
        self.fit = _Fit(config.window)
        self.candidate: tuple[float, float, float] | None = None
        self.rolling: Kick | None = None  # the latest kick while the ball rolls from it
        self.kicks = 0  # kicks so far
        self.changes = 0  # changes of the ball's motion confirmed so far, kicks or not
        self._robots: deque[tuple[float, tuple[RobotState, ...],
                                  tuple[RobotState, ...]]] = deque(maxlen=4)
        self._period = math.inf  # the shortest interval between two frames so far (s)
        self._last_frame: float | None = None
        self._last_seen: float | None = None  # when the ball was last detected
        # the last frame the ball was hidden: its time and every robot's centre then
        self._hidden: tuple[float, tuple[tuple[float, float], ...]] | None = None
        self._told = False  # the candidate was reported as a kick out of hiding

    def update(self, t: float, detection: BallDetection | None, ball: BallState | None,
               own: tuple[RobotState, ...], opponents: tuple[RobotState, ...]
               ) -> Kick | None:
        """Take one frame; the kick it confirms, if any.

        Parameters
        ----------
        t : float
            The frame's timestamp (s).
        detection : BallDetection or None
            The ball detection the estimator took this frame.
        ball : BallState or None
            The ball's estimate after this frame (a lost ball starts the fit afresh).
        own, opponents : tuple of RobotState
            The robots' estimates after this frame.
        """
        self._robots.append((t, own, opponents))
        if self._last_frame is not None and t > self._last_frame:
            self._period = min(self._period, t - self._last_frame)
        self._last_frame = t
        if self.rolling is not None and t >= self.rolling.stop_t:
            self.rolling = None
        if ball is None or ball.visibility is BallVisibility.LOST:
            self.fit.reset()
            self.candidate, self.rolling, self._last_seen = None, None, None
            return None
        if detection is None:
            if ball.visibility is BallVisibility.OCCLUDED and self.candidate is None \
                    and self.fit.points:
                # hidden beside a robot: the estimate (the contact model carrying it)
                # stands for its motion, so that a kick out of hiding is told against it
                self.fit.carry((t, ball.x, ball.y))
                self._hidden = t, tuple((r.pose.x, r.pose.y) for r in own + opponents)
            return None
        point = (t, detection.x, detection.y)
        unseen = self._last_seen is not None \
            and t - self._last_seen > UNSEEN_PERIODS * self._period
        self._last_seen = t
        fit, config = self.fit, self.config
        if fit.points and t - fit.points[-1][0] > config.max_gap:
            fit.reset()  # too long unseen to tell a change from the gap
            self.candidate = None
        if len(fit.points) < 2:
            fit.points.append(point)
            return None
        if not fit.miss(t, detection.x, detection.y, config.gate, config.noise):
            self.candidate, self._told = None, False  # a lone outlier before: forgotten
            fit.points.append(point)
            return None
        candidate = self.candidate
        if candidate is None or t - candidate[0] > config.max_gap:
            self.candidate, self._told = point, False
            kick = self._unhidden(point) if unseen else None
            if kick is not None:  # reported now; the next detection refines it
                self._told, self.rolling = True, kick
                self.kicks += 1
            return kick
        self.candidate = None
        self.changes += 1
        new = self._split([candidate, point])
        kick = self._change(new)
        fit.reset(*new)
        told, self._told = self._told, False
        if told:  # reported on the first detection: the two refine what rolls from it
            self.rolling = kick or self.rolling
            return None
        self.rolling = kick
        if kick is not None:
            self.kicks += 1
        return kick

    def _split(self, new: list[tuple[float, float, float]]) -> list[tuple[float, float, float]]:
        """The new motion's detections: these two, and the old fit's last one or two if
        they lie nearer the new motion than the old (a kick just before a frame leaves
        that frame's detection within the old motion's gate)."""
        points = self.fit.points
        for _ in range(2):
            if len(points) <= 2 or points[-1][0] in self.fit.carried:
                break  # an estimate is no detection of the new motion
            last = points[-1]
            if _off(last, _line(new)) >= _off(last, _line(list(points)[:-1])):
                break
            new.insert(0, points.pop())
        return new

    def _change(self, new: list[tuple[float, float, float]]) -> Kick | None:
        """The change from the fitted motion to the one of the new detections: the kick it
        is, or None."""
        mt, mx, my, vx, vy, stt = self.fit.line()
        nt, nx, ny, nvx, nvy, ntt = _line(new)
        # the two lines' difference, c + w t, closest at t = -c.w / w.w
        cx, cy = nx - nvx * nt - mx + vx * mt, ny - nvy * nt - my + vy * mt
        wx, wy = nvx - vx, nvy - vy
        ww = wx * wx + wy * wy
        last = self.fit.points[-1][0]
        t0 = -(cx * wx + cy * wy) / ww if ww > 0 else last
        t0 = min(max(t0, last), new[0][0])
        sx, sy = mx + vx * (t0 - mt), my + vy * (t0 - mt)
        after = math.hypot(nvx, nvy)
        if after <= 0.0:
            return None
        a = self.model.rolling_deceleration
        speed = after + a * (nt - t0)  # rolled back to the start
        config = self.config
        # the two speeds' difference is uncertain by the detections' noise over each fit
        spread = config.noise * math.sqrt(1.0 / ntt + 1.0 / stt)
        kick, robot = self._judge(sx, sy, t0, speed, GAIN_SIGMAS * spread)
        if not kick:
            return None
        return self._kick(robot, t0, sx, sy, speed * nvx / after, speed * nvy / after)

    def _unhidden(self, point: tuple[float, float, float]) -> Kick | None:
        """The kick a first detection out of hiding shows on its own, or None.

        The ball left its old motion at t0, between the fit's last point and this
        detection; whenever it did, its speed since is at least the distance from where it
        was last placed to the detection over the time between, less what that place's
        uncertainty allows: from its last detection, ``GAIN_SIGMAS`` times the two
        detections' noise; from the last frame it was hidden, ``[ball]
        occlusion_distance`` from the centre of the robot nearest the detection (a hidden
        ball lies within reach of some robot). The larger bound must pass the kick's tests
        (``_judge``; above the speed before, it bounds the speed after the kick too: the
        mean of a ball that sped up once); the start is the old motion at the fit's last
        point, the velocity the straight line from it to the detection."""
        t, x, y = point
        fit, noise = self.fit, self.config.noise
        t0 = fit.points[-1][0]
        mt, mx, my, vx, vy, _ = fit.line()
        sx, sy = mx + vx * (t0 - mt), my + vy * (t0 - mt)
        bound = -math.inf
        seen = [p for p in fit.points if p[0] not in fit.carried]
        if seen:
            ts, xs, ys = seen[-1]
            bound = (math.hypot(x - xs, y - ys) - GAIN_SIGMAS * noise * math.sqrt(2.0)) \
                / (t - ts)
        if self._hidden is not None and self._hidden[0] == t0 and t0 in fit.carried \
                and self._hidden[1]:
            # hidden, it lay within reach of a robot: which one, the camera does not say
            th, centres = self._hidden
            near = min(math.hypot(x - cx, y - cy) for cx, cy in centres)
            bound = max(bound, (near - self.model.occlusion_distance) / (t - th))
        distance = math.hypot(x - sx, y - sy)
        kick, robot = self._judge(sx, sy, t0, bound, 0.0)
        if not kick or distance <= 0.0:
            return None
        speed = distance / (t - t0) + self.model.rolling_deceleration * (t - t0) / 2
        return self._kick(robot, t0, sx, sy, speed * (x - sx) / distance,
                          speed * (y - sy) / distance)

    def _judge(self, sx: float, sy: float, t0: float, speed: float,
               uncertainty: float) -> tuple[bool, RobotRef | None]:
        """Whether a ball leaving (sx, sy) at t0 at ``speed`` is a kick, and its kicker
        (None: none, where none is required). The speed must exceed the old motion's
        (``_Fit.speed``) by ``min_speed_gain`` and by ``uncertainty``, and the robot
        nearest by ``push_margin``; the ball must not be squeezed against a wall."""
        config = self.config
        if speed - self.fit.speed() < max(config.min_speed_gain, uncertainty):
            return False, None
        robot, robot_speed = self._kicker(sx, sy, t0)
        if (robot is None and config.require_robot) or speed <= robot_speed + config.push_margin:
            return False, robot
        if robot is not None and _wall_gap(sx, sy, self.walls, self.model.radius) \
                <= PINCH_GAP:
            return False, robot  # squeezed out between the robot and the wall
        return True, robot

    def _kick(self, robot: RobotRef | None, t0: float, sx: float, sy: float, kvx: float,
              kvy: float) -> Kick | None:
        """The kick with its stop, the ball's roll from the start (``roll``); None for a
        ball faster than ``KICK_SPEED_LIMIT``, which jumped."""
        if not math.hypot(kvx, kvy) <= KICK_SPEED_LIMIT:
            return None
        stop_after, stop_x, stop_y = roll(sx, sy, kvx, kvy, self.model, self.walls).stop
        return Kick(robot, t0, sx, sy, kvx, kvy, t0 + stop_after, stop_x, stop_y)

    def _kicker(self, x: float, y: float, t0: float) -> tuple[RobotRef | None, float]:
        """The robot nearest the ball at (x, y) within ``kick_distance``, over the frames
        kept from the one before t0 on, and the fastest speed over them of its point under
        the ball (its centre's velocity and its turn, v + omega x r: a turning robot's
        front moves faster than its centre), 0 if none."""
        frames = list(self._robots)
        start = max((k for k, (t, _, _) in enumerate(frames) if t <= t0), default=0)
        best, best_gap, speeds = None, self.config.kick_distance, {}
        for _, own, opponents in frames[start:]:
            for ref, robot in _robots(own, opponents):
                gap = box_gap(x, y, robot, self.box, self.model.radius)
                v, pose = robot.velocity, robot.pose
                dx, dy = x - pose.x, y - pose.y
                speed = math.hypot(v.vx - v.omega * dy, v.vy + v.omega * dx)
                speeds[ref] = max(speeds.get(ref, 0.0), speed)
                if gap <= best_gap:
                    best, best_gap = ref, gap
        return best, speeds.get(best, 0.0) if best is not None else 0.0


def _wall_gap(x: float, y: float, walls: WallLines, radius: float) -> float:
    """The distance from the ball's surface to the nearest wall it lies against (m; a wall
    counts within its extent and a ball's radius beyond its ends)."""
    offset = np.array([x, y]) - walls.start
    across = np.einsum("ij,ij->i", offset, walls.inward) - radius
    along = np.einsum("ij,ij->i", offset, walls.direction)
    facing = (along >= -radius) & (along <= walls.length + radius) & (across > -radius)
    return float(across[facing].min()) if facing.any() else math.inf


class BallEvents:
    """Possession and kicks together, as the estimator runs them at the end of each frame."""

    def __init__(self, config: BallEventsConfig, box: Box, model: BallModel,
                 walls: WallLines) -> None:
        self.possession = Possession(config, box, model.radius)
        self.kicks = KickDetector(config, box, model, walls)

    def update(self, t: float, detection: BallDetection | None, ball: BallState | None,
               own: tuple[RobotState, ...], opponents: tuple[RobotState, ...]
               ) -> tuple[RobotRef | None, tuple[Kick, ...]]:
        """This frame's holder of the ball and its kicks (none or one)."""
        holder = self.possession.update(ball, own, opponents)
        kick = self.kicks.update(t, detection, ball, own, opponents)
        return holder, (() if kick is None else (kick,))
