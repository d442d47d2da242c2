"""Team behaviour: the decision stub's policies (``play`` among them, the game's, with its
score), differential-drive control, and the wiggle that asks robots in doubt to show who
they are.
"""

from mi20.exports import lazy_exports

__all__ = [
    "POLICIES",
    "PROBE_ID",
    "Decision",
    "DecisionConfig",
    "DriveController",
    "PlayConfig",
    "Score",
    "Target",
    "Wheels",
    "Wiggle",
    "WiggleConfig",
]

__getattr__, __dir__ = lazy_exports(__name__, {
    "Decision": "decision",
    "DecisionConfig": "decision",
    "POLICIES": "decision",
    "PROBE_ID": "decision",
    "Target": "decision",
    "PlayConfig": "play",
    "Score": "play",
    "DriveController": "control",
    "Wheels": "control",
    "Wiggle": "wiggle",
    "WiggleConfig": "wiggle",
})
