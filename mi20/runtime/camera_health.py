"""Cameras that report their own health: each camera's rate, jitter, latency, dropped and
late frames, clock offset and drift, and its calibration offset against the cameras it
overlaps, measured from the frames as they come (design: ``docs/notes/runtime.md``,
"Camera health"). Pure: the caller passes the times in (s, Unix)."""

from __future__ import annotations

import math
import statistics
from collections import deque
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np

from mi20.checks import require
from mi20.world import PROBLEMS, CameraStatus


@dataclass(frozen=True, slots=True)
class HealthConfig:
    """What a healthy camera is.

    Attributes
    ----------
    nominal_rate : float
        Frames per second a camera should give; 0: the cameras' median rate.
    max_offset : float
        Largest calibration offset (m) against the overlapping cameras; beyond it a
        camera is flagged and weighted down in the fusion (``flagged_weight``).
    max_lag : float
        Largest latency (s) above the other cameras' median.
    max_clock_offset, max_drift : float
        Largest clock offset (s) and drift (s/s) against the other cameras.
    rate_tolerance, max_drop_fraction : float
        A rate below ``(1 - rate_tolerance)`` times the nominal one, and more than this
        fraction of a window's frames missing, are problems.
    window, clock_window : float
        Seconds the rate, jitter, latency and drops (``window``), and the clock's offset and
        drift (``clock_window``), are measured over.
    samples, min_samples : int
        Overlap offsets kept per camera pair (a running median), and how many it takes to
        judge one.
    flagged_weight : float
        A camera flagged for its offset weighs this much (times its confidence) in the
        fusion of a robot several cameras see.
    clock_deadband : float
        Clock offsets (s) smaller than this are not applied (receipt jitter).
    warn_every : float
        Seconds before a problem that cleared and came back is warned of again.
    """

    nominal_rate: float = 0.0
    max_offset: float = 0.02
    max_lag: float = 0.01
    max_clock_offset: float = 0.004
    max_drift: float = 0.001
    rate_tolerance: float = 0.2
    max_drop_fraction: float = 0.1
    window: float = 1.0
    clock_window: float = 2.0
    samples: int = 60
    min_samples: int = 10
    flagged_weight: float = 0.1
    clock_deadband: float = 0.001
    warn_every: float = 10.0

    def __post_init__(self) -> None:
        require(self.nominal_rate >= 0, "nominal_rate", "must be 0 (the cameras' median) "
                "or more")
        for name in ("max_offset", "max_lag", "max_clock_offset", "max_drift", "window",
                     "clock_window", "warn_every"):
            require(getattr(self, name) > 0, name, "must be positive")
        require(0 < self.rate_tolerance < 1, "rate_tolerance", "must lie in (0, 1)")
        require(0 < self.max_drop_fraction < 1, "max_drop_fraction", "must lie in (0, 1)")
        require(2 <= self.min_samples <= self.samples, "min_samples",
                "must lie in [2, samples]")
        require(0 < self.flagged_weight <= 1, "flagged_weight", "must lie in (0, 1]")
        require(self.clock_deadband >= 0, "clock_deadband", "must be 0 s or more")


def median_abs_deviation(values: Sequence[float]) -> float:
    """The median of the distances from the median."""
    middle = statistics.median(values)
    return statistics.median(abs(v - middle) for v in values)


#: The quantile of a camera's ``t_sent - receipt`` taken as its clock: high, for the packets
#: read at once, but not the maximum, which one odd packet would make.
ENVELOPE = 0.9


def envelope(values: Sequence[float]) -> float:
    """The ``ENVELOPE`` quantile of the values (linear between the two nearest)."""
    return float(np.quantile(np.asarray(values, float), ENVELOPE))


def envelope_slope(points: Sequence[tuple[float, float]]) -> float:
    """The slope of y over x between the two halves of the points (by x), each half's
    ``envelope`` of y at its median x: robust to the y of late packets, exact on a line."""
    half = len(points) // 2
    first, second = points[:half], points[len(points) - half:]
    x1 = statistics.median(x for x, _ in first)
    x2 = statistics.median(x for x, _ in second)
    if x2 <= x1:
        return 0.0
    return (envelope([y for _, y in second]) - envelope([y for _, y in first])) / (x2 - x1)


