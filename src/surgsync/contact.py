"""Contact-sensor logic shared by the bridge node and its tests (no ROS imports).

Two sources feed a per-PSM contact state:

* dVRK digital-input events (``sensor_msgs/Joy`` on ``/IO/IO1/<PSM>_contact``): ``buttons[0]`` is
  1 pressed, 0 released, 2 clicked, published on change only. Whether "pressed" means contact
  depends on the input's ``pressed_value`` in the dVRK IO configuration, hence ``pressed_means_contact``.
* The Arduino's USB serial lines ``t_ms,raw1..rawN,s1..sN`` (see firmware/contact_sensor), with the
  threshold and hysteresis applied here so that a lab can tune without reflashing.

The bridge holds (latches) the state between events and republishes it stamped, so that a recorder
can ask "contact at time t" by taking the latest state stamped at or before t.
All times are int64 nanoseconds.
"""
from __future__ import annotations

import dataclasses
import enum
from typing import List, Optional, Sequence

#: Firmware default (capacitiveSensor(10) with a 2 MOhm resistor, as in the SurgSync paper).
DEFAULT_THRESHOLD = 205
#: Firmware default: contact ends when the reading falls below threshold - hysteresis.
DEFAULT_HYSTERESIS = 20
#: The firmware reads at most this many sensors (one Arduino UNO).
MAX_SERIAL_CHANNELS = 3


class ContactError(ValueError):
    """An input (event, serial line, parameter) that the contact logic cannot use."""


class ButtonEvent(enum.IntEnum):
    """``buttons[0]`` of a dVRK digital-input event (sawRobotIO1394 mtsDigitalInput)."""

    RELEASED = 0
    PRESSED = 1
    #: A press and release in quick succession: the input is back at its released level.
    CLICKED = 2


def event_to_contact(buttons: Sequence[int], pressed_means_contact: bool) -> bool:
    """Contact state after a digital-input event.

    ``pressed_means_contact`` is True when the dVRK input reports "pressed" while the Arduino
    drives its output HIGH (the shipped config: ``pressed_value`` false, i.e. active high); set it
    False for an input configured the other way round. A click leaves the input released.
    """
    if len(buttons) < 1:
        raise ContactError("digital-input event has no buttons[0]")
    try:
        event = ButtonEvent(int(buttons[0]))
    except ValueError as err:
        raise ContactError(f"digital-input event buttons[0]={buttons[0]!r} is not 0, 1 or 2") from err
    pressed = event is ButtonEvent.PRESSED
    return pressed if pressed_means_contact else not pressed


@dataclasses.dataclass(frozen=True)
class ContactState:
    """A held contact state: ``contact`` holds from ``since_ns`` (arrival of the event that set it)."""

    contact: bool
    since_ns: int


class ContactLatch:
    """The latched state of one PSM. Only a change of state moves ``since_ns``."""

    def __init__(self, initial_contact: bool, start_ns: int):
        self._state = ContactState(bool(initial_contact), int(start_ns))
        self.event_count = 0

    @property
    def state(self) -> ContactState:
        return self._state

    def apply(self, contact: bool, arrival_ns: int) -> bool:
        """Record an observation at ``arrival_ns``; return True when the state changed."""
        self.event_count += 1
        if bool(contact) == self._state.contact:
            return False
        self._state = ContactState(bool(contact), int(arrival_ns))
        return True


class HysteresisThreshold:
    """Threshold with hysteresis on a capacitance reading (the firmware's rule, mirrored).

    Contact starts when ``raw >= threshold`` and ends when ``raw < threshold - hysteresis``. A
    negative reading is the library's error code (-1 bad pin, -2 timeout): it means no usable
    measurement, and the state goes to no contact rather than sticking at contact.
    The same rule lives in firmware/contact_sensor/contact_logic.h; both are checked against
    test/data/contact_hysteresis_cases.json.
    """

    def __init__(self, threshold: int = DEFAULT_THRESHOLD, hysteresis: int = DEFAULT_HYSTERESIS):
        if threshold <= 0:
            raise ContactError(f"threshold must be positive, got {threshold}")
        if not 0 <= hysteresis < threshold:
            raise ContactError(f"hysteresis must be in [0, threshold), got {hysteresis}")
        self.threshold = int(threshold)
        self.hysteresis = int(hysteresis)
        self.contact = False

    def update(self, raw: int) -> bool:
        if raw < 0:
            self.contact = False
        elif self.contact:
            self.contact = raw >= self.threshold - self.hysteresis
        else:
            self.contact = raw >= self.threshold
        return self.contact


@dataclasses.dataclass(frozen=True)
class SerialSample:
    """One firmware cycle: Arduino ``millis()`` stamp, raw readings and the firmware's own states."""

    t_ms: int
    raw: List[int]
    firmware_contact: List[bool]


def parse_serial_line(line: str) -> Optional[SerialSample]:
    """Parse ``t_ms,raw1..rawN,s1..sN`` (N = 1..3). Blank lines and ``#`` comments give None
    (the firmware prints a ``#`` banner at boot). Anything else malformed raises ContactError."""
    text = line.strip()
    if not text or text.startswith("#"):
        return None
    fields = text.split(",")
    channels, odd = divmod(len(fields) - 1, 2)
    if odd or not 1 <= channels <= MAX_SERIAL_CHANNELS:
        raise ContactError(f"serial line {text!r}: expected t_ms,raw1..rawN,s1..sN with N 1..3")
    try:
        values = [int(f) for f in fields]
    except ValueError as err:
        raise ContactError(f"serial line {text!r}: non-integer field") from err
    states = values[1 + channels:]
    if any(s not in (0, 1) for s in states):
        raise ContactError(f"serial line {text!r}: states must be 0 or 1")
    return SerialSample(values[0], values[1:1 + channels], [bool(s) for s in states])


