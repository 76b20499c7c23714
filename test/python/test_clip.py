"""Round trips of the raw clip writer through its reader and validator, and each rule violation."""
import json
import math

import numpy as np
import pytest

from surgsync.clip import (CameraCalibration, ClipExistsError, ClipFormatError, ClipWriter, RawClip,
                           Variant, errors, hand_eye_files_dict, kinematic_record, meta_data_record,
                           next_clip_dir, parse_kinematic_record, read_hand_eye, stamp_from_dict,
                           stamp_to_dict, time_syn_record, validate_clip)
from surgsync.clip import schema

T0_NS = 1_700_000_000_123_456_789
PERIOD_NS = 33_333_333


def calibration(name, tx=0.0):
    K = np.array([[800.0, 0, 320], [0, 800.0, 240], [0, 0, 1]])
    P = np.hstack([K, [[-800.0 * tx], [0], [0]]])
    return CameraCalibration(width=64, height=48, camera_name=name, K=K, D=np.zeros(5), R=np.eye(3), P=P,
                             T_stereo=np.array([-tx, 0.0, 0.0]))


def arm_topics(arm, t):
    joints = {"position": [t + k for k in range(schema.JOINT_COUNT[arm])],
              "velocity": [0.1] * schema.JOINT_COUNT[arm], "effort": [0.0] * schema.JOINT_COUNT[arm]}
    pose = {"position": [0.01 * t, -0.02, 0.1], "orientation": [0.0, 0.0, math.sin(t), math.cos(t)]}
    topics = {"measured_js": joints, "setpoint_js": joints, "measured_cp": pose, "setpoint_cp": pose,
              "local_measured_cp": pose, "measured_cv": {"linear": [0.1, 0.2, 0.3], "angular": [0, 0, 1e-3]}}
    if arm.startswith("PSM"):
        topics["jaw_measured_js"] = {"position": [0.5]}
        topics["jaw_setpoint_js"] = {"position": [0.6]}
    return topics


def write_clip(data_root, dataset="online_test", frames=3, side=False):
    variant = Variant.from_dataset_name(dataset)
    with ClipWriter.create(data_root, dataset) as writer:
        for i in range(frames):
            left_ns = T0_NS + i * PERIOD_NS
            images = {s: np.full((48, 64, 3), 10 * i, np.uint8) for s in (["left", "right"] + (["side"] if side else []))}
            kin = {arm: kinematic_record(arm, arm_topics(arm, i / 30), 1000.0) for arm in schema.REQUIRED_ARMS}
            stamps = {arm: {topic: left_ns + 200_000 for topic in arm_topics(arm, 0)} for arm in schema.REQUIRED_ARMS}
            image_stamps = {"left": left_ns, "right": left_ns + 1000}
            if side:
                image_stamps["side"] = left_ns - 5_000_000
            writer.write_frame(i, kinematics=kin, time_syn=time_syn_record(image_stamps, stamps),
                               contact={"PSM1": i % 2}, images=images)
        writer.write_calibration(calibration("left"), calibration("right", tx=0.005))
        writer.write_hand_eye(hand_eye_files_dict("PSM1", np.eye(4)))
        writer.finalize(meta_data_record(user_id="2", skill_level="Novice", case_type="Ex-vivo",
                                         tools={"PSM1": "Large_Needle_Driver"}, failure=[[0, 1]], task="peg"))
    assert writer.path.parent.name == dataset and variant
    return writer.path


def codes(clip):
    return {issue.code for issue in validate_clip(clip)}


def test_written_clip_validates_and_reads_back(tmp_path):
    clip = write_clip(tmp_path, side=True)
    assert validate_clip(clip) == []
    raw = RawClip(clip)
    assert raw.variant is Variant.ONLINE and raw.indices == [0, 1, 2]
    assert raw.streams() == ["left", "right", "side"]
    assert raw.read_image("left", 2).shape == (48, 64, 3) and raw.read_image("left", 2)[0, 0, 0] == 20
    ts = raw.time_syn(1)
    assert ts["images"]["left"] == T0_NS + PERIOD_NS and ts["images"]["side"] == T0_NS + PERIOD_NS - 5_000_000
    assert ts["kinematics"]["PSM1"]["jaw_measured_js"] == T0_NS + PERIOD_NS + 200_000
    kin = raw.kinematics("PSM2", 1)
    assert kin["measured_frequency"] == 1000.0 and kin["jaw"]["measured_data"]["position"] == [0.5]
    cp = kin["arm"]["measured_data"]["measured_cp"]
    assert cp["velocity"] == [0.1, 0.2, 0.3, 0, 0, 1e-3]
    assert cp["orientation"][3] == math.cos(1 / 30)  # floats round-trip exactly
    assert "jaw" not in json.loads((clip / "kinematic/ECM/0.json").read_text())[0]
    assert raw.contact(1) == {"PSM1": 1, "PSM2": 0} and raw.phase(0) is None and raw.step(2) is None
    assert raw.meta()["tool"] == {"PSM1": "Large_Needle_Driver", "PSM2": None}
    assert raw.camera_calibration("right").baseline_m == pytest.approx(0.005)
    stereo = json.loads((clip / "camera_calibration/stereo_calib_params.json").read_text())
    assert stereo["baseline_m"] == pytest.approx(0.005)