def relative_offsets(pairs: dict[tuple[int, int], tuple[float, float]]
                     ) -> dict[int, tuple[float, float]]:
    """Each camera's offset (m) from pairwise medians ``pairs[(a, b)] = b - a``: the least
    squares solution, shifted so that the median camera has none (a camera off alone then
    carries the whole difference; with two cameras each carries half)."""
    cameras = sorted({c for pair in pairs for c in pair})
    index = {c: k for k, c in enumerate(cameras)}
    A = np.zeros((len(pairs), len(cameras)))
    m = np.zeros((len(pairs), 2))
    for row, ((a, b), d) in enumerate(pairs.items()):
        A[row, index[a]], A[row, index[b]] = -1.0, 1.0
        m[row] = d
    o = np.linalg.lstsq(A, m, rcond=None)[0]
    o -= np.median(o, axis=0)
    return {c: (float(o[k, 0]), float(o[k, 1])) for c, k in index.items()}


@dataclass(slots=True)
class _Camera:
    """What is kept of one camera's frames."""

    captures: deque[tuple[float, float]] = field(default_factory=deque)  # t_capture, lat.
    clock: deque[tuple[float, float]] = field(default_factory=deque)  # now, t_sent - now
    gaps: deque[tuple[float, int]] = field(default_factory=deque)  # t_capture, missing
    lates: deque[float] = field(default_factory=deque)  # t_capture of late frames
    last_number: int | None = None
    dropped: int = 0
    late: int = 0


