"""Asking robots whose ids are in doubt to show who they are: a short turn in place, one
robot at a time, that the swap detector (``mi20.runtime.autoreid``) tells apart (design:
``docs/notes/runtime.md``). Pure: the decision module passes each world state and its
commands."""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

from mi20.checks import require
from mi20.team.control import Wheels
from mi20.world import Visibility, WorldState


@dataclass(frozen=True, slots=True)
class WiggleConfig:
    """One wiggle: ``turn`` s at ``rate`` rad/s to the left, ``rest`` s still, as long to
    the right (the robot ends facing about as it began), then ``rest`` s still before the
    next robot's.

    Attributes
    ----------
    rate : float
        Turn rate (rad/s).
    turn : float
        How long each turn lasts (s), or ``frames`` intervals if that is longer.
    rest : float
        How long the robot stands still after each turn (s).
    at_start : bool
        Wiggle every robot, in id order, when tracking starts.
    when_found : bool
        Wiggle a robot seen again after it was lost.
    settle : float
        Wait this long after the first world state before the first wiggle (s).
    frames : int
        Each turn lasts at least this many of the world states' intervals.
    """

    rate: float = 5.0
    turn: float = 0.3
    rest: float = 0.15
    at_start: bool = True
    when_found: bool = True
    settle: float = 0.3
    frames: int = 8

    def __post_init__(self) -> None:
        require(0 < self.rate <= 20.0, "rate", "must be more than 0 and at most 20 rad/s")
        require(0 < self.turn <= 2.0, "turn", "must be more than 0 and at most 2 s")
        require(0 <= self.rest <= 2.0, "rest", "must lie in [0, 2] s")
        require(0 <= self.settle <= 5.0, "settle", "must lie in [0, 5] s")
        require(1 <= self.frames <= 100, "frames", "must lie in [1, 100]")

    def duration(self, turn: float) -> float:
        """One robot's wiggle with its pauses (s), each turn lasting ``turn`` s (the
        setting, or longer for a slow camera)."""
        return 2 * (turn + self.rest)


class Wiggle:
    """The queue of robots to wiggle and the one wiggling now; ``apply`` puts its turn in
    place of the policy's command, by the frame clock.

    Parameters
    ----------
    settings : WiggleConfig
        How each wiggle goes and when.
    wheel_base : float
        The robots' (m): a turn in place is the wheels at ``rate * wheel_base / 2``.
    """

    def __init__(self, settings: WiggleConfig, wheel_base: float) -> None:
        self.settings = settings
        self.wheel_base = wheel_base
        self.queue: deque[int] = deque()
        # (robot, when its wiggle began, how long each of its turns lasts)
        self.current: tuple[int, float, float] | None = None
        self.started: float | None = None  # the first world state's time
        self.began: list[tuple[int, float]] = []  # each wiggle: robot, when it began
        self.intervals: deque[float] = deque(maxlen=16)  # between recent world states (s)
        self._previous: float | None = None
        self.lost: set[int] = set()
        self.done = 0  # wiggles finished

    def ask(self, robot_id: int) -> None:
        """Wiggle this robot when its turn comes (once, however often asked meanwhile)."""
        if robot_id not in self.queue and (self.current is None
                                           or self.current[0] != robot_id):
            self.queue.append(robot_id)

    def _turn(self) -> float:
        """How long a turn lasts now (s): ``turn``, or ``frames`` world-state intervals
        (their mean, which dropped frames lengthen) if that is longer."""
        if not self.intervals:
            return self.settings.turn
        interval = sum(self.intervals) / len(self.intervals)
        return max(self.settings.turn, self.settings.frames * interval)

    def apply(self, world: WorldState, wheels: dict[int, Wheels]) -> dict[int, Wheels]:
        """The policy's commands with the wiggling robot's replaced by its turn.

        Parameters
        ----------
        world : WorldState
            The latest estimate: its time drives the wiggles, its own robots' visibility
            says who is asked; a clock that goes back starts the wiggles afresh.
        wheels : dict of int to Wheels
            The policy's commands by robot id.

        Returns
        -------
        dict of int to Wheels
            A new dict.
        """
        settings = self.settings
        if self._previous is not None and world.timestamp < self._previous:
            self.queue.clear()
            self.current = self.started = self._previous = None
            self.intervals.clear()
            self.lost.clear()
        if self.started is None:
            self.started = world.timestamp
            if settings.at_start:
                for robot in sorted(world.own, key=lambda r: r.id):
                    self.ask(robot.id)
        for robot in world.own:
            if robot.visibility is Visibility.LOST:
                self.lost.add(robot.id)
            elif robot.id in self.lost and robot.visibility is Visibility.SEEN:
                self.lost.discard(robot.id)
                if settings.when_found:
                    self.ask(robot.id)
        now = world.timestamp
        if self._previous is not None and now > self._previous:
            self.intervals.append(now - self._previous)
        self._previous = now
        if self.current is not None and \
                now - self.current[1] >= settings.duration(self.current[2]):
            self.current = None
            self.done += 1
        settling = now - self.started < settings.settle
        while self.current is None and self.queue and not settling:
            robot_id = self.queue.popleft()
            if any(r.id == robot_id and r.visibility is not Visibility.LOST
                   for r in world.own):  # one lost meanwhile is asked again when found
                self.current = (robot_id, now, self._turn())
                self.began.append((robot_id, now))
        if self.current is None:
            return wheels
        robot_id, began, length = self.current
        phase = now - began
        if phase < length:
            turn = settings.rate
        elif length + settings.rest <= phase < 2 * length + settings.rest:
            turn = -settings.rate
        else:
            turn = 0.0
        side = turn * self.wheel_base / 2  # a turn in place: the wheels at ± this (m/s)
        return {**wheels, robot_id: Wheels(-side, side)}
