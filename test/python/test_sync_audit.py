"""sync_audit.py on simulator-like clips of known camera latency (sync_clip_factory).

The grid here is reduced to fit a one-core test budget: five seeds, one clip each, whose three
cameras carry three different latencies of 0, 20, 45, 100, 500 ms (rotated over the seeds, so that
every latency is met by every camera once); every (camera, latency) case must be recovered within
2 ms. bench/sync_audit_bench.py runs the full grid (every latency x 5 seeds, medians).

Ground truth of a corrected copy: sync_clip_factory.equivalent_time_errors_ms (the time code of each
left image is the frame's true capture time; the kinematics' tip position against the simulator's,
as the time shift that best explains the difference).
"""
import json
import math

import numpy as np
import pytest

import sync_clip_factory as factory
from surgsync.audit import audit_clip, cli, retime
from surgsync.audit.estimate import block_bootstrap_weights
from surgsync.clip import RawClip, validate_clip

LATENCIES_MS = (0.0, 20.0, 45.0, 100.0, 500.0)
SEEDS = (0, 1, 2, 3, 4)
TOLERANCE_MS = 2.0
CAMERAS = ("left", "right", "side")
CORRECTED_SEED = 2  # left latency 45 ms


def latencies(seed):
    return {camera: LATENCIES_MS[(seed + k) % len(LATENCIES_MS)] for k, camera in enumerate(CAMERAS)}


@pytest.fixture(scope="module")
def grid(tmp_path_factory):
    """seed -> (clip spec, the --json summary), each clip audited through the command line; the
    45 ms clip also with --correct."""
    root = tmp_path_factory.mktemp("sync_grid")
    audited = {}
    for seed in SEEDS:
        spec = factory.make_sync_clip(root, latencies(seed), seed=seed)
        summary = root / f"audit_{seed}.json"
        argv = [str(spec.path), "--json", str(summary)] + ([] if seed == 0 else ["--no-plot"])
        if seed == CORRECTED_SEED:
            argv += ["--correct", str(root / "corrected")]
        assert cli.main(argv) == 0
        audited[seed] = (spec, json.loads(summary.read_text()))
    return root, audited


def test_every_camera_recovers_every_latency_within_2_ms(grid):
    _, audited = grid
    errors = {}
    for seed, (spec, summary) in audited.items():
        for camera in CAMERAS:
            result = summary[camera]
            truth_ms = spec.latency_ns[camera] / 1e6
            assert result["identifiable"], (seed, camera, result)
            lo, hi = result["ci_ms"]
            assert lo <= result["lag_ms"] <= hi and hi - lo < 10.0, (seed, camera, result)
            errors.setdefault(truth_ms, []).append(result["lag_ms"] - truth_ms)
            assert abs(result["lag_ms"] - truth_ms) <= TOLERANCE_MS, (seed, camera, truth_ms, result)
    for truth_ms, values in errors.items():  # each latency met by all three cameras
        assert len(values) == 3 and abs(float(np.median(values))) <= TOLERANCE_MS


def test_side_and_right_relative_to_left_are_the_latency_differences(grid):
    _, audited = grid
    for seed, (spec, summary) in audited.items():
        for camera in ("right", "side"):
            truth_ms = (spec.latency_ns[camera] - spec.latency_ns["left"]) / 1e6
            result = summary[f"{camera}-left"]
            assert result["identifiable"] and abs(result["lag_ms"] - truth_ms) <= TOLERANCE_MS, (seed, result)


