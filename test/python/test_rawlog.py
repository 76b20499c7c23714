"""surgsync.rawlog.reader: kinematic log and timetable readers on synthetic files, incl. crash damage."""
import json

import numpy as np
import pytest

from surgsync.rawlog import reader as rawlog
from surgsync.rawlog.reader import KinMessageType, RawLogError


def _joint_log(n=5, joints=6, topic="/PSM1/measured_js"):
    stamps = np.arange(n, dtype=np.int64) * 1_000_000 + 1_700_000_000_000_000_000
    receive = stamps + 250_000
    values = np.arange(n * 3 * joints, dtype=float).reshape(n, 3 * joints) / 7.0
    data = rawlog.encode_kin_log(topic, KinMessageType.JOINT_STATE, (joints,) * 3, stamps, receive, values)
    return data, stamps, receive, values


def test_round_trip_every_message_type(tmp_path):
    layouts = {KinMessageType.JOINT_STATE: (4, 4, 4), KinMessageType.POSE: (3, 4),
               KinMessageType.TWIST: (3, 3), KinMessageType.CONTACT: (1,)}
    for message_type, counts in layouts.items():
        n = 3
        stamps = np.array([10, 20, 30], dtype=np.int64)
        values = np.random.default_rng(1).normal(size=(n, sum(counts)))
        path = tmp_path / f"{message_type.name}.bin"
        path.write_bytes(rawlog.encode_kin_log("/ECM/x", message_type, counts, stamps, stamps + 1, values))
        log = rawlog.read_kin_log(path)
        assert log.message_type is message_type
        assert log.group_counts == counts
        assert log.topic == "/ECM/x"
        np.testing.assert_array_equal(log.stamps_ns, stamps)
        np.testing.assert_array_equal(log.receive_ns, stamps + 1)
        np.testing.assert_array_equal(log.values, values)
        assert log.truncated_bytes == 0


def test_groups_split_the_values(tmp_path):
    data, _, _, values = _joint_log(joints=6)
    path = tmp_path / "js.bin"
    path.write_bytes(data)
    log = rawlog.read_kin_log(path)
    np.testing.assert_array_equal(log.group("velocity"), values[:, 6:12])
    with pytest.raises(KeyError, match="no group 'orientation'"):
        log.group("orientation")


def test_truncated_last_record_is_dropped_and_counted(tmp_path):
    data, stamps, _, values = _joint_log(n=5)
    path = tmp_path / "cut.bin"
    path.write_bytes(data[:-13])
    log = rawlog.read_kin_log(path)
    assert len(log) == 4
    record_bytes = 16 + 8 * 18
    assert log.truncated_bytes == record_bytes - 13
    np.testing.assert_array_equal(log.stamps_ns, stamps[:4])
    np.testing.assert_array_equal(log.values, values[:4])


def test_header_only_file_has_no_samples(tmp_path):
    data, *_ = _joint_log(n=0)
    path = tmp_path / "empty.bin"
    path.write_bytes(data)
    log = rawlog.read_kin_log(path)
    assert len(log) == 0 and log.truncated_bytes == 0


@pytest.mark.parametrize("damage, message", [
    (lambda d: b"XXKINLOG" + d[8:], "bad magic"),
    (lambda d: d[:8] + (9).to_bytes(2, "little") + d[10:], "format version 9"),
    (lambda d: d[:10] + (77).to_bytes(2, "little") + d[12:], "unknown message type 77"),
    (lambda d: d[:16] + (99).to_bytes(4, "little") + d[20:], "record size 99"),
    (lambda d: d[:20], "shorter than the 40-byte header"),
    (lambda d: d[:12] + (2).to_bytes(2, "little") + d[14:], "group count 2"),
])
def test_corrupt_headers_are_refused_by_name(tmp_path, damage, message):
    data, *_ = _joint_log()
    path = tmp_path / "bad.bin"
    path.write_bytes(damage(data))
    with pytest.raises(RawLogError, match=message) as info:
        rawlog.read_kin_log(path)
    assert str(path) in str(info.value)


def test_missing_file_is_a_raw_log_error(tmp_path):
    with pytest.raises(RawLogError, match="cannot read kinematic log"):
        rawlog.read_kin_log(tmp_path / "nope.bin")


def _entries(n):
    return [{"frame": i, "timestamp_ns": 1000 + 10 * i, "receive_ns": 1005 + 10 * i,
             "byte_offset": 100 * i, "byte_size": 100} for i in range(n)]


def test_timetable_list_form(tmp_path):
    path = tmp_path / "left_timetable.json"
    path.write_text(json.dumps(_entries(4)))
    table = rawlog.read_timetable(path)
    assert table.finalized and not table.dropped_partial_line
    np.testing.assert_array_equal(table.stamps_ns, [1000, 1010, 1020, 1030])
    np.testing.assert_array_equal(table.byte_offsets, [0, 100, 200, 300])


def test_timetable_lines_form_with_partial_last_line(tmp_path):
    path = tmp_path / "left_timetable.json"
    lines = [json.dumps(e) for e in _entries(3)]
    path.write_text("\n".join(lines) + "\n" + lines[0][:11])
    table = rawlog.read_timetable(path)
    assert not table.finalized and table.dropped_partial_line
    assert len(table) == 3


def test_timetable_without_byte_ranges_and_receive_times(tmp_path):
    path = tmp_path / "side1_timetable.json"
    path.write_text(json.dumps([{"frame": 0, "timestamp_ns": 5}, {"frame": 1, "timestamp_ns": 9}]))
    table = rawlog.read_timetable(path)
    assert table.byte_offsets is None
    np.testing.assert_array_equal(table.receive_ns, [-1, -1])


@pytest.mark.parametrize("text, message", [
    ('[{"frame": 0, "timestamp_ns": 1}', "corrupt timetable"),
    ('{"frame": 0, "timestamp_ns": 1}\nnot json\n{"frame": 2, "timestamp_ns": 3}\n', "line 2"),
    ('[{"frame": 0, "timestamp_ns": 1}, {"frame": 2, "timestamp_ns": 3}]', "entry 1 is frame 2"),
    ('[{"frame": 0}]', "valid 'timestamp_ns' field"),
])
def test_corrupt_timetables_are_refused(tmp_path, text, message):
    path = tmp_path / "t.json"
    path.write_text(text)
    with pytest.raises(RawLogError, match=message):
        rawlog.read_timetable(path)


def test_first_non_monotonic():
    assert rawlog.first_non_monotonic(np.array([1, 2, 2, 3])) is None
    assert rawlog.first_non_monotonic(np.array([1, 5, 4, 6])) == 2
