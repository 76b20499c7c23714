"""config/dvrk: the dVRK 2.3+ JSON and the older XML IO files describe the same digital inputs,
the system/console snippets reference files that exist, and the bridge's default topics and
polarity match what the dVRK will publish with these files."""
import json
import pathlib
import xml.etree.ElementTree as ET

import pytest

from surgsync import contact, params

REPO = pathlib.Path(__file__).resolve().parents[2]
DVRK = REPO / "config/dvrk"
JSON_IO = DVRK / "sawRobotIO1394-contact-sensor.json"
XML_IO = DVRK / "sawRobotIO1394-contact-sensor.xml"
EXPECTED_BITS = {"PSM1_contact": 2, "PSM2_contact": 6, "PSM3_contact": 10}  # board 0


def inputs_from_json(path):
    doc = json.loads(path.read_text())
    assert doc["$id"] == "saw-robot-io.schema.json" and doc["$version"] == "6"
    return {d["name"]: {"board": d["board_id"], "bit": d["bit_id"], "debounce_s": d["debounce_time"],
                        "pressed_value": d["pressed_value"],
                        "on_press": d["trigger_when_pressed"], "on_release": d["trigger_when_released"]}
            for d in doc["digital_inputs"]}


def inputs_from_xml(path):
    root = ET.parse(path).getroot()
    assert root.tag == "Config" and root.get("Version") == "5"
    inputs = {}
    for d in root.iter("DigitalIn"):
        # Only "all" is used here: an event on both edges, which latching needs.
        assert d.get("Trigger") == "all", f"{d.get('Name')}: Trigger must be 'all' for the bridge"
        assert d.get("Pressed") in ("0", "1")
        inputs[d.get("Name")] = {"board": int(d.get("BoardID")), "bit": int(d.get("BitID")),
                                 "debounce_s": float(d.get("Debounce")),
                                 "pressed_value": d.get("Pressed") == "1",
                                 "on_press": True, "on_release": True}
    return inputs


def test_json_and_xml_agree():
    assert inputs_from_json(JSON_IO) == inputs_from_xml(XML_IO)


def test_inputs_are_bits_2_6_10_of_board_0_on_both_edges():
    inputs = inputs_from_json(JSON_IO)
    assert {name: d["bit"] for name, d in inputs.items()} == EXPECTED_BITS
    assert all(d["board"] == 0 and d["on_press"] and d["on_release"] for d in inputs.values())


def test_snippets_reference_the_files_here():
    system = json.loads((DVRK / "system-contact-sensor.json").read_text())
    referenced = [f for io in system["IOs"] for f in io["configuration_files"]]
    assert referenced == [JSON_IO.name]
    console = json.loads((DVRK / "console-contact-sensor.json").read_text())
    assert console["io"]["configuration-files"] == [XML_IO.name]
    assert all((DVRK / f).is_file() for f in referenced + console["io"]["configuration-files"])


def test_bridge_defaults_match_the_dvrk_side():
    system = json.loads((DVRK / "system-contact-sensor.json").read_text())
    (io,) = [io for io in system["IOs"] if JSON_IO.name in io["configuration_files"]]
    inputs = inputs_from_json(JSON_IO)
    config = contact.BridgeConfig.from_params(params.load_defaults(REPO / "config/contact_bridge.yaml"))
    # The dVRK publishes input <name> of IO <io> on /IO/<io>/<name>.
    assert sorted(config.input_topics.values()) == sorted(f"/IO/{io['name']}/{n}" for n in inputs)
    # pressed_value false = active high: "pressed" while the Arduino drives HIGH = contact.
    assert all(d["pressed_value"] is False for d in inputs.values())
    assert config.pressed_means_contact is True


@pytest.mark.parametrize("text, message", [
    ('<Config Version="5"><DigitalIn BitID="2" BoardID="0" Debounce="0.001" Name="PSM1_contact" '
     'Pressed="0" Trigger="rise"/></Config>', "Trigger must be 'all'")])
def test_xml_check_rejects_single_edge_triggers(tmp_path, text, message):
    path = tmp_path / "io.xml"
    path.write_text(text)
    with pytest.raises(AssertionError, match=message):
        inputs_from_xml(path)
