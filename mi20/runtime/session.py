"""One estimator's run between its inputs and its world states, without I/O, live or from
a log: this PC's time is passed in, so that a replay computes the recorded states bit for
bit (design: ``docs/notes/runtime.md``)."""

from __future__ import annotations

import dataclasses
import logging

from mi20.estimator.loop import Estimator
from mi20.estimator.motion import Control
from mi20.estimator.settings import EstimatorConfig
from mi20.geometry import Pose
from mi20.log_rate import worth_logging
from mi20.runtime.autoreid import AutoReidConfig, SwapDetector
from mi20.runtime.command_history import CommandHistory
from mi20.runtime.compensation import MAX_HORIZON, LatencyConfig, ahead
from mi20.runtime.start import (
    first_off_field,
    labelled,
    line_up,
    not_a_row,
    off_spots,
    on_spots,
)
from mi20.world import Ahead, Visibility, VisionFrame, WorldState

log = logging.getLogger(__name__)

#: Commands kept for frames tracked late: more than the vision link's queue can hold.
COMMAND_HISTORY = 64
#: A frame this much older (s) than the last tracked one: the source's clock went back (a
#: camera system restarted): tracking starts again from the robots' last poses.
RESTART_AFTER = 1.0
#: A timestamp later than this (s) is Unix time (2001 on): the source's clock is a wall one.
UNIX_2001 = 978307200.0


