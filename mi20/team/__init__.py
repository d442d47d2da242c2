"""Team behaviour: the decision stub's policies, differential-drive control, and the wiggle
that asks robots in doubt to show who they are.
"""

from mi20.exports import lazy_exports

__all__ = [
    "POLICIES",
    "PROBE_ID",
    "Decision",
    "DecisionConfig",
    "DriveController",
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
    "DriveController": "control",
    "Wheels": "control",
    "Wiggle": "wiggle",
    "WiggleConfig": "wiggle",
})
