"""repair_clip: a clip cut short as a SIGKILL or a power loss leaves it is finalized as the recorder would.

Each clip is written whole by clip_factory, its files kept, then damaged the way a crash damages it:

    frame:        0  1  2  3  4  5  6  7  8  9
    time_syn:     x  x  x  x  .  x  x  x  .  .     (written last: missing for frames still in flight)
    damage:             E     G        T  S  K     E empty kinematic/ECM, G gap (time_syn only),
                                                   T truncated right PNG, S step missing, K PSM2 missing
    kept:         0  1     2     3  4              (old 3 -> 2, 5 -> 3, 6 -> 4)
"""
import json
import os
import pathlib
import shutil
import subprocess
import sys

import pytest

from clip_factory import PERIOD_NS, make_clip
from surgsync.clip import RawClip, errors, schema, validate_clip
from surgsync.clip import repair
from surgsync.clip.io import atomic_write_text
from surgsync.dataset import open_dataset

REPO_ROOT = pathlib.Path(__file__).resolve().parents[2]
MARKER_TEXT = "online_recorder is writing this clip\n"
KEPT = [0, 1, 3, 5, 6]
REMOVED = {2: "kinematic/ECM/2.json is empty", 4: "time_syn/4.json is missing",
           7: "image/right/7.png is cut short (no IEND chunk at its end)",
           8: "time_syn/8.json is missing; annotation/step/8.json is missing",
           9: "time_syn/9.json is missing; kinematic/PSM2/9.json is missing"}


@pytest.fixture(autouse=True)
def no_idle_wait(monkeypatch):
    """Clips made by a test were written just now; the recorder-still-running guard has its own test."""
    monkeypatch.setattr(repair, "IDLE_S", 0.0)


def frame_folders(clip):
    variant = schema.Variant.from_dataset_name(clip.parent.name)
    folders = [f for f in schema.frame_folders(variant) if (clip / f).is_dir()]
    return folders + sorted(d.relative_to(clip).as_posix() for d in (clip / "annotation").iterdir()
                            if d.is_dir() and d.relative_to(clip).as_posix() not in folders)


def originals(clip):
    """Old index -> {folder: bytes} of every per-frame file of a whole clip."""
    found = {}
    for folder in frame_folders(clip):
        for path in (clip / folder).iterdir():
            found.setdefault(int(path.name.split(".")[0]), {})[folder] = path.read_bytes()
    return found


