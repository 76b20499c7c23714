"""surgsync.contact: event polarity, latching, serial parsing, bridge configuration and routing."""
import pathlib

import pytest
import yaml

from surgsync import contact, params
from surgsync.contact import BridgeConfig, ContactBridge, ContactError, ContactLatch

REPO = pathlib.Path(__file__).resolve().parents[2]
DEFAULTS = params.load_defaults(REPO / "config/contact_bridge.yaml")


def config(**overrides):
    return BridgeConfig.from_params({**DEFAULTS, **overrides})


@pytest.mark.parametrize("button, pressed_means_contact, expected", [
    (1, True, True), (0, True, False), (2, True, False),
    (1, False, False), (0, False, True), (2, False, True)])
def test_event_polarity(button, pressed_means_contact, expected):
    assert contact.event_to_contact([button], pressed_means_contact) is expected


@pytest.mark.parametrize("buttons, message", [([], "no buttons"), ([3], "not 0, 1 or 2"),
                                              ([-1], "not 0, 1 or 2")])
def test_bad_events_are_rejected(buttons, message):
    with pytest.raises(ContactError, match=message):
        contact.event_to_contact(buttons, True)


def test_latch_moves_its_stamp_only_on_change():
    # Events:  t=10 on, t=20 on (repeat), t=30 off, t=40 off (repeat)
    # State:   on since 10 ........... off since 30
    latch = ContactLatch(False, 0)
    assert latch.apply(True, 10)
    assert not latch.apply(True, 20)
    assert latch.state == contact.ContactState(True, 10)
    assert latch.apply(False, 30)
    assert not latch.apply(False, 40)
    assert latch.state == contact.ContactState(False, 30)
    assert latch.event_count == 4


@pytest.mark.parametrize("line, expected", [
    ("1234,300,12,1,0\r\n", contact.SerialSample(1234, [300, 12], [True, False])),
    ("5,-2,0", contact.SerialSample(5, [-2], [False])),
    ("7,1,2,3,0,1,0", contact.SerialSample(7, [1, 2, 3], [False, True, False])),
    ("# surgsync contact_sensor channels=2", None), ("", None)])
def test_parse_serial_line(line, expected):
    assert contact.parse_serial_line(line) == expected


@pytest.mark.parametrize("line, message", [
    ("1,2,3,4", "expected t_ms"), ("1,2,3,4,5,6,7,8,9", "expected t_ms"),
    ("1,x,0", "non-integer"), ("1,300,2", "0 or 1"), ("garbage", "expected t_ms")])
def test_parse_serial_line_rejects(line, message):
    with pytest.raises(ContactError, match=message):
        contact.parse_serial_line(line)


def test_default_config_topics():
    cfg = config()
    assert cfg.source is contact.Source.DVRK
    assert cfg.input_topics == {p: f"/IO/IO1/{p}_contact" for p in ("PSM1", "PSM2", "PSM3")}
    assert cfg.output_topics["PSM2"] == "/PSM2/contact"
    assert cfg.raw_topics["PSM3"] == "/PSM3/contact_raw"


def test_per_psm_topic_override():
    cfg = config(input_topics={"PSM3": "/IO/IO2/PSM3_contact"})
    assert cfg.input_topics["PSM3"] == "/IO/IO2/PSM3_contact"
    assert cfg.input_topics["PSM1"] == "/IO/IO1/PSM1_contact"


@pytest.mark.parametrize("overrides, message", [
    ({"psms": []}, "non-empty"), ({"psms": ["PSM1", "PSM1"]}, "distinct"),
    ({"source": "usb"}, "'dvrk' or 'serial'"),
    ({"input_topics": {"PSM4": "/x"}}, "not in ~psms"),
    ({"input_topic_format": "/IO/{arm}"}, "only {psm}"),
    ({"heartbeat_rate_hz": 0}, "positive"),
    ({"threshold": 10, "hysteresis": 10}, "hysteresis"),
    ({"source": "serial", "serial_channels": ["PSM1", "PSM4"]}, "not in ~psms"),
    ({"source": "serial", "serial_channels": []}, "1..3"),
    ({"source": "serial", "serial_port": ""}, "serial_port is empty")])
def test_bad_config_is_one_clear_error(overrides, message):
    with pytest.raises(ContactError, match=message):
        config(**overrides)


def test_bridge_routes_events_and_heartbeats():
    bridge = ContactBridge(config(psms=["PSM1", "PSM2"]), start_ns=100)
    assert bridge.heartbeat() == {"PSM1": False, "PSM2": False}
    assert bridge.on_event("PSM1", [1], 200) == contact.ContactState(True, 200)
    assert bridge.on_event("PSM1", [1], 250) is None
    assert bridge.on_event("PSM2", [0], 300) is None
    assert bridge.heartbeat() == {"PSM1": True, "PSM2": False}


def test_bridge_applies_its_own_threshold_to_serial_readings():
    # The firmware says 0 on channel 1 (its threshold is higher); the node's threshold decides.
    bridge = ContactBridge(config(source="serial", serial_channels=["PSM2", "PSM1"], threshold=100,
                                  hysteresis=10), start_ns=0)
    first = list(bridge.on_serial_sample(contact.parse_serial_line("10,150,50,0,0"), 1000))
    assert first == [("PSM2", 150, False, contact.ContactState(True, 1000)), ("PSM1", 50, False, None)]
    second = list(bridge.on_serial_sample(contact.parse_serial_line("20,95,50,1,0"), 2000))
    assert second == [("PSM2", 95, True, None), ("PSM1", 50, False, None)]  # hysteresis holds
    third = list(bridge.on_serial_sample(contact.parse_serial_line("30,89,50,1,0"), 3000))
    assert third[0] == ("PSM2", 89, True, contact.ContactState(False, 3000))
    with pytest.raises(ContactError, match="expects 2"):
        list(bridge.on_serial_sample(contact.parse_serial_line("40,89,0"), 4000))


def test_params_reads_every_default_and_finds_typos():
    seen = {}

    def get_param(name, default):
        seen[name] = default
        return "serial" if name == "~source" else default

    values = params.read_params(DEFAULTS, get_param)
    assert set(seen) == {f"~{k}" for k in DEFAULTS}
    assert values["source"] == "serial" and values["threshold"] == 205
    names = ["/contact_bridge/source", "/contact_bridge/treshold", "/contact_bridge/input_topics/PSM1",
             "/other/x"]
    assert params.unknown_params(names, "/contact_bridge", DEFAULTS) == ["~treshold"]


def test_launch_args_match_the_yaml_defaults():
    # The launch file overrides a few parameters by arg; its defaults must be the YAML's.
    import xml.etree.ElementTree as ET
    root = ET.parse(REPO / "launch/contact_bridge.launch").getroot()
    for arg in root.iter("arg"):
        assert yaml.safe_load(arg.get("default")) == DEFAULTS[arg.get("name")], arg.get("name")
