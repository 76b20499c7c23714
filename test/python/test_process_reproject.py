"""Stage reproject: known-answer projection and heatmaps, flags, both cameras, ECM motion."""
import math

import cv2
import numpy as np
import pytest
import yaml

import clip_factory as factory
from surgsync.process import pipeline
from surgsync.process.reproject import (attention_image, gaussian_heatmap, pose_matrix, project_point,
                                        read_tips)

K = np.array([[200.0, 0, 79.5], [0, 200.0, 59.5], [0, 0, 1]])


def test_project_point_through_a_pinhole():
    assert project_point([0.01, -0.02, 0.1], K) == pytest.approx((99.5, 19.5, 0.1))


def test_project_point_with_distortion_matches_opencv():
    D = np.array([-0.2, 0.05, 0.001, -0.002, 0.01])
    point = np.array([0.03, -0.02, 0.12])
    expected, _ = cv2.projectPoints(point.reshape(1, 3), np.zeros(3), np.zeros(3), K, D)
    u, v, depth = project_point(point, K, D)
    assert (u, v) == pytest.approx(tuple(expected.reshape(2)), abs=1e-9) and depth == 0.12


def test_project_point_through_a_projection_matrix_with_baseline():
    P = np.hstack([K, [[-200.0 * 0.005], [0], [0]]])
    u, v, _ = project_point([0.0, 0.0, 0.1], P)
    assert (u, v) == pytest.approx((79.5 - 10.0, 59.5))  # disparity f b / z = 10 px


def test_heatmap_peaks_at_the_point_and_follows_the_formula():
    heatmap = gaussian_heatmap((120, 160), 70.0, 40.0, 10.0, 5.0)
    assert heatmap.shape == (120, 160) and heatmap.dtype == np.float32
    assert np.unravel_index(np.argmax(heatmap), heatmap.shape) == (40, 70)
    assert heatmap[40, 70] == pytest.approx(1.0)
    assert heatmap[40, 80] == pytest.approx(math.exp(-1), rel=1e-6)   # one sigma_x away
    assert heatmap[45, 70] == pytest.approx(math.exp(-1), rel=1e-6)   # one sigma_y away
    assert heatmap[45, 80] == pytest.approx(math.exp(-2), rel=1e-6)


def test_attention_is_heatmap_times_grey():
    gray = np.full((4, 4), 200, np.uint8)
    heatmap = np.array([[0.0, 0.5, 1.0, 0.25]] * 4, np.float32)
    assert attention_image(heatmap, gray)[0].tolist() == [0, 100, 200, 50]


def test_pose_matrix_rotates_by_the_quaternion():
    matrix = pose_matrix({"position": [1, 2, 3], "orientation": [0, 0, math.sin(math.pi / 4), math.cos(math.pi / 4)]})
    np.testing.assert_allclose(matrix @ [1, 0, 0, 1], [1, 3, 3, 1], atol=1e-12)  # 90 deg about z


def heatmap_peak(clip, camera, arm, index):
    image = cv2.imread(str(clip / f"preprocess/reproject/{camera}/{arm}/heatmap/{index}.png"), cv2.IMREAD_GRAYSCALE)
    row, col = np.unravel_index(np.argmax(image), image.shape)
    return col, row


def run_reproject(tmp_path, clip, **overrides):
    overrides.setdefault("image_space", "raw")  # these tests check the raw-camera model; rectified below
    config = tmp_path / "reproject.yaml"
    config.write_text(yaml.safe_dump({"reproject": overrides}))
    return pipeline.main([str(clip), "--stages", "reproject", "--config", str(config), "--quiet", "--workers", "1"])


def test_stage_heatmap_peaks_at_the_projected_tip_in_both_cameras(tmp_path):
    clip = factory.make_clip(tmp_path, frames=3)
    assert run_reproject(tmp_path, clip, sigma_px=[4, 4]) == 0
    tips = {(r["frame"], r["camera"], r["arm"]): r for r in read_tips(clip)}
    for index in range(3):
        for k, arm in enumerate(("PSM1", "PSM2")):
            point = (0.02 * math.cos(index) - 0.01 * k, 0.015 * math.sin(index), 0.12)
            u, v = factory.expected_pixel(point)
            right_u = u - factory.FOCAL_PX * factory.BASELINE_M / point[2]
            for camera, expected_u in (("left", u), ("right", right_u)):
                row = tips[(index, camera, arm)]
                assert row["status"] == "visible"
                assert (row["u_px"], row["v_px"]) == pytest.approx((expected_u, v), abs=1e-3)
                peak = heatmap_peak(clip, camera, arm, index)
                # 8-bit PNG: the two pixels either side of a tip between pixels can tie at the top value
                assert abs(peak[0] - expected_u) <= 1.0 and abs(peak[1] - v) <= 1.0
    attention = cv2.imread(str(clip / "preprocess/reproject/left/PSM1/attention/0.png"), cv2.IMREAD_GRAYSCALE)
    gray = cv2.cvtColor(cv2.imread(str(clip / "image/left/0.png")), cv2.COLOR_BGR2GRAY)
    heatmap = gaussian_heatmap(gray.shape, *factory.expected_pixel((0.02, 0.0, 0.12)), 4, 4)
    assert np.abs(attention.astype(int) - attention_image(heatmap, gray).astype(int)).max() <= 1


