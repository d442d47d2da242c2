"""The vision receiver's camera health report on the wire: round trips, and refusals that
name the field."""

import math

import msgpack
import pytest
from golden_messages import MESSAGES
from hypothesis import given, settings
from hypothesis import strategies as st

from mi20.protocol import messages
from mi20.protocol.messages import CameraReport, ProtocolError, decode, encode
from mi20.runtime.camera_health import PROBLEMS, CameraStatus

figure = st.none() | st.floats(-1e3, 1e3)


@settings(max_examples=30)
@given(st.lists(st.builds(
    CameraStatus, st.integers(0, 15), figure, figure, figure, figure, st.integers(0, 10**6),
    st.integers(0, 10**6), st.none() | st.tuples(st.floats(-1, 1), st.floats(-1, 1)), figure,
    figure, figure, st.lists(st.sampled_from(sorted(PROBLEMS)), unique=True).map(tuple)),
    max_size=8))
def test_a_report_comes_back_as_it_went(cameras):
    report = CameraReport(1.8e9, tuple(cameras))
    assert decode(encode(report)) == report


def _report(**changes) -> bytes:
    wire = messages.to_wire(MESSAGES["cameras"])
    wire["cameras"][1].update(changes)
    return msgpack.packb(wire)


@pytest.mark.parametrize(("data", "field", "text"), [
    (_report(problems=["smudged"]), "cameras[1].problems[0]", "is not one of"),
    (_report(rate=math.nan), "cameras[1].rate", "not a finite number"),
    (_report(late=-1), "cameras[1].late", "outside"),
    (_report(offset=[0.1]), "cameras[1].offset", "expected two numbers"),
    (_report(colour="red"), "cameras[1].colour", "unknown field"),
])
def test_a_bad_camera_is_refused_by_name(data, field, text):
    with pytest.raises(ProtocolError, match=text) as caught:
        decode(data)
    assert caught.value.field == field


def test_a_figure_not_measured_is_left_off_the_wire():
    wire = msgpack.unpackb(encode(MESSAGES["cameras"]))
    assert "clock_offset" not in wire["cameras"][0] and "drift" not in wire["cameras"][0]
    assert wire["cameras"][1]["clock_offset"] == 0.0005
