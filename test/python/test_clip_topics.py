"""The Python topic table (surgsync.clip.topics) equals the C++ recorders' stream table, as the
``stream_table`` executable prints it, and every reader derives kinds and keys from it."""
import json
import os
import pathlib
import re
import shutil
import subprocess

import pytest

from surgsync import dataset
from surgsync.clip import schema, topics

REPO = pathlib.Path(__file__).resolve().parents[2]


def _stream_table_executable():
    built = REPO / "build/ws/devel/lib/surgsync/stream_table"
    if built.is_file() and os.access(built, os.X_OK):
        return str(built)
    return shutil.which("stream_table")


def _cpp_table(*args):
    executable = _stream_table_executable()
    if executable is None:
        pytest.skip("the stream_table executable is not built (catkin_make builds it in build/ws/devel)")
    done = subprocess.run([executable, *args], capture_output=True, text=True, timeout=30)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


# The fields each entry of stream_table's output is compared on; codec-specific fields (the video
# file's extension, codec) belong to the raw logger's options, not to the table.
COMPARED = ("id", "topic", "kind", "arm", "required", "clip_topic", "file", "info_topic", "timetable",
            "image_transport")
# Fields a later stream_table may add for arm rows; compared where printed.
OPTIONAL_ROW_FIELDS = {"block": lambda row: row.block.value, "json_key": lambda row: row.json_key,
                       "stamp_key": lambda row: row.stamp_key}


@pytest.mark.parametrize("args,options", [
    ((), {}),
    (("--arms", "PSM1,PSM2,PSM3,ECM", "--contact-arms", "PSM1,PSM2", "--side-camera"),
     dict(arms=("PSM1", "PSM2", "PSM3", "ECM"), contact_arms=("PSM1", "PSM2"), side_camera=True)),
    (("--arms", "ECM", "--mono", "--camera-ns", "/cam/", "--image-transport", "compressed", "--side-camera",
      "--side-image-transport", "raw"),
     dict(arms=("ECM",), mono=True, camera_ns="/cam/", image_transport="compressed", side_camera=True,
          side_image_transport="raw")),
])
def test_python_table_equals_the_recorders_stream_table(args, options):
    printed = _cpp_table(*args)
    assert tuple(printed["known_arms"]) == topics.KNOWN_ARMS
    expected = topics.stream_manifest(**options)
    got = printed["streams"]
    assert [s["id"] for s in got] == [s["id"] for s in expected]
    for cpp, python in zip(got, expected):
        for key in COMPARED:
            if key == "file" and cpp["kind"] == "image":
                assert cpp["file"].startswith(python["timetable"][len("meta/"):-len("_timetable.json")] + ".")
                continue
            assert cpp.get(key) == python.get(key), (cpp["id"], key)
        if cpp["arm"] and cpp["kind"] != "contact":
            row = schema.KINEMATIC_TOPICS[cpp["clip_topic"]]
            assert row.kind is topics.MessageKind(cpp["kind"])
            for key, value_of in OPTIONAL_ROW_FIELDS.items():
                if key in cpp:
                    assert cpp[key] == value_of(row), (cpp["id"], key)


# The C++ rows as written (the executable does not print their clip keys): the dVRK interface
# table, or the recorders' stream table where it still held the rows.
CPP_TABLES = (REPO / "src/dvrk/interface.cpp", REPO / "src/recorder/stream_table.cpp")
CPP_ROW = re.compile(r'\{(?:ArmTopic::\w+,\s*)?"([^"]+)",\s*(?:\w+::)?k(\w+),\s*ArmBlock::k(\w+),\s*"([^"]+)",\s*'
                     r'"([^"]+)",\s*(true|false)\}')
CPP_KIND = {"JointState": topics.MessageKind.JOINT_STATE, "Pose": topics.MessageKind.POSE,
            "Twist": topics.MessageKind.TWIST}
CPP_BLOCK = {"Measured": topics.ArmBlock.MEASURED, "Setpoint": topics.ArmBlock.SETPOINT, "Jaw": topics.ArmBlock.JAW}