def test_offline_variant_uses_side1(tmp_path):
    clip = write_clip(tmp_path, dataset="offline_data", side=True)
    assert (clip / "image/side1/0.png").exists() and not (clip / "image/side").exists()
    assert validate_clip(clip) == []
    (clip / "image/side").mkdir()
    assert "E_SIDE_FOLDER" in codes(clip)


def test_next_clip_index_never_reuses_a_folder(tmp_path):
    first = write_clip(tmp_path)
    second = next_clip_dir(tmp_path, "online_test")
    assert (first.name, second.name) == ("0", "1")
    with pytest.raises(ClipExistsError):
        ClipWriter(first)
    with pytest.raises(ClipFormatError, match="must start with 'online' or 'offline'"):
        next_clip_dir(tmp_path, "session")


def test_resume_continues_an_unfinished_clip_only_when_asked(tmp_path):
    path = next_clip_dir(tmp_path, "offline_data")
    writer = ClipWriter(path)
    writer.write_frame(0, kinematics={}, time_syn=time_syn_record({"left": T0_NS}, {}), contact={})
    with pytest.raises(ClipExistsError, match="unfinished clip"):
        ClipWriter(path)
    assert ClipWriter(path, resume=True).complete_frames() == {0}


@pytest.mark.parametrize("damage, code", [
    (lambda c: (c / "time_syn/1.json").rename(c / "time_syn/01.json"), "E_PADDED_INDEX"),
    (lambda c: [(c / f / "2.json").unlink() for f in schema.FRAME_FOLDERS if not f.startswith("image")]
     and [(c / f / "2.png").unlink() for f in ("image/left", "image/right", "image/side")], None),
    (lambda c: (c / "kinematic/PSM1/1.json").unlink(), "E_INDEX_MISMATCH"),
    (lambda c: (c / "image/left/.5.png.tmp").write_bytes(b""), "E_PARTIAL_FILE"),
    (lambda c: (c / ".recording_in_progress").write_text(""), "E_IN_PROGRESS"),
    (lambda c: (c / "annotation/contact_detection/0.json").write_text('{"PSM1": null, "PSM2": 0}'), "E_CONTACT"),
    (lambda c: (c / "annotation/phase/0.json").write_text('{"phase": "None"}'), "E_LABEL"),
    (lambda c: (c / "kinematic/ECM/0.json").write_text('[{"joints": []}]'), "E_KINEMATIC_FORMAT"),
    (lambda c: (c / "kinematic/PSM1/0.json").write_text(
        (c / "kinematic/PSM1/0.json").read_text().replace("0.5", "NaN", 1)), "E_NON_FINITE"),
    (lambda c: (c / "time_syn/0.json").write_text('{"Kinematics_set_1": {}}'), "E_TIME_SYN"),
    (lambda c: (c / "camera_calibration/right.yaml").write_text(
        "\n".join(l for l in (c / "camera_calibration/right.yaml").read_text().splitlines()
                  if not l.startswith(("R_stereo", "T_stereo", "  ")))), "E_CALIBRATION"),
    (lambda c: (c / "hand_eye_calibration/PSM1-registration-dVRK.json").unlink()
     or (c / "hand_eye_calibration/PSM1-registration-open-cv.json").unlink()
     or (c / "hand_eye_calibration").rmdir(), "E_HAND_EYE"),
    (lambda c: (c / "meta_data.json").write_text('{"user_id": "1", "failure": [[1]], "recovery": []}'), "E_META"),
    (lambda c: (c / "image/right/1.png").write_bytes(__import__("cv2").imencode(".png", np.zeros((48, 64), np.uint8))[1].tobytes()),
     "E_IMAGE_FORMAT"),
    (lambda c: (c / "image/right/1.png").write_bytes(__import__("cv2").imencode(".png", np.zeros((40, 64, 3), np.uint8))[1].tobytes()),
     "E_IMAGE_SIZE"),
])
def test_validator_reports_each_violation(tmp_path, damage, code):
    clip = write_clip(tmp_path, side=True)
    damage(clip)
    found = codes(clip)
    if code is None:  # a whole frame removed at the end: still valid
        assert found == set()
    else:
        assert code in found, found


def test_index_gap_is_an_error(tmp_path):
    clip = write_clip(tmp_path)
    for folder in schema.FRAME_FOLDERS:
        for path in (clip / folder).glob("1.*"):
            path.unlink()
    assert "E_INDEX_GAP" in codes(clip)


