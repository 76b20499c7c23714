"""The process.py frame: outputs under preprocess/, completion markers, --force, --all, errors, workers."""
import hashlib
import os
import pathlib
import subprocess
import sys

import pytest
import yaml

from clip_factory import make_clip
from surgsync.process import pipeline
from surgsync.process.common import read_marker
from surgsync.process.config import load_config

REPO = pathlib.Path(__file__).resolve().parents[2]


def raw_digest(clip):
    digest = hashlib.sha256()
    for path in sorted(p for p in clip.rglob("*") if p.is_file() and "preprocess" not in p.parts):
        digest.update(str(path.relative_to(clip)).encode() + path.read_bytes())
    return digest.hexdigest()


def run(args):
    return pipeline.main([str(a) for a in args] + ["--quiet"])


def test_every_stage_writes_under_preprocess_and_leaves_the_raw_clip_alone(tmp_path):
    clip = make_clip(tmp_path, frames=3)
    before = raw_digest(clip)
    assert run([clip, "--workers", "1", "--stages", ",".join(pipeline.STAGES)]) == 0  # resize is not a default
    assert raw_digest(clip) == before
    for stage in pipeline.STAGES:
        marker = read_marker(clip, stage)
        assert marker is not None and marker["stage"] == stage
    assert sorted(p.name for p in (clip / "preprocess").iterdir()) == sorted(pipeline.STAGES)
    assert len(list((clip / "preprocess/rectify/left").glob("*.png"))) == 3
    assert len(list((clip / "preprocess/flow/left/flow").glob("*.npy"))) == 2


def test_a_finished_stage_is_skipped_unless_forced(tmp_path):
    clip = make_clip(tmp_path, frames=2)
    assert run([clip, "--stages", "quality", "--workers", "1"]) == 0
    sentinel = clip / "preprocess/quality/sentinel"
    sentinel.write_text("left by hand")
    assert run([clip, "--stages", "quality"]) == 0
    assert sentinel.exists()
    assert run([clip, "--stages", "quality", "--force"]) == 0
    assert not sentinel.exists() and read_marker(clip, "quality") is not None


def test_an_unfinished_stage_has_no_marker_and_is_redone(tmp_path):
    clip = make_clip(tmp_path, frames=2)
    partial = clip / "preprocess/quality"
    partial.mkdir(parents=True)
    (partial / "sharpness.csv").write_text("half a file")
    assert run([clip, "--stages", "quality", "--workers", "1"]) == 0
    assert (partial / "sharpness.csv").read_text().startswith("frame,left,right")


def test_depth_runs_its_prerequisite_rectify_first(tmp_path):
    clip = make_clip(tmp_path, frames=2)
    assert run([clip, "--stages", "depth", "--workers", "1"]) == 0
    assert read_marker(clip, "rectify") is not None and read_marker(clip, "depth") is not None
    assert read_marker(clip, "flow") is None


def test_redoing_rectify_makes_depth_stale(tmp_path):
    clip = make_clip(tmp_path, frames=2)
    assert run([clip, "--stages", "depth", "--workers", "1"]) == 0
    assert run([clip, "--stages", "rectify", "--force", "--workers", "1"]) == 0
    assert read_marker(clip, "rectify") is not None and read_marker(clip, "depth") is None
    assert run([clip, "--stages", "depth", "--workers", "1"]) == 0  # redone without --force
    assert read_marker(clip, "depth") is not None


def test_missing_hand_eye_file_is_a_one_line_error_without_traceback(tmp_path):
    clip = make_clip(tmp_path, frames=2, hand_eye_arms=("PSM1",))
    env = dict(os.environ, PYTHONPATH=str(REPO / "src"))
    result = subprocess.run([sys.executable, "-m", "surgsync.process", str(clip), "--stages", "reproject", "--quiet"],
                            capture_output=True, text=True, env=env, timeout=60)
    assert result.returncode == 1
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in result.stderr
    assert "no hand-eye file for PSM2" in lines[0] and str(clip) in lines[0]
    assert not (clip / "preprocess/reproject").exists()


def test_unknown_config_key_is_rejected_by_name(tmp_path, capsys):
    clip = make_clip(tmp_path, frames=1)
    config = tmp_path / "bad.yaml"
    config.write_text(yaml.safe_dump({"depth": {"sgbm": {"blocksize": 3}}}))
    assert run([clip, "--config", config]) == 2
    assert "unknown config key 'depth.sgbm.blocksize'" in capsys.readouterr().err