class CameraHealth:
    """The cameras' health, frame by frame (``frame``, ``overlap``, ``late``); the clock
    offset to apply to a camera's times (``clock_offset``), its weight in the fusion
    (``weight``), its status (``statuses``) and the problems to warn of (``warnings``)."""

    def __init__(self, settings: HealthConfig | None = None) -> None:
        self.settings = settings or HealthConfig()
        self._cameras: dict[int, _Camera] = {}
        self._pairs: dict[tuple[int, int], tuple[deque[float], deque[float]]] = {}
        self._statuses: dict[int, CameraStatus] = {}
        self._warned: dict[tuple[int, str], float] = {}  # (camera, problem) -> when
        self._active: set[tuple[int, str]] = set()
        self._applied: dict[int, float] = {}  # the clock offsets applied
        self._lags: dict[int, float] = {}  # lagging cameras' latency above the others'

    def frame(self, camera: int, number: int, t_capture: float, t_sent: float,
              now: float | None = None) -> None:
        """A camera's frame: its number, capture and send times (its clock) and when it came
        (``now``, this PC's clock; None: unknown, and its clock is not measured)."""
        s = self.settings
        c = self._cameras.setdefault(camera, _Camera())
        if c.last_number is not None and number > c.last_number + 1:
            c.dropped += number - c.last_number - 1
            c.gaps.append((t_capture, number - c.last_number - 1))
        c.last_number = number  # numbers that go back: the camera restarted, counted afresh
        c.captures.append((t_capture, t_sent - t_capture))
        for kept in (c.captures, c.gaps):
            while kept and kept[0][0] < t_capture - s.window:
                kept.popleft()
        while c.lates and c.lates[0] < t_capture - s.window:
            c.lates.popleft()
        if now is not None:
            c.clock.append((now, t_sent - now))
            while c.clock and c.clock[0][0] < now - s.clock_window:
                c.clock.popleft()

    def late(self, camera: int, t_capture: float) -> None:
        """A camera's frame came after its capture was merged."""
        c = self._cameras.setdefault(camera, _Camera())
        c.late += 1
        c.lates.append(t_capture)

    def overlap(self, group: Sequence[tuple[int, float, float]]) -> None:
        """One robot as several cameras saw it in one capture: (camera, x, y) each."""
        for k, (a, xa, ya) in enumerate(group):
            for b, xb, yb in group[k + 1:]:
                if a > b:
                    a, xa, ya, b, xb, yb = b, xb, yb, a, xa, ya
                dx, dy = self._pairs.setdefault(
                    (a, b), (deque(maxlen=self.settings.samples),
                             deque(maxlen=self.settings.samples)))
                dx.append(xb - xa)
                dy.append(yb - ya)

    def clock_offset(self, camera: int) -> float:
        """Seconds to take from a camera's times to put them on the other cameras' clock
        (as of the last ``update``)."""
        return self._applied.get(camera, 0.0)

    def weight(self, camera: int) -> float:
        """A camera's weight in the fusion: ``flagged_weight`` if its offset is out of
        bounds, else 1."""
        status = self._statuses.get(camera)
        flagged = status is not None and "offset" in status.problems
        return self.settings.flagged_weight if flagged else 1.0

    def lag(self, camera: int) -> float:
        """Seconds a camera flagged ``lag`` sends later than the others (0 unless flagged):
        how long the merge waits for its frame of a capture."""
        return self._lags.get(camera, 0.0)

    def statuses(self) -> tuple[CameraStatus, ...]:
        """Every camera's status, by camera id (as of the last ``update``)."""
        return tuple(self._statuses[c] for c in sorted(self._statuses))

    def update(self) -> None:
        """Measure every camera afresh from what was kept."""
        s = self.settings
        rates = {c: _rate(kept) for c, kept in self._cameras.items()}
        measured = [r for r in rates.values() if r is not None]
        nominal = s.nominal_rate or (statistics.median(measured) if measured else None)
        latencies = {c: (statistics.median(lat for _, lat in kept.captures)
                         if kept.captures else None) for c, kept in self._cameras.items()}
        clocks = self._clocks()
        offsets, spreads, judged = self._overlaps()
        off = {c for c, o in offsets.items() if math.hypot(*o) > s.max_offset}
        out, lags = {}, {}
        for camera, kept in self._cameras.items():
            others = [v for c, v in latencies.items() if c != camera and v is not None]
            offset, clock = offsets.get(camera), clocks.get(camera)
            problems = []
            if camera in off:
                problems.append("offset")
            elif any(camera in pair and bad and not off.intersection(pair)
                     for pair, bad in judged.items()):
                problems.append("overlap")  # a pair apart, and neither is the one off
            rate = rates[camera]
            if rate is not None and nominal and rate < (1 - s.rate_tolerance) * nominal:
                problems.append("rate")
            excess = (latencies[camera] - statistics.median(others)
                      if others and latencies[camera] is not None else 0.0)
            if excess > s.max_lag:
                problems.append("lag")
                lags[camera] = excess
            if clock is not None and abs(clock[0]) > s.max_clock_offset:
                problems.append("clock")
            if clock is not None and clock[1] is not None and abs(clock[1]) > s.max_drift:
                problems.append("drift")
            missing = sum(n for _, n in kept.gaps)
            if missing > s.max_drop_fraction * (missing + len(kept.captures)):
                problems.append("drops")
            if kept.lates:
                problems.append("late")
            out[camera] = CameraStatus(
                camera, rate, nominal, _jitter(kept), latencies[camera], kept.dropped,
                kept.late, offset, spreads.get(camera),
                None if clock is None else clock[0], None if clock is None else clock[1],
                tuple(problems))
        self._statuses, self._lags = out, lags
        self._applied = {c: v[0] for c, v in clocks.items() if abs(v[0]) >= s.clock_deadband}

    def _clocks(self) -> dict[int, tuple[float, float | None]]:
        """Each camera's clock offset (s) and drift (s/s, None while its window is short)
        against the other cameras'. A packet read late makes ``t_sent - receipt`` smaller,
        never larger: each camera's figure is the upper envelope of it (its ``ENVELOPE``
        quantile), the drift the envelope's slope between the window's two halves, the
        offset the envelope with the drift taken out, at the latest receipt of any camera;
        each less the cameras' median."""
        kept = {c: list(k.clock) for c, k in self._cameras.items() if len(k.clock) >= 3}
        if not kept:
            return {}
        latest = max(clock[-1][0] for clock in kept.values())
        drifts = {c: envelope_slope(clock) for c, clock in kept.items()
                  if clock[-1][0] - clock[0][0] >= self.settings.clock_window / 2}
        raw = {c: envelope([d - drifts.get(c, 0.0) * (t - latest) for t, d in clock])
               for c, clock in kept.items()}
        middle = statistics.median(raw.values())
        drift_middle = statistics.median(drifts.values()) if drifts else 0.0
        return {c: (offset - middle, drifts[c] - drift_middle if c in drifts else None)
                for c, offset in raw.items()}

    def _overlaps(self):
        """Each overlapping camera's offset and spread, and for each judged pair whether
        it is out of bounds."""
        s = self.settings
        medians, spreads, judged = {}, {}, {}
        for pair, (dx, dy) in self._pairs.items():
            if len(dx) < s.min_samples:
                continue
            medians[pair] = (statistics.median(dx), statistics.median(dy))
            judged[pair] = math.hypot(*medians[pair]) > s.max_offset
            spread = math.hypot(median_abs_deviation(dx), median_abs_deviation(dy))
            for camera in pair:
                spreads[camera] = max(spread, spreads.get(camera, 0.0))
        return (relative_offsets(medians) if medians else {}), spreads, judged

    def warnings(self, now: float) -> list[str]:
        """The problems to warn of now: each one as it starts, unless the same camera's
        same problem was warned of less than ``warn_every`` s ago (``now``: any clock)."""
        active = {(st.camera, p) for st in self._statuses.values() for p in st.problems}
        out = []
        for key in sorted(active - self._active):
            if now - self._warned.get(key, -math.inf) >= self.settings.warn_every:
                self._warned[key] = now
                out.append(describe(self._statuses[key[0]], key[1]))
        self._active = active
        return out


