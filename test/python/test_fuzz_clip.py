"""Fuzzing the raw clip readers and the validator (surgsync.clip) with hypothesis.

One file of a good clip is replaced by fuzzed content (random bytes, the original with bytes
flipped or cut, or well-formed JSON of the wrong shape). Contracts: ``validate_clip`` never raises,
it returns findings (and a damaged frame file is an error finding, not a valid clip);
``RawClip`` readers and the schema parsers raise only ClipError (ClipFormatError) or, for the
parsers, ValueError (what the validator itself catches). Derandomized, no example database.
"""
import json

import pytest
from hypothesis import given
from hypothesis import strategies as st

import clip_factory
from surgsync.clip import ClipError, ClipFormatError, RawClip, annotations, errors, schema, validate_clip
from test_fuzz_rawlog import WORK, fuzz

CLIP = clip_factory.make_clip(WORK / "clips", frames=2)
JSON_FILES = ("time_syn/1.json", "kinematic/PSM1/1.json", "kinematic/ECM/0.json",
              "annotation/contact_detection/1.json", "annotation/phase/0.json", "annotation/step/1.json",
              "meta_data.json")
YAML_FILES = ("camera_calibration/left.yaml", "camera_calibration/right.yaml")
ORIGINALS = {name: (CLIP / name).read_bytes() for name in JSON_FILES + YAML_FILES + ("image/left/1.png",)}

json_values = st.recursive(
    st.none() | st.booleans() | st.integers(-2**64, 2**64) | st.floats(allow_nan=False) | st.text(max_size=6),
    lambda children: st.lists(children, max_size=3) | st.dictionaries(
        st.sampled_from(("sec", "nsec", "arm", "image_left_stamp", "Kinematics_set_1", "measured_data", "PSM1",
                         "phase", "step", "gesture", "PSM2", "tool", "failure", "image_width", "data", "rows", "cols")) | st.text(max_size=6),
        children, max_size=4),
    max_leaves=8)


@st.composite
def damaged_content(draw, name):
    original = ORIGINALS[name]
    kind = draw(st.sampled_from(("bytes", "flip", "cut", "json")))
    if kind == "bytes":
        return draw(st.binary(max_size=120))
    if kind == "json":
        return json.dumps(draw(json_values)).encode()
    data = bytearray(original)
    if kind == "cut":
        return bytes(data[:draw(st.integers(0, len(data) - 1))])
    for _ in range(draw(st.integers(1, 3))):
        data[draw(st.integers(0, len(data) - 1))] ^= draw(st.integers(1, 255))
    return bytes(data)


@st.composite
def damaged_files(draw, names):
    name = draw(st.sampled_from(names))
    return name, draw(damaged_content(name))


def with_damage(name, content, check):
    path = CLIP / name
    path.write_bytes(content)
    try:
        check()
    finally:
        path.write_bytes(ORIGINALS[name])


def read_everything(clip):
    """Each reader a tool uses: time stamps, kinematics, annotations, meta data, calibration."""
    for index in clip.indices:
        clip.time_syn(index)
        for arm in clip.arms():
            clip.kinematics(arm, index)
        clip.contact(index)
        clip.phase(index)
        clip.step(index)
    clip.meta()
    clip.camera_calibration("left")
    clip.camera_calibration("right")


# file groups the validator and the readers are fuzzed on
VALIDATOR_CASES = [
    pytest.param(("kinematic/PSM1/1.json", "kinematic/ECM/0.json"), id="kinematic"),
    pytest.param(("annotation/phase/0.json", "annotation/step/1.json"), id="phase_step"),
    pytest.param(("time_syn/1.json",), id="time_syn"),
    pytest.param(("annotation/contact_detection/1.json", "meta_data.json"), id="contact_meta"),
    pytest.param(YAML_FILES, id="calibration"),
]
READER_CASES = [
    pytest.param(("kinematic/PSM1/1.json", "kinematic/ECM/0.json", "annotation/contact_detection/1.json",
                  "meta_data.json"), id="kinematic_contact_meta"),
    pytest.param(("time_syn/1.json",), id="time_syn"),
    pytest.param(("annotation/phase/0.json", "annotation/step/1.json"), id="phase_step"),
    pytest.param(YAML_FILES, id="calibration"),
]


@pytest.mark.parametrize("names", VALIDATOR_CASES)
@fuzz(250)
@given(data=st.data())
def test_validator_never_raises_and_flags_a_file_that_is_not_json(names, data):
    name, content = data.draw(damaged_files(names))

    def check():
        issues = validate_clip(CLIP)
        if name.endswith(".json"):
            try:
                json.loads(content)
            except ValueError:  # not JSON at all (UnicodeDecodeError is a ValueError too)
                assert errors(issues), f"{name} is not JSON but the clip validated"

    with_damage(name, content, check)


@pytest.mark.parametrize("names", READER_CASES)
@fuzz(200)
@given(data=st.data())
def test_readers_raise_only_clip_errors(names, data):
    def check():
        try:
            read_everything(RawClip(CLIP))
        except ClipError:
            pass
    with_damage(*data.draw(damaged_files(names)), check)


@fuzz(300)
@given(json_values)
def test_kinematic_parser_raises_only_documented_errors(value):
    try:
        schema.parse_kinematic_record(value)
    except (ClipError, ValueError):
        pass


@fuzz(100)
@given(json_values)
def test_time_syn_parser_raises_only_documented_errors(value):
    try:
        schema.parse_time_syn(value)
    except (ClipError, ValueError):
        pass


@fuzz(200)
@given(damaged_content("image/left/1.png"))
def test_validator_never_raises_on_a_damaged_png(content):
    with_damage("image/left/1.png", content, lambda: validate_clip(CLIP))


@fuzz(200)
@given(st.sampled_from(list(annotations.AnnotationKind)), json_values)
def test_annotation_parser_raises_only_format_errors(kind, value):
    # One parser for the reader, the validator and annotate: any JSON value is a value or a ClipFormatError.
    try:
        annotations.parse(kind, value)
    except ClipFormatError:
        pass
