"""The Arduino sketch compiles for the UNO (avr-g++ and the Arduino AVR core from Debian), and its
threshold rule (contact_logic.h, also run by the gtest test_contact_logic) is the same as the
bridge's serial-source rule, surgsync.contact.HysteresisThreshold, on the shared case table."""
import json
import pathlib
import shutil
import subprocess

import pytest

from surgsync.contact import ContactError, HysteresisThreshold

REPO = pathlib.Path(__file__).resolve().parents[2]
SKETCH_DIR = REPO / "firmware/contact_sensor"
AVR_CORE = pathlib.Path("/usr/share/arduino/hardware/arduino/avr")
CASES = json.loads((REPO / "test/data/contact_hysteresis_cases.json").read_text())["cases"]


def compile_sketch(sketch: pathlib.Path, out_dir: pathlib.Path) -> subprocess.CompletedProcess:
    """Compile the way the Arduino builder does for an UNO (Arduino.h prepended), without linking."""
    command = [
        "avr-g++", "-c", "-std=gnu++11", "-Os", "-Wall", "-Wextra", "-Werror", "-mmcu=atmega328p",
        "-DF_CPU=16000000L", "-DARDUINO=10819", "-DARDUINO_AVR_UNO", "-DARDUINO_ARCH_AVR",
        f"-I{AVR_CORE / 'cores/arduino'}", f"-I{AVR_CORE / 'variants/standard'}",
        f"-I{REPO / 'test/firmware'}", f"-I{sketch.parent}", "-include", "Arduino.h",
        "-x", "c++", str(sketch), "-o", str(out_dir / "sketch.o")]
    return subprocess.run(command, capture_output=True, text=True, timeout=120)


def test_sketch_compiles_for_uno(tmp_path):
    assert shutil.which("avr-g++"), "avr-g++ missing: run `make deps` (gcc-avr, arduino-core-avr)"
    result = compile_sketch(SKETCH_DIR / "contact_sensor.ino", tmp_path)
    assert result.returncode == 0, result.stderr
    assert (tmp_path / "sketch.o").stat().st_size > 0


def test_compile_check_catches_a_broken_sketch(tmp_path):
    broken_dir = tmp_path / "broken"
    shutil.copytree(SKETCH_DIR, broken_dir)
    sketch = broken_dir / "contact_sensor.ino"
    sketch.write_text(sketch.read_text().replace("contact_logic::update(", "contact_logic::updat("))
    result = compile_sketch(sketch, tmp_path)
    assert result.returncode != 0
    assert "updat" in result.stderr


def test_sketch_constants_match_the_bridge_defaults():
    text = (SKETCH_DIR / "contact_sensor.ino").read_text()
    assert "const long THRESHOLD[3] = {205, 205, 205};" in text
    assert "const long HYSTERESIS[3] = {20, 20, 20};" in text
    assert "set_CS_AutocaL_Millis(0xFFFFFFFF)" in text


@pytest.mark.parametrize("case", CASES, ids=[c["name"] for c in CASES])
def test_python_rule_matches_the_case_table(case):
    rule = HysteresisThreshold(case["threshold"], case["hysteresis"])
    assert [int(rule.update(r)) for r in case["readings"]] == case["contact"]


@pytest.mark.parametrize("threshold, hysteresis", [(0, 0), (205, -1), (205, 205)])
def test_bad_threshold_settings_are_rejected(threshold, hysteresis):
    with pytest.raises(ContactError):
        HysteresisThreshold(threshold, hysteresis)