def test_python_rows_equal_the_cpp_rows_clip_keys_included():
    rows = []
    for path in CPP_TABLES:
        if path.is_file():
            rows = CPP_ROW.findall(path.read_text())
            if rows:
                break
    assert rows, f"no arm topic rows found in {[str(p) for p in CPP_TABLES]}: the C++ table moved, update CPP_TABLES"
    cpp = [(suffix, CPP_KIND[kind], CPP_BLOCK[block], json_key, stamp_key, psm_only == "true")
           for suffix, kind, block, json_key, stamp_key, psm_only in rows]
    python = [(t.suffix, t.kind, t.block, t.json_key, t.stamp_key, t.psm_only) for t in topics.KINEMATIC_TABLE]
    assert python == cpp


def test_kind_codes_equal_the_cpp_enum():
    header = REPO / "include/surgsync/dvrk/interface.h"
    if not header.is_file():
        pytest.skip(f"{header} does not exist in this tree")
    body = re.search(r"enum class MessageKind[^{]*\{([^}]*)\}", header.read_text())
    assert body, f"no MessageKind enum in {header}"
    codes = {name: int(code) for name, code in re.findall(r"k(\w+)\s*=\s*(\d+)", body.group(1))}
    names = {"JointState": "JOINT_STATE", "Pose": "POSE", "Twist": "TWIST", "Contact": "CONTACT", "Image": "IMAGE"}
    assert {names[n]: c for n, c in codes.items()} == {k.name: k.code for k in topics.MessageKind}


def test_every_kind_of_the_table_is_a_raw_log_message_type():
    # The raw log's binary type codes (surgsync.rawlog.reader; surgsync.rawlog before it was a package).
    try:
        from surgsync.rawlog.reader import GROUP_NAMES, KinMessageType
    except ImportError:
        from surgsync.rawlog import GROUP_NAMES, KinMessageType
    kinds = {row.kind for row in topics.KINEMATIC_TABLE} | {topics.CONTACT_TOPIC.kind}
    assert {k.name for k in kinds} == {t.name for t in KinMessageType}
    for kind in kinds:
        assert GROUP_NAMES[KinMessageType[kind.name]] == kind.fields
        assert int(KinMessageType[kind.name]) == kind.code


def test_kinds_not_names_decide_the_fields():
    # A twist's groups are linear/angular, a pose's position/orientation, whatever the topic is named.
    assert [f.name for f in dataset.kinematic_fields("ECM") if f.topic == "measured_cv"] == \
        ["measured_cv.linear", "measured_cv.angular"]
    for arm in topics.KNOWN_ARMS:
        for field in dataset.kinematic_fields(arm):
            row = field.row
            assert field.component in row.kind.fields
            assert field.length == row.group_lengths(arm)[field.component]
    assert not any(f.row.block is topics.ArmBlock.JAW for f in dataset.kinematic_fields("ECM"))
    assert {f.topic for f in dataset.kinematic_fields("PSM3")} == set(schema.KINEMATIC_TOPICS)


def test_time_syn_and_kinematic_records_use_the_table_keys():
    stamps = {row.name: 1_000 + i for i, row in enumerate(topics.KINEMATIC_TABLE)}
    record = schema.time_syn_record({"left": 1_000}, {"PSM1": stamps})
    for row in topics.KINEMATIC_TABLE:
        block = record["Kinematics_set_1"]["PSM1"][row.block.value]
        assert block[row.stamp_key] == schema.stamp_to_dict(stamps[row.name])
    assert schema.parse_time_syn(record)["kinematics"]["PSM1"] == stamps
    samples = {"jaw_measured_js": {"position": [0.25]}, "measured_cv": {"linear": [1, 2, 3], "angular": [4, 5, 6]}}
    parsed = schema.parse_kinematic_record(schema.kinematic_record("PSM2", samples))
    assert schema.KINEMATIC_TOPICS["jaw_measured_js"].values_in(parsed) == {"position": [0.25]}
    assert schema.KINEMATIC_TOPICS["measured_cv"].values_in(parsed)["angular"] == [4.0, 5.0, 6.0]
    assert schema.KINEMATIC_TOPICS["setpoint_cp"].values_in(parsed) is None
