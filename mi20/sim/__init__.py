"""The simulated field (pymunk) and its camera: the mock hardware for tests and evaluation."""
