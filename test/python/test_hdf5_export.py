"""surgsync.clip.hdf5: a clip written as HDF5 and read back equals the clip's files; the format and its
version are checked on read; the command's errors are one line."""
import json
import subprocess
import sys
import pathlib

import numpy as np
import pytest

h5py = pytest.importorskip("h5py", reason="h5py (python3-h5py) is not installed")

import clip_factory as factory  # noqa: E402
import raw_log_factory  # noqa: E402
from surgsync.clip import RawClip  # noqa: E402
from surgsync.clip import hdf5, schema  # noqa: E402
from surgsync.clip.errors import ClipError, ClipFormatError  # noqa: E402
from surgsync.detached_match import MatchOptions, run_match  # noqa: E402


def _assert_round_trip(clip_path: pathlib.Path, h5_path: pathlib.Path) -> None:
    clip = RawClip(clip_path)
    with hdf5.Hdf5Clip(h5_path) as h5:
        assert h5.frames == len(clip) and h5.format_version == hdf5.FORMAT_VERSION
        assert h5.variant == clip.variant.value
        assert h5.meta == json.loads((clip_path / "meta_data.json").read_text())
        assert h5.cameras() == sorted(clip.streams())
        for camera in clip.streams():
            for position, index in enumerate(clip.indices):
                np.testing.assert_array_equal(h5.image(camera, position), clip.read_image(camera, index))
        stems = set(h5.stamp_stems())
        for position, index in enumerate(clip.indices):
            parsed = clip.time_syn(index)
            for camera, stamp_ns in parsed["images"].items():
                assert h5.stamps_ns(camera)[position] == stamp_ns
            for arm, topics in parsed["kinematics"].items():
                for topic, stamp_ns in topics.items():
                    assert h5.stamps_ns(f"{arm}_{topic}")[position] == stamp_ns
                    stems.discard(f"{arm}_{topic}")
            assert h5.contact("PSM1")[position] == clip.contact(index)["PSM1"]
        for arm in clip.arms():
            columns = h5.kinematics(arm)
            for position, index in enumerate(clip.indices):
                record = json.loads((clip_path / "kinematic" / arm / f"{index}.json").read_text())
                flat = hdf5.flatten_kinematics(record)
                assert flat, arm
                for path, values in flat.items():
                    np.testing.assert_array_equal(columns[path][position], values)
                if arm.startswith("PSM"):
                    assert columns["measured_frequency"][position] == record[0]["measured_frequency"]
        calibration = clip_path / "camera_calibration"
        assert h5.calibration_files() == {p.name: p.read_text() for p in calibration.iterdir()}


def test_online_clip_round_trip(tmp_path):
    clip = factory.make_clip(tmp_path, frames=3, side=True)
    out = hdf5.export_clip(clip)
    assert out == clip / "clip.h5" and not (clip / ".clip.h5.tmp").exists()
    _assert_round_trip(clip, out)
    with h5py.File(out, "r") as raw:  # the documented layout, read without the library
        assert raw.attrs["format"] == "surgsync-clip-hdf5" and raw.attrs["format_version"] == 1
        assert raw["image/left"].shape == (3, factory.HEIGHT, factory.WIDTH, 3)
        assert raw["image/left"].chunks == (1, factory.HEIGHT, factory.WIDTH, 3)
        assert raw["kinematic/PSM2/measured_js/position"].dtype == np.float64
        assert raw["annotation/contact_detection/PSM1"][()].tolist() == [0, 1, 0]


def test_offline_clip_round_trip_with_contact_stamps(tmp_path):
    raw = raw_log_factory.make_raw_log(tmp_path, duration_s=0.3)
    result = run_match(raw, tmp_path, MatchOptions(workers=1), log=lambda line: None)
    out = hdf5.export_clip(result.clip_dir, tmp_path / "copy.h5")
    _assert_round_trip(result.clip_dir, out)
    with hdf5.Hdf5Clip(out) as h5:
        assert "side" in h5.cameras()  # the offline image/side1 folder is camera "side"
        clip = RawClip(result.clip_dir)
        held = 0
        for position, index in enumerate(clip.indices):
            contact = clip.time_syn(index)["raw"]["contact_stamps"].get("PSM1")
            expected = contact["sec"] * 10**9 + contact["nsec"] if contact else 0  # 0: before the first event
            assert h5.stamps_ns("PSM1_contact")[position] == expected
            held += contact is not None
        assert held > 0


def test_format_and_version_are_checked_on_read(tmp_path):
    clip = factory.make_clip(tmp_path, frames=2)
    out = hdf5.export_clip(clip)
    with h5py.File(out, "a") as raw:
        raw.attrs["format_version"] = 2
    with pytest.raises(ClipFormatError, match="format version 2; this reader reads version 1"):
        hdf5.Hdf5Clip(out)
    other = tmp_path / "other.h5"
    with h5py.File(other, "w") as raw:
        raw.attrs["format"] = "something-else"
    with pytest.raises(ClipFormatError, match="format 'something-else'"):
        hdf5.Hdf5Clip(other)
    (tmp_path / "text.h5").write_text("not hdf5")
    with pytest.raises(ClipError, match="cannot be opened as HDF5"):
        hdf5.Hdf5Clip(tmp_path / "text.h5")


def test_a_clip_still_being_recorded_is_refused(tmp_path):
    clip = factory.make_clip(tmp_path, frames=2)
    (clip / schema.IN_PROGRESS_MARKER).write_text("")
    with pytest.raises(ClipError, match="still being recorded"):
        hdf5.export_clip(clip)
    assert not (clip / "clip.h5").exists()


def _cli(*args):
    script = pathlib.Path(__file__).resolve().parents[2] / "nodes" / "export_hdf5.py"
    return subprocess.run([sys.executable, str(script), *map(str, args)], capture_output=True, text=True)


def test_command_writes_and_errors_in_one_line(tmp_path):
    clip = factory.make_clip(tmp_path, frames=2)
    done = _cli(clip, "--out", tmp_path / "x.h5")
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == f"export_hdf5: wrote {tmp_path / 'x.h5'}: 2 frames, cameras left, right"
    failed = _cli(tmp_path / "nope")
    assert failed.returncode == 1 and "Traceback" not in failed.stderr
    assert len(failed.stderr.strip().splitlines()) == 1 and failed.stderr.startswith("export_hdf5: error:")
