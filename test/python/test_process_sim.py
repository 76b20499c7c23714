"""The toolbox on a simulator clip: reprojection against the simulator's ground-truth tip pixel, and
sync_report's ground-truth synchronization error from the frames' time code."""
import cv2
import numpy as np
import pytest

import clip_factory as factory
from surgsync import sync_report
from surgsync.clip import RawClip, validate_clip
from surgsync.process import pipeline
from surgsync.process.reproject import read_tips
from surgsync.process.rectify import read_rectified
from surgsync.sim import true_tip_pixel
from surgsync.sim.ground_truth import load_camera, true_yaw_link_pixel

PEAK_TOLERANCE_PX = 3.0


@pytest.fixture(scope="module")
def sim_clip(tmp_path_factory):
    clip = factory.make_sim_clip(tmp_path_factory.mktemp("sim"), frames=4)
    assert validate_clip(clip) == []
    return clip


def test_heatmap_peak_is_within_3_px_of_the_true_tip_in_every_visible_frame(sim_clip, tmp_path):
    config = tmp_path / "sim.yaml"
    # the tool-tip option on the raw images (the defaults, yaw link on rectified images, are tested below)
    config.write_text("reproject: {save_attention: false, sigma_px: [6, 6], image_space: raw, point: tip}\n")
    assert pipeline.main([str(sim_clip), "--stages", "reproject", "--config", str(config), "--quiet",
                          "--workers", "1"]) == 0
    raw = RawClip(sim_clip)
    checked = 0
    for row in read_tips(sim_clip):
        sample_ns = raw.time_syn(row["frame"])["kinematics"][row["arm"]]["local_measured_cp"]
        truth = true_tip_pixel(row["arm"], sample_ns, row["camera"])
        width, height = factory_size(raw, row["camera"])
        truth_visible = truth is not None and 0 <= truth[0] < width and 0 <= truth[1] < height
        assert (row["status"] == "visible") == truth_visible, row
        if not truth_visible:
            continue
        heatmap = cv2.imread(str(sim_clip / f"preprocess/reproject/{row['camera']}/{row['arm']}/heatmap/"
                                            f"{row['frame']}.png"), cv2.IMREAD_GRAYSCALE)
        peak_v, peak_u = np.unravel_index(np.argmax(heatmap), heatmap.shape)
        assert np.hypot(peak_u - truth[0], peak_v - truth[1]) <= PEAK_TOLERANCE_PX, row
        assert np.hypot(row["u_px"] - truth[0], row["v_px"] - truth[1]) < 0.01  # same model, same numbers
        checked += 1
    assert checked >= 8  # most of the 4 frames x 2 arms x 2 cameras see the tips


def rectified_truth(raw_pixel, camera, model):
    """The true raw pixel carried into the rectified image through OpenCV's own undistortion."""
    calibration = load_camera(camera)
    R, P = (model.R1, model.P1) if camera == "left" else (model.R2, model.P2)
    point = cv2.undistortPoints(np.array([[raw_pixel]], np.float64), calibration.camera_matrix,
                                np.asarray(calibration.distortion, float), R=R, P=P)
    return point.reshape(2)


def test_defaults_project_the_yaw_link_into_the_rectified_images(sim_clip, tmp_path):
    # the defaults (point yaw_link, image_space rectified, no tool_types): the simulator's tool
    # geometry comes from the clip's meta_data.json tool_types (SURGSYNC_SIM)
    assert RawClip(sim_clip).meta()["tool_types"]["PSM1"] == "SURGSYNC_SIM"
    config = tmp_path / "sim.yaml"
    config.write_text("reproject: {sigma_px: [6, 6]}\n")
    assert pipeline.main([str(sim_clip), "--stages", "reproject", "--config", str(config), "--quiet",
                          "--workers", "1", "--force"]) == 0
    raw, model = RawClip(sim_clip), read_rectified(sim_clip)
    checked = 0
    for row in read_tips(sim_clip):
        sample_ns = raw.time_syn(row["frame"])["kinematics"][row["arm"]]["local_measured_cp"]
        truth_raw = true_yaw_link_pixel(row["arm"], sample_ns, row["camera"])
        tip_raw = true_tip_pixel(row["arm"], sample_ns, row["camera"])
        if row["status"] != "visible":
            continue
        truth = rectified_truth(truth_raw, row["camera"], model)
        assert np.hypot(row["u_px"] - truth[0], row["v_px"] - truth[1]) < 0.05, row
        # the yaw-link point is not the tip: 9 mm back along the tool, several pixels in these views
        assert np.hypot(*np.subtract(truth, rectified_truth(tip_raw, row["camera"], model))) > 2.0, row
        folder = sim_clip / f"preprocess/reproject/{row['camera']}/{row['arm']}"
        heatmap = cv2.imread(str(folder / f"heatmap/{row['frame']}.png"), cv2.IMREAD_GRAYSCALE)
        assert heatmap.shape == (model.height, model.width)
        peak_v, peak_u = np.unravel_index(np.argmax(heatmap), heatmap.shape)
        assert np.hypot(peak_u - truth[0], peak_v - truth[1]) <= PEAK_TOLERANCE_PX, row
        # attention = heatmap times the *rectified* grey image (not the raw one)
        grey = cv2.cvtColor(cv2.imread(str(sim_clip / f"preprocess/rectify/{row['camera']}/{row['frame']}.png")),
                            cv2.COLOR_BGR2GRAY).astype(np.float32)
        attention = cv2.imread(str(folder / f"attention/{row['frame']}.png"), cv2.IMREAD_GRAYSCALE)
        expected = np.clip(np.rint(heatmap.astype(np.float32) / 255.0 * grey), 0, 255)
        assert np.abs(attention.astype(np.float32) - expected).max() <= 2.0  # heatmap PNG is 8-bit
        checked += 1
    assert checked >= 8


