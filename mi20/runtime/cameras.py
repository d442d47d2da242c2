"""The simulated field's SSL-Vision cameras: one whole-field frame as several cameras side by
side see it, each with the faults it is given (a calibration shifted, frames late, a lower
rate, a clock off or drifting), to test that the cameras' health finds them. Here, beside
the merge, rather than in ``mi20.sim``: the system file's ``[[sim.faults]]`` are these, and
the commands that only read settings load no simulator."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, replace

from mi20.checks import require
from mi20.runtime.merge import CameraFrame, Detection, split_into_cameras
from mi20.world import VisionFrame


@dataclass(frozen=True, slots=True)
class CameraFault:
    """What is wrong with one camera (``camera``: its id, from 0).

    Attributes
    ----------
    shift_x, shift_y : float
        Metres added to every detection's x and y: a calibration off.
    lag : float
        Seconds it sends each frame later than the others (and stamps ``t_sent`` so).
    every : int
        It sends one capture in ``every`` (its rate divided by it), numbered on.
    clock_offset, clock_drift : float
        Seconds its clock is ahead of the others', and seconds it gains a second.
    """

    camera: int
    shift_x: float = 0.0
    shift_y: float = 0.0
    lag: float = 0.0
    every: int = 1
    clock_offset: float = 0.0
    clock_drift: float = 0.0

    def __post_init__(self) -> None:
        require(0 <= self.camera < 8, "camera", "must be a camera's id, 0 to 7")
        require(abs(self.shift_x) <= 0.5, "shift_x", "must lie within ±0.5 m")
        require(abs(self.shift_y) <= 0.5, "shift_y", "must lie within ±0.5 m")
        require(0 <= self.lag <= 0.5, "lag", "must lie in [0, 0.5] s")
        require(1 <= self.every <= 10, "every", "must be 1 to 10 (one capture in every)")
        require(abs(self.clock_offset) <= 1.0, "clock_offset", "must lie within ±1 s")
        require(abs(self.clock_drift) <= 0.1, "clock_drift", "must lie within ±0.1 s/s")


@dataclass(frozen=True, slots=True)
class Packet:
    """One camera's frame of a capture, to be sent ``delay`` s after the capture's others."""

    delay: float
    frame: CameraFrame


class SslCameras:
    """``cameras`` cameras in strips along x, each seeing ``overlap`` m into its
    neighbours'; ``faults`` by camera. A capture's packets (``capture``) carry times on
    each camera's clock: Unix time, the field's clock plus ``epoch``."""

    def __init__(self, cameras: int, overlap: float, length: float, own: str = "blue",
                 faults: Iterable[CameraFault] = (), epoch: float = 0.0) -> None:
        self.cameras, self.overlap, self.length, self.own = cameras, overlap, length, own
        self.faults = {f.camera: f for f in faults}
        self.epoch = epoch

    def capture(self, frame: VisionFrame, t_sent: float,
                ids: tuple[int, ...] | None = None) -> list[Packet]:
        """A whole-field ``frame`` (its time the field's clock) sent at ``t_sent`` (Unix
        time) by every camera that takes this capture, faults applied."""
        captured = replace(frame, timestamp=self.epoch + frame.timestamp)
        out = []
        for camera in split_into_cameras(captured, self.own, self.cameras, self.overlap,
                                         self.length, t_sent, ids=ids or None):
            fault = self.faults.get(camera.camera_id)
            if fault is None:
                out.append(Packet(0.0, camera))
            elif frame.frame_number % fault.every == 0:
                out.append(Packet(fault.lag, _faulty(camera, fault, frame.timestamp)))
        return out


def _faulty(camera: CameraFrame, fault: CameraFault, t: float) -> CameraFrame:
    """A camera's frame with its fault: shifted, renumbered, sent late, its times on a clock
    ``clock_offset + clock_drift * t`` ahead (``t``: the field's time)."""
    dx, dy = fault.shift_x, fault.shift_y
    ahead = fault.clock_offset + fault.clock_drift * t

    def moved(robots: tuple[Detection, ...]) -> tuple[Detection, ...]:
        return tuple(replace(d, x=d.x + dx, y=d.y + dy) for d in robots)

    return replace(camera, frame_number=camera.frame_number // fault.every,
                   t_capture=camera.t_capture + ahead,
                   t_sent=camera.t_sent + fault.lag + ahead, blue=moved(camera.blue),
                   yellow=moved(camera.yellow),
                   balls=tuple((x + dx, y + dy, c) for x, y, c in camera.balls))
