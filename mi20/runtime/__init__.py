"""What a live or replayed run adds to the estimator: the session, start rules, the command
history, latency compensation, re-identification by commanded motion, and the warm-up.
"""

from mi20.exports import lazy_exports

__all__ = [
    "RULES",
    "AutoReidConfig",
    "CommandHistory",
    "LatencyConfig",
    "NotTracking",
    "OffField",
    "RuleNotMet",
    "Session",
    "Suspicion",
    "SwapDetector",
    "UnknownRobot",
    "ahead",
    "labelled",
    "line_up",
    "on_spots",
    "warm_up",
]

__getattr__, __dir__ = lazy_exports(__name__, {
    "Session": "session",
    "RuleNotMet": "session",
    "NotTracking": "session",
    "OffField": "session",
    "UnknownRobot": "session",
    "line_up": "start",
    "labelled": "start",
    "on_spots": "start",
    "RULES": "start",
    "CommandHistory": "command_history",
    "LatencyConfig": "compensation",
    "ahead": "compensation",
    "AutoReidConfig": "autoreid",
    "SwapDetector": "autoreid",
    "Suspicion": "autoreid",
    "warm_up": "warmup",
})
