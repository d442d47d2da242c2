"""Shared test settings: hypothesis profiles and the reference cases from shared/design."""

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

ROOT = Path(__file__).resolve().parent.parent
DESIGN = ROOT.parent / "shared" / "design"


@pytest.fixture(scope="session")
def collision_cases() -> list[dict]:
    """The brute-force reference cases of estimator.md section 4."""
    path = DESIGN / "collision-cases.json"
    if not path.exists():
        pytest.fail(f"missing reference vectors {path} (shared/ must sit beside the repo)")
    return json.loads(path.read_text())["cases"]