class Session:
    """The estimator's run: the start rule, the commands, the clock, compensation and
    re-identification.

    Parameters
    ----------
    config : EstimatorConfig
        The estimator's configuration.
    own : dict of int to Pose, or None
        The own robots' ids and start poses; None to take them from the first frame that
        shows ``line_up`` own robots.
    line_up : int
        How many own robots that frame must show.
    from_ids : bool
        Take the ids the vision system labelled the robots with, not left to right by x.
    compensation : LatencyConfig, optional
        Latency compensation, on where ``compensate`` is set: each world state also carries
        the own robots predicted to when the next command acts. None: off.
    autoreid : AutoReidConfig, optional
        Repair swapped ids by commanded motion with these settings, where ``enabled`` is set.
        None: off.
    """

    def __init__(self, config: EstimatorConfig, own: dict[int, Pose] | None,
                 line_up: int = 0, from_ids: bool = False,
                 compensation: LatencyConfig | None = None,
                 autoreid: AutoReidConfig | None = None) -> None:
        self.config = config
        # repairs swapped ids by commanded motion, if asked (mi20.runtime.autoreid)
        self.detector = (SwapDetector(autoreid) if autoreid is not None and autoreid.enabled
                         else None)
        self.auto_swaps = 0
        self.last_auto_swap: tuple[int, int] | None = None  # the latest pair it swapped
        self.estimator = Estimator(config, own) if own is not None else None
        self.start_poses = dict(own) if own is not None else None  # the layout, if given
        self.frame: VisionFrame | None = None  # the latest frame tracked
        self.line_up = line_up
        self.from_ids = from_ids
        self.compensation = (compensation if compensation is not None and compensation.compensate
                             else None)
        self.controls: dict[int, Control] = {}  # the latest commands
        # recent commands by the time of the frame they answered: a frame tracked late (a
        # backlog after a stall) is predicted with the commands in force then, not now
        self.history = CommandHistory(COMMAND_HISTORY)
        # commands by the time they act on the robots (the frame clock), for compensation
        self.acting = CommandHistory(COMMAND_HISTORY)
        self.clock_offset: float | None = None  # this PC's clock minus the frame clock
        self.last: WorldState | None = None
        self.waited = 0  # frames that did not show the line-up the start rule waits for
        self.restarts = 0  # times the source's clock went back and tracking began again
        self.dropped = 0  # frames refused (out of order)
        self.horizons_clamped = 0  # predictions that would have gone too far (or back)
        # every own robot was lost: the next frames are checked against the start rule
        self.all_lost = False
        self.in_doubt: frozenset[int] = frozenset()  # ids given without the rule, after
        self.rule_reapplied = 0  # times the start rule gave the ids again after all were lost

    @property
    def waiting(self) -> str:
        """What the start rule waits for."""
        return (f"{self.line_up} own robots "
                f"{'labelled by vision' if self.from_ids else 'in a row'}")

    def command(self, decided: float, wheels: tuple[tuple[int, float, float], ...],
                now: float) -> None:
        """Take new wheel commands.

        Parameters
        ----------
        decided : float
            The timestamp (s, the frame clock) of the frame they were decided on.
        wheels : tuple of (int, float, float)
            Each robot's id and left and right wheel speeds (m/s).
        now : float
            When they came (s, this PC's clock).
        """
        wheel_base = self.config.robot.wheel_base
        self.controls = {i: Control.from_wheels(left, right, wheel_base)
                         for i, left, right in wheels}
        self.history.record(decided, self.controls)
        if self.compensation is not None and self.clock_offset is not None:
            self.acting.record(now + self.compensation.command - self.clock_offset,
                               self.controls)

    def track(self, frame: VisionFrame, now: float) -> WorldState | None:
        """Track one frame; ``last`` becomes its world state.

        Parameters
        ----------
        frame : VisionFrame
            The camera frame.
        now : float
            When it came (s, this PC's clock).

        Returns
        -------
        WorldState or None
            None if it starts nothing yet (the start rule waits) or is refused (out of
            order: counted, logged).
        """
        if self.estimator is None and not self._start_from(frame):
            return None
        if self.estimator.time is not None and \
                frame.timestamp < self.estimator.time - RESTART_AFTER:
            self._restart(frame)
        # robots put back after all were lost stand where they were put: no command of
        # the time they were lost moves them on this frame
        placed = self.all_lost and bool(frame.own) and self._after_all_lost(frame)
        try:
            world = self.estimator.step(frame, {} if placed else
                                        self.history.at(frame.timestamp))
        except ValueError as exc:  # a frame out of order: counted, not fatal
            self.dropped += 1
            log.warning("frame %d dropped: %s", frame.frame_number, exc)
            return None
        if self.compensation is not None:
            world = self._ahead(world, frame, now)
        if self.in_doubt:
            world = dataclasses.replace(world, in_doubt=tuple(sorted(self.in_doubt)))
        self.all_lost = self.all_lost or _every_one_lost(world)
        self.last = dataclasses.replace(world, t_received=frame.t_received)
        self.frame = frame
        if self.detector is not None:
            self._check_labels(world)
        return self.last

    def _after_all_lost(self, frame: VisionFrame) -> bool:
        """The first frames that show own robots after all were lost (a kick-off after a
        goal, the cameras restarted): the ids by the start rule where the frame meets it,
        else the lost tracks take the detections and their ids are in doubt, for the wiggle
        and a re-identification to settle."""
        tracked = self.estimator.own.ids
        poses, why_not = self._rule_poses(frame, len(tracked))
        if poses is not None and set(poses) <= set(tracked):
            self.estimator.reidentify(poses)
            self.all_lost, self.in_doubt = False, frozenset()
            self.rule_reapplied += 1
            if self.detector is not None:
                self.detector.forget()
            log.warning("every own robot was lost; frame %d meets the start rule: robots %s "
                        "identified by it again", frame.frame_number,
                        ", ".join(map(str, sorted(poses))))
            return True
        if len(frame.own) >= len(tracked):  # all back, and not as the rule needs them
            self.all_lost = False
        if self.in_doubt != frozenset(tracked):
            self.in_doubt = frozenset(tracked)
            log.warning("every own robot was lost, and frame %d does not meet the start rule "
                        "(%s): robots %s take the detections nearest their last poses, their "
                        "ids in doubt until re-identified", frame.frame_number, why_not,
                        ", ".join(map(str, sorted(tracked))))
        return False

    def _rule_poses(self, frame: VisionFrame,
                    count: int) -> tuple[dict[int, Pose] | None, str]:
        """The ids this frame's own robots get by the start rule, or None and why not."""
        if self.from_ids or self.start_poses is None:
            poses = self._labelled_or_in_a_row(frame, count)
            if poses is None:
                return None, f"{len(frame.own)} own robots seen, {self.waiting} needed"
            # left to right again only from a row: a team scattered mid-game (the cameras
            # restarted) is no line-up, and numbering it by x would give ids at random
            problem = None if self.from_ids else not_a_row(frame.own)
            return (None, problem) if problem else (poses, "")
        problem = off_spots(frame.own, self.start_poses)
        return (None, problem) if problem else (on_spots(frame.own, self.start_poses), "")

    def _check_labels(self, world: WorldState) -> None:
        """Swap two ids whose tracks move as each other's robot was told to (the next
        world state shows it)."""
        lagged = [self.history.at(world.timestamp - lag)
                  for lag in self.detector.settings.lags]
        found = self.detector.observe(world, lagged)
        if found is None:
            return
        self.estimator.swap(found.first, found.second)
        self.detector.forget()
        self.auto_swaps += 1
        self.last_auto_swap = (found.first, found.second)
        log.warning("automatic re-identification: robots %d and %d move as each other was "
                    "told: swapped (confidence %.2f, frame %d)", found.first, found.second,
                    found.confidence, world.frame_number)

    def captured(self, frame: VisionFrame, now: float) -> float:
        """The frame's capture in Unix time, as the tracker protocol stamps it: its own
        timestamp where the source stamps Unix time (SSL-Vision), else the time it came in
        less the camera's latency (the simulated field's clock starts at 0)."""
        if frame.timestamp > UNIX_2001:
            return frame.timestamp
        received = frame.t_received if frame.t_received is not None else now
        return received - (self.compensation.camera if self.compensation else 0.0)

    def _ahead(self, world: WorldState, frame: VisionFrame, now: float) -> WorldState:
        """The world state with its own robots predicted from the frame's capture to when
        the next command will act: ``now``, plus the command's delay, in the frame's
        clock."""
        settings = self.compensation
        received = frame.t_received if frame.t_received is not None else now
        camera = (received - frame.timestamp if settings.camera_from_clock
                  else settings.camera)
        self.clock_offset = received - camera - frame.timestamp
        horizon = now + settings.command - self.clock_offset - frame.timestamp
        if not 0.0 <= horizon <= MAX_HORIZON:  # a clock or a latency set wrong: said, and
            self.horizons_clamped += 1  # the estimate is passed on as it is (no prediction)
            if worth_logging(self.horizons_clamped):
                log.warning("latency compensation: %.3f s ahead is outside [0, %g] s (a "
                            "clock not synchronised, or a latency set wrong?): not predicted "
                            "(%d times so far)", horizon, MAX_HORIZON, self.horizons_clamped)
            horizon = 0.0
        acts = frame.timestamp + horizon
        own = tuple(ahead(r, self.acting, frame.timestamp, acts, self.config.drive)
                    for r in world.own)
        return dataclasses.replace(world, ahead=Ahead(horizon, own))

    def _restart(self, frame: VisionFrame) -> None:
        """Track afresh from this frame, every own robot from its last pose: the source's
        clock went back, so the filters' time would refuse every frame from now on."""
        last = self.last.own if self.last is not None else ()
        poses = ({r.id: r.pose for r in last} if last
                 else {i: Pose(*x[:3]) for i, x in zip(self.estimator.own.ids,
                                                      self.estimator.own_bank.x.tolist(),
                                                      strict=True)})
        self.restarts += 1
        log.warning("frame %d is %.3f s older than the last one tracked: the source's clock "
                    "went back; tracking again from the robots' last poses (%d restarts)",
                    frame.frame_number, self.estimator.time - frame.timestamp, self.restarts)
        self.estimator = Estimator(self.config, poses)
        self.acting = CommandHistory(COMMAND_HISTORY)
        self.history = CommandHistory(COMMAND_HISTORY)

    def _start_from(self, frame: VisionFrame) -> bool:
        """Start tracking from this frame if it shows the line-up (ids by x), or, from
        vision's ids, labels every robot."""
        poses = self._labelled_or_in_a_row(frame, self.line_up)
        if poses is None:
            self.waited += 1
            return False
        self.estimator = Estimator(self.config, poses)
        log.info("robots %s identified %s in frame %d", ", ".join(map(str, sorted(poses))),
                 "by vision's ids" if self.from_ids else "left to right", frame.frame_number)
        return True

    def _labelled_or_in_a_row(self, frame: VisionFrame, count: int) -> dict[int, Pose] | None:
        """The ids of this frame's ``count`` own robots by vision's labels (``from_ids``),
        else left to right; None unless the frame shows them so."""
        if self.from_ids:
            return labelled(frame.own, frame.own_ids, count) if frame.own_ids else None
        return line_up(frame.own, count)

    def reidentify(self, swap: tuple[int, int] | None = None,
                   poses: tuple[tuple[int, Pose], ...] = (), by_rule: bool = False) -> str:
        """Re-identify own robots between two frames.

        Parameters
        ----------
        swap : tuple of (int, int), optional
            Two ids to swap.
        poses : tuple of (int, Pose)
            Robots to start afresh at these poses.
        by_rule : bool
            Every robot afresh from the latest frame by the start rule.

        Returns
        -------
        str
            What was done, for the log and the one who asked.

        Raises
        ------
        NotTracking
            No robot is tracked yet.
        UnknownRobot
            An id is not one of the tracked.
        OffField
            A pose lies off the field, as the start rules judge it.
        RuleNotMet
            The latest frame does not show what the start rule needs.
        """
        if self.estimator is None:
            raise NotTracking(f"no robot is tracked yet: waiting for a frame with "
                              f"{self.waiting}")
        if by_rule:
            poses = tuple(sorted(self._by_rule().items()))
        self._check_on_field(poses)
        tracked = self.estimator.own.ids
        asked = swap if swap is not None else [i for i, _ in poses]
        unknown = [i for i in asked if i not in tracked]
        if unknown:
            raise UnknownRobot(f"robot {unknown[0]} is not tracked (tracked: "
                               f"{', '.join(map(str, sorted(tracked)))})")
        if swap is not None:
            self.estimator.swap(*swap)
            detail = f"swapped robots {swap[0]} and {swap[1]}"
        else:
            self.estimator.reidentify(dict(poses))
            detail = ("by the start rule, " if by_rule else "") + "set " + ", ".join(
                f"robot {i} to ({p.x:.3f}, {p.y:.3f}, {p.theta:.3f})" for i, p in poses)
        log.warning("re-identified: %s", detail)
        self.in_doubt -= set(swap if swap is not None else (i for i, _ in poses))
        if self.detector is not None:
            self.detector.forget()
        return detail

    def _check_on_field(self, poses: tuple[tuple[int, Pose], ...]) -> None:
        """OffField for the first pose off the estimator's field (a robot set there would
        be tracked where no robot can stand)."""
        off = first_off_field(poses, self.estimator.field, self.config.robot.box)
        if off is not None:
            raise OffField(f"robot {off[0]}: {off[1]}")

    def _by_rule(self) -> dict[int, Pose]:
        """The tracked robots' ids given to the latest frame's detections as at the start:
        by vision's labels, left to right, or to the detections nearest the layout's
        spots (the robots put back on them)."""
        frame, tracked = self.frame, self.estimator.own.ids
        if frame is None:
            raise RuleNotMet("no frame tracked yet to re-identify from")
        if self.from_ids or self.start_poses is None:
            poses = self._labelled_or_in_a_row(frame, len(tracked))
            wanted = f"{len(tracked)} own robots" + (" labelled by vision" if self.from_ids
                                                      else "")
        else:
            poses = on_spots(frame.own, self.start_poses)
            if poses is None and len(frame.own) == len(self.start_poses):  # one too far
                raise RuleNotMet(f"frame {frame.frame_number}: "
                                 f"{off_spots(frame.own, self.start_poses)}; the start rule "
                                 "needs the robots put back on their start spots")
            wanted = f"{len(self.start_poses)} own robots (one at each start spot)"
        if poses is None:
            raise RuleNotMet(f"frame {frame.frame_number} shows {len(frame.own)} own robots"
                             f"{' labelled' if self.from_ids else ''}; the start rule needs "
                             f"{wanted}")
        unknown = sorted(set(poses) - set(tracked))
        if unknown:
            raise UnknownRobot(f"robot {unknown[0]} is not tracked")
        return poses


def _every_one_lost(world: WorldState) -> bool:
    """Whether every own robot of this world state is lost (and there is one)."""
    return bool(world.own) and all(r.visibility is Visibility.LOST for r in world.own)


class RuleNotMet(ValueError):
    """A re-identification by the start rule from a frame that does not show its robots."""


class OffField(ValueError):
    """A re-identification that would set a robot where no robot can stand."""


class NotTracking(ValueError):
    """A re-identification asked before the start rule found its robots."""


class UnknownRobot(ValueError):
    """A re-identification naming a robot that is not tracked."""
