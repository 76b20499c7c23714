"""detached_match --export-kinematics: every raw-log sample, per topic, back from CSV and parquet equals
the raw log's samples; frame and nearest_frame agree with the clip's time_syn."""
import csv
import json
import pathlib
import subprocess
import sys

import numpy as np
import pytest

import raw_log_factory as factory
from surgsync.clip import RawClip
from surgsync.detached_match import MatchError, MatchOptions, kinematics_export, run_match
from surgsync.rawlog import reader as rawlog


def _read_csv(path: pathlib.Path):
    with open(path, newline="") as handle:
        rows = list(csv.reader(handle))
    header, body = rows[0], rows[1:]
    columns = {}
    for k, name in enumerate(header):
        texts = [row[k] for row in body]
        columns[name] = (np.array([int(t) for t in texts], dtype=np.int64) if name in kinematics_export.INDEX_COLUMNS
                         else np.array([float(t) for t in texts]))
    return columns


def _read_parquet(path: pathlib.Path):
    pq = pytest.importorskip("pyarrow.parquet", reason="pyarrow is not installed (make deps puts it into build/venv)")
    table = pq.read_table(path)
    return {name: table.column(name).to_numpy() for name in table.column_names}


def _assert_equals_the_raw_log(raw: pathlib.Path, clip_dir: pathlib.Path, read, extension: str):
    clip = RawClip(clip_dir)
    left = np.array([clip.time_syn(i)["images"]["left"] for i in clip.indices])
    files = sorted((clip_dir / "kinematics_full").glob(f"*.{extension}"))
    manifest = json.loads((raw / "meta" / "streams.json").read_text())
    kinematic_ids = [s["id"] for s in manifest["streams"] if s["kind"] not in ("image",)]
    assert sorted(f.stem for f in files) == sorted(i.replace("/", "_") for i in kinematic_ids)
    for path in files:
        stream = next(s for s in manifest["streams"] if s["id"].replace("/", "_") == path.stem)
        log = rawlog.read_kin_log(raw / stream["file"])
        table = read(path)
        names = kinematics_export.value_columns(log.message_type, log.group_counts)
        assert list(table) == list(kinematics_export.INDEX_COLUMNS) + names
        np.testing.assert_array_equal(table["stamp_ns"], log.stamps_ns)  # every sample, in order
        np.testing.assert_array_equal(table["receive_ns"], log.receive_ns)
        np.testing.assert_array_equal(np.column_stack([table[n] for n in names]), log.values)  # bit for bit
        # nearest_frame: the frame whose left stamp is nearest, by brute force
        distance = np.abs(log.stamps_ns[:, None] - left[None, :])
        nearest = np.array(clip.indices)[np.argmin(distance, axis=1)]
        assert np.all(np.abs(left[table["nearest_frame"]] - log.stamps_ns) == distance.min(axis=1))
        assert np.count_nonzero(table["nearest_frame"] != nearest) <= 2  # ties only (equidistant frames)
        # frame: the sample the frame's time_syn names
        arm, _, topic = stream["id"].partition("/")
        for index in clip.indices:
            raw_ts = clip.time_syn(index)
            named = (raw_ts["kinematics"].get(arm, {}).get(topic) if topic != "contact" else
                     (lambda s: s and s["sec"] * 10**9 + s["nsec"])(raw_ts["raw"]["contact_stamps"].get(arm)))
            if named:
                first = int(np.nonzero(log.stamps_ns == named)[0][0])
                assert table["frame"][first] <= index and table["frame"][first] >= 0
        if topic != "contact":
            matched = table["frame"] >= 0
            assert np.count_nonzero(matched) == len(clip.indices)  # one sample per frame at 1 kHz / 30 Hz
            assert np.all(np.diff(table["frame"][matched]) > 0)


def test_csv_round_trip_against_the_raw_log(tmp_path):
    raw = factory.make_raw_log(tmp_path, duration_s=0.3)
    result = run_match(raw, tmp_path, MatchOptions(workers=1), log=lambda line: None, export_kinematics="csv")
    assert result.report["kinematics_export"][0].startswith("kinematics_full/")
    _assert_equals_the_raw_log(raw, result.clip_dir, _read_csv, "csv")


def test_parquet_round_trip_against_the_raw_log(tmp_path):
    pytest.importorskip("pyarrow", reason="pyarrow is not installed (make deps puts it into build/venv)")
    raw = factory.make_raw_log(tmp_path, duration_s=0.3)
    result = run_match(raw, tmp_path, MatchOptions(workers=1), log=lambda line: None, export_kinematics="parquet")
    _assert_equals_the_raw_log(raw, result.clip_dir, _read_parquet, "parquet")


def test_value_columns_name_the_axes():
    assert kinematics_export.value_columns(rawlog.KinMessageType.POSE, (3, 4)) == [
        "position_x", "position_y", "position_z", "orientation_x", "orientation_y", "orientation_z", "orientation_w"]
    assert kinematics_export.value_columns(rawlog.KinMessageType.JOINT_STATE, (2, 2, 0)) == [
        "position_0", "position_1", "velocity_0", "velocity_1"]
    assert kinematics_export.value_columns(rawlog.KinMessageType.CONTACT, (1,)) == ["state"]


def test_an_unknown_format_is_refused_before_matching(tmp_path):
    raw = factory.make_raw_log(tmp_path, duration_s=0.2)
    with pytest.raises(MatchError, match="--export-kinematics must be one of"):
        run_match(raw, tmp_path, MatchOptions(workers=1), log=lambda line: None, export_kinematics="xlsx")
    assert not (tmp_path / "offline_data").exists()


def test_cli_exports_csv(tmp_path):
    raw = factory.make_raw_log(tmp_path, duration_s=0.2)
    script = pathlib.Path(__file__).resolve().parents[2] / "nodes" / "detached_match.py"
    done = subprocess.run([sys.executable, str(script), str(raw), "--out", str(tmp_path), "--workers", "1",
                           "--no-progress", "--export-kinematics", "csv"], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert "every kinematic sample:" in done.stderr
    assert (tmp_path / "offline_data" / "0" / "kinematics_full" / "PSM1_measured_js.csv").is_file()
