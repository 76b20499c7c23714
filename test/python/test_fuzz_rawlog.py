"""Fuzzing the offline raw-log readers (surgsync.rawlog.reader, surgsync.rawlog.recording) with hypothesis.

A raw log on a lab disk can be anything after a crash, a full disk or a bad copy. The readers'
contract (surgsync/rawlog/reader.py): return checked data, or raise RawLogError with a message naming the
file. So for every input the only exception allowed is RawLogError, and data that is returned must
be self-consistent. Examples are derandomized (the same cases on every run) and nothing is stored
in a hypothesis database.
"""
import json
import pathlib
import tempfile

import hypothesis.configuration
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import raw_log_factory
from surgsync.rawlog import reader as rawlog
from surgsync.rawlog.recording import RawRecording
from surgsync.rawlog.reader import KinMessageType, RawLogError

WORK = pathlib.Path(tempfile.mkdtemp(prefix="surgsync_fuzz_"))
hypothesis.configuration.set_hypothesis_home_dir(str(WORK / "hypothesis"))  # not .hypothesis/ in the repo
_FUZZ = settings(derandomize=True, database=None, deadline=None, print_blob=False,
                 suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])


def fuzz(examples: int) -> settings:
    return settings(_FUZZ, max_examples=examples)

VALID_LOG = rawlog.encode_kin_log("/PSM1/measured_js", KinMessageType.JOINT_STATE, (6, 6, 6),
                                  np.arange(5, dtype=np.int64) * 1_000_000 + 10**18,
                                  np.arange(5, dtype=np.int64) * 1_000_000 + 10**18 + 50_000,
                                  np.linspace(0.0, 1.0, 5 * 18).reshape(5, 18))


def _write(name: str, data: bytes) -> pathlib.Path:
    path = WORK / name
    path.write_bytes(data)
    return path


def _check_kin_log(log: rawlog.KinLog, file_size: int) -> None:
    """What a returned log promises: one stamp, receive time and value row per whole record."""
    count = len(log)
    assert log.stamps_ns.shape == (count,) and log.receive_ns.shape == (count,)
    assert log.values.shape == (count, sum(log.group_counts))
    assert 0 <= log.truncated_bytes < 16 + 8 * sum(log.group_counts)
    assert count * (16 + 8 * sum(log.group_counts)) + log.truncated_bytes <= file_size
    for name in rawlog.GROUP_NAMES[log.message_type]:
        assert log.group(name).shape[0] == count


def _read_kin(data: bytes) -> None:
    path = _write("fuzz.bin", data)
    try:
        log = rawlog.read_kin_log(path)
    except RawLogError as err:
        assert str(path) in str(err)
        return
    _check_kin_log(log, len(data))


@fuzz(400)
@given(st.binary(max_size=200))
def test_arbitrary_bytes_are_a_kin_log_or_a_raw_log_error(data):
    _read_kin(data)


@st.composite
def damaged_logs(draw):
    """A valid log with bytes flipped, a cut, or bytes inserted: what disks and crashes produce."""
    data = bytearray(VALID_LOG)
    for _ in range(draw(st.integers(1, 4))):
        kind = draw(st.sampled_from(("flip", "cut", "insert", "header_field")))
        if kind == "flip" and data:
            data[draw(st.integers(0, len(data) - 1))] ^= draw(st.integers(1, 255))
        elif kind == "cut":
            del data[draw(st.integers(0, len(data))):]
        elif kind == "insert":
            at = draw(st.integers(0, len(data)))
            data[at:at] = draw(st.binary(min_size=1, max_size=24))
        elif len(data) >= 40:  # overwrite one 16/32-bit field of the fixed header
            at = draw(st.sampled_from((8, 10, 12, 14, 16, 20, 24, 28, 32, 36)))
            data[at:at + 2] = draw(st.binary(min_size=2, max_size=2))
    return bytes(data)


