"""surgsync.detached_match on synthetic raw logs: clip layout, exact interpolation, held contact,
resume, crash cuts and the clear errors."""
import json
import math
import os
import pathlib
import subprocess
import sys

import cv2
import numpy as np
import pytest

import raw_log_factory as factory
from surgsync import detached_match
from surgsync.rawlog import reader as rawlog
from surgsync.clip import RawClip, errors, validate_clip
from surgsync.detached_match import MatchError, MatchOptions, run_match
from surgsync.latency.summary import SUMMARY_KEYS
from surgsync.rawlog.reader import RawLogError


def _run(raw, root, **kwargs):
    options = MatchOptions(workers=1, **kwargs)
    lines = []
    return run_match(raw, root, options, log=lines.append), lines


def _json(path):
    return json.loads(path.read_text())


def test_clip_is_valid_offline_variant(tmp_path):
    raw = factory.make_raw_log(tmp_path)
    result, _ = _run(raw, tmp_path)
    assert result.clip_dir == tmp_path / "offline_data" / "0"
    assert errors(validate_clip(result.clip_dir)) == []
    assert (result.clip_dir / "image" / "side1" / "0.png").is_file()
    assert not (result.clip_dir / "image" / "side").exists()
    assert len(RawClip(result.clip_dir)) == result.frames
    meta = _json(result.clip_dir / "meta_data.json")
    assert meta["user_id"] == "7" and meta["case_type"] == "Digital Simulation"
    assert meta["recorder"] == "surgsync raw_logger + surgsync detached_match"


def test_each_frame_holds_the_image_its_stamp_names(tmp_path):
    raw = factory.make_raw_log(tmp_path)
    result, _ = _run(raw, tmp_path)
    left_stamps = factory.camera_stamps(30.0, 1.0, 0)
    right_stamps = factory.camera_stamps(30.0, 1.0, 2_000_000)
    for index in range(result.frames):
        time_syn = _json(result.clip_dir / "time_syn" / f"{index}.json")
        for folder, key, stamps in (("left", "image_left_stamp", left_stamps),
                                    ("right", "image_right_stamp", right_stamps)):
            stamp = time_syn[key]["sec"] * 10**9 + time_syn[key]["nsec"]
            number = int(np.nonzero(stamps == stamp)[0][0])
            image = cv2.imread(str(result.clip_dir / "image" / folder / f"{index}.png"))
            assert abs(float(image.mean()) - factory.grey_level(number)) < 2.0


def test_lossless_ffv1_log_gives_bit_exact_pngs(tmp_path):
    raw = factory.make_raw_log(tmp_path, codec="ffv1")
    result, _ = _run(raw, tmp_path)
    assert errors(validate_clip(result.clip_dir)) == []
    left_stamps = factory.camera_stamps(30.0, 1.0, 0)
    for index in range(result.frames):
        time_syn = _json(result.clip_dir / "time_syn" / f"{index}.json")
        number = int(np.nonzero(left_stamps == time_syn["image_left_stamp"]["sec"] * 10**9
                                + time_syn["image_left_stamp"]["nsec"])[0][0])
        image = cv2.imread(str(result.clip_dir / "image" / "left" / f"{index}.png"))
        np.testing.assert_array_equal(image, factory.frame_image(number))


def test_ffv1_video_shorter_than_its_timetable_is_cut_after_a_crash(tmp_path):
    raw = factory.make_raw_log(tmp_path, codec="ffv1", clean=False)
    table = raw / "meta" / "right_timetable.json"
    lines = table.read_text().splitlines()
    extra = json.loads(lines[-1])
    extra.update(frame=len(lines), timestamp_ns=extra["timestamp_ns"] + 33_333_333)
    table.write_text("\n".join(lines + [json.dumps(extra)]) + "\n")  # listed, never muxed
    result, _ = _run(raw, tmp_path)
    assert any("right.mkv: the last 1 frame(s) listed in the timetable were not in the video" in line
               for line in result.report["cut"])


