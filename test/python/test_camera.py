"""surgsync.camera: gscam parameter handling, buffer layout, stamps, camera_info URLs, and the
GStreamer capture itself on videotestsrc pipelines (no camera, no ROS)."""
import pathlib

import pytest

from surgsync import params as node_params
from surgsync.camera import camera_info, frames
from surgsync.camera.capture import CaptureError, EndOfStream, GstCapture
from surgsync.camera.params import CameraConfig, CameraConfigError

REPO = pathlib.Path(__file__).resolve().parents[2]
DEFAULTS = node_params.load_defaults(REPO / "config/gst_camera.yaml")
TEST_YAML = REPO / "test/data/camera_info_320x240.yaml"


def config(env=None, **overrides):
    return CameraConfig.from_params({**DEFAULTS, **overrides}, env or {})


def test_pipeline_from_param_wins_over_env():
    cfg = config(env={"GSCAM_CONFIG": "v4l2src"}, gscam_config="videotestsrc ! videoconvert !")
    assert (cfg.gscam_config, cfg.config_source) == ("videotestsrc ! videoconvert", "param")
    cfg = config(env={"GSCAM_CONFIG": "videotestsrc"})
    assert (cfg.gscam_config, cfg.config_source) == ("videotestsrc", "env")


@pytest.mark.parametrize("overrides, message", [
    ({}, "set ~gscam_config or the GSCAM_CONFIG"),
    ({"gscam_config": "videotestsrc ! appsink"}, "must not contain an appsink"),
    ({"gscam_config": "videotestsrc", "image_encoding": "yuv422"}, "is not one of"),
    ({"gscam_config": "videotestsrc", "start_timeout_s": 0}, "start_timeout_s must be positive"),
    ({"gscam_config": "videotestsrc", "max_queued_frames": 0}, "at least 1")])
def test_bad_parameters_are_one_clear_error(overrides, message):
    with pytest.raises(CameraConfigError, match=message):
        config(**overrides)


@pytest.mark.parametrize("encoding, caps", [("rgb8", "format=RGB"), ("bgr8", "format=BGR"),
                                            ("mono8", "format=GRAY8"), ("jpeg", "image/jpeg")])
def test_pipeline_description_ends_in_the_appsink(encoding, caps):
    cfg = config(gscam_config="videotestsrc", image_encoding=encoding, sync_sink=False)
    description = cfg.pipeline_description()
    assert description.startswith("videotestsrc ! appsink name=surgsync_sink")
    assert caps in description and "sync=false" in description


def test_packed_rows_strips_gstreamer_row_padding():
    # 3 px x 2 rows of BGR: 9 bytes per row, padded to 12 by GStreamer.
    row0, row1 = bytes(range(9)), bytes(range(9, 18))
    padded = row0 + b"\0\0\0" + row1 + b"\0\0\0"
    assert frames.packed_rows(padded, 3, 2, 3) == (row0 + row1, 9)
    assert frames.packed_rows(row0 + row1, 3, 2, 3) == (row0 + row1, 9)
    with pytest.raises(frames.FrameError, match="does not fit 3x2"):
        frames.packed_rows(padded[:-1], 3, 2, 3)


def test_gst_stamp():
    assert frames.gst_stamp_ns(1_000, 50_000, 1_700_000_000_000_000_000) == 1_700_000_000_000_051_000
    with pytest.raises(frames.FrameError, match="no timestamp"):
        frames.gst_stamp_ns(-1, 0, 0)


def fake_package_path(name):
    return str(REPO) if name == "surgsync" else None


@pytest.mark.parametrize("url, expected", [
    ("", None),
    ("file:///calib/${NAME}.yaml", pathlib.Path("/calib/left.yaml")),
    ("file://${ROS_HOME}/camera_info/${NAME}.yaml", pathlib.Path("/home/ros/camera_info/left.yaml")),
    ("package://surgsync/test/data/x.yaml", REPO / "test/data/x.yaml")])
def test_resolve_url(url, expected):
    assert camera_info.resolve_url(url, "left", fake_package_path, ros_home="/home/ros") == expected


@pytest.mark.parametrize("url, message", [
    ("http://example/left.yaml", "only file:// and package://"),
    ("package://surgsync", "package://<package>/<path>"),
    ("package://nosuch/x.yaml", "package 'nosuch' not found")])
