"""surgsync.dataset: typed records, lazy images, named kinematic fields, selection, CSV export, data roots."""
import csv
import importlib.util
import math
import os
import subprocess
import sys

import numpy as np
import pytest

import clip_factory as factory
from surgsync.clip.errors import ClipError
from surgsync.dataset import ClipDataset, DataRootDataset, kinematic_fields, open_dataset


def test_records_carry_stamps_kinematics_annotations_and_lazy_images(tmp_path):
    clip = factory.make_clip(tmp_path, frames=3, side=True)
    data = open_dataset(clip)
    assert isinstance(data, ClipDataset) and len(data) == 3
    frame = data[1]
    assert frame.index == 1 and frame.stamps_ns["left"] == factory.T0_NS + factory.PERIOD_NS
    assert frame.stamps_ns["PSM1/measured_js"] == frame.stamps_ns["left"] + factory.KINEMATIC_OFFSET_NS["measured_js"]
    assert frame.stamps_ns["right"] - frame.stamps_ns["left"] == factory.RIGHT_OFFSET_NS
    expected_base = factory.base_point((0.02 * math.cos(1), 0.015 * math.sin(1), 0.12))
    np.testing.assert_allclose(frame.kinematics["PSM1"]["local_measured_cp.position"], expected_base)
    assert frame.kinematics["PSM2"]["jaw_measured_js.position"].tolist() == [0.3]
    assert frame.kinematics["ECM"]["measured_js.position"].shape == (4,)
    assert frame.contact == {"PSM1": 1, "PSM2": 0} and frame.phase == "3" and frame.step is None
    assert frame.gesture is None
    assert frame.images._loaded == {}  # nothing read yet
    assert frame.images["side"].shape == (factory.HEIGHT, factory.WIDTH, 3)
    assert list(frame.images._loaded) == ["side"]
    assert data[-1].index == 2
    with pytest.raises(IndexError):
        data[3]


def test_selection_of_arms_cameras_and_fields(tmp_path):
    clip = factory.make_clip(tmp_path, frames=2)
    data = ClipDataset(clip, arms=["PSM2"], cameras=["left"], fields=["measured_cp.position", "jaw_setpoint_js.position"])
    frame = data[0]
    assert list(frame.kinematics) == ["PSM2"]
    assert frame.kinematics["PSM2"].dtype.names == ("measured_cp.position", "jaw_setpoint_js.position")
    assert list(frame.images) == ["left"]
    with pytest.raises(KeyError, match="not selected"):
        frame.images["right"]
    with pytest.raises(ClipError, match="unknown kinematic field"):
        ClipDataset(clip, fields=["measured_cp.pos"])
    with pytest.raises(ClipError, match="no kinematics for \\['PSM3'\\]"):
        ClipDataset(clip, arms=["PSM3"])


def test_missing_block_reads_as_nan(tmp_path):
    clip = factory.make_clip(tmp_path, frames=1)
    path = clip / "kinematic/PSM1/0.json"
    path.write_text(path.read_text().replace('"setpoint_cp"', '"unused_block"'))
    value = ClipDataset(clip, arms=["PSM1"])[0].kinematics["PSM1"]
    assert np.isnan(value["setpoint_cp.position"]).all() and not np.isnan(value["measured_cp.position"]).any()


def test_kinematics_export_to_csv_has_one_row_per_frame(tmp_path):
    clip = factory.make_clip(tmp_path, frames=3)
    data = ClipDataset(clip, arms=["PSM1"], fields=["local_measured_cp.position"])
    out = data.export_kinematics(tmp_path / "psm1.csv")
    with open(out) as handle:
        rows = list(csv.DictReader(handle))
    assert list(rows[0]) == ["frame", "left_stamp_ns"] + [f"PSM1.local_measured_cp.position.{k}" for k in range(3)]
    assert [int(r["frame"]) for r in rows] == [0, 1, 2]
    assert int(rows[2]["left_stamp_ns"]) == factory.T0_NS + 2 * factory.PERIOD_NS
    expected = factory.base_point((0.02 * math.cos(2), 0.015 * math.sin(2), 0.12))
    assert [float(rows[2][f"PSM1.local_measured_cp.position.{k}"]) for k in range(3)] == pytest.approx(expected, abs=0)