def test_interpolated_kinematics_are_exact_for_linear_motion(tmp_path):
    raw = factory.make_raw_log(tmp_path)
    result, _ = _run(raw, tmp_path)
    for index in (0, result.frames // 2, result.frames - 1):
        time_syn = _json(result.clip_dir / "time_syn" / f"{index}.json")
        t_ns = time_syn["image_left_stamp"]["sec"] * 10**9 + time_syn["image_left_stamp"]["nsec"]
        psm2 = _json(result.clip_dir / "kinematic" / "PSM2" / f"{index}.json")[0]
        joints = psm2["arm"]["measured_data"]["measured_js"]["position"]
        np.testing.assert_allclose(joints, [factory.joint_value("PSM2", j, t_ns) for j in range(6)], atol=1e-12)
        cp = psm2["arm"]["measured_data"]["measured_cp"]
        np.testing.assert_allclose(cp["position"], factory.position_value(t_ns), atol=1e-12)
        np.testing.assert_allclose(cp["orientation"], factory.orientation_value(t_ns), atol=1e-12)
        assert cp["velocity"] == [0.002, 0.001, -0.003, 0.0, 0.0, factory.ANGULAR_RATE_RAD_S]
        assert psm2["jaw"]["measured_data"]["position"] == pytest.approx([factory.joint_value("PSM2", 0, t_ns)])
        assert psm2["measured_frequency"] == pytest.approx(1000.0)
        interpolation = time_syn["interpolation"]["PSM2"]["measured_js"]
        before = interpolation["before_stamp"]["sec"] * 10**9 + interpolation["before_stamp"]["nsec"]
        after = interpolation["after_stamp"]["sec"] * 10**9 + interpolation["after_stamp"]["nsec"]
        assert before <= t_ns <= after and after - before <= 1_000_000
        assert abs(interpolation["residual_ns"]) <= 500_000


def test_nearest_sample_without_interpolation(tmp_path):
    raw = factory.make_raw_log(tmp_path)
    result, _ = _run(raw, tmp_path, interpolate="none", k=3)
    time_syn = _json(result.clip_dir / "time_syn" / "3.json")
    t_ns = time_syn["image_left_stamp"]["sec"] * 10**9 + time_syn["image_left_stamp"]["nsec"]
    stamp = time_syn["Kinematics_set_1"]["ECM"]["measured_data"]["measured_js_stamp"]
    stamp_ns = stamp["sec"] * 10**9 + stamp["nsec"]
    ecm = _json(result.clip_dir / "kinematic" / "ECM" / "3.json")[0]
    assert ecm["arm"]["measured_data"]["measured_js"]["position"] == pytest.approx(
        [factory.joint_value("ECM", j, stamp_ns) for j in range(4)], abs=0)
    assert abs(stamp_ns - t_ns) <= 500_000
    assert "interpolation" not in time_syn
    assert len(time_syn["k_closest_stamps"]["ECM"]["measured_js"]) == 3
    latency = result.report["latency_ms"]["per_topic"]["ECM/measured_js"]
    assert latency["count"] == 3 * result.frames and latency["max_ms"] <= 1.5
    assert tuple(latency) == SUMMARY_KEYS  # the one latency summary of every report
    assert "left" not in result.report["latency_ms"]["per_topic"]
    assert "PSM1/contact" not in result.report["latency_ms"]["per_topic"]
    assert result.report["latency_ms"]["all_topics"]["count"] > latency["count"]


def test_contact_is_held_between_events(tmp_path):
    raw = factory.make_raw_log(tmp_path)
    result, _ = _run(raw, tmp_path)
    for index in range(result.frames):
        time_syn = _json(result.clip_dir / "time_syn" / f"{index}.json")
        t_s = (time_syn["image_left_stamp"]["sec"] * 10**9 + time_syn["image_left_stamp"]["nsec"]
               - factory.T0_NS) / 1e9
        contact = _json(result.clip_dir / "annotation" / "contact_detection" / f"{index}.json")
        assert contact == {"PSM1": int(0.3 <= t_s < 0.6), "PSM2": 0}
    assert result.report["contact_sensors"] == ["PSM1"]


def test_default_fps_is_the_left_rate_and_lower_fps_subsamples(tmp_path):
    raw = factory.make_raw_log(tmp_path)
    result, _ = _run(raw, tmp_path)
    assert result.report["fps"] == pytest.approx(30.0, rel=1e-6)
    # Window = the side camera (15 Hz: 5 ms .. 938 ms): left frames 1..28 (33 ms .. 933 ms).
    assert result.frames == 28
    slower, _ = _run(raw, tmp_path / "slow", fps=10.0)
    assert 9 <= slower.frames <= 10


def test_rerun_resumes_an_unfinished_clip(tmp_path):
    raw = factory.make_raw_log(tmp_path)
    result, _ = _run(raw, tmp_path)
    clip = result.clip_dir
    # Simulate a run stopped half-way: frames 10.. never completed, the clip still in progress.
    for index in range(10, result.frames):
        (clip / "time_syn" / f"{index}.json").unlink()
    (clip / ".recording_in_progress").write_text("")
    again, lines = _run(raw, tmp_path)
    assert again.clip_dir == clip
    assert again.resumed_frames == 10
    assert any("resuming" in line for line in lines)
    assert errors(validate_clip(clip)) == []
    with pytest.raises(MatchError, match="already matched with these options"):
        _run(raw, tmp_path)


def test_crash_cuts_are_reported(tmp_path):
    raw = factory.make_raw_log(tmp_path, clean=False)
    left = raw / "left.mjpeg"
    data = left.read_bytes()
    left.write_bytes(data[:-50])  # the last frame was being written when the logger died
    kin = raw / "kin" / "PSM1_measured_js.bin"
    kin.write_bytes(kin.read_bytes()[:-7])
    result, lines = _run(raw, tmp_path)
    cut = result.report["cut"]
    assert any("did not stop cleanly" in line for line in cut)
    assert any("left.mjpeg: the last 1 frame(s) were unfinished" in line for line in cut)
    assert any("PSM1_measured_js.bin: a partial last record" in line for line in cut)
    assert all(any(line.endswith(c) for line in lines) for c in cut)
    assert errors(validate_clip(result.clip_dir)) == []


def test_zero_stamped_samples_are_ignored_with_a_note(tmp_path):
    raw = factory.make_raw_log(tmp_path)
    path = raw / "kin" / "ECM_measured_cp.bin"
    log = rawlog.read_kin_log(path)
    stamps = log.stamps_ns.copy()
    stamps[[100, 500]] = 0  # what the dVRK publishes for invalid data
    path.write_bytes(rawlog.encode_kin_log(log.topic, log.message_type, log.group_counts, stamps,
                                           np.asarray(log.receive_ns), np.asarray(log.values)))
    result, _ = _run(raw, tmp_path)
    assert "ECM_measured_cp.bin: 2 sample(s) stamped 0 (invalid dVRK data) were ignored" in result.report["cut"]
    assert errors(validate_clip(result.clip_dir)) == []


def _rewrite_stamps(path, change):
    log = rawlog.read_kin_log(path)
    stamps = log.stamps_ns.copy()
    change(stamps)
    path.write_bytes(rawlog.encode_kin_log(log.topic, log.message_type, log.group_counts, stamps,
                                           np.asarray(log.receive_ns), np.asarray(log.values)))
    return log


def test_out_of_order_duplicated_and_jumped_samples_are_ignored_with_a_note(tmp_path):
    raw = factory.make_raw_log(tmp_path)
    path = raw / "kin" / "ECM_measured_cp.bin"

    def damage(stamps):
        stamps[200], stamps[201] = stamps[201], stamps[200]  # a pair out of order: 200 is dropped
        stamps[300] = stamps[299]  # a duplicate
        stamps[400] += 1_500_000_000  # a clock jump: far ahead of its arrival
    original = _rewrite_stamps(path, damage)
    result, _ = _run(raw, tmp_path)
    assert ("ECM_measured_cp.bin: 3 sample(s) ignored: 1 stamped more than 500 ms ahead of their arrival "
            "(clock jump), 2 not after the previous sample (duplicated or out of order)") in result.report["cut"]
    assert errors(validate_clip(result.clip_dir)) == []
    clip = RawClip(result.clip_dir)
    used = {clip.time_syn(i)["kinematics"]["ECM"]["measured_cp"] for i in clip.indices}
    bad = {int(original.stamps_ns[400]) + 1_500_000_000}
    assert not used & bad


def test_one_sample_stamped_400_ms_ahead_costs_no_other_sample(tmp_path):
    """Under the clock-jump limit, but out of line with the samples around it: dropped alone (it must
    not become the stamp that the 400 real samples after it have to exceed)."""
    raw = factory.make_raw_log(tmp_path)
    path = raw / "kin" / "ECM_measured_cp.bin"
    original = _rewrite_stamps(path, lambda stamps: stamps.__setitem__(400, stamps[400] + 400_000_000))
    result, _ = _run(raw, tmp_path)
    assert errors(validate_clip(result.clip_dir)) == []
    assert "ECM/measured_cp" not in result.report["frames_without_stream"], result.report["frames_without_stream"]
    clip = RawClip(result.clip_dir)
    used = {clip.time_syn(i)["kinematics"]["ECM"]["measured_cp"] for i in clip.indices}
    assert int(original.stamps_ns[400]) + 400_000_000 not in used


def test_a_log_mostly_out_of_order_is_refused(tmp_path):
    raw = factory.make_raw_log(tmp_path)
    path = raw / "kin" / "ECM_measured_cp.bin"
    _rewrite_stamps(path, lambda stamps: stamps.__setitem__(slice(None), stamps[::-1].copy()))
    with pytest.raises(RawLogError, match="ECM_measured_cp.bin: stamps go backwards at entry 1 .*samples out of order"):
        _run(raw, tmp_path)


def _delay_timetable(raw, stem, from_frame, delay_ns):
    """Stamps of the frames from ``from_frame`` on moved later: a gap in that camera's stream."""
    path = raw / "meta" / f"{stem}_timetable.json"
    table = _json(path)
    for entry in table[from_frame:]:
        entry["timestamp_ns"] += delay_ns
    path.write_text(json.dumps(table))
    return [entry["timestamp_ns"] for entry in table]


def test_a_left_frame_without_a_side_frame_within_tolerance_is_skipped_and_counted(tmp_path):
    raw = factory.make_raw_log(tmp_path)
    _delay_timetable(raw, "side1", 5, 400_000_000)  # 15 Hz: 0.4 s without a frame
    result, lines = _run(raw, tmp_path)
    tolerance_ns = 1e9 / 15 / 2 + 5e6
    assert result.report["image_tolerance_ms"]["side"] == pytest.approx(tolerance_ns / 1e6, abs=0.01)
    clip = RawClip(result.clip_dir)
    for index in clip.indices:
        images = clip.time_syn(index)["images"]
        assert abs(images["side"] - images["left"]) <= tolerance_ns, f"frame {index}"
    skipped = result.report["skipped_without_camera_frame"]["side"]
    assert skipped >= 8
    assert any(line.startswith(f"warning: {skipped} left frame(s) skipped: no side frame") for line in lines)
    assert len(clip) == result.report["grid_points"] - skipped - result.report["skipped_duplicate_left_frames"]
    assert errors(validate_clip(result.clip_dir)) == []


def test_a_left_frame_without_a_right_frame_is_skipped_and_counted(tmp_path):
    raw = factory.make_raw_log(tmp_path)
    _delay_timetable(raw, "right", 10, 200_000_000)  # 30 Hz: about 5 left frames have no right one
    result, _ = _run(raw, tmp_path)
    skipped = result.report["skipped_without_camera_frame"]["right"]
    assert 4 <= skipped <= 7
    clip = RawClip(result.clip_dir)
    tolerance_ns = result.report["image_tolerance_ms"]["right"] * 1e6
    for index in clip.indices:
        images = clip.time_syn(index)["images"]
        assert abs(images["right"] - images["left"]) <= tolerance_ns, f"frame {index}"
    assert errors(validate_clip(result.clip_dir)) == []


def test_kinematics_are_not_interpolated_across_a_pause(tmp_path):
    raw = factory.make_raw_log(tmp_path)
    path = raw / "kin" / "ECM_measured_cp.bin"
    log = _rewrite_stamps(path, lambda stamps: stamps.__setitem__(slice(500, None), stamps[500:] + 300_000_000))
    paused = (int(log.stamps_ns[499]), int(log.stamps_ns[500]) + 300_000_000)
    result, lines = _run(raw, tmp_path, kinematic_max_gap_ms=20.0)
    clip = RawClip(result.clip_dir)
    inside = 0
    for index in clip.indices:
        time_syn = clip.time_syn(index)
        left = time_syn["images"]["left"]
        used = time_syn["raw"]["interpolation"].get("ECM", {}).get("measured_cp")
        if paused[0] < left < paused[1]:
            inside += 1
            assert used is None and "measured_cp" not in time_syn["kinematics"].get("ECM", {}), f"frame {index}"
        else:
            assert used is not None, f"frame {index}"
    assert inside >= 7 and result.report["frames_without_stream"]["ECM/measured_cp"] == inside
    assert f"warning: ECM/measured_cp absent from {inside} frame(s): no samples around the frame's stamp at " \
        "most 20 ms apart (a pause or the stream's ends)" in lines
    assert errors(validate_clip(result.clip_dir)) == []


@pytest.mark.parametrize("option", ["image_tolerance_ms", "kinematic_max_gap_ms"])
def test_stream_limits_must_be_positive(tmp_path, option):
    raw = factory.make_raw_log(tmp_path)
    with pytest.raises(MatchError, match=option.replace("_", "-")):
        _run(raw, tmp_path, **{option: 0.0})


def test_mismatched_timetable_after_clean_stop_is_an_error(tmp_path):
    raw = factory.make_raw_log(tmp_path)
    (raw / "right.mjpeg").write_bytes((raw / "right.mjpeg").read_bytes() + b"\xff\xd8junk")
    with pytest.raises(RawLogError, match="does not match the video's frame count"):
        _run(raw, tmp_path)


def test_non_monotonic_stamps_are_an_error(tmp_path):
    raw = factory.make_raw_log(tmp_path)
    table_path = raw / "meta" / "left_timetable.json"
    table = _json(table_path)
    table[5]["timestamp_ns"], table[6]["timestamp_ns"] = table[6]["timestamp_ns"], table[5]["timestamp_ns"]
    table_path.write_text(json.dumps(table))
    with pytest.raises(RawLogError, match="stamps go backwards at entry 6"):
        _run(raw, tmp_path)


def test_streams_that_never_overlap_are_an_error(tmp_path):
    raw = factory.make_raw_log(tmp_path)
    table_path = raw / "meta" / "side1_timetable.json"
    table = _json(table_path)
    for entry in table:
        entry["timestamp_ns"] += 5 * 10**9
    table_path.write_text(json.dumps(table))
    with pytest.raises(MatchError, match="never overlap"):
        _run(raw, tmp_path)


def test_missing_manifest_and_missing_video_are_clear(tmp_path):
    raw = factory.make_raw_log(tmp_path)
    (raw / "right.mjpeg").unlink()
    with pytest.raises(RawLogError, match="right.mjpeg is missing"):
        _run(raw, tmp_path)
    (raw / "meta" / "streams.json").unlink()
    with pytest.raises(RawLogError, match="not a raw_logger folder"):
        _run(raw, tmp_path)


def test_bad_options_are_refused():
    for options, message in ((MatchOptions(k=0), "--k"), (MatchOptions(fps=-1.0), "--fps"),
                             (MatchOptions(interpolate="cubic"), "--interpolate")):
        with pytest.raises(MatchError, match=message):
            options.check()


def test_topic_fields_leave_out_missing_groups():
    values = np.array([1.0, 2.0, np.nan, np.nan])
    fields = detached_match.topic_fields(rawlog.KinMessageType.JOINT_STATE, (2, 2, 0), values)
    assert fields == {"position": [1.0, 2.0]}
    assert not math.isnan(sum(fields["position"]))


def _cli(*args):
    script = pathlib.Path(__file__).resolve().parents[2] / "nodes" / "detached_match.py"
    env = dict(os.environ, PYTHONPATH=str(script.parents[1] / "src"))
    return subprocess.run([sys.executable, str(script), *map(str, args), "--no-progress", "--workers", "1"],
                          capture_output=True, text=True, timeout=120, env=env)


def test_cli_errors_are_one_line_without_traceback(tmp_path):
    result = _cli(tmp_path / "nowhere")
    assert result.returncode == 2
    assert result.stderr.strip().splitlines() == [f"detached_match: error: {tmp_path / 'nowhere'}: no such raw "
                                                  "log folder"]
    raw = factory.make_raw_log(tmp_path)
    (raw / "kin" / "PSM1_measured_js.bin").write_bytes(b"garbage" * 10)
    result = _cli(raw, "--out", tmp_path)
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert "PSM1_measured_js.bin: bad magic" in result.stderr


def test_cli_matches_and_prints_the_summary(tmp_path):
    raw = factory.make_raw_log(tmp_path, clean=False)
    result = _cli(raw, "--out", tmp_path, "--fps", "10")
    assert result.returncode == 0, result.stderr
    assert "detached_match: note: the logger did not stop cleanly" in result.stderr
    assert "frames at 10.000 Hz" in result.stdout and "latency |stamp - reference|" in result.stdout


def _lose_right_frames(raw, keep):
    """The right camera's video and timetable rewritten with only the frames in ``keep`` (a boolean
    mask over its 30 Hz stamps): frames lost upstream."""
    stamps = factory.camera_stamps(30.0, 3.0, 2_000_000)
    factory.write_video(raw, "right", stamps[keep])
    return stamps[keep]


def _assert_no_stale_right_partner(result, period_ns):
    clip = RawClip(result.clip_dir)
    assert len(clip) > 0
    for index in clip.indices:
        images = clip.time_syn(index)["images"]
        assert abs(images["right"] - images["left"]) <= period_ns / 2, f"frame {index}"
    assert errors(validate_clip(result.clip_dir)) == []


def test_right_camera_that_lost_90_percent_of_its_frames_gives_no_stale_pair(tmp_path):
    """The tolerance comes from the camera's nominal rate (its shortest common frame interval), not
    from the median interval of a log that lost frames (which would allow partners 150 ms away)."""
    raw = factory.make_raw_log(tmp_path, duration_s=3.0)
    keep = np.random.default_rng(7).random(90) < 0.1
    kept = _lose_right_frames(raw, keep)
    assert np.any(np.diff(kept) < 40_000_000), "the seed must leave one pair of consecutive frames"
    assert np.median(np.diff(kept)) > 200_000_000  # the median period is many frames long
    result, _ = _run(raw, tmp_path)
    period_ns = 1e9 / 30
    assert result.report["image_tolerance_ms"]["right"] == pytest.approx(period_ns / 2e6 + 5, abs=0.1)
    _assert_no_stale_right_partner(result, period_ns)
    skipped = result.report["skipped_without_camera_frame"]["right"]
    assert skipped >= 0.8 * (skipped + len(RawClip(result.clip_dir)))  # only frames with a partner


def test_camera_rate_option_sets_the_nominal_period(tmp_path):
    """Every tenth frame kept: the log alone cannot show the rate, --camera-rate-hz gives it."""
    raw = factory.make_raw_log(tmp_path, duration_s=3.0)
    _lose_right_frames(raw, np.arange(90) % 10 == 0)
    result, _ = _run(raw, tmp_path, camera_rates_hz=(("right", 30.0),))
    _assert_no_stale_right_partner(result, 1e9 / 30)
    with pytest.raises(MatchError, match="camera-rate-hz"):
        _run(raw, tmp_path / "bad", camera_rates_hz=(("right", 0.0),))


def _set_manifest_latency(raw, latencies_ms):
    path = raw / "meta" / "streams.json"
    manifest = _json(path)
    for entry in manifest["streams"]:
        if entry["id"] in latencies_ms:
            entry["latency_ms"] = latencies_ms[entry["id"]]
            entry["latency_source"] = "config"
    path.write_text(json.dumps(manifest))


def test_camera_latency_from_the_raw_log_is_removed_and_the_header_stamps_kept(tmp_path):
    """Clip image stamps are capture times (header - latency); kinematics are matched to them."""
    raw = factory.make_raw_log(tmp_path, side=False)
    _set_manifest_latency(raw, {"left": 30.0, "right": 30.0})
    result, lines = _run(raw, tmp_path)
    assert result.report["camera_latency_ms"]["left"] == {"latency_ms": 30.0, "source": "config"}
    assert not any("uncalibrated" in line for line in lines)
    clip = RawClip(result.clip_dir)
    header_left = set(_json(raw / "meta" / "left_timetable.json")[i]["timestamp_ns"] for i in range(30))
    for index in clip.indices:
        time_syn = clip.time_syn(index)
        left = time_syn["images"]["left"]
        header = time_syn["raw"]["image_header_stamps"]["left"]
        assert header["sec"] * 1_000_000_000 + header["nsec"] == left + 30_000_000
        assert left + 30_000_000 in header_left
        assert time_syn["raw"]["camera_latency_ms"] == {"left": 30.0, "right": 30.0}
        # kinematics interpolated at the capture time: exact for the factory's linear motion
        values = clip.kinematics("PSM1", index)["arm"]["measured_data"]["measured_js"]["position"]
        assert values[0] == pytest.approx(factory.joint_value("PSM1", 0, left), abs=1e-9)
    assert errors(validate_clip(result.clip_dir)) == []


def test_latency_option_overrides_and_uncalibrated_cameras_are_noted(tmp_path):
    raw = factory.make_raw_log(tmp_path, side=False)
    result, lines = _run(raw, tmp_path, latency_ms=(("left", 12.5),))
    assert result.report["camera_latency_ms"]["left"] == {"latency_ms": 12.5, "source": "--latency-ms"}
    assert result.report["camera_latency_ms"]["right"]["source"] == "uncalibrated"
    assert any(line.startswith("note: camera latency uncalibrated for right") for line in lines)
    with pytest.raises(RawLogError, match="side"):
        _run(raw, tmp_path / "other", latency_ms=(("side", 5.0),))
    with pytest.raises(MatchError, match="latency-ms"):
        _run(raw, tmp_path / "nan", latency_ms=(("left", float("nan")),))