def test_resolve_url_rejects(url, message):
    with pytest.raises(camera_info.CameraInfoError, match=message):
        camera_info.resolve_url(url, "left", fake_package_path)


def test_load_calibration_and_fields():
    calib = camera_info.load_calibration(f"file://{TEST_YAML}", "left", fake_package_path)
    fields = camera_info.camera_info_fields(calib, 320, 240)
    assert (fields["width"], fields["height"], fields["distortion_model"]) == (320, 240, "plumb_bob")
    assert fields["K"] == [300.0, 0.0, 160.0, 0.0, 301.0, 120.0, 0.0, 0.0, 1.0]
    assert fields["D"] == [0.1, -0.05, 0.001, 0.002, 0.0] and len(fields["P"]) == 12
    assert camera_info.size_mismatch(calib, 320, 240) is None
    assert "calibration is 320x240 but frames are 640x480" in camera_info.size_mismatch(calib, 640, 480)


def test_blank_camera_info_has_the_frame_size():
    fields = camera_info.camera_info_fields(None, 640, 480)
    assert (fields["width"], fields["height"], fields["K"]) == (640, 480, [0.0] * 9)


def test_missing_or_bad_calibration_file(tmp_path):
    with pytest.raises(camera_info.CameraInfoError, match="does not exist"):
        camera_info.load_calibration(f"file://{tmp_path}/none.yaml", "left", fake_package_path)
    bad = tmp_path / "bad.yaml"
    bad.write_text("image_width: 10\nimage_height: 10\n")
    with pytest.raises(camera_info.CameraInfoError, match="camera_matrix"):
        camera_info.load_calibration(f"file://{bad}", "left", fake_package_path)


# --- the GStreamer capture on real (test-source) pipelines --------------------------------------

RED = "videotestsrc num-buffers={n} pattern=solid-color foreground-color=0xffff0000 ! " \
      "video/x-raw,width={w},height=4,framerate=30/1 ! videoconvert"


def capture_all(encoding, n=3, w=6):
    cfg = config(gscam_config=RED.format(n=n, w=w), image_encoding=encoding)
    got = []
    with GstCapture(cfg.pipeline_description(), start_timeout_s=10) as capture:
        with pytest.raises(EndOfStream):
            while True:
                frame = capture.pull(2.0)
                assert frame is not None, "no frame within 2 s"
                got.append(frame)
    return cfg, got


@pytest.mark.parametrize("encoding, red_pixel", [("bgr8", b"\x00\x00\xff"), ("rgb8", b"\xff\x00\x00")])
def test_capture_colour_order(encoding, red_pixel):
    cfg, got = capture_all(encoding)
    assert len(got) == 3
    frame = got[0]
    assert (frame.width, frame.height) == (6, 4)
    data, step = frames.packed_rows(frame.data, frame.width, frame.height, cfg.bytes_per_pixel)
    assert step == 18 and data == red_pixel * 24
    assert [f.pts_ns for f in got] == sorted(f.pts_ns for f in got) and got[0].pts_ns >= 0


def test_capture_padded_rows_and_mono():
    cfg, got = capture_all("bgr8", n=1, w=5)  # 15 bytes a row, padded to 16
    assert len(got[0].data) == 16 * 4
    assert frames.packed_rows(got[0].data, 5, 4, 3)[1] == 15
    cfg, got = capture_all("mono8", n=1, w=8)
    assert len(got[0].data) == 8 * 4


def test_capture_errors_are_clear():
    with pytest.raises(CaptureError, match="does not parse .*no element \"nosuchelement\""):
        GstCapture("videotestsrc ! nosuchelement ! appsink name=surgsync_sink").start()
    with pytest.raises(CaptureError, match="failed to start: .*Cannot identify device '/dev/surgsync_none'"):
        GstCapture("v4l2src device=/dev/surgsync_none ! videoconvert ! appsink name=surgsync_sink").start()


def test_capture_with_preroll_delivers_the_first_frame():
    cfg = config(gscam_config=RED.format(n=2, w=6), image_encoding="bgr8", preroll=True)
    with GstCapture(cfg.pipeline_description(), start_timeout_s=10, preroll=cfg.preroll) as capture:
        first = capture.pull(2.0)
    assert first is not None and first.pts_ns == 0
