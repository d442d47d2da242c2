"""Shared test settings: hypothesis profiles and the reference collision cases (a copy of
shared/design/collision-cases.json in tests/data, so that a clone tests on its own)."""

import json
import os
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

settings.register_profile(
    "default", deadline=None, max_examples=200, suppress_health_check=[HealthCheck.too_slow]
)
settings.register_profile(
    "thorough", deadline=None, max_examples=2000, suppress_health_check=[HealthCheck.too_slow]
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))

DATA = Path(__file__).resolve().parent / "data"


@pytest.fixture(scope="session")
def collision_cases() -> list[dict]:
    """The brute-force reference cases of estimator.md section 4."""
    return json.loads((DATA / "collision-cases.json").read_text())["cases"]
