"""The committed protobuf modules are what protoc makes of the committed .proto files now,
and the .proto files keep the public definitions' names and numbers."""

from pathlib import Path

import pytest

from mi20.protocol.pb import generate

PB = Path(generate.__file__).parent


def test_the_generated_modules_are_up_to_date(tmp_path):
    written = generate.generate(tmp_path)
    assert {p.name for p in written} == {p.name for p in PB.glob("*_pb2.py")}
    stale = [p.name for p in written if p.read_bytes() != (PB / p.name).read_bytes()]
    assert not stale, f"run 'python -m mi20.protocol.pb.generate': {stale} are stale"


@pytest.mark.parametrize(("module", "message", "numbers"), [
    ("ssl_vision_wrapper_pb2", "SSL_WrapperPacket", {"detection": 1, "geometry": 2,
                                                     "source": 3}),
    ("ssl_vision_detection_pb2", "SSL_DetectionFrame", {
        "frame_number": 1, "t_capture": 2, "t_sent": 3, "camera_id": 4, "balls": 5,
        "robots_yellow": 6, "robots_blue": 7, "t_capture_camera": 8}),
    ("ssl_vision_detection_pb2", "SSL_DetectionRobot", {
        "confidence": 1, "robot_id": 2, "x": 3, "y": 4, "orientation": 5, "pixel_x": 6,
        "pixel_y": 7, "height": 8}),
    ("ssl_vision_wrapper_tracked_pb2", "TrackerWrapperPacket", {
        "uuid": 1, "source_name": 2, "tracked_frame": 3}),
    ("ssl_vision_detection_tracked_pb2", "TrackedRobot", {
        "robot_id": 1, "pos": 2, "orientation": 3, "vel": 4, "vel_angular": 5,
        "visibility": 6}),
    ("firasim_packet_pb2", "Environment", {"step": 1, "frame": 2, "field": 3,
                                           "goals_blue": 4, "goals_yellow": 5}),
    ("firasim_command_pb2", "Command", {"id": 1, "yellowteam": 2, "wheel_left": 6,
                                        "wheel_right": 7}),
])
def test_the_messages_keep_the_public_names_and_numbers(module, message, numbers):
    import importlib

    descriptor = getattr(importlib.import_module(f"mi20.protocol.pb.{module}"),
                         message).DESCRIPTOR
    assert {f.name: f.number for f in descriptor.fields} == numbers
    expected_package = "fira_message.sim_to_ref" if module.startswith("firasim") else ""
    assert descriptor.full_name == ".".join(filter(None, (expected_package, message)))
