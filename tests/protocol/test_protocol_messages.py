"""Wire messages: golden vectors, round trips, and refusals that name the field."""

import contextlib
import dataclasses
import math
from pathlib import Path

import msgpack
import pytest
from golden_messages import MESSAGES
from hypothesis import given
from hypothesis import strategies as st

from mi20.geometry import Pose
from mi20.protocol import messages
from mi20.protocol.messages import MAX_MESSAGE, ProtocolError, decode, encode
from mi20.world import VisionFrame

GOLDEN = Path(__file__).resolve().parents[2] / "protocol" / "golden"


@pytest.mark.parametrize("name", sorted(MESSAGES))
def test_golden_vectors_decode_and_encode_byte_for_byte(name):
    data = (GOLDEN / f"{name}.msgpack").read_bytes()
    assert decode(data) == MESSAGES[name]
    assert encode(MESSAGES[name]) == data


def test_robots_travel_as_lists_with_an_id_field():
    wire = msgpack.unpackb((GOLDEN / "world.msgpack").read_bytes())
    assert isinstance(wire["robots"], list)
    assert wire["robots"][0]["id"] == 1 and wire["robots"][0]["team"] == "own"
    assert set(wire["robots"][0]) == {"id", "team", "pos", "orientation", "vel", "vel_angular",
                                      "visibility", "collided"}


def _world(**changes):
    wire = messages.to_wire(MESSAGES["world_contacts"])
    wire.update(changes)
    return msgpack.packb(wire)


@pytest.mark.parametrize(("data", "field", "text"), [
    (_world(contacts=0), "contacts", "outside"),
    (_world(contacts=-3), "contacts", "outside"),
    (_world(contacts=2.5), "contacts", "expected an integer"),
    (_world(budget_hit=False), "budget_hit", "only true is sent"),
    (_world(budget_hit=1), "budget_hit", "only true is sent"),
])
def test_a_bad_contact_report_is_refused_by_name(data, field, text):
    with pytest.raises(ProtocolError, match=text) as caught:
        decode(data)
    assert caught.value.field == field


def test_an_ordinary_frame_reports_no_contacts_on_the_wire():
    wire = msgpack.unpackb(encode(MESSAGES["world"]))
    assert "contacts" not in wire and "budget_hit" not in wire
    busy = decode((GOLDEN / "world_contacts.msgpack").read_bytes())
    assert (busy.contacts, busy.budget_hit) == (37, True)


def _vision(**changes):
    wire = messages.to_wire(MESSAGES["vision"])
    wire.update(changes)
    return msgpack.packb(wire)


@pytest.mark.parametrize(("data", "field", "text"), [
    (b"\xc1garbage", "", "not a msgpack message"),
    (msgpack.packb([1, 2]), "", "a message is a map"),
    (msgpack.packb({"type": "vision"}), "version", "missing"),
    (_vision(version=2), "version", "version 2 is not spoken here"),
    (_vision(type="telemetry"), "type", "unknown message type 'telemetry'"),
    (_vision(timestamp="noon"), "timestamp", "expected a number, got str"),
    (_vision(timestamp=math.nan), "timestamp", "not a finite number"),
    (_vision(frame_number=-1), "frame_number", "outside"),
    (_vision(own=[{"pos": [0.1, math.inf], "orientation": 0.0}]), "own[0].pos[1]",
     "not a finite number"),
    (_vision(own=[{"pos": [0.1], "orientation": 0.0}]), "own[0].pos", "two numbers"),
    (_vision(own=[{"pos": [0.1, 0.2]}]), "own[0].orientation", "missing"),
    (_vision(own=[{"pos": [0.1, 0.2], "orientation": 0.0, "name": 3}]), "own[0].name",
     "unknown field"),
    (_vision(own=[{"pos": [0.1, 0.2], "orientation": 0.0, "id": 300}]), "own[0].id",
     "outside"),
    (_vision(opponents=[{"pos": [0.1, 0.2], "orientation": 0.0, "id": 3}]),
     "opponents[0].id", "unknown field"),  # only our own robots carry vision's ids
    (_vision(opponents=[{"pos": [50.0, 0.0], "orientation": 0.0}]), "opponents[0].pos[0]",
     "outside"),
    (_vision(balls="none"), "balls", "expected a list"),
    (_vision(colour="blue"), "colour", "unknown field"),
])
def test_bad_messages_are_refused_naming_the_field(data, field, text):
    with pytest.raises(ProtocolError) as refused:
        decode(data)
    assert refused.value.field == field
    assert text in str(refused.value)


