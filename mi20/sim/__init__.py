"""The simulated field (pymunk) and its camera: the mock hardware for the live system, the
tests and the evaluation, with robots and cameras drawn unlike the estimator's model.
"""

from mi20.exports import lazy_exports

__all__ = [
    "SCENARIOS",
    "SUITES",
    "Camera",
    "CameraConfig",
    "CameraFrame",
    "Game",
    "Match",
    "Recording",
    "Scenario",
    "SimBallConfig",
    "SimConfig",
    "SimField",
    "SimRobotConfig",
    "Team",
    "World",
    "WorldRanges",
    "record",
    "record_game",
]

__getattr__, __dir__ = lazy_exports(__name__, {
    "SimField": "physics",
    "SimConfig": "physics",
    "SimRobotConfig": "physics",
    "SimBallConfig": "physics",
    "Team": "physics",
    "Camera": "camera",
    "CameraConfig": "camera",
    "CameraFrame": "camera",
    "Game": "game",
    "Match": "match",
    "record_game": "game",
    "Recording": "recording",
    "record": "recording",
    "Scenario": "scenarios",
    "SCENARIOS": "scenarios",
    "SUITES": "scenarios",
    "World": "worlds",
    "WorldRanges": "worlds",
})
