"""Bad input to the offline tools: detached_match.py and the toolbox (process.py, sync_report.py,
surgsync.dataset, the clip validator) on damaged raw logs and clips.

Each case damages a good synthetic input in one way and asserts on what the tool printed, its exit
status and what is on disk afterwards: a one-line error naming the problem (no traceback, no clip
left that looks finished), or a warning saying what was skipped and an output that is still right.
Cases marked xfail(strict) are known defects: the reason names the fix (docs/reliability.md).
"""
import json
import os
import pathlib
import shutil
import subprocess
import sys

import pytest

import clip_factory
import raw_log_factory
from surgsync import dataset, sync_report
from surgsync.rawlog import reader as rawlog
from surgsync.clip import errors, validate_clip

REPO = pathlib.Path(__file__).resolve().parents[2]
ENV = dict(os.environ, PYTHONPATH=str(REPO / "src"))


def run_tool(*args, timeout_s=120):
    """(exit status, stdout + stderr lines) of a surgsync command-line tool run as a user would."""
    result = subprocess.run([sys.executable, *map(str, args)], capture_output=True, text=True, env=ENV,
                            timeout=timeout_s, cwd=REPO)
    return result.returncode, (result.stdout + result.stderr).splitlines()


def assert_one_line_error(status, lines, prefix, *needles):
    text = "\n".join(lines)
    assert status != 0, text
    assert not any("Traceback" in line for line in lines), text
    error_lines = [line for line in lines if line.startswith(f"{prefix}: error:")]
    assert len(error_lines) == 1, text
    for needle in needles:
        assert needle in error_lines[0], text
    # Nothing else but notes/warnings the tool prints on purpose (an error message split over
    # several lines would leave continuation lines here).
    stray = [line for line in lines if line and not line.startswith(f"{prefix}:")]
    assert stray == [], text


# --- detached_match.py on damaged raw logs ----------------------------------------------------------

def run_detached_match(raw, out):
    return run_tool(REPO / "nodes" / "detached_match.py", raw, "--out", out, "--workers", "1", "--no-progress")


def clips_under(out):
    folder = pathlib.Path(out) / "offline_data"
    return sorted(p for p in folder.iterdir() if p.name.isdigit()) if folder.is_dir() else []


def _truncate_kin_header(raw):
    path = raw / "kin" / "PSM1_measured_js.bin"
    path.write_bytes(path.read_bytes()[:20])


def _corrupt_kin_records(raw):
    """Flip bytes all through the records (a disk or copy error): the stamps come out scrambled."""
    path = raw / "kin" / "PSM1_measured_js.bin"
    data = bytearray(path.read_bytes())
    for offset in range(200, len(data), 97):
        data[offset] ^= 0xFF
    path.write_bytes(bytes(data))


def _bad_magic(raw):
    path = raw / "kin" / "ECM_measured_cp.bin"
    path.write_bytes(b"NOTALOG!" + path.read_bytes()[8:])


