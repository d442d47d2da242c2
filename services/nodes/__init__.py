"""The system's nodes, one module each: the simulated field, the vision receiver, the
state estimator, the decision stub and the RF broadcaster, all with one lifecycle
(``base.Node``)."""

from mi20.services.nodes.base import Node
from mi20.services.nodes.decision import DecisionService
from mi20.services.nodes.estimator import EstimatorService
from mi20.services.nodes.radio import RadioService
from mi20.services.nodes.sim import MockDongle, SimService
from mi20.services.nodes.vision import VisionService

__all__ = ["DecisionService", "EstimatorService", "MockDongle", "Node", "RadioService",
           "SimService", "VisionService"]
