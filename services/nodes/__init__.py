"""The system's nodes, one module each: the simulated field, the vision receiver, the
state estimator, the decision stub and the RF broadcaster, all with one lifecycle
(``base.Node``). Each name is imported on first use, so that a command that needs one node's
helper (``radio_port``) does not load the estimator or the simulator."""

from mi20.exports import lazy_exports

__all__ = ["DecisionService", "EstimatorService", "MockDongle", "Node", "RadioService",
           "SimService", "VisionService"]

__getattr__, __dir__ = lazy_exports(__name__, {
    "Node": "base",
    "DecisionService": "decision",
    "EstimatorService": "estimator",
    "RadioService": "radio",
    "MockDongle": "sim",
    "SimService": "sim",
    "VisionService": "vision",
})