def killed(data_root, dataset="online_test", frames=10, **options):
    """(clip, originals): a whole clip, then damaged as the module docstring draws it."""
    clip = make_clip(data_root, frames=frames, dataset=dataset, side=True, **options)
    before = originals(clip)
    atomic_write_text(clip / schema.IN_PROGRESS_MARKER, MARKER_TEXT)
    if frames == 10:
        (clip / "kinematic/ECM/2.json").write_bytes(b"")
        (clip / "time_syn/4.json").unlink()
        png = (clip / "image/right/7.png").read_bytes()
        (clip / "image/right/7.png").write_bytes(png[:len(png) // 2])
        (clip / "annotation/step/8.json").unlink()
        (clip / "time_syn/8.json").unlink()
        (clip / "kinematic/PSM2/9.json").unlink()
        (clip / "time_syn/9.json").unlink()
        (clip / "image/left/.9.png.tmp").write_bytes(png[:100])
    return clip, before


def snapshot(clip):
    """Every file and folder under the clip with its bytes and mtime: equal snapshots, nothing changed."""
    return {p.relative_to(clip).as_posix(): (p.read_bytes(), p.stat().st_mtime_ns) if p.is_file() else "dir"
            for p in sorted(clip.rglob("*"))}


def assert_renumbered(clip, before, kept):
    """Frame j of the repaired clip is, file for file and byte for byte, frame kept[j] of the original."""
    assert RawClip(clip).indices == list(range(len(kept)))
    for new, old in enumerate(kept):
        for folder, data in before[old].items():
            assert (clip / folder / f"{new}{schema.frame_file_suffix(folder)}").read_bytes() == data, (folder, new)
    for folder in frame_folders(clip):
        names = sorted(p.name for p in (clip / folder).iterdir())
        assert all(not n.startswith(".") for n in names), (folder, names)
        assert len(names) == sum(folder in before[old] for old in kept), folder


def assert_loads(clip, frames):
    assert errors(validate_clip(clip)) == []
    data = open_dataset(clip)
    assert len(data) == frames and data.order_problems == []
    assert data[frames - 1].images["left"].shape == (120, 160, 3)


def report(clip):
    return json.loads((clip / repair.REPORT_FILE).read_text())


@pytest.mark.parametrize("dataset, side", [("online_test", "image/side"), ("offline_test", "image/side1")])
def test_crashed_clip_keeps_its_complete_frames_renumbered(tmp_path, capsys, dataset, side):
    clip, before = killed(tmp_path, dataset)
    assert {"E_IN_PROGRESS", "E_INDEX_GAP", "E_INDEX_MISMATCH"} <= {i.code for i in validate_clip(clip)}
    assert repair.main([str(clip)]) == 0
    out = capsys.readouterr().out
    assert f"{clip}: removed frame 4: time_syn/4.json is missing" in out
    assert f"{clip}: repaired: 5 of 10 frames kept, 5 incomplete removed, 3 renumbered" in out
    assert (clip / side / "4.png").read_bytes() == before[6][side]
    assert_renumbered(clip, before, KEPT)
    assert_loads(clip, 5)
    assert not (clip / schema.IN_PROGRESS_MARKER).exists() and not (clip / repair.JOURNAL_FILE).exists()
    written = report(clip)
    assert written["cut_short"] is True and written["frames"] == 5
    section = written["repair"]
    assert {r["index"]: r["reason"] for r in section["removed"]} == REMOVED
    assert section["renumbered"] == [{"from": 3, "to": 2, "count": 1}, {"from": 5, "to": 3, "count": 2}]
    assert section["removed_files"] == [{"file": "image/left/.9.png.tmp", "reason": "partial file of an interrupted write"}]
    assert section["in_progress_marker"] == MARKER_TEXT.strip()
    assert (section["frames_before"], section["frames_after"], section["meta_data_written"]) == (10, 5, None)


def test_frames_are_renumbered_in_left_stamp_order(tmp_path):
    # Left stamps:  0   2P  P   3P     (frames 1 and 2 were written out of stamp order)
    # New order:    0   2   1   3      a swap: no in-place rename order would be safe
    clip, before = killed(tmp_path, frames=4, period_ns=[2 * PERIOD_NS, -PERIOD_NS, 2 * PERIOD_NS])
    assert "E_STAMP_ORDER" in {i.code for i in validate_clip(clip)}
    assert repair.main([str(clip)]) == 0
    assert_renumbered(clip, before, [0, 2, 1, 3])
    assert_loads(clip, 4)
    assert report(clip)["repair"]["renumbered"] == [{"from": 2, "to": 1, "count": 1}, {"from": 1, "to": 2, "count": 1}]


def test_second_run_changes_nothing_and_says_so(tmp_path, capsys):
    clip, _ = killed(tmp_path)
    assert repair.main([str(clip)]) == 0
    repaired = snapshot(clip)
    capsys.readouterr()
    assert repair.main([str(clip)]) == 0
    assert capsys.readouterr().out == f"{clip}: nothing to do (5 complete frames, finalized)\n"
    assert snapshot(clip) == repaired


def test_a_finished_clip_has_nothing_to_do(tmp_path, capsys):
    clip = make_clip(tmp_path, frames=3)
    whole = snapshot(clip)
    assert repair.main([str(clip)]) == 0 and "nothing to do (3 complete frames" in capsys.readouterr().out
    assert snapshot(clip) == whole and not (clip / repair.REPORT_FILE).exists()


def test_dry_run_prints_the_plan_and_changes_nothing(tmp_path, capsys):
    clip, _ = killed(tmp_path)
    damaged = snapshot(clip)
    assert repair.main(["--dry-run", str(clip)]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0] == f"{clip}: would remove frame 2: kinematic/ECM/2.json is empty"
    assert f"{clip}: would renumber frames 5..6 -> 3..4" in out
    assert out[-2:] == [f"{clip}: would remove {schema.IN_PROGRESS_MARKER}", f"{clip}: dry run, nothing changed"]
    assert snapshot(clip) == damaged


class Crash(BaseException):
    """The process dies here (BaseException: nothing on the way catches it)."""


def count_changes(monkeypatch, crash_at=None):
    """Route every change of repair through a counter; the change numbered ``crash_at`` is not made."""
    done = []
    for name in ("_rename", "_unlink", "_write"):
        def step(*args, _real=getattr(repair, name)):
            if len(done) == crash_at:
                raise Crash()
            done.append(args)
            _real(*args)
        monkeypatch.setattr(repair, name, step)
    return done


def without_time(written):
    """The report but its time and path (each interrupted copy of the clip lies elsewhere)."""
    written["repair"].pop("repaired_unix_ns")
    written.pop("clip")
    return written


def copied(clip, root):
    target = root / clip.parent.name / clip.name
    shutil.copytree(clip, target)
    return target


def test_an_interrupted_repair_finishes_when_run_again(tmp_path, monkeypatch):
    base, before = killed(tmp_path / "base")
    reference = copied(base, tmp_path / "reference")
    with monkeypatch.context() as patch:
        changes = count_changes(patch)
        repair.apply_repair(repair.plan_repair(reference))
    assert len(changes) > 100  # deletions, two rename passes, journal phases, report, marker
    for crash_at in range(len(changes)):
        clip = copied(base, tmp_path / f"crash{crash_at}")
        with monkeypatch.context() as patch:
            count_changes(patch, crash_at)
            with pytest.raises(Crash):
                repair.apply_repair(repair.plan_repair(clip))
        assert repair.main([str(clip)]) == 0, crash_at
        assert_renumbered(clip, before, KEPT)
        assert not (clip / schema.IN_PROGRESS_MARKER).exists() and not (clip / repair.JOURNAL_FILE).exists()
        assert without_time(report(clip)) == without_time(report(reference)), crash_at
        assert errors(validate_clip(clip)) == [], crash_at
    assert_loads(clip, 5)


def test_missing_calibration_is_refused_and_nothing_changes(tmp_path, capsys):
    clip, _ = killed(tmp_path)
    shutil.rmtree(clip / schema.CALIBRATION_FOLDER)
    damaged = snapshot(clip)
    assert repair.main([str(clip)]) == 2
    err = capsys.readouterr().err
    assert err == (f"repair_clip: error: {clip} cannot be repaired: camera_calibration/left.yaml and right.yaml "
                   "missing; copy the calibration the recording used there and re-run\n")
    assert snapshot(clip) == damaged


def test_paths_that_are_not_clips_get_one_line_each(tmp_path):
    clip, _ = killed(tmp_path)
    (tmp_path / "other/0/time_syn").mkdir(parents=True)
    (tmp_path / "online_x/3").mkdir(parents=True)
    paths = [tmp_path / "nope", clip / "meta_data.json", clip.parent, tmp_path / "other/0", tmp_path / "online_x/3"]
    run = subprocess.run([sys.executable, str(REPO_ROOT / "nodes/repair_clip.py"), *map(str, paths)],
                         capture_output=True, text=True, env={"PYTHONPATH": str(REPO_ROOT / "src"), "PATH": "/usr/bin:/bin"})
    lines = run.stderr.splitlines()
    assert run.returncode == 2 and run.stdout == "" and len(lines) == len(paths), run.stderr
    assert all(line.startswith("repair_clip: error: ") for line in lines)
    assert lines[0].endswith("nope is not a folder") and lines[1].endswith("meta_data.json is not a folder")
    assert "must start with 'online' or 'offline'" in lines[2] and "must start with 'online'" in lines[3]
    assert lines[4].endswith("is not a clip (it needs a decimal name and a time_syn/ folder)")


def test_usage_error_exits_2(capsys):
    with pytest.raises(SystemExit) as exit_info:
        repair.main([])
    assert exit_info.value.code == 2 and "usage: repair_clip.py" in capsys.readouterr().err


def test_each_clip_is_repaired_and_the_worst_status_returned(tmp_path, capsys):
    clip, before = killed(tmp_path)
    finished = make_clip(tmp_path, frames=2)
    assert repair.main([str(tmp_path / "nope"), str(clip), str(finished)]) == 2
    assert_renumbered(clip, before, KEPT)
    assert "nothing to do" in capsys.readouterr().out


def test_a_clip_without_a_complete_frame_is_left_alone(tmp_path, capsys):
    clip, _ = killed(tmp_path)
    for path in (clip / "time_syn").iterdir():
        path.unlink()
    damaged = snapshot(clip)
    assert repair.main([str(clip)]) == 1
    assert "it holds no complete frame (10 incomplete), there is nothing to keep" in capsys.readouterr().err
    assert snapshot(clip) == damaged


def test_a_clip_still_being_written_is_left_alone(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(repair, "IDLE_S", 3600.0)
    clip, _ = killed(tmp_path)
    damaged = snapshot(clip)
    assert repair.main([str(clip)]) == 1
    assert "is the recorder still running? Stop it (or wait) and re-run" in capsys.readouterr().err
    assert snapshot(clip) == damaged


def test_staging_files_without_their_journal_are_refused(tmp_path, capsys):
    clip, _ = killed(tmp_path)
    os.rename(clip / "image/left/3.png", clip / "image/left/.repair-2.png")
    assert repair.main([str(clip)]) == 1 and "restore the journal" in capsys.readouterr().err
    assert (clip / "image/left/.repair-2.png").exists() and (clip / schema.IN_PROGRESS_MARKER).exists()


def test_disk_full_clip_keeps_the_recorders_report(tmp_path):
    # The online recorder finalized the frames, wrote its report and left the marker (disk full).
    clip, before = killed(tmp_path, frames=3)
    recorder_report = {"recorder": "surgsync 0.1.0 online_recorder", "stop_reason": "disk full", "cut_short": True,
                       "frames": 3, "drops": {"match_total": 4}}
    (clip / repair.REPORT_FILE).write_text(json.dumps(recorder_report))
    atomic_write_text(clip / schema.IN_PROGRESS_MARKER, "online_recorder stopped before the end: disk full\n")
    assert repair.main([str(clip)]) == 0
    written = report(clip)
    assert {k: written[k] for k in recorder_report} == recorder_report
    assert written["repair"]["removed"] == [] and written["repair"]["renumbered"] == []
    assert written["repair"]["in_progress_marker"] == "online_recorder stopped before the end: disk full"
    assert_renumbered(clip, before, [0, 1, 2])
    assert_loads(clip, 3)


def test_annotation_folders_are_renumbered_along(tmp_path):
    clip = make_clip(tmp_path, frames=10, side=True)
    for index in range(10):
        (clip / schema.GESTURE_FOLDER).mkdir(exist_ok=True)
        (clip / schema.GESTURE_FOLDER / f"{index}.json").write_text(
            json.dumps(schema.gesture_record({"PSM1": str(index)})) if index != 5 else "")
    (clip / "annotation/contact_detection_sensor").mkdir()
    for index in (3, 6, 9):
        (clip / f"annotation/contact_detection_sensor/{index}.json").write_text(json.dumps({"PSM1": index % 2}))
    before = originals(clip)
    atomic_write_text(clip / schema.IN_PROGRESS_MARKER, MARKER_TEXT)
    (clip / "time_syn/4.json").unlink()
    assert repair.main([str(clip)]) == 0
    before[5].pop(schema.GESTURE_FOLDER)  # empty: removed, its frame kept
    assert_renumbered(clip, before, [0, 1, 2, 3, 5, 6, 7, 8, 9])
    assert sorted(p.name for p in (clip / "annotation/contact_detection_sensor").iterdir()) == ["3.json", "5.json",
                                                                                             "8.json"]
    assert report(clip)["repair"]["removed_files"] == [{"file": "annotation/gesture/5.json", "reason":
                                                        "annotation/gesture/5.json is empty (the frame is kept, "
                                                        "without gesture labels)"}]
    assert_loads(clip, 9)


def test_missing_meta_data_is_written_as_the_writer_would(tmp_path):
    # The offline matcher writes meta_data.json when it finalizes: a killed one has none.
    clip, before = killed(tmp_path, "offline_test")
    (clip / schema.META_FILE).unlink()
    assert repair.main([str(clip)]) == 0
    assert json.loads((clip / schema.META_FILE).read_text()) == schema.meta_data_record()
    assert report(clip)["repair"]["meta_data_written"] == "meta_data.json is missing: written with null fields"
    assert_loads(clip, 5)
