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