def _halve_video(raw):
    path = raw / "left.mjpeg"
    data = path.read_bytes()
    path.write_bytes(data[:len(data) // 2])


def _swap_timetable_stamps(raw):
    path = raw / "meta" / "right_timetable.json"
    table = json.loads(path.read_text())
    table[3]["timestamp_ns"] = table[1]["timestamp_ns"]
    path.write_text(json.dumps(table))


def _corrupt_timetable(raw):
    path = raw / "meta" / "side1_timetable.json"
    path.write_text(path.read_text()[:-40])


def _remove_calibration(raw):
    shutil.rmtree(raw / "camera_info")
    shutil.rmtree(raw / "camera_calibration")


# damage -> (file named in the error, what the error says)
REFUSED_RAW_LOGS = {
    "kinematic_log_cut_inside_its_header": (_truncate_kin_header, "PSM1_measured_js.bin", "shorter than"),
    "kinematic_log_records_corrupted": (_corrupt_kin_records, "PSM1_measured_js.bin", "stamps go backwards"),
    "kinematic_log_bad_magic": (_bad_magic, "ECM_measured_cp.bin", "bad magic"),
    "video_with_fewer_frames_than_its_timetable": (_halve_video, "left.mjpeg", "does not match the video"),
    "timetable_stamps_not_monotonic": (_swap_timetable_stamps, "right_timetable.json", "stamps go backwards"),
    "timetable_not_json": (_corrupt_timetable, "side1_timetable.json", "corrupt timetable"),
}


@pytest.mark.parametrize("case", sorted(REFUSED_RAW_LOGS))
def test_detached_match_refuses_a_damaged_raw_log_before_writing(tmp_path, case):
    damage, file_name, message = REFUSED_RAW_LOGS[case]
    raw = raw_log_factory.make_raw_log(tmp_path / "root")
    damage(raw)
    status, lines = run_detached_match(raw, tmp_path / "out")
    assert status == 2
    assert_one_line_error(status, lines, "detached_match", file_name, message)
    assert clips_under(tmp_path / "out") == [], "a refused raw log left a clip folder"


def test_detached_match_without_calibration_creates_nothing(tmp_path):
    raw = raw_log_factory.make_raw_log(tmp_path / "root")
    _remove_calibration(raw)
    status, lines = run_detached_match(raw, tmp_path / "out")
    assert_one_line_error(status, lines, "detached_match", "no left.yaml")
    assert clips_under(tmp_path / "out") == []


def test_undecodable_frame_is_an_error_and_the_clip_stays_unfinished(tmp_path):
    """Bytes zeroed inside one JPEG of a cleanly stopped log: found only when that frame is decoded."""
    raw = raw_log_factory.make_raw_log(tmp_path / "root")
    path = raw / "left.mjpeg"
    data = bytearray(path.read_bytes())
    middle = len(data) // 2
    data[middle:middle + 200] = bytes(200)
    path.write_bytes(bytes(data))
    status, lines = run_detached_match(raw, tmp_path / "out")
    assert_one_line_error(status, lines, "detached_match", "left.mjpeg", "not a decodable JPEG")
    for clip in clips_under(tmp_path / "out"):
        codes = {issue.code for issue in validate_clip(clip)}
        assert "E_IN_PROGRESS" in codes, f"{clip} holds part of a refused log but looks finished"


def test_partial_last_record_after_clean_stop_is_cut_with_a_warning(tmp_path):
    raw = raw_log_factory.make_raw_log(tmp_path / "root")
    path = raw / "kin" / "PSM1_measured_js.bin"
    full = rawlog.read_kin_log(path)
    path.write_bytes(path.read_bytes()[:-7])
    status, lines = run_detached_match(raw, tmp_path / "out")
    assert status == 0, "\n".join(lines)
    assert any("PSM1_measured_js.bin: a partial last record" in line for line in lines), "\n".join(lines)
    clip = clips_under(tmp_path / "out")[0]
    assert errors(validate_clip(clip)) == []
    report = json.loads((clip / "match_report.json").read_text())
    assert any("PSM1_measured_js.bin" in cut for cut in report["cut"])
    # Every frame's PSM1 joint stamps come from samples that really were in the log (the cut one excluded).
    stamps = set(full.stamps_ns[:-1].tolist())
    for path in sorted((clip / "time_syn").glob("*.json")):
        used = json.loads(path.read_text())["interpolation"]["PSM1"]["measured_js"]
        for key in ("before_stamp", "after_stamp"):
            if used.get(key) is not None:
                stamp = used[key]["sec"] * 10**9 + used[key]["nsec"]
                assert stamp in stamps, f"{path.name}: {key} {stamp} is no recorded sample"


def test_video_cut_short_by_a_crash_gives_only_the_frames_that_exist(tmp_path):
    raw = raw_log_factory.make_raw_log(tmp_path / "root", clean=False)
    table = rawlog.read_timetable(raw / "meta" / "left_timetable.json")
    path = raw / "left.mjpeg"
    keep_bytes = int(table.byte_offsets[12] + table.byte_sizes[12])  # frames 0..12 complete
    path.write_bytes(path.read_bytes()[:keep_bytes + 100])  # plus part of frame 13
    status, lines = run_detached_match(raw, tmp_path / "out")
    assert status == 0, "\n".join(lines)
    assert any("left.mjpeg: the last" in line and "were cut" in line for line in lines), "\n".join(lines)
    clip = clips_under(tmp_path / "out")[0]
    assert errors(validate_clip(clip)) == []
    last_kept_ns = int(table.stamps_ns[12])
    left_stamps = [json.loads(p.read_text())["image_left_stamp"] for p in (clip / "time_syn").glob("*.json")]
    assert left_stamps, "no frame was matched"
    assert max(s["sec"] * 10**9 + s["nsec"] for s in left_stamps) <= last_kept_ns


# --- the toolbox on damaged clips -------------------------------------------------------------------

def _remove_frame_everywhere(clip, index=2):
    for path in clip.rglob(f"{index}.*"):
        if path.parent.name != "camera_calibration":
            path.unlink()


def _stamp_goes_back(clip, index=2):
    path = clip / "time_syn" / f"{index}.json"
    time_syn = json.loads(path.read_text())
    time_syn["image_left_stamp"]["sec"] -= 5
    path.write_text(json.dumps(time_syn))


def _truncate_png(clip):
    path = clip / "image" / "left" / "1.png"
    path.write_bytes(path.read_bytes()[:100])


@pytest.fixture
def clip(tmp_path):
    return clip_factory.make_clip(tmp_path, frames=4)


def run_process(clip, *stages):
    return run_tool(REPO / "nodes" / "process.py", clip, "--stages", ",".join(stages), "--workers", "1", "--quiet")


def finished_stages(clip):
    return sorted(p.parent.name for p in (clip / "preprocess").glob("*/.complete.json"))


def test_validator_flags_non_contiguous_indices_and_stamps_going_back(clip):
    _remove_frame_everywhere(clip)
    _stamp_goes_back(clip, 3)
    codes = {issue.code for issue in errors(validate_clip(clip))}
    assert {"E_INDEX_GAP", "E_STAMP_ORDER"} <= codes


def test_process_refuses_missing_calibration_in_one_line(clip):
    (clip / "camera_calibration" / "left.yaml").unlink()
    status, lines = run_process(clip, "rectify")
    assert_one_line_error(status, lines, "process", "camera_calibration/left.yaml")
    assert finished_stages(clip) == []


def test_process_refuses_a_frame_missing_from_one_folder(clip):
    (clip / "image" / "right" / "2.png").unlink()
    status, lines = run_process(clip, "rectify")
    assert_one_line_error(status, lines, "process", "image/right/2.png", "missing")
    assert finished_stages(clip) == []


# The YAML parser's own message spans several lines (problem, context, a caret): it must be one.
def test_process_refuses_a_malformed_config_file(clip, tmp_path):
    config = tmp_path / "bad.yaml"
    config.write_text("rectify:\n  alpha: [0.5\n")
    status, lines = run_tool(REPO / "nodes" / "process.py", clip, "--config", config, "--quiet")
    assert_one_line_error(status, lines, "process", "bad.yaml")
    assert not (clip / "preprocess").exists()


def test_process_refuses_a_malformed_calibration_file_in_one_line(clip):
    (clip / "camera_calibration" / "right.yaml").write_text("image_width: [unclosed\n")
    status, lines = run_process(clip, "rectify")
    assert_one_line_error(status, lines, "process", "right.yaml")
    assert finished_stages(clip) == []


def test_validator_flags_a_malformed_calibration_file(clip):
    (clip / "camera_calibration" / "right.yaml").write_text("image_width: [unclosed\n")
    assert "E_CALIBRATION" in {issue.code for issue in errors(validate_clip(clip))}


def test_validator_flags_a_truncated_png(clip):
    _truncate_png(clip)
    assert "E_IMAGE_FORMAT" in {issue.code for issue in errors(validate_clip(clip))}


def test_process_refuses_a_truncated_png_naming_it(clip):
    _truncate_png(clip)
    status, lines = run_process(clip, "quality")
    lines = [line for line in lines if not line.startswith("libpng error")]  # libpng's own stderr line
    assert_one_line_error(status, lines, "process", "image/left/1.png")
    assert finished_stages(clip) == []


def test_dataset_refuses_a_corrupt_kinematic_file(clip, capsys):
    (clip / "kinematic" / "PSM1" / "1.json").write_text('{"cut')
    status = dataset.main([str(clip), "--export", str(clip.parent / "x.csv")])
    err = capsys.readouterr().err
    assert status == 1
    assert err.startswith("dataset: error:") and "kinematic/PSM1/1.json" in err and err.count("\n") == 1
    assert not (clip.parent / "x.csv").exists()


# A clip the validator rejects (frame 2 missing everywhere, or stamps going back) must not be
# processed, reported or loaded as if it were whole: each tool has to say what it found.


# damage -> what the one warning line says
REJECTED_CLIPS = {"index_gap": (_remove_frame_everywhere, "frame indices are not contiguous from 0 (3 frames, "
                                                          "missing [2])"),
                  "stamp_back": (_stamp_goes_back, "left image stamps go backwards or repeat at frame 2")}


def _warning_lines(text, tool, clip):
    return [line for line in text.splitlines() if line.startswith(f"{tool}: warning: {clip}: ")]


@pytest.mark.parametrize("case", sorted(REJECTED_CLIPS))
def test_sync_report_warns_about_a_clip_the_validator_rejects(clip, capsys, case):
    damage, message = REJECTED_CLIPS[case]
    damage(clip)
    status = sync_report.main([str(clip), "--no-plots", "--no-ground-truth"])
    warnings = _warning_lines(capsys.readouterr().err, "sync_report", clip)
    assert status == 0 and len(warnings) == 1 and message in warnings[0], warnings


@pytest.mark.parametrize("case", sorted(REJECTED_CLIPS))
def test_dataset_warns_about_a_clip_the_validator_rejects(clip, capsys, case):
    damage, message = REJECTED_CLIPS[case]
    damage(clip)
    status = dataset.main([str(clip)])
    warnings = _warning_lines(capsys.readouterr().err, "dataset", clip)
    assert status == 0 and len(warnings) == 1 and message in warnings[0], warnings


def test_process_warns_about_an_index_gap(clip):
    _remove_frame_everywhere(clip)
    status, lines = run_process(clip, "quality")
    warnings = [line for line in lines if line.startswith(f"process: warning: {clip}: ")]
    assert len(warnings) == 1 and REJECTED_CLIPS["index_gap"][1] in warnings[0], lines


def test_sync_report_latency_reveals_a_stamp_jump(clip):
    """Stamps going back by 5 s are not hidden: the per-topic maximum shows the offset (about 5000 ms)."""
    _stamp_goes_back(clip)
    report, _, _ = sync_report.build_report(str(clip), None, plots=False, ground_truth=False)
    worst_ms = report["variants"]["online"]["latency"]["all_topics"]["max_ms"]
    assert 4000.0 < worst_ms < 6000.0