def test_int_keyed_maps_are_refused():
    data = msgpack.packb({"type": "vision", "version": 1, 1: "x"})
    with pytest.raises(ProtocolError, match="not a msgpack message"):
        decode(data)


def test_wheels_for_one_robot_twice_are_refused():
    wire = messages.to_wire(MESSAGES["wheels"])
    wire["commands"].append({"id": 1, "left": 0.0, "right": 0.0})
    with pytest.raises(ProtocolError, match=r"commands\[2\].id: robot 1 commanded twice"):
        decode(msgpack.packb(wire))


def test_oversized_messages_are_refused_before_unpacking():
    with pytest.raises(ProtocolError, match="over"):
        decode(b"\x00" * (MAX_MESSAGE + 1))


coordinate = st.floats(-2.0, 2.0)
poses = st.builds(Pose, coordinate, coordinate, st.floats(-math.pi, math.pi))


@given(st.floats(0.0, 1e6), st.lists(poses, max_size=11), st.lists(poses, max_size=11),
       st.integers(0, 2**40))
def test_vision_frames_round_trip(timestamp, own, opponents, number):
    frame = VisionFrame(timestamp, tuple(own), tuple(opponents), (), number)
    assert decode(encode(frame)) == frame


@given(st.binary(max_size=300))
def test_any_bytes_give_a_message_or_a_protocol_error(data):
    with contextlib.suppress(ProtocolError):
        decode(data)


@pytest.mark.parametrize("name", ["vision", "world", "wheels"])
def test_the_receipt_stamp_travels_with_each_stage(name):
    message = dataclasses.replace(MESSAGES[name], t_received=1797170400.5)
    assert decode(encode(message)).t_received == 1797170400.5
    assert "t_received" not in messages.to_wire(MESSAGES[name])  # cameras do not send it


@pytest.mark.parametrize(("stamp", "text"), [
    ("noon", "expected a number, got str"), (math.nan, "not a finite number"),
    (-1.0, "outside"),
])
def test_a_bad_receipt_stamp_is_named(stamp, text):
    with pytest.raises(ProtocolError) as refused:
        decode(_vision(t_received=stamp))
    assert refused.value.field == "t_received" and text in str(refused.value)


def test_own_robots_may_carry_the_ids_a_vision_system_gave_them():
    from mi20.geometry import Pose

    frame = VisionFrame(1.0, own=(Pose(0.1, 0.2, 0.0), Pose(0.3, 0.4, 0.5)),
                        frame_number=3, own_ids=(7, None))
    wire = msgpack.unpackb(encode(frame))
    assert wire["own"][0]["id"] == 7 and "id" not in wire["own"][1]
    assert decode(encode(frame)) == frame
    anonymous = VisionFrame(1.0, own=(Pose(0.1, 0.2, 0.0),))
    assert "id" not in msgpack.unpackb(encode(anonymous))["own"][0]
    assert decode(encode(anonymous)).own_ids == ()


def test_a_robot_in_contact_carries_its_prediction_before_and_after_the_correction():
    world = decode((GOLDEN / "world_contacts.msgpack").read_bytes())
    robot = world.own[0]
    assert robot.collided and robot.pose == Pose(0.25, -0.5, 1.5)
    assert (robot.predicted, robot.corrected) == (Pose(0.3125, -0.5, 1.5),
                                                  Pose(0.25, -0.5, 1.25))
    assert world.contact_points == ((0.3125, -0.4375),)


def _robot(**changes):
    wire = messages.to_wire(MESSAGES["world_contacts"])
    wire["robots"][0].update(changes)
    return msgpack.packb(wire)


