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
from surgsync.sim import true_tip_pixel

PEAK_TOLERANCE_PX = 3.0


@pytest.fixture(scope="module")
def sim_clip(tmp_path_factory):
    clip = factory.make_sim_clip(tmp_path_factory.mktemp("sim"), frames=4)
    assert validate_clip(clip) == []
    return clip


def test_heatmap_peak_is_within_3_px_of_the_true_tip_in_every_visible_frame(sim_clip, tmp_path):
    config = tmp_path / "sim.yaml"
    config.write_text("reproject: {save_attention: false, sigma_px: [6, 6]}\n")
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