def test_tips_behind_or_outside_are_flagged_without_heatmap(tmp_path):
    tips = {"PSM1": [(0.0, 0.0, -0.05), (0.5, 0.0, 0.1)], "PSM2": [(0.0, 0.0, 0.1), (0.0, 0.0, 0.1)]}
    clip = factory.make_clip(tmp_path, frames=2, tips_cam=tips)
    assert run_reproject(tmp_path, clip, cameras=["left"]) == 0
    status = {(r["frame"], r["arm"]): r["status"] for r in read_tips(clip)}
    assert status == {(0, "PSM1"): "behind_camera", (1, "PSM1"): "outside_image",
                      (0, "PSM2"): "visible", (1, "PSM2"): "visible"}
    assert not (clip / "preprocess/reproject/left/PSM1/heatmap").exists()
    assert sorted(p.name for p in (clip / "preprocess/reproject/left/PSM2/heatmap").iterdir()) == ["0.png", "1.png"]


def test_ecm_motion_moves_the_camera_with_the_ecm_tip(tmp_path):
    # The tip stays put in the PSM base; the ECM (camera) moves 1 cm along camera x in frame 1.
    tips = {arm: [(0.0, 0.0, 0.1)] * 2 for arm in ("PSM1", "PSM2")}
    ecm = [factory.pose((0, 0, 0)), factory.pose((0.01, 0, 0))]
    clip = factory.make_clip(tmp_path, frames=2, tips_cam=tips, ecm_poses=ecm)
    assert run_reproject(tmp_path, clip, cameras=["left"], arms=["PSM1"], ecm_motion="relative") == 0
    rows = {r["frame"]: r for r in read_tips(clip)}
    assert rows[0]["u_px"] == pytest.approx(factory.CENTER[0], abs=1e-3)
    assert rows[1]["u_px"] == pytest.approx(factory.CENTER[0] - factory.FOCAL_PX * 0.01 / 0.1, abs=1e-3)
    assert run_reproject(tmp_path, clip, cameras=["left"], arms=["PSM1"], ecm_motion="none") == 0
    # without --force the finished stage is kept; redo it with ECM motion off
    assert pipeline.main([str(clip), "--stages", "reproject", "--force", "--quiet", "--workers", "1",
                          "--config", str(tmp_path / "reproject.yaml")]) == 0
    assert {r["frame"]: r["u_px"] for r in read_tips(clip)}[1] == pytest.approx(factory.CENTER[0], abs=1e-3)


def test_rectified_image_space_uses_the_rectified_model(tmp_path, capsys):
    clip = factory.make_clip(tmp_path, frames=1)
    config = tmp_path / "c.yaml"
    config.write_text(yaml.safe_dump({"rectify": {"target_size": [80, 60]},
                                      "reproject": {"image_space": "rectified", "arms": ["PSM1"]}}))
    # the rectified image space makes rectify a prerequisite: it runs first when it has not finished
    assert pipeline.main([str(clip), "--stages", "reproject", "--config", str(config), "--quiet",
                          "--workers", "1"]) == 0
    assert (clip / "preprocess/rectify/.complete.json").is_file()
    left = next(r for r in read_tips(clip) if r["camera"] == "left")
    u, v = factory.expected_pixel((0.02, 0.0, 0.12))
    # half-size rectified image: pixel centres scale as (x + 0.5) / 2 - 0.5
    assert (left["u_px"], left["v_px"]) == pytest.approx(((u + 0.5) / 2 - 0.5, (v + 0.5) / 2 - 0.5), abs=0.3)
    assert cv2.imread(str(clip / "preprocess/reproject/left/PSM1/attention/0.png")).shape[:2] == (60, 80)