@pytest.mark.parametrize(("data", "field", "text"), [
    (_robot(collided=False), "robots[0].predicted", "only a robot that collided"),
    (_robot(corrected={"pos": [0.0, 0.0]}), "robots[0].corrected.orientation", "missing"),
    (_robot(predicted={"pos": [0.0, math.nan], "orientation": 0.0}),
     "robots[0].predicted.pos[1]", "not a finite number"),
    (_world(contact_points=[]), "contact_points", "leave it out"),
    (_world(contact_points=[[0.1]]), "contact_points[0]", "two numbers"),
    (_world(contact_points=[[0.1, 11.0]]), "contact_points[0][1]", "outside"),
    (_world(contact_points=[[0.0, 0.0]] * 257), "contact_points", "at most 256"),
    (msgpack.packb({"type": "reidentify", "version": 1, "by_rule": False}), "by_rule",
     "only true"),
    (msgpack.packb({"type": "reidentify", "version": 1, "by_rule": True, "swap": [1, 2]}),
     "swap", "unknown field"),
])
def test_contact_poses_points_and_the_rule_request_are_checked_by_name(data, field, text):
    with pytest.raises(ProtocolError, match=text) as caught:
        decode(data)
    assert caught.value.field == field


def test_a_re_identification_is_exactly_one_of_swap_set_and_rule():
    with pytest.raises(ValueError, match="exactly one"):
        messages.Reidentify(swap=(1, 2), by_rule=True)
    with pytest.raises(ValueError, match="exactly one"):
        messages.Reidentify()


def test_ids_in_doubt_travel_only_when_there_are_some_and_are_checked():
    world = MESSAGES["world_contacts"]
    own = [r.id for r in world.own]
    doubted = dataclasses.replace(world, in_doubt=tuple(own))
    assert decode(encode(doubted)).in_doubt == tuple(own)
    assert "in_doubt" not in msgpack.unpackb(encode(world))
    for bad, field in (([], "in_doubt"), ([99], "in_doubt[0]"), ([True], "in_doubt[0]"),
                       ([own[0], own[0]], "in_doubt")):
        with pytest.raises(ProtocolError) as caught:
            decode(_world(in_doubt=bad))
        assert caught.value.field == field


def _robot_wire(**changes):
    robot = messages.to_wire(MESSAGES["world"])["robots"][0]
    robot.update(changes)
    return robot


def test_the_usual_robot_is_decoded_in_one_pass_as_the_checked_path_does():
    # the golden world state's robots take the one pass (and decode to the golden values)
    assert all(messages._usual_robot(robot) is not None
               for robot in messages.to_wire(MESSAGES["world"])["robots"])
    floats = _robot_wire(pos=[1.0, -2.0], orientation=3.0, vel=[0.0, 1.0], vel_angular=-4.0)
    ints = _robot_wire(pos=[1, -2], orientation=3, vel=[0, 1], vel_angular=-4)
    assert messages._usual_robot(ints) is None  # ints are numbers too: the checked path
    assert messages._robot_state(floats, "r") == messages._robot_state(ints, "r")


@pytest.mark.parametrize("changes", [
    {"id": True}, {"id": -1}, {"id": 1.0}, {"team": "ours"}, {"team": 3},
    {"pos": [0.1, math.nan]}, {"pos": [0.1, 11.0]}, {"pos": [0, 0.2]}, {"pos": [0.1]},
    {"orientation": math.inf}, {"vel": [0.0, 21.0]}, {"vel_angular": math.nan},
    {"visibility": "hidden"}, {"visibility": 1}, {"collided": 0}, {"colour": "blue"},
])
def test_any_other_robot_is_left_to_the_checked_path(changes):
    robot = _robot_wire(**changes)
    assert messages._usual_robot(robot) is None
    with contextlib.suppress(ProtocolError):  # decoded or refused there, by name
        messages._robot_state(robot, "robots[0]")