def test_time_syn_window_and_stamp_conversion():
    assert stamp_from_dict(stamp_to_dict(T0_NS)) == T0_NS
    assert stamp_to_dict(1_500_000_001) == {"sec": 1, "nsec": 500_000_001}
    with pytest.raises(ClipFormatError, match="within 2.1 s"):
        time_syn_record({"left": T0_NS}, {"PSM1": {"measured_js": T0_NS + 2_200_000_000}})
    with pytest.raises(ClipFormatError, match="master clock"):
        time_syn_record({"right": T0_NS}, {})


def test_kinematic_record_rejects_nan_and_bad_quaternion():
    topics = arm_topics("PSM1", 0)
    topics["measured_js"] = dict(topics["measured_js"], position=[float("nan")] * 6)
    with pytest.raises(ClipFormatError, match="NaN"):
        kinematic_record("PSM1", topics)
    with pytest.raises(ClipFormatError, match="expected 4"):
        kinematic_record("PSM1", {"measured_cp": {"position": [0, 0, 0], "orientation": [0, 0, 1]}})
    with pytest.raises(ClipFormatError, match="unknown arm"):
        kinematic_record("PSM9", {})


def test_reader_accepts_released_placement_of_jaw_and_frequency():
    released = [{"arm": {"measured_data": {}, "jaw": {"measured_data": {"position": [0.2]}},
                         "measured_frequency": 998.0}}]
    parsed = parse_kinematic_record(released)
    assert parsed["jaw"]["measured_data"]["position"] == [0.2] and parsed["measured_frequency"] == 998.0
    assert "jaw" not in parsed["arm"]


def test_meta_data_vocabulary():
    with pytest.raises(ClipFormatError, match="released vocabulary"):
        meta_data_record(skill_level="Beginner")
    assert meta_data_record()["operator_skill_level"] is None


def test_hand_eye_reader_accepts_both_files_and_bare_fragment(tmp_path):
    matrix = np.array([[0, -1, 0, 0.01], [1, 0, 0, 0.02], [0, 0, 1, 0.1], [0, 0, 0, 1]], float)
    for name, doc in hand_eye_files_dict("PSM2", matrix).items():
        (tmp_path / name).write_text(json.dumps(doc))
        assert np.allclose(read_hand_eye(tmp_path / name), matrix)
    bare = json.dumps(hand_eye_files_dict("PSM2", matrix)["PSM2-registration-open-cv.json"])[1:-1]
    (tmp_path / "bare.json").write_text(bare)
    assert np.allclose(read_hand_eye(tmp_path / "bare.json"), matrix)
    # The dVRK variant in the base-frame layout of the dVRK's own files is told apart by its name.
    flipped = np.diag([-1.0, -1.0, 1, 1]) @ matrix
    (tmp_path / "PSM2-registration-dVRK.json").write_text(
        json.dumps({"base-frame": {"reference-frame": "cam", "transform": flipped.tolist()}}))
    assert np.allclose(read_hand_eye(tmp_path / "PSM2-registration-dVRK.json"), matrix)


def test_errors_filter_keeps_only_errors(tmp_path):
    clip = write_clip(tmp_path)
    (clip / "kinematic/ECM/0.json").write_text(json.dumps(kinematic_record("ECM", {"measured_js": {"position": [1, 2]}})))
    issues = validate_clip(clip)
    assert {i.code for i in issues} == {"W_JOINT_COUNT"} and errors(issues) == []


def test_command_line_reports_findings_and_exit_status(tmp_path):
    import subprocess
    import sys as _sys
    clip = write_clip(tmp_path)
    env_path = str(__import__("pathlib").Path(__file__).resolve().parents[2] / "src")
    run = lambda: subprocess.run([_sys.executable, "-m", "surgsync.clip", str(clip)], capture_output=True,  # noqa: E731
                                 text=True, env={"PYTHONPATH": env_path, "PATH": "/usr/bin:/bin"})
    ok = run()
    assert ok.returncode == 0 and ok.stdout.strip().endswith("valid") and ok.stderr == ""
    (clip / "annotation/phase/0.json").write_text('{"phase": "None"}')
    bad = run()
    assert bad.returncode == 1 and "E_LABEL" in bad.stdout and "1 errors" in bad.stdout


def test_left_stamps_going_back_are_an_error(tmp_path):
    clip = write_clip(tmp_path)
    first, last = (clip / "time_syn/0.json").read_text(), (clip / "time_syn/2.json").read_text()
    (clip / "time_syn/0.json").write_text(last)
    (clip / "time_syn/2.json").write_text(first)
    messages = [i.message for i in validate_clip(clip) if i.code == "E_STAMP_ORDER"]
    assert messages and "go backwards or repeat at frame 1" in messages[0]