def test_config_file_overrides_only_the_keys_it_names(tmp_path):
    config = tmp_path / "mine.yaml"
    config.write_text(yaml.safe_dump({"reproject": {"sigma_px": [3, 4]}, "workers": 1}))
    merged = load_config(config)
    assert merged["reproject"]["sigma_px"] == [3, 4] and merged["workers"] == 1
    assert merged["reproject"]["arms"] == load_config()["reproject"]["arms"]


@pytest.mark.parametrize("override, message", [
    ({"workers": 0}, "'workers' must be an integer >= 1"),
    ({"max_tasks_per_worker": -1}, "'max_tasks_per_worker' must be an integer >= 1"),
    ({"reproject": {"sigma_px": "wide"}}, "bad value in the reproject section"),
])
def test_bad_config_values_are_one_line_errors(tmp_path, capsys, override, message):
    clip = make_clip(tmp_path, frames=1)
    config = tmp_path / "bad.yaml"
    config.write_text(yaml.safe_dump(override))
    assert run([clip, "--config", config, "--stages", "reproject"]) in (1, 2)
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1


def test_corrupt_image_is_a_one_line_error_naming_the_file(tmp_path, capsys):
    clip = make_clip(tmp_path, frames=2)
    (clip / "image/left/1.png").write_bytes(b"not a png")
    assert run([clip, "--stages", "quality", "--workers", "1"]) == 1
    err = capsys.readouterr().err.strip()
    assert "image/left/1.png" in err and len(err.splitlines()) == 1


def test_unknown_stage_is_rejected(tmp_path, capsys):
    clip = make_clip(tmp_path, frames=1)
    assert run([clip, "--stages", "rectify,sharpen"]) == 2
    assert "unknown stage(s) ['sharpen']" in capsys.readouterr().err


def test_clip_still_being_recorded_is_refused(tmp_path, capsys):
    clip = make_clip(tmp_path, frames=1)
    (clip / ".recording_in_progress").write_text("")
    assert run([clip, "--stages", "quality"]) == 1
    assert "still being recorded" in capsys.readouterr().err


def test_all_processes_every_clip_and_reports_the_bad_one(tmp_path, capsys, caplog):
    good = make_clip(tmp_path, frames=2)
    bad = make_clip(tmp_path, frames=2, dataset="offline_test", hand_eye_arms=())
    recording = make_clip(tmp_path, frames=1)
    (recording / ".recording_in_progress").write_text("")
    assert run(["--all", tmp_path, "--stages", "reproject,quality", "--workers", "1"]) == 1
    assert read_marker(good, "reproject") is not None and read_marker(good, "quality") is not None
    assert read_marker(bad, "reproject") is None
    err = capsys.readouterr().err
    assert f"{bad}: no hand-eye file for PSM1" in err and str(good) not in err
    assert f"{recording}: still being recorded, skipped" in caplog.text
    assert not (recording / "preprocess").exists()


def test_worker_processes_give_the_same_outputs_as_one_process(tmp_path):
    serial = make_clip(tmp_path, frames=4)
    pooled = make_clip(tmp_path, frames=4)
    assert run([serial, "--stages", "quality,flow", "--workers", "1"]) == 0
    assert run([pooled, "--stages", "quality,flow", "--workers", "2"]) == 0
    assert (serial / "preprocess/quality/sharpness.csv").read_text() == \
        (pooled / "preprocess/quality/sharpness.csv").read_text()
    for index in range(3):
        name = f"preprocess/flow/left/flow/{index}.npy"
        assert (serial / name).read_bytes() == (pooled / name).read_bytes()


def test_usage_errors(tmp_path):
    with pytest.raises(SystemExit) as exit_info:
        pipeline.main([])
    assert exit_info.value.code == 2
    assert run(["--all", tmp_path / "nowhere"]) == 2


def test_progress_must_be_a_boolean():
    from surgsync.process.errors import ConfigError
    with pytest.raises(ConfigError, match="'progress' must be true or false"):
        pipeline.check_config(dict(load_config(), progress="yes"))


def test_find_clips_leaves_raw_logs_out(tmp_path):
    online = make_clip(tmp_path, frames=2, dataset="online")
    offline = make_clip(tmp_path, frames=2, dataset="offline_data")
    raw_log = tmp_path / "offline_raw" / "0"  # what the raw logger writes beside the clips
    (raw_log / "meta").mkdir(parents=True)
    (raw_log / "meta" / "streams.json").write_text("[]")
    assert pipeline.find_clips(tmp_path) == [offline, online]