@pytest.mark.skipif(importlib.util.find_spec("pyarrow") is not None, reason="pyarrow is installed here")
def test_parquet_without_pyarrow_is_a_clear_error(tmp_path):
    data = ClipDataset(factory.make_clip(tmp_path, frames=1))
    with pytest.raises(ClipError, match="parquet export needs pyarrow"):
        data.export_kinematics(tmp_path / "k.parquet")


def test_data_root_concatenates_clips_and_works_like_a_map_style_dataset(tmp_path):
    first = factory.make_clip(tmp_path, frames=2)
    second = factory.make_clip(tmp_path, frames=3, dataset="offline_x")
    data = open_dataset(tmp_path, arms=["PSM1"], transform=lambda r: (r.clip, r.index))
    assert isinstance(data, DataRootDataset) and len(data) == 5
    assert [data[i] for i in range(len(data))] == [(second, 0), (second, 1), (second, 2), (first, 0), (first, 1)]
    assert data[-1] == (first, 1) and list(data)[0] == (second, 0)


def test_dataset_does_not_import_torch(tmp_path):
    # In a fresh interpreter: other tests of this session import torch themselves.
    clip = factory.make_clip(tmp_path, frames=1)
    code = ("import sys; from surgsync.dataset import ClipDataset; "
            f"ClipDataset({str(clip)!r})[0]; print('torch' in sys.modules)")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False", out.stderr
    data = ClipDataset(clip)
    if importlib.util.find_spec("torch") is None:
        with pytest.raises(ClipError, match="needs torch"):
            data.as_torch_dataset()


def test_every_psm_field_has_the_schema_length():
    lengths = {f.name: f.length for f in kinematic_fields("PSM1")}
    assert lengths["measured_js.position"] == 6 and lengths["measured_cp.orientation"] == 4
    assert lengths["measured_cv.angular"] == 3 and "jaw_measured_js.position" in lengths
    assert "jaw_measured_js.position" not in {f.name for f in kinematic_fields("ECM")}


def test_command_line_export_and_error(tmp_path, capsys):
    from surgsync.dataset import main
    clip = factory.make_clip(tmp_path, frames=2)
    assert main([str(clip), "--export", str(tmp_path / "k.csv"), "--arms", "PSM1,PSM2"]) == 0
    assert "2 frames" in capsys.readouterr().out and (tmp_path / "k.csv").is_file()
    assert main([str(clip), "--export", str(tmp_path / "k.xlsx")]) == 1
    assert "unknown export format 'xlsx'" in capsys.readouterr().err


def test_released_offline_layout_reads_jaw_inside_arm_and_side1(tmp_path):
    import json
    clip = factory.make_clip(tmp_path, frames=2, dataset="offline_released", side=True)
    for index in range(2):  # the released offline form: jaw and measured_frequency inside arm, no setpoint_cp
        path = clip / f"kinematic/PSM1/{index}.json"
        record = json.loads(path.read_text())[0]
        record["arm"]["jaw"] = record.pop("jaw")
        record["arm"]["measured_frequency"] = record.pop("measured_frequency")
        del record["arm"]["setpoint_data"]["setpoint_cp"]
        path.write_text(json.dumps([record]))
    assert (clip / "image/side1/0.png").is_file()
    frame = open_dataset(clip, arms=["PSM1"])[1]
    assert frame.kinematics["PSM1"]["jaw_measured_js.position"].tolist() == [0.3]
    assert np.isnan(frame.kinematics["PSM1"]["setpoint_cp.orientation"]).all()
    assert frame.images["side"].shape == (factory.HEIGHT, factory.WIDTH, 3)
