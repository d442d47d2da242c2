"""Each camera fault of issue 22, injected into the simulated field's SSL-Vision cameras, is
flagged on its camera (and no other) within 2 s of simulated time, and heeding the health
brings the merged detections measurably closer to the truth where it can."""

import pytest

from mi20.evaluation.cameras import EXPECTED, FAULTS, record, run_fault
from mi20.field import Field

FIELD = Field.named("5x5")


@pytest.fixture(scope="module")
def results():
    """Each fault's run, on one recorded game of 2.5 s (run once, as first asked for)."""
    game = record(2.5, seed=3, field_=FIELD)
    done = {}

    def result(name: str):
        if name not in done:
            done[name] = run_fault(name, *game, FIELD.length)
        return done[name]

    return result


@pytest.mark.parametrize("name", [name for name in FAULTS if name != "none"])
def test_a_fault_is_flagged_within_2_s_on_its_camera_alone(results, name):
    result = results(name)
    assert result.flagged_after is not None and result.flagged_after <= 2.0
    assert EXPECTED[name] in result.problems
    assert result.others_flagged == ()


def test_healthy_cameras_are_not_flagged_and_heeding_changes_nothing(results):
    result = results("none")
    assert result.flagged_after is None and result.problems == ()
    assert result.others_flagged == ()
    assert result.heeded == result.ignored


@pytest.mark.parametrize("name", ["shifted 3 cm", "clock drifting 5 ms/s",
                                  "clock 20 ms ahead"])
def test_heeding_the_health_brings_the_fusion_closer_to_the_truth(results, name):
    result = results(name)
    # in the overlaps, the median error at least halved
    assert result.seams_heeded[0] < 0.5 * result.seams_ignored[0]
