"""What the field view's page is sent, as plain JSON-ready maps: the field's shape once,
then each world state with the truth of its frame and the figures of the side panel.
Metres, seconds and radians, as everywhere; the page scales them to pixels."""

from __future__ import annotations

from dataclasses import dataclass

from mi20.estimator.ball_events import roll
from mi20.estimator.motion import WallLines
from mi20.estimator.settings import EstimatorConfig
from mi20.protocol.messages import CameraReport
from mi20.runtime.camera_health import status_line
from mi20.world import Kick, RobotState, WorldState

#: The lines painted on a MiroSoT field (m), drawn only (the estimator knows walls and
#: goals): centre circle radius, and each goal area's depth and width in front of a goal.
MARKINGS = {"3x3": (0.20, 0.15, 0.50), "5x5": (0.25, 0.15, 0.50), "7x7": (0.25, 0.15, 0.50)}
#: Seconds (of the frames' clock) a kick's path is drawn after the kick, at most (and not
#: after its predicted stop).
KICK_SHOWN = 2.0


@dataclass(frozen=True, slots=True)
class Figures:
    """The side panel's figures for one frame."""

    rate: float  # world states a second, recently
    latency: dict[str, tuple[float, float] | None]  # stage -> p50, p99 (s) since receipt
    swaps: int  # ID swaps against the truth so far
    swapped: frozenset[int]  # own robots whose id is on another's robot now
    frames: int  # world states so far
    corrected: int  # of them, with a corrected collision
    kicks: int = 0  # kicks reported so far
    kick: Kick | None = None  # the latest of them
    score: str | None = None  # goals own:opponents, where the truth has a ball


class KickPaths:
    """A kick's predicted roll from its start to its stop, bounces and all, on the
    estimator's field (``mi20.estimator.ball_events.roll``): the points the page draws."""

    def __init__(self, config: EstimatorConfig) -> None:
        self.model = config.ball
        self.walls = WallLines.of(config.field.build().walls)
        self._last: tuple[Kick, list[list[float]]] | None = None

    def __call__(self, kick: Kick) -> list[list[float]]:
        if self._last is None or self._last[0] != kick:  # one kick is drawn many frames
            path = roll(kick.x, kick.y, kick.vx, kick.vy, self.model, self.walls)
            self._last = (kick, [[x, y] for _, x, y in path.points])
        return self._last[1]


def _kick(kick: Kick | None, now: float, paths: KickPaths | None) -> dict | None:
    """The latest kick for the page while it is shown: from its start until ``KICK_SHOWN``
    s later or its stop."""
    if kick is None or not kick.t <= now <= min(kick.stop_t, kick.t + KICK_SHOWN):
        return None
    robot = None if kick.robot is None else {"team": kick.robot.team, "id": kick.robot.id}
    return {"robot": robot, "t": kick.t, "x": kick.x, "y": kick.y, "vx": kick.vx,
            "vy": kick.vy, "stop_t": kick.stop_t, "stop": [kick.stop_x, kick.stop_y],
            "path": paths(kick) if paths is not None
            else [[kick.x, kick.y], [kick.stop_x, kick.stop_y]]}


def field_message(config: EstimatorConfig, mode: str, control: bool,
                  frames: int = 0) -> dict:
    """The field's shape (its boundary polygon, goals, centre circle) and the robots' size,
    sent when a page connects. ``mode``: "live" or "log" (``frames`` in the log);
    ``control``: whether the page may re-identify (a live estimator's control link)."""
    field_ = config.field.build()
    centre, area_depth, area_width = MARKINGS[config.field.size]
    return {"type": "field", "mode": mode, "control": control, "frames": frames,
            "length": field_.length, "width": field_.width,
            "goal_width": field_.goal_width, "goal_depth": field_.goal_depth,
            "boundary": [list(p) for p in field_.boundary],
            "centre_radius": min(centre, field_.width / 4),
            "goal_area": [min(area_depth, field_.length / 4), min(area_width, field_.width / 2)],
            "robot": {"half_length": config.robot.half_length,
                      "half_width": config.robot.half_width}}


def _robot(r: RobotState, swapped: frozenset[int] = frozenset()) -> dict:
    entry = {"id": r.id, "x": r.pose.x, "y": r.pose.y, "theta": r.pose.theta,
             "vx": r.velocity.vx, "vy": r.velocity.vy, "visibility": str(r.visibility),
             "collided": r.collided, "swapped": r.id in swapped}
    if r.collided:
        entry["predicted"] = [r.predicted.x, r.predicted.y, r.predicted.theta]
        entry["corrected"] = [r.corrected.x, r.corrected.y, r.corrected.theta]
    return entry


def frame_message(world: WorldState, truth: WorldState | None, figures: Figures,
                  index: int | None = None, playing: bool | None = None,
                  paths: KickPaths | None = None) -> dict:
    """One world state for the page, with its frame's truth (from the simulated field) and
    the panel's figures; in a log, its ``index`` and whether it is ``playing``. The ball
    comes with how it was seen and who holds it; the latest kick while it is shown, with
    its path (``paths``; without, a straight line from its start to its stop)."""
    ball = None
    if world.ball is not None:
        b = world.ball
        ball = {"x": b.x, "y": b.y, "vx": b.vx, "vy": b.vy, "seen": b.seen,
                "visibility": b.visibility.value}
    held = world.possession
    message = {
        "type": "frame", "frame_number": world.frame_number, "timestamp": world.timestamp,
        "own": [_robot(r, figures.swapped) for r in world.own],
        "opponents": [_robot(r) for r in world.opponents],
        "ball": ball, "contacts": world.contacts,
        "contact_points": [list(p) for p in world.contact_points],
        "in_doubt": list(world.in_doubt),
        "possession": None if held is None else {"team": held.team, "id": held.id},
        "kick": _kick(figures.kick, world.timestamp, paths),
        "truth": None if truth is None else {
            "own": [{"id": r.id, "x": r.pose.x, "y": r.pose.y, "theta": r.pose.theta}
                    for r in truth.own],
            "opponents": [{"id": r.id, "x": r.pose.x, "y": r.pose.y, "theta": r.pose.theta}
                          for r in truth.opponents],
            "ball": None if truth.ball is None else {"x": truth.ball.x, "y": truth.ball.y}},
        "figures": {"rate": figures.rate, "swaps": figures.swaps, "frames": figures.frames,
                    "corrected": figures.corrected, "kicks": figures.kicks,
                    "score": figures.score,
                    "latency": {stage: None if p is None else list(p)
                                for stage, p in figures.latency.items()}},
    }
    if index is not None:
        message["index"], message["playing"] = index, bool(playing)
    return message


def cameras_message(report: CameraReport | None) -> list[dict] | None:
    """The SSL-Vision cameras' health for the page's camera panel: one entry per camera,
    its line of figures and its problems (None: no camera reports its health)."""
    if report is None:
        return None
    return [{"camera": c.camera, "line": status_line(c), "problems": list(c.problems)}
            for c in report.cameras]