@pytest.mark.parametrize(("command", "usual"), [
    ({"id": 1, "left": 0.5, "right": -0.5}, True),
    ({"id": 1, "left": 1, "right": -0.5}, False),  # an int speed: the checked path
    ({"id": True, "left": 0.5, "right": -0.5}, False),
    ({"id": 300, "left": 0.5, "right": -0.5}, False),
    ({"id": 1, "left": math.nan, "right": -0.5}, False),
    ({"id": 1, "left": 0.5, "right": 25.0}, False),
    ({"id": 1, "left": 0.5}, False),
])
def test_the_usual_wheel_command_is_decoded_in_one_pass(command, usual):
    assert (messages._usual_command(command) is not None) == usual
    wire = {"type": "wheels", "version": 1, "timestamp": 1.0, "commands": [command]}
    try:
        decoded = decode(msgpack.packb(wire))
    except ProtocolError:
        assert not usual
    else:
        assert decoded.commands == ((command["id"], float(command["left"]),
                                     float(command["right"])),)


def _world_with_ball(ball, **extra):
    from mi20.world import WorldState

    return WorldState(1.5, 90, (), (), ball, 0, **extra)


def test_the_ball_travels_with_its_visibility_the_robot_hiding_it_possession_and_kicks():
    from mi20.world import BallState, BallVisibility, Kick, RobotRef

    hidden = BallState(0.1, -0.2, 0.5, 0.0, BallVisibility.OCCLUDED, RobotRef("opponent", 4))
    kick = Kick(RobotRef("own", 2), 1.48, 0.1, -0.2, 2.0, 0.5, 6.6, 1.1, 0.1)
    world = _world_with_ball(hidden, possession=RobotRef("own", 2), kicks=(kick,))
    wire = msgpack.unpackb(encode(world))
    assert wire["ball"]["visibility"] == "occluded"
    assert wire["ball"]["hidden_by"] == {"team": "opponent", "id": 4}
    assert wire["possession"] == {"team": "own", "id": 2}
    assert wire["kicks"][0]["robot"] == {"team": "own", "id": 2}
    assert decode(encode(world)) == world
    for visibility in BallVisibility:  # each of the four, and no more fields than before
        plain = _world_with_ball(BallState(0.0, 0.0, 0.0, 0.0, visibility))
        assert decode(encode(plain)) == plain
        assert set(msgpack.unpackb(encode(plain))) == {
            "type", "version", "frame_number", "timestamp", "robots", "ball"}
    assert not hidden.seen and BallState(0.0, 0.0, 0.0, 0.0).seen


@pytest.mark.parametrize(("change", "field", "text"), [
    (lambda w: w["ball"].update(visibility="gone"), "ball.visibility", "not one of"),
    (lambda w: w["ball"].update(visibility="seen"), "ball.hidden_by", "only an occluded"),
    (lambda w: w["ball"]["hidden_by"].update(team="referee"), "ball.hidden_by.team",
     "not one of"),
    (lambda w: w.update(possession={"team": "own"}), "possession.id", "missing"),
    (lambda w: w.update(kicks=[]), "kicks", "leave it out"),
    (lambda w: w["kicks"][0].update(stop_t=1.0), "kicks[0].stop_t", "outside"),
    (lambda w: w["kicks"][0].update(vel=[25.0, 0.0]), "kicks[0].vel[0]", "outside"),
    (lambda w: w["kicks"][0].pop("stop_pos"), "kicks[0].stop_pos", "missing"),
])
def test_a_bad_ball_possession_or_kick_is_refused_by_name(change, field, text):
    from mi20.world import BallState, BallVisibility, Kick, RobotRef

    world = _world_with_ball(
        BallState(0.1, -0.2, 0.5, 0.0, BallVisibility.OCCLUDED, RobotRef("opponent", 4)),
        kicks=(Kick(None, 1.48, 0.1, -0.2, 2.0, 0.5, 6.6, 1.1, 0.1),))
    wire = msgpack.unpackb(encode(world))
    change(wire)
    with pytest.raises(ProtocolError) as refused:
        decode(msgpack.packb(wire))
    assert refused.value.field == field and text in str(refused.value)