@fuzz(800)
@given(damaged_logs())
def test_damaged_kin_logs_are_read_or_refused_by_name(data):
    _read_kin(data)


BEYOND_INT64 = st.integers(-2**70, 2**70)
json_values = st.recursive(
    st.none() | st.booleans() | BEYOND_INT64 | st.floats(allow_nan=True) | st.text(max_size=8),
    lambda children: st.lists(children, max_size=4) | st.dictionaries(st.text(max_size=12), children, max_size=4),
    max_leaves=5)
timetable_entries = st.fixed_dictionaries(
    {"frame": st.integers(0, 3) | json_values, "timestamp_ns": BEYOND_INT64 | json_values},
    optional={"receive_ns": json_values | st.integers(0, 2**62), "byte_offset": json_values | st.integers(0, 99),
              "byte_size": json_values | st.integers(0, 99)})


@st.composite
def timetable_texts(draw):
    entries = draw(st.lists(timetable_entries | json_values, max_size=4))
    form = draw(st.sampled_from(("list", "lines", "lines_cut", "garbage")))
    if form == "list":
        return json.dumps(entries)
    text = "".join(json.dumps(entry) + "\n" for entry in entries)
    if form == "lines_cut":
        return text[:draw(st.integers(0, len(text)))]
    if form == "garbage":
        return draw(st.text(max_size=60))
    return text


def _read_timetable(text: str) -> None:
    path = _write("fuzz_timetable.json", text.encode("utf-8", "surrogatepass"))
    try:
        table = rawlog.read_timetable(path)
    except RawLogError as err:
        assert str(path) in str(err)
        return
    assert table.stamps_ns.dtype == np.int64 and table.receive_ns.shape == table.stamps_ns.shape
    if table.byte_offsets is not None:
        assert table.byte_offsets.shape == table.byte_sizes.shape == table.stamps_ns.shape


@fuzz(400)
@given(timetable_texts())
def test_timetables_are_read_or_refused_by_name(text):
    _read_timetable(text)


def test_timetable_with_a_stamp_beyond_int64_is_a_raw_log_error(tmp_path):
    for value in ("1e400", "Infinity", str(2**64)):
        path = tmp_path / "timetable.json"
        path.write_text('[{"frame": 0, "timestamp_ns": %s}]' % value)
        with pytest.raises(RawLogError, match="out of the int64 range"):
            rawlog.read_timetable(path)


@pytest.fixture(scope="module")
def raw_log_dir():
    return raw_log_factory.make_raw_log(WORK / "recording", duration_s=0.3, left_hz=20.0, kin_hz=100.0)


@fuzz(200)
@given(member=st.sampled_from(("meta/streams.json", "meta/left_timetable.json", "meta/side1_timetable.json",
                               "kin/PSM2_measured_cp.bin", "kin/PSM1_contact.bin", "right.mjpeg")),
       cut=st.floats(0.0, 1.0), flips=st.lists(st.tuples(st.floats(0.0, 1.0), st.integers(1, 255)), max_size=3))
def test_a_damaged_file_of_a_raw_log_is_opened_or_refused(raw_log_dir, member, cut, flips):
    """RawRecording.open (the first thing detached_match does) on a raw log with one file damaged."""
    path = raw_log_dir / member
    original = path.read_bytes()
    data = bytearray(original[:int(len(original) * cut)] if cut < 0.95 else original)
    for where, mask in flips:
        if data:
            data[int(where * (len(data) - 1))] ^= mask
    path.write_bytes(bytes(data))
    try:
        recording = RawRecording.open(raw_log_dir)
        for camera in recording.cameras.values():
            assert len(camera.stamps_ns) == len(camera.timetable)
            assert np.all(np.diff(camera.stamps_ns) >= 0)
        for stream in recording.kinematics:
            assert np.all(np.diff(stream.stamps_ns) >= 0)
    except RawLogError:
        pass
    finally:
        path.write_bytes(original)