def test_resized_clip_reprojects_within_1_px_of_the_truth_at_the_new_scale(sim_clip, tmp_path):
    config = tmp_path / "resize.yaml"
    # no tool_types: the clip's meta_data.json names SURGSYNC_SIM
    config.write_text("resize: {scale: 0.5}\nreproject: {image_space: resized, save_attention: false}\n")
    assert pipeline.main([str(sim_clip), "--stages", "reproject", "--config", str(config), "--quiet",
                          "--workers", "1", "--force"]) == 0  # runs resize first
    raw = RawClip(sim_clip)
    checked = 0
    for row in read_tips(sim_clip):
        width, height = factory_size(raw, row["camera"])
        size = (round(width * 0.5), round(height * 0.5))
        assert cv2.imread(str(sim_clip / f"preprocess/resize/{row['camera']}/{row['frame']}.png")).shape[:2] \
            == (size[1], size[0])
        if row["status"] != "visible":
            continue
        sample_ns = raw.time_syn(row["frame"])["kinematics"][row["arm"]]["local_measured_cp"]
        truth = true_yaw_link_pixel(row["arm"], sample_ns, row["camera"], image_size=size)
        assert np.hypot(row["u_px"] - truth[0], row["v_px"] - truth[1]) <= 1.0, row
        checked += 1
    assert checked >= 8


def test_config_tool_types_override_the_clips_per_arm(sim_clip, tmp_path):
    # PSM1 set in the config (a dVRK tool: offset zero, so the reported pose, the jaw tip, is
    # projected); PSM2 not set: the clip's SURGSYNC_SIM (the yaw-link point)
    config = tmp_path / "override.yaml"
    config.write_text("reproject: {image_space: raw, save_heatmap: false, save_attention: false, "
                      "tool_types: {PSM1: LARGE_NEEDLE_DRIVER_400006}}\n")
    assert pipeline.main([str(sim_clip), "--stages", "reproject", "--config", str(config), "--quiet",
                          "--workers", "1", "--force"]) == 0
    raw = RawClip(sim_clip)
    checked = set()
    for row in read_tips(sim_clip):
        if row["status"] != "visible":
            continue
        sample_ns = raw.time_syn(row["frame"])["kinematics"][row["arm"]]["local_measured_cp"]
        truth = (true_tip_pixel if row["arm"] == "PSM1" else true_yaw_link_pixel)(row["arm"], sample_ns,
                                                                                  row["camera"])
        assert np.hypot(row["u_px"] - truth[0], row["v_px"] - truth[1]) < 0.01, row
        checked.add(row["arm"])
    assert checked == {"PSM1", "PSM2"}


def factory_size(raw, camera):
    calibration = raw.camera_calibration(camera)
    return calibration.width, calibration.height


def test_sync_report_measures_the_ground_truth_error_from_the_time_code(sim_clip, tmp_path):
    report, text, _ = sync_report.build_report(sim_clip, out_dir=tmp_path, plots=False)
    online = report["variants"]["online"]
    # Matched on header stamps, the kinematics look synchronized to within half a 1 kHz tick ...
    assert online["latency"]["per_topic"]["PSM1/measured_js"]["max_ms"] <= 0.5
    # ... but the image was captured SIM_LATENCY_NS before its stamp: the true error is that latency.
    truth = online["ground_truth_error"]["per_topic"]
    latency_ms = factory.SIM_LATENCY_NS / 1e6
    assert truth["PSM1/measured_js"]["mean_ms"] == pytest.approx(latency_ms, abs=0.5)
    assert truth["image_right"]["max_ms"] == 0.0  # genlocked pair, one capture time
    assert "ground-truth synchronization error" in text
