"""The robot protocol's messages: parsing, errors, and the schema the docs print."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from micobot import protocol
from micobot.errors import ProtocolError

DOCS = Path(__file__).parents[2] / "docs" / "robot.md"

SAMPLES: list[protocol.Message] = [
    protocol.Hello(role="brain", name="micobot", task="pour_package"),
    protocol.Execute(
        id="7",
        step=2,
        primitive=protocol.PrimitiveCall(skill="pickplace", args=("bowl", "coffee_table")),
        text="pickplace(bowl, coffee_table)",
        travel_s=12.5,
        expected_s=37.5,
        deadline_s=120.0,
    ),
    protocol.Progress(id="7", fraction=0.5, note="grasped"),
    protocol.Outcome(
        id="7",
        status="failure",
        seconds=40.0,
        changed=protocol.Seen(robot="coffee_table", objects={"bowl": "couch"}),
        note="dropped it",
    ),
    protocol.Cancel(id="7", reason="timed out after 120 s"),
    protocol.World(
        human="coffee_table",
        flags=(protocol.Flag(entity="package", state="open", value=True),),
        done_by_human=(4,),
    ),
    protocol.Heard(text="I'll open it", confidence=0.9),
    protocol.Say(text="Could you open the package?", act="ask_for_help"),
    protocol.Heartbeat(t=1797347320.5),
]


@pytest.mark.parametrize("message", SAMPLES, ids=lambda m: m.type)
def test_every_message_survives_its_json(message):
    assert protocol.parse(protocol.dump(message)) == message


def test_the_docs_print_the_schema_the_code_checks():
    text = DOCS.read_text()
    assert json.dumps(protocol.json_schema(), indent=2) in text
    for message in SAMPLES:  # and every type is documented with an example
        assert f'"type":"{message.type}"' in text, message.type


def test_another_version_is_refused_naming_both():
    with pytest.raises(ProtocolError, match=r"protocol version 2, this micobot speaks 1"):
        protocol.parse('{"v": 2, "type": "heartbeat", "t": 0}')


def test_a_bad_field_is_named():
    with pytest.raises(ProtocolError, match=r"execute\.deadline_s"):
        protocol.parse(
            '{"type":"execute","id":"1","step":1,"text":"x","travel_s":0,"expected_s":0,'
            '"deadline_s":-1,"primitive":{"skill":"fold","args":["towel"]}}'
        )
    with pytest.raises(ProtocolError, match=r"outcome\.status"):
        protocol.parse('{"type":"outcome","id":"1","status":"done","seconds":1}')
    with pytest.raises(ProtocolError, match="not JSON"):
        protocol.parse("{nope")


_json = st.recursive(
    st.none() | st.booleans() | st.floats(allow_nan=False) | st.integers() | st.text(max_size=8),
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=8), inner),
    max_leaves=12,
)
_types = st.sampled_from([m.type for m in SAMPLES] + ["nope"])


@given(st.dictionaries(st.text(max_size=10), _json, max_size=6), _types)
def test_anything_a_driver_sends_is_a_message_or_a_protocol_error(data, kind):
    data["type"] = kind
    try:
        message = protocol.parse(json.dumps(data))
    except ProtocolError:
        return
    assert message.type == kind
    assert protocol.parse(protocol.dump(message)) == message


@given(st.text(max_size=40) | st.binary(max_size=40))
def test_any_text_is_a_message_or_a_protocol_error(text):
    try:
        message = protocol.parse(text)
    except ProtocolError:
        return
    assert message.type in {m.type for m in SAMPLES}