def _rate(kept: _Camera) -> float | None:
    """Frames a second over the window (None below three frames)."""
    times = [t for t, _ in kept.captures]
    if len(times) < 3 or times[-1] - times[0] <= 0:
        return None
    return (len(times) - 1) / (times[-1] - times[0])


def _jitter(kept: _Camera) -> float | None:
    times = [t for t, _ in kept.captures]
    if len(times) < 3:
        return None
    return statistics.pstdev(np.diff(times).tolist())


def describe(status: CameraStatus, problem: str) -> str:
    """A problem of a camera in words, with its figure."""
    s, c = status, f"camera {status.camera}"
    if problem == "offset" and s.offset is not None:
        return (f"{c}: calibration offset {100 * math.hypot(*s.offset):.1f} cm against the "
                "cameras it overlaps (weighted down in the fusion)")
    if problem == "rate" and s.rate is not None:
        return f"{c}: {s.rate:.1f} frames/s of a nominal {s.nominal:.1f}"
    if problem == "lag" and s.latency is not None:
        return f"{c}: latency {1000 * s.latency:.1f} ms, above the other cameras'"
    if problem == "clock" and s.clock_offset is not None:
        return f"{c}: clock {1000 * s.clock_offset:+.1f} ms off the other cameras' (corrected)"
    if problem == "drift" and s.drift is not None:
        return f"{c}: clock drifting {1000 * s.drift:+.2f} ms/s against the other cameras'"
    return f"{c}: {PROBLEMS[problem]}"


def summary(statuses: Iterable[CameraStatus]) -> str:
    """The cameras in a status line: "all 4 healthy", or the flagged ones' problems."""
    statuses = list(statuses)
    flagged = [f"{s.camera} ({', '.join(s.problems)})" for s in statuses if s.flagged]
    if not statuses:
        return "no camera heard yet"
    return "flagged " + "; ".join(flagged) if flagged else f"all {len(statuses)} healthy"


def status_line(s: CameraStatus) -> str:
    """One camera's figures in a line ("-" where not measured), its problems last."""

    def figure(value: float | None, scale: float, form: str) -> str:
        return "-" if value is None else format(scale * value, form)

    offset = None if s.offset is None else math.hypot(*s.offset)
    return (f"camera {s.camera}: {figure(s.rate, 1, '.1f')}/{figure(s.nominal, 1, '.1f')} "
            f"frames/s, jitter {figure(s.jitter, 1000, '.1f')} ms, latency "
            f"{figure(s.latency, 1000, '.1f')} ms, {s.dropped} dropped, {s.late} late, "
            f"offset {figure(offset, 100, '.1f')} cm (spread {figure(s.spread, 100, '.1f')}), "
            f"clock {figure(s.clock_offset, 1000, '+.1f')} ms, drift "
            f"{figure(s.drift, 1000, '+.2f')} ms/s"
            + (f": {', '.join(s.problems)}" if s.problems else ""))