def topic_for(psm: str, topic_format: str) -> str:
    """Expand a per-PSM topic format such as ``/IO/IO1/{psm}_contact``."""
    try:
        return topic_format.format(psm=psm)
    except (KeyError, IndexError, ValueError) as err:
        raise ContactError(f"topic format {topic_format!r} must use only {{psm}}") from err


class Source(enum.Enum):
    """Where the bridge's contact states come from."""

    DVRK = "dvrk"      # dVRK digital-input events (the Arduino output wired into a controller)
    SERIAL = "serial"  # the Arduino's USB serial lines, thresholded here


@dataclasses.dataclass(frozen=True)
class BridgeConfig:
    """The contact bridge's parameters (defaults and meaning: config/contact_bridge.yaml)."""

    psms: List[str]
    source: Source
    input_topics: dict            # PSM -> dVRK digital-input event topic
    output_topics: dict           # PSM -> latched state topic
    raw_topics: dict              # PSM -> raw capacitance topic (serial source)
    pressed_means_contact: bool
    initial_contact: bool
    heartbeat_rate_hz: float
    no_publisher_warn_s: float
    serial_port: str
    serial_baud: int
    serial_channels: List[str]    # serial channel i (0-based) -> PSM
    serial_silence_warn_s: float
    threshold: int
    hysteresis: int

    @classmethod
    def from_params(cls, params: dict) -> "BridgeConfig":
        """Validate the node's ``~`` parameters; every problem is a one-line ContactError."""
        psms = [str(p) for p in params["psms"]]
        if not psms or len(set(psms)) != len(psms):
            raise ContactError(f"~psms must be a non-empty list of distinct arm names, got {psms}")
        try:
            source = Source(params["source"])
        except ValueError as err:
            raise ContactError(f"~source must be 'dvrk' or 'serial', got {params['source']!r}") from err
        overrides = dict(params.get("input_topics") or {})
        unknown = sorted(set(overrides) - set(psms))
        if unknown:
            raise ContactError(f"~input_topics names {unknown}, which are not in ~psms {psms}")
        input_topics = {p: overrides.get(p) or topic_for(p, params["input_topic_format"]) for p in psms}
        channels = [str(p) for p in params["serial_channels"]]
        if source is Source.SERIAL:
            if not 1 <= len(channels) <= MAX_SERIAL_CHANNELS:
                raise ContactError(f"~serial_channels must list 1..3 PSMs, got {channels}")
            stray = sorted(set(channels) - set(psms))
            if stray:
                raise ContactError(f"~serial_channels names {stray}, which are not in ~psms {psms}")
            if not str(params["serial_port"]):
                raise ContactError("~serial_port is empty; set it to the Arduino's port, e.g. /dev/ttyACM0")
        rate_hz = float(params["heartbeat_rate_hz"])
        if rate_hz <= 0:
            raise ContactError(f"~heartbeat_rate_hz must be positive, got {rate_hz}")
        # Validates threshold/hysteresis with the rule's own checks.
        HysteresisThreshold(int(params["threshold"]), int(params["hysteresis"]))
        return cls(
            psms=psms, source=source, input_topics=input_topics,
            output_topics={p: topic_for(p, params["output_topic_format"]) for p in psms},
            raw_topics={p: topic_for(p, params["raw_topic_format"]) for p in psms},
            pressed_means_contact=bool(params["pressed_means_contact"]),
            initial_contact=bool(params["initial_contact"]),
            heartbeat_rate_hz=rate_hz,
            no_publisher_warn_s=float(params["no_publisher_warn_s"]),
            serial_port=str(params["serial_port"]), serial_baud=int(params["serial_baud"]),
            serial_channels=channels,
            serial_silence_warn_s=float(params["serial_silence_warn_s"]),
            threshold=int(params["threshold"]), hysteresis=int(params["hysteresis"]))


class ContactBridge:
    """All PSMs' latches; returns what the node must publish. Not thread-safe: the node serializes
    calls and takes each arrival stamp inside that lock, so that published stamps never go back."""

    def __init__(self, config: BridgeConfig, start_ns: int):
        self.config = config
        self.latches = {p: ContactLatch(config.initial_contact, start_ns) for p in config.psms}
        self.thresholds = [HysteresisThreshold(config.threshold, config.hysteresis)
                           for _ in config.serial_channels]

    def on_event(self, psm: str, buttons: Sequence[int], arrival_ns: int) -> Optional[ContactState]:
        """A digital-input event; the new state when it changed (to publish now), else None."""
        latch = self.latches[psm]
        if latch.apply(event_to_contact(buttons, self.config.pressed_means_contact), arrival_ns):
            return latch.state
        return None

    def on_serial_sample(self, sample: SerialSample, arrival_ns: int):
        """A firmware line: yields (psm, raw, firmware_contact, changed state or None) per channel."""
        if len(sample.raw) < len(self.config.serial_channels):
            raise ContactError(f"serial line has {len(sample.raw)} channels, "
                               f"~serial_channels expects {len(self.config.serial_channels)}")
        for channel, psm in enumerate(self.config.serial_channels):
            raw = sample.raw[channel]
            latch = self.latches[psm]
            changed = latch.apply(self.thresholds[channel].update(raw), arrival_ns)
            yield psm, raw, sample.firmware_contact[channel], latch.state if changed else None

    def heartbeat(self) -> dict:
        """PSM -> current contact, for the periodic republication."""
        return {p: latch.state.contact for p, latch in self.latches.items()}
