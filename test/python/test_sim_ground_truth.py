"""Ground-truth queries, the shipped calibration files and the publish-log reader."""
import json
import struct

import numpy as np
import pytest
import yaml

from surgsync.sim import calibration, ground_truth, publish_log
from surgsync.sim.trajectory import DEFAULT_SEED, PSMS

EPOCH_NS = 1_796_000_000_000_000_000


def _numbers_equal(a, b, where):
    """Structures equal, numbers to 1e-12 (the generator's last bits may differ per CPU)."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and a.keys() == b.keys(), where
        for key in a:
            _numbers_equal(a[key], b[key], f"{where}/{key}")
    elif isinstance(a, list):
        assert isinstance(b, list) and len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b)):
            _numbers_equal(x, y, f"{where}[{i}]")
    elif isinstance(a, float) or isinstance(b, float):
        assert a == pytest.approx(b, abs=1e-12), where
    else:
        assert a == b, where


def test_shipped_config_is_what_the_generator_writes(tmp_path):
    calibration.write_default_config(tmp_path)
    for rel in ["calibration/left.yaml", "calibration/right.yaml", "calibration/side.yaml",
                "calibration/stereo_calib_params.json"] + [
                    f"hand_eye/{arm}-registration-{v}.json" for arm in PSMS
                    for v in ("open-cv", "dVRK")]:
        load = json.loads if rel.endswith(".json") else yaml.safe_load
        _numbers_equal(load((tmp_path / rel).read_text()),
                       load((calibration.CONFIG_DIR / rel).read_text()), rel)


def test_python_defaults_match_the_node_parameters():
    params = ground_truth.simulator_parameters()
    assert params["dvrk_sim"]["seed"] == DEFAULT_SEED == params["camera_sim"]["seed"]
    assert params["camera_sim"]["arms"] == params["dvrk_sim"]["arms"]
    assert 0.05 < params["dvrk_sim"]["tissue_depth_m"] < 0.2


def test_stereo_files_agree():
    left = ground_truth.load_camera("left")
    right = ground_truth.load_camera("right")
    stereo = json.loads((calibration.CONFIG_DIR / "calibration/stereo_calib_params.json").read_text())
    baseline = -right.projection[0, 3] / right.projection[0, 0]
    assert baseline == pytest.approx(stereo["baseline_m"]) and baseline > 0
    np.testing.assert_allclose(np.array(stereo["T"]).ravel(), right.translation_from_left_m)
    np.testing.assert_allclose(stereo["cameraMatrixL"], left.camera_matrix)
    # a point seen by both satisfies the epipolar constraint x_R^T F x_L = 0 (undistorted pixels)
    point = np.array([0.01, -0.02, 0.1])
    x_l = left.camera_matrix @ (point / point[2])
    p_r = right.rotation_from_left @ point + right.translation_from_left_m
    x_r = right.camera_matrix @ (p_r / p_r[2])
    assert abs(x_r @ np.array(stereo["F"]) @ x_l) < 1e-9


def test_dvrk_hand_eye_is_the_flipped_open_cv_one():
    for arm in PSMS:
        open_cv = calibration.load_hand_eye(calibration.hand_eye_path(arm))
        dvrk = json.loads(calibration.hand_eye_path(arm, variant="dVRK").read_text())
        assert dvrk["name"] == arm
        np.testing.assert_allclose(dvrk["measured_cp"], calibration.DVRK_FLIP @ open_cv)
        np.testing.assert_allclose(dvrk["base-frame"]["transform"], dvrk["measured_cp"])


def test_hand_eye_reader_accepts_the_bare_fragment_and_rejects_garbage(tmp_path):
    full = json.loads(calibration.hand_eye_path("PSM1").read_text())
    bare = tmp_path / "bare.json"
    bare.write_text(json.dumps(full)[1:-1])
    np.testing.assert_array_equal(calibration.load_hand_eye(bare),
                                  calibration.load_hand_eye(calibration.hand_eye_path("PSM1")))
    bad = tmp_path / "bad.json"
    bad.write_text('{"base-frame": {}}')
    with pytest.raises(calibration.CalibrationError, match="malformed"):
        calibration.load_hand_eye(bad)


def test_tips_stay_in_view_and_scale_with_the_image():
    for arm in PSMS:
        for k in range(0, 60_000, 500):
            u, v = ground_truth.true_tip_pixel(arm, EPOCH_NS + k * 1_000_000, "left")
            assert 0 <= u < 1920 and 0 <= v < 1080
        full = ground_truth.true_tip_pixel(arm, EPOCH_NS, "side")
        half = ground_truth.true_tip_pixel(arm, EPOCH_NS, "side", image_size=(960, 540))
        assert half == pytest.approx((full[0] / 2, full[1] / 2))


def test_right_camera_sees_the_tip_shifted_by_the_disparity():
    tip = ground_truth.true_tip_camera_m("PSM1", EPOCH_NS, "left")
    u_left, _ = ground_truth.true_tip_pixel("PSM1", EPOCH_NS, "left")
    u_right, _ = ground_truth.true_tip_pixel("PSM1", EPOCH_NS, "right")
    assert u_left - u_right == pytest.approx(1100.0 * 0.005 / tip[2], rel=0.05)


def test_contact_happens_a_few_times_per_ten_seconds():
    for arm in PSMS:
        states = np.array([ground_truth.in_contact(arm, EPOCH_NS + k * 10_000_000)
                           for k in range(6000)])  # 60 s at 100 Hz
        rises = int(np.sum(states[1:] & ~states[:-1]))
        assert 6 <= rises <= 30, (arm, rises)


def test_unknown_camera_and_arm_are_clear_errors():
    with pytest.raises(ground_truth.GroundTruthError, match="unknown camera"):
        ground_truth.true_tip_pixel("PSM1", 0, "top")
    with pytest.raises(ground_truth.GroundTruthError, match="no tool"):
        ground_truth.true_tip_pixel("ECM", 0, "left")


def _log_bytes(topics, records, tail=b"", version=publish_log.VERSION):
    header = publish_log.MAGIC + struct.pack("<II", version, len(topics))
    for topic in topics:
        header += struct.pack("<H", len(topic)) + topic.encode()
    # version 2 records: the four fields of version 1, then pixel_ns (= sample_ns), loop_index -1
    packed = (struct.pack("<Iqqq", *r) if version == 1 else struct.pack("<Iqqqqi", *r, r[2], -1)
              for r in records)
    return header + b"".join(packed) + tail


@pytest.mark.parametrize("version", [1, 2])
def test_publish_log_reader(tmp_path, version):
    path = tmp_path / "log.bin"
    records = [(0, 100, 100, 150), (1, 100, 100, 160), (0, 0, 200, 250), (0, 300, 300, 350)]
    path.write_bytes(_log_bytes(["/PSM1/measured_cp", "/PSM1/measured_js"], records, b"\x01\x02",
                                version))
    log = publish_log.read_publish_log(path)
    assert list(log.topic_records("/PSM1/measured_cp")["pixel_ns"]) == [100, 200, 300]
    assert list(log.records["loop_index"]) == [-1] * 4
    assert log.topics == ("/PSM1/measured_cp", "/PSM1/measured_js")
    assert log.truncated_bytes == 2
    assert log.counts() == {"/PSM1/measured_cp": 3, "/PSM1/measured_js": 1}
    assert list(log.topic_records("/PSM1/measured_cp")["sample_ns"]) == [100, 200, 300]
    assert log.nearest_stamp_ns("/PSM1/measured_cp", 210) == 300  # the zero stamp is skipped
    assert log.nearest_stamp_ns("/PSM1/measured_cp", 210, published_before_wall_ns=300) == 100
    with pytest.raises(KeyError, match="not in publish log"):
        log.topic_records("/ECM/measured_cp")


def test_publish_log_rejects_other_files_and_versions(tmp_path):
    other = tmp_path / "other.bin"
    other.write_bytes(b"hello world, not a log")
    with pytest.raises(publish_log.PublishLogError, match="magic"):
        publish_log.read_publish_log(other)
    newer = tmp_path / "newer.bin"
    newer.write_bytes(publish_log.MAGIC + struct.pack("<II", 9, 0))
    with pytest.raises(publish_log.PublishLogError, match="version 9"):
        publish_log.read_publish_log(newer)


def test_replayed_frame_truth_comes_from_the_stamp_and_is_checked_by_the_time_code(tmp_path):
    # camera_sim replaying a 2-frame JPEG loop at 10 Hz: frame k shows the capture time of loop
    # frame (k - base) mod 2; its true capture time is its own (the stamp's, 20 ms earlier).
    topic = "/endoscope/left/image_raw/compressed"
    base_ns, period_ns, latency_ns = 1_000_000_000, 100_000_000, 20_000_000
    header = publish_log.MAGIC + struct.pack("<II", 2, 1) + struct.pack("<H", len(topic)) + topic.encode()
    body = b""
    for k in range(5):
        t_c = base_ns + k * period_ns
        body += struct.pack("<Iqqqqi", 0, t_c + latency_ns, t_c, t_c + latency_ns,
                            base_ns + (k % 2) * period_ns, k % 2)
    path = tmp_path / "replay.bin"
    path.write_bytes(header + body)
    log = publish_log.read_publish_log(path)
    stamp_ns = base_ns + 3 * period_ns + latency_ns
    assert log.true_capture_ns(topic, stamp_ns) == base_ns + 3 * period_ns
    assert log.true_capture_ns(topic, stamp_ns, pixel_ns=base_ns + period_ns) == base_ns + 3 * period_ns
    with pytest.raises(publish_log.FrameTruthError, match="shows time code"):
        log.true_capture_ns(topic, stamp_ns, pixel_ns=base_ns)  # loop frame 0's pixels: wrong frame
    with pytest.raises(publish_log.FrameTruthError, match="no frame stamped"):
        log.true_capture_ns(topic, stamp_ns + 1)
