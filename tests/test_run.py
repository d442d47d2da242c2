"""The all-in-one system on the simulated field: real services, in-process links, a real
radio byte stream over socket:// to the mock dongle."""

import pytest

from mi20.config import EstimatorConfig
from mi20.services.cli import main
from mi20.services.run_view import run_all_in_one


@pytest.mark.asyncio
async def test_the_robots_collide_keep_their_ids_and_are_stopped_at_the_end():
    summary = await run_all_in_one(EstimatorConfig(), duration=3.0)
    assert summary.frames > 60  # about 30 frames/s reached the estimator
    assert summary.corrected_frames > 5  # the pairs met and pushed
    assert summary.swaps == 0
    assert summary.rf_frames > 100  # the radio ticks faster than the camera
    assert summary.robots_stopped


def test_mi20_run_ends_with_a_summary_and_exit_code_0(capsys):
    assert main(["run", "--duration", "1.5"]) == 0
    out = capsys.readouterr().out
    assert "Summary" in out and "ID swaps" in out