def test_report_is_written_into_the_clip_with_a_plot(grid):
    _, audited = grid
    spec, summary = audited[0]
    folder = spec.path / "preprocess" / "sync_audit"
    document = json.loads((folder / "sync_audit.json").read_text())
    assert {name: {k: v for k, v in entry.items() if k in ("lag_ms", "ci_ms", "identifiable", "reason")}
            for name, entry in document["cameras"].items()} == summary
    assert document["plot"] == "sync_audit.png" and document["arms"] == ["PSM1", "PSM2"]
    assert (folder / "sync_audit.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "left" in (folder / "sync_audit.txt").read_text()
    assert validate_clip(spec.path) == []  # the report sits in preprocess/: the clip is still valid


def test_corrected_copy_is_valid_and_its_kinematics_meet_the_true_capture_time(grid):
    root, audited = grid
    spec, summary = audited[CORRECTED_SEED]
    copy_path = root / "corrected" / "online_sync" / "0"
    assert validate_clip(copy_path) == []
    before = factory.equivalent_time_errors_ms(spec.path, CORRECTED_SEED)
    after = factory.equivalent_time_errors_ms(copy_path, CORRECTED_SEED)
    assert abs(before.mean() - 45.0) < 1.0          # the metric sees the uncorrected latency ...
    assert np.abs(after).mean() <= 1.0, np.abs(after).mean()  # ... and the copy within 1 ms
    source, copy = RawClip(spec.path), RawClip(copy_path)
    mapping = json.loads((copy_path / retime.RETIME_FILE).read_text())
    assert mapping["dropped_source_frames"] == [0, 1]  # 45 ms before frame 1's capture: no kinematics
    assert len(copy.indices) == len(source.indices) - 2
    for new_index in (0, 100, len(copy.indices) - 1):
        old_index = mapping["source_frame_of"][new_index]
        for camera in CAMERAS:
            assert copy.image_path(camera, new_index).read_bytes() == source.image_path(camera, old_index).read_bytes()
        stamps, original = copy.time_syn(new_index), source.time_syn(old_index)
        kept = stamps["raw"][retime.ORIGINAL_KEY]
        assert kept["source_frame"] == old_index
        assert kept["original"]["image_left_stamp"] == original["raw"]["image_left_stamp"]
        assert kept["original"]["Kinematics_set_1"] == original["raw"]["Kinematics_set_1"]
        for camera in CAMERAS:
            lag_ns = round(summary[camera]["lag_ms"] * 1e6)
            assert stamps["images"][camera] == original["images"][camera] - lag_ns
        assert set(stamps["kinematics"]["PSM1"].values()) == {stamps["images"]["left"]}
    assert retime.ORIGINAL_KEY not in source.time_syn(0)["raw"]  # the original is never edited


def test_corrected_copy_audits_to_no_lag(grid):
    root, _ = grid
    result = audit_clip(root / "corrected" / "online_sync" / "0")
    for camera in CAMERAS:
        assert result.cameras[camera].identifiable and abs(result.cameras[camera].lag_ms) <= TOLERANCE_MS


@pytest.fixture(scope="module")
def still_clip(tmp_path_factory):
    return factory.make_sync_clip(tmp_path_factory.mktemp("still"), 45.0, seed=1, still=True)


def test_a_tool_held_still_is_not_identifiable_and_gets_no_number(still_clip, tmp_path, capsys):
    summary = tmp_path / "still.json"
    assert cli.main([str(still_clip.path), "--json", str(summary), "--no-plot"]) == 0
    result = json.loads(summary.read_text())
    for camera in CAMERAS + ("right-left", "side-left"):
        assert result[camera]["identifiable"] is False and result[camera]["lag_ms"] is None
        assert result[camera]["ci_ms"] is None and result[camera]["reason"]
    assert "too little tool motion" in result["left"]["reason"]
    assert "no: too little tool motion" in capsys.readouterr().out


def test_correct_refuses_a_clip_whose_left_lag_is_unknown(still_clip, tmp_path, capsys):
    assert cli.main([str(still_clip.path), "--no-plot", "--correct", str(tmp_path / "out")]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("sync_audit: error: --correct: the left camera's lag is not "
                                               "identifiable (too little tool motion")
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("make, expected", [
    (lambda root: root / "missing", "is not a folder"),
    (lambda root: root, "is not a clip (no time_syn/ folder"),
    (lambda root: factory.make_sync_clip(root, 0.0, seconds=0.5, side=False, hand_eye=False).path,
     "no hand-eye file in hand_eye_calibration/ (PSM1-registration-open-cv.json / PSM1-registration-dVRK.json"),
    (lambda root: factory.make_sync_clip(root, 0.0, seconds=0.5, side=False, calibration=False).path,
     "camera_calibration/left.yaml is missing"),
])
def test_a_path_that_cannot_be_audited_is_one_line_naming_what_is_missing(tmp_path, capsys, make, expected):
    assert cli.main([str(make(tmp_path))]) == 1
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("sync_audit: error: ") and expected in lines[0], lines
    assert "Traceback" not in captured.err + captured.out


def test_a_clip_still_being_recorded_is_refused(tmp_path, capsys):
    clip = factory.make_sync_clip(tmp_path, 0.0, seconds=0.5, side=False).path
    (clip / ".recording_in_progress").write_text("")
    assert cli.main([str(clip)]) == 1
    assert "is still being recorded" in capsys.readouterr().err


def test_interpolated_block_is_linear_and_slerps_orientations():
    half = math.sqrt(0.5)
    before = {"position": [0.0, 0.0, 0.0], "orientation": [0.0, 0.0, 0.0, 1.0], "tag": "a"}
    after = {"position": [1.0, 2.0, 4.0], "orientation": [0.0, 0.0, half, half], "tag": "b"}
    value = retime.interpolate_block(before, after, 0.25)
    assert value["position"] == pytest.approx([0.25, 0.5, 1.0])
    angle = math.radians(90 * 0.25)  # a quarter of the 90 degree turn about z
    assert value["orientation"] == pytest.approx([0.0, 0.0, math.sin(angle / 2), math.cos(angle / 2)])
    assert value["tag"] == "a"  # not a number: from the nearer sample


def test_block_bootstrap_draws_whole_blocks():
    weights = block_bootstrap_weights(100, 10, 50, seed=3)
    assert weights.shape == (50, 100) and np.all(weights.sum(axis=1) == 100)
    assert np.all(np.abs(np.diff(weights, axis=1)).sum(axis=1) <= 2 * 10)  # 10 runs of 10 frames, not scattered frames


def test_a_registration_error_of_a_few_millimetres_costs_little(tmp_path):
    """The hand-eye files are 2-3 mm off (the images show the true tools): the fit's per-PSM
    registration term (an image offset plus a 3-D translation) absorbs it."""
    spec = factory.make_sync_clip(tmp_path, 45.0, seed=3, side=False, hand_eye_error_m=(0.002, -0.0015, 0.003))
    left = audit_clip(spec.path).cameras["left"]
    assert left.identifiable and abs(left.lag_ms - 45.0) <= TOLERANCE_MS and left.ci_ms[0] <= 45.0 <= left.ci_ms[1]