def test_hand_eye_of_either_file_form_gives_the_same_transform(tmp_path):
    import json

    from surgsync.clip import hand_eye_files_dict
    from surgsync.clip.calibration import DVRK_FLIP, read_hand_eye
    documents = hand_eye_files_dict("PSM1", factory.CAMERA_T_BASE)
    paths = {}
    for name, document in documents.items():
        paths[name] = tmp_path / name
        paths[name].write_text(json.dumps(document))
    # the base-frame layout of a dVRK file (as the dVRK writes it and the simulator too)
    flipped = (DVRK_FLIP @ factory.CAMERA_T_BASE).tolist()
    both = tmp_path / "both" / "PSM1-registration-dVRK.json"
    both.parent.mkdir()
    both.write_text(json.dumps({"name": "PSM1", "measured_cp": flipped,
                                "base-frame": {"reference-frame": "left", "transform": flipped}}))
    for path in list(paths.values()) + [both]:
        np.testing.assert_allclose(read_hand_eye(path), factory.CAMERA_T_BASE, atol=1e-12)


def test_missing_kinematics_is_flagged_and_warned_once(tmp_path, caplog):
    clip = factory.make_clip(tmp_path, frames=3)
    for index in (0, 2):
        path = clip / f"kinematic/PSM2/{index}.json"
        path.write_text(path.read_text().replace('"local_measured_cp"', '"elsewhere"'))
    assert run_reproject(tmp_path, clip, cameras=["left"]) == 0
    status = {(r["frame"], r["arm"]): r["status"] for r in read_tips(clip)}
    assert status[(0, "PSM2")] == status[(2, "PSM2")] == "no_kinematics" and status[(1, "PSM2")] == "visible"
    warnings = [r for r in caplog.records if "had no local_measured_cp kinematics" in r.getMessage()]
    assert len(warnings) == 1 and "2 tip projections" in warnings[0].getMessage()


def test_defaults_multiply_the_heatmap_with_the_rectified_grey_image(tmp_path):
    # the defaults: yaw-link point (for the dVRK tools, the reported pose's origin) on rectified images
    clip = factory.make_clip(tmp_path, frames=2)
    config = tmp_path / "c.yaml"
    config.write_text(yaml.safe_dump({"rectify": {"target_size": [80, 60]}, "reproject": {"sigma_px": [6, 6]}}))
    assert pipeline.main([str(clip), "--stages", "reproject", "--config", str(config), "--quiet",
                          "--workers", "1"]) == 0
    for index in range(2):
        folder = clip / "preprocess/reproject/left/PSM1"
        heatmap = cv2.imread(str(folder / f"heatmap/{index}.png"), cv2.IMREAD_GRAYSCALE).astype(np.float32) / 255
        grey = cv2.cvtColor(cv2.imread(str(clip / f"preprocess/rectify/left/{index}.png")), cv2.COLOR_BGR2GRAY)
        attention = cv2.imread(str(folder / f"attention/{index}.png"), cv2.IMREAD_GRAYSCALE)
        assert attention.shape == grey.shape == (60, 80)
        assert np.abs(attention.astype(int) - attention_image(heatmap, grey).astype(int)).max() <= 1
        assert attention.max() > 50  # the textured scene shows through


def test_unknown_tool_type_and_point_are_config_errors(tmp_path, capsys):
    clip = factory.make_clip(tmp_path, frames=1)
    assert run_reproject(tmp_path, clip, tool_types={"PSM1": "NO_SUCH_TOOL"}) == 1
    assert "unknown tool type 'NO_SUCH_TOOL'" in capsys.readouterr().err
    assert run_reproject(tmp_path, clip, point="jaw") == 1
    assert "reproject.point must be yaw_link or tip" in capsys.readouterr().err
    assert run_reproject(tmp_path, clip, image_space="warped") == 1
    assert "reproject.image_space must be one of raw, rectified, resized" in capsys.readouterr().err


def test_tool_types_precedence_config_then_clip_then_default():
    from surgsync.process.errors import ConfigError
    from surgsync.process.tools import resolve_tool_types
    meta = {"tool_types": {"PSM1": "SURGSYNC_SIM", "PSM2": None}}
    arms = ("PSM1", "PSM2")
    assert resolve_tool_types(None, "LARGE_NEEDLE_DRIVER_400006", meta, arms) == {
        "PSM1": "SURGSYNC_SIM", "PSM2": "LARGE_NEEDLE_DRIVER_400006"}
    assert resolve_tool_types({"PSM1": "PROGRASP_FORCEPS_400093"}, "LARGE_NEEDLE_DRIVER_400006", meta, arms) == {
        "PSM1": "PROGRASP_FORCEPS_400093", "PSM2": "LARGE_NEEDLE_DRIVER_400006"}
    assert resolve_tool_types(None, "CADIERE_FORCEPS_400049", None, arms) == {
        "PSM1": "CADIERE_FORCEPS_400049", "PSM2": "CADIERE_FORCEPS_400049"}
    with pytest.raises(ConfigError, match="must be null or a mapping"):
        resolve_tool_types(["SURGSYNC_SIM"], "LARGE_NEEDLE_DRIVER_400006", meta, arms)
