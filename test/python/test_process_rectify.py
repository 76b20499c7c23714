"""Stage rectify: known rectified models, row alignment, resize, outputs and missing extrinsics."""
import cv2
import numpy as np
import pytest
import yaml

import clip_factory as factory
from surgsync.clip import RawClip
from surgsync.process import pipeline, rectify
from surgsync.process.errors import StageInputError


def test_ideal_pair_rectifies_to_itself():
    left, right = factory.calibration("left"), factory.calibration("right", factory.BASELINE_M)
    model = rectify.stereo_rectification(left, right, np.eye(3), np.array([-factory.BASELINE_M, 0, 0]))
    np.testing.assert_allclose(model.R1, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(model.P1[:, :3], left.K, atol=1e-9)
    assert model.baseline_m == pytest.approx(factory.BASELINE_M)
    assert (model.width, model.height) == (factory.WIDTH, factory.HEIGHT)


def test_rectified_rows_agree_for_a_rotated_right_camera():
    left, right = factory.calibration("left"), factory.calibration("right")
    R, _ = cv2.Rodrigues(np.array([0.02, -0.03, 0.01]))
    T = np.array([-0.005, 0.0003, 0.0002])
    model = rectify.stereo_rectification(left, right, R, T)
    for point in ([0.01, 0.005, 0.1], [-0.02, -0.01, 0.15], [0.0, 0.02, 0.08]):
        p = np.asarray(point)
        in_left = model.P1 @ np.append(model.R1 @ p, 1)
        # P2 maps rectified *left* coordinates into the right image (it carries -f*b) ...
        in_right = model.P2 @ np.append(model.R1 @ p, 1)
        # ... which equals the rectified right camera's own coordinates through the shared intrinsics
        own = model.P2[:, :3] @ (model.R2 @ (R @ p + T))
        np.testing.assert_allclose(in_right / in_right[2], own / own[2], atol=1e-9)
        assert in_left[1] / in_left[2] == pytest.approx(in_right[1] / in_right[2], abs=1e-6)
        disparity = in_left[0] / in_left[2] - in_right[0] / in_right[2]
        depth = (model.R1 @ p)[2]
        assert disparity == pytest.approx(model.focal_px * model.baseline_m / depth, rel=1e-6)
    assert model.baseline_m == pytest.approx(np.linalg.norm(T))


def test_target_size_scales_the_rectified_model():
    left, right = factory.calibration("left"), factory.calibration("right", factory.BASELINE_M)
    model = rectify.stereo_rectification(left, right, np.eye(3), np.array([-factory.BASELINE_M, 0, 0]),
                                         target_size=(80, 60))
    assert (model.width, model.height) == (80, 60)
    assert model.focal_px == pytest.approx(factory.FOCAL_PX / 2, rel=1e-6)
    assert model.baseline_m == pytest.approx(factory.BASELINE_M)


def test_stage_writes_rectified_images_and_calibration(tmp_path):
    clip = factory.make_clip(tmp_path, frames=2)
    config = tmp_path / "c.yaml"
    config.write_text("rectify: {target_size: [80, 60]}\n")
    assert pipeline.main([str(clip), "--stages", "rectify", "--config", str(config), "--quiet", "--workers", "1"]) == 0
    image = cv2.imread(str(clip / "preprocess/rectify/right/1.png"))
    assert image.shape == (60, 80, 3)
    model = rectify.read_rectified(clip)
    assert (model.width, model.height) == (80, 60) and model.baseline_m == pytest.approx(factory.BASELINE_M)
    # ideal cameras: the rectified image is the raw one, resized
    raw = RawClip(clip).read_image("right", 1)
    resized = cv2.resize(raw, (80, 60), interpolation=cv2.INTER_LINEAR)
    assert np.abs(image.astype(int) - resized.astype(int))[5:-5, 5:-5].mean() < 12


def test_extrinsics_fall_back_to_the_stereo_json_then_fail_clearly(tmp_path):
    clip = factory.make_clip(tmp_path, frames=1)
    path = clip / "camera_calibration/right.yaml"
    doc = yaml.safe_load(path.read_text())
    doc["T_stereo"]["data"] = [0.0, 0.0, 0.0]
    path.write_text(yaml.safe_dump(doc))
    raw = RawClip(clip)
    right = raw.camera_calibration("right")
    assert not right.T_stereo.any()
    _, T = rectify.stereo_extrinsics(raw, right)
    assert T[0] == pytest.approx(-factory.BASELINE_M)
    (clip / "camera_calibration/stereo_calib_params.json").unlink()
    with pytest.raises(StageInputError, match="no T_stereo and there is no stereo_calib_params.json"):
        rectify.stereo_extrinsics(raw, right)


def test_clip_without_right_camera_is_refused(tmp_path, capsys):
    clip = factory.make_clip(tmp_path, frames=1, stereo=False)
    assert pipeline.main([str(clip), "--stages", "rectify", "--quiet"]) == 1
    assert "needs the right camera images" in capsys.readouterr().err
