"""latency_probe's library (surgsync.latency): the on-screen code rendered, photographed
synthetically and decoded; simulator frames; message pixels; statistics; the measurement session;
the latency file; the window (offscreen). No ROS master."""
import json
import os
import time

import cv2
import numpy as np
import pytest

from surgsync.latency import estimate, images, probe_code
from surgsync.latency.estimate import CameraLatency, LatencyFileError
from surgsync.latency.probe import (LatencyProbe, ProbeError, camera_topics, format_report,
                                   locked_rate_warnings)
from surgsync.latency.probe_code import (CodeFailure, CodeSource, ProbeCodeError, decode_display_time,
                                         render_screen_code, screen_layout, time_code_bits, time_from_bits)
from surgsync.sim.ground_truth import TIME_CODE_CELLS, encode_time_code

T_NS = 1_796_000_000_123_456_789
TIMES_NS = [0, 1, -1, T_NS, 2**63 - 1, -2**63, 1_796_000_000_987_654_321]
MS = 1_000_000


# --- the code's bits --------------------------------------------------------------------------

@pytest.mark.parametrize("t_ns", TIMES_NS)
def test_bits_are_the_simulator_stripes_cell_for_cell(t_ns):
    stripe = np.zeros((48, TIME_CODE_CELLS * 4, 3), np.uint8)
    encode_time_code(t_ns, stripe)
    cells = tuple(int(stripe[0, 4 * i + 2, 0] > 127) for i in range(TIME_CODE_CELLS))
    assert time_code_bits(t_ns) == cells
    assert time_from_bits(cells) == t_ns


def test_bits_with_a_flipped_cell_or_wrong_sync_are_rejected():
    bits = list(time_code_bits(T_NS))
    for i in (0, 9, 70, 87):
        damaged = list(bits)
        damaged[i] ^= 1
        assert time_from_bits(damaged) is None
    assert time_from_bits(bits[:-1]) is None


# --- rendering and decoding -------------------------------------------------------------------

@pytest.mark.parametrize("size", [(1920, 1080), (1280, 1024), (800, 600), (1080, 1920), (3840, 2160)])
def test_rendered_screen_decodes_exactly(size):
    for t_ns in TIMES_NS:
        decoded = decode_display_time(render_screen_code(t_ns, *size))
        assert decoded == probe_code.Decoded(t_ns, CodeSource.SCREEN)


def test_layout_keeps_a_quiet_zone_and_fits_the_screen():
    for width, height in [(1920, 1080), (1080, 1920), (640, 480), (68, 56)]:
        layout = screen_layout(width, height)
        x, y, w, h = layout.field_rect
        assert x >= layout.cell_px and y >= layout.cell_px
        assert x + w + layout.cell_px <= width and y + h + layout.cell_px <= height
    with pytest.raises(ValueError, match="too small for the code"):
        screen_layout(60, 40)


def _photograph(screen, corners, camera_size=(640, 480), *, blur_sigma=1.2, noise=6.0, gain=1.0,
                offset=0.0, gradient=0.0, jpeg_quality=70, bezel=True, seed=0):
    """A camera's view of `screen` (grey): the screen's corners land on `corners` (TL, TR, BR, BL),
    in front of a cluttered background, with a dark bezel; then optics and sensor effects."""
    rng = np.random.default_rng(seed)
    width, height = camera_size
    background = cv2.resize(rng.integers(0, 256, (height // 8, width // 8), dtype=np.uint8),
                            (width, height), interpolation=cv2.INTER_LINEAR)
    corners = np.float32(corners)
    if bezel:
        centre = corners.mean(axis=0)
        cv2.fillConvexPoly(background, np.int32(centre + 1.08 * (corners - centre)), 25)
    h, w = screen.shape
    source = np.float32([[0, 0], [w, 0], [w, h], [0, h]])
    warp = cv2.getPerspectiveTransform(source, corners)
    image = cv2.warpPerspective(screen, warp, (width, height), dst=background,
                                borderMode=cv2.BORDER_TRANSPARENT, flags=cv2.INTER_AREA)
    image = image.astype(np.float64)
    if blur_sigma:
        image = cv2.GaussianBlur(image, (0, 0), blur_sigma)
    ramp = np.linspace(1.0 - gradient, 1.0, width)[None, :]
    image = image * gain * ramp + offset + rng.normal(0.0, noise, image.shape)
    image = np.clip(image, 0, 255).astype(np.uint8)
    if jpeg_quality:
        ok, data = cv2.imencode(".jpg", image, [cv2.IMWRITE_JPEG_QUALITY, jpeg_quality])
        assert ok
        image = cv2.imdecode(data, cv2.IMREAD_GRAYSCALE)
    return image


FRONT = [[70, 40], [590, 50], [580, 440], [60, 430]]
OBLIQUE = [[150, 60], [560, 20], [600, 470], [120, 400]]  # perspective: the right side nearer
QUARTER = [[190, 130], [510, 140], [500, 370], [180, 360]]  # the screen ~1/4 of the image
PHOTOS = {
    "front": dict(corners=FRONT),
    "oblique": dict(corners=OBLIQUE),
    "quarter of the image": dict(corners=QUARTER),
    "upside down": dict(corners=[FRONT[2], FRONT[3], FRONT[0], FRONT[1]]),
    "rolled 90 degrees": dict(corners=[[520, 20], [540, 460], [120, 450], [100, 30]]),
    "mirrored": dict(corners=[FRONT[1], FRONT[0], FRONT[3], FRONT[2]]),
    "blurred": dict(corners=FRONT, blur_sigma=3.0),
    "noisy": dict(corners=OBLIQUE, noise=15.0),
    "dim, low contrast": dict(corners=FRONT, gain=0.35, offset=50.0),
    "bright, washed out": dict(corners=FRONT, gain=0.5, offset=120.0),
    "uneven lighting": dict(corners=OBLIQUE, gradient=0.6),
    "jpeg q30": dict(corners=FRONT, jpeg_quality=30),
    "no bezel": dict(corners=FRONT, bezel=False),
    "1080p camera": dict(corners=[[300, 120], [1650, 160], [1600, 980], [330, 1000]], camera_size=(1920, 1080)),
}


@pytest.mark.parametrize("name", list(PHOTOS))
def test_photographed_screen_decodes_exactly(name):
    screen = render_screen_code(T_NS, 1920, 1080)
    image = _photograph(screen, **PHOTOS[name])
    assert decode_display_time(image) == probe_code.Decoded(T_NS, CodeSource.SCREEN)


def test_photographs_of_many_times_decode_exactly():
    rng = np.random.default_rng(5)
    for k in range(20):
        t_ns = int(rng.integers(1_700_000_000, 2_000_000_000)) * 10**9 + int(rng.integers(0, 10**9))
        jitter = rng.uniform(-25, 25, (4, 2))
        image = _photograph(render_screen_code(t_ns, 1920, 1080), np.float32(OBLIQUE) + jitter, seed=k)
        assert probe_code.decode_display_time_ns(image) == t_ns


def test_colour_images_decode_too():
    image = _photograph(render_screen_code(T_NS, 1280, 720), FRONT)
    assert probe_code.decode_display_time_ns(cv2.cvtColor(image, cv2.COLOR_GRAY2BGR)) == T_NS
    assert probe_code.decode_display_time_ns(cv2.cvtColor(image, cv2.COLOR_GRAY2BGRA)) == T_NS


def test_a_frame_torn_between_two_codes_is_rejected_or_one_of_them():
    """A refresh (or a rolling shutter) caught mid-way: top rows of one code, the rest of the next.
    Never a third value."""
    t1, t2 = T_NS, T_NS + 16_666_667
    a, b = render_screen_code(t1, 1920, 1080), render_screen_code(t2, 1920, 1080)
    rejected = 0
    for tear_row in range(100, 1000, 50):
        torn = np.vstack([a[:tear_row], b[tear_row:]])
        try:
            assert probe_code.decode_display_time_ns(_photograph(torn, FRONT)) in (t1, t2)
        except ProbeCodeError as err:
            assert err.reason is CodeFailure.CHECK_FAILED, err
            assert "check failed" in str(err)
            rejected += 1
    assert rejected >= 5  # the tears through the changing bits


def test_an_image_without_a_code_says_where_to_point_the_camera():
    scene = np.random.default_rng(1).integers(0, 256, (480, 640), dtype=np.uint8)
    with pytest.raises(ProbeCodeError, match="point the camera at the screen; the code must fill "
                                             "at least 1/4 of the image") as info:
        decode_display_time(cv2.GaussianBlur(scene, (0, 0), 2))
    assert info.value.reason is CodeFailure.NOT_FOUND
    with pytest.raises(ProbeCodeError):
        decode_display_time(np.full((480, 640), 200, np.uint8))


def test_a_code_too_small_in_the_image_is_not_found():
    image = _photograph(render_screen_code(T_NS, 1920, 1080), [[300, 220], [340, 220], [340, 245], [300, 245]])
    with pytest.raises(ProbeCodeError):
        decode_display_time(image)


def test_bad_image_arrays_are_refused():
    for bad in (np.zeros((0, 0), np.uint8), np.zeros((10, 10), np.float32), np.zeros((4, 4, 2), np.uint8)):
        with pytest.raises(ValueError, match="8-bit grey, BGR or BGRA"):
            decode_display_time(bad)


# --- simulator frames -------------------------------------------------------------------------

def _sim_frame(t_ns, width, height, seed=0):
    image = np.random.default_rng(seed).integers(60, 230, (height, width, 3), dtype=np.uint8)
    encode_time_code(t_ns, image)
    return image


@pytest.mark.parametrize("size", [(320, 240), (1920, 1080)])
def test_simulator_frames_decode_by_their_stripe(size):
    for t_ns in TIMES_NS:
        frame = _sim_frame(t_ns, *size)
        assert decode_display_time(frame) == probe_code.Decoded(t_ns, CodeSource.STRIPE)
        assert decode_display_time(cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY)).t_ns == t_ns


def test_simulator_frames_through_the_message_readers():
    frame = _sim_frame(T_NS, 320, 240)
    grey = images.raw_image("bgr8", 240, 320, 960, frame.tobytes())
    assert probe_code.decode_display_time_ns(grey) == T_NS
    ok, jpeg = cv2.imencode(".jpg", frame, [cv2.IMWRITE_JPEG_QUALITY, 80])
    assert probe_code.decode_display_time_ns(images.jpeg_image(jpeg.tobytes())) == T_NS


# --- message pixels ---------------------------------------------------------------------------

def test_raw_encodings_give_the_grey_image():
    grey = np.random.default_rng(2).integers(0, 256, (6, 8), dtype=np.uint8)
    bgr = cv2.cvtColor(grey, cv2.COLOR_GRAY2BGR)
    padded = np.zeros((6, 30), np.uint8)
    padded[:, :24] = bgr.reshape(6, 24)
    cases = {
        ("mono8", 8): grey, ("bgr8", 24): bgr, ("rgb8", 24): bgr, ("bgr8", 30): padded,
        ("bgra8", 32): cv2.cvtColor(grey, cv2.COLOR_GRAY2BGRA),
        ("mono16", 16): np.stack([np.zeros_like(grey), grey], axis=2),  # little endian: high byte 2nd
        ("yuv422", 16): np.stack([np.full_like(grey, 128), grey], axis=2),  # UYVY: Y second
        ("yuv422_yuy2", 16): np.stack([grey, np.full_like(grey, 128)], axis=2),  # YUYV: Y first
    }
    for (encoding, step), pixels in cases.items():
        result = images.raw_image(encoding, 6, 8, step, np.ascontiguousarray(pixels).tobytes())
        np.testing.assert_array_equal(result, grey, err_msg=encoding)


def test_unreadable_messages_say_why():
    with pytest.raises(images.ImageError, match="encoding '32FC1' is not supported"):
        images.raw_image("32FC1", 2, 2, 16, bytes(32))
    with pytest.raises(images.ImageError, match="12 bytes of data, 24 expected"):
        images.raw_image("bgr8", 2, 4, 12, bytes(12))
    with pytest.raises(images.ImageError, match="row step"):
        images.raw_image("bgr8", 2, 4, 8, bytes(16))
    with pytest.raises(images.ImageError, match="could not be decoded"):
        images.jpeg_image(b"not a jpeg")


# --- statistics -------------------------------------------------------------------------------

def test_statistics_of_synthetic_latencies():
    rng = np.random.default_rng(3)
    latencies_ms = 35.0 + rng.uniform(0.0, 2.0, 5000)
    delays_ns = np.round(latencies_ms * MS).astype(np.int64) + 8_333_333  # + the display latency
    stats = estimate.summarize(delays_ns.tolist(), display_latency_ns=8_333_333)
    exact = (delays_ns - 8_333_333) / MS
    assert stats.n == 5000
    assert stats.latency_ms == pytest.approx(np.mean(exact), abs=1e-9)
    assert stats.std_ms == pytest.approx(np.std(exact, ddof=1), abs=1e-9)
    assert stats.p99_ms == pytest.approx(np.percentile(exact, 99), abs=1e-9)
    assert (stats.min_ms, stats.max_ms) == (pytest.approx(exact.min()), pytest.approx(exact.max()))
    assert abs(stats.latency_ms - 36.0) < 0.05 and abs(stats.std_ms - 2 / 12 ** 0.5) < 0.02
    assert stats.record() == CameraLatency(stats.latency_ms, stats.std_ms, stats.p99_ms, 5000)


def test_statistics_of_one_and_of_no_sample():
    one = estimate.summarize([36 * MS])
    assert (one.latency_ms, one.std_ms, one.p99_ms, one.n) == (36.0, 0.0, 36.0, 1)
    with pytest.raises(ValueError, match="no latency samples"):
        estimate.summarize([])


# --- the measurement session ------------------------------------------------------------------

TOPICS = {"left": "/endoscope/left/image_raw", "side": "/side/image_raw"}
START_NS = 1_796_000_000 * 10**9


def _feed(probe, camera, count, latency_ns, *, first_arrival_ns=START_NS + 2 * 10**9, period_ns=16_666_667,
          image=None):
    for k in range(count):
        t_c = START_NS + 10**9 + k * period_ns
        frame = image if image is not None else _sim_frame(t_c, 320, 240)
        probe.on_frame(camera, first_arrival_ns + k * period_ns, t_c + latency_ns, frame)


def test_session_measures_each_camera_and_ignores_frames_before_the_window():
    probe = LatencyProbe(TOPICS, START_NS)
    _feed(probe, "left", 5, 35 * MS, first_arrival_ns=START_NS)  # before the window: only seen
    probe.open_window(START_NS + 10**9)
    _feed(probe, "left", 30, 35 * MS)
    _feed(probe, "side", 20, 70 * MS)
    probe.on_frame("side", START_NS + 3 * 10**9, 0, _sim_frame(START_NS, 320, 240))  # stamp 0
    probe.on_unreadable("side", START_NS + 3 * 10**9)
    tallies = probe.tallies()
    assert (tallies["left"].seen, tallies["left"].received, tallies["left"].decoded) == (35, 30, 30)
    assert (tallies["side"].received, tallies["side"].decoded) == (22, 20)
    assert (tallies["side"].zero_stamp, tallies["side"].unreadable) == (1, 1)
    results = probe.results(display_latency_ns=0)
    assert results["left"].latency_ms == 35.0 and results["left"].n == 30
    assert results["side"].latency_ms == 70.0 and results["side"].std_ms == 0.0
    assert probe.results(5 * MS)["side"].latency_ms == 65.0
    report = format_report(results, tallies, 0.0, "test")
    assert "20/22 decoded (0 without a code, 0 failing the check, 1 unreadable, 1 stamped 0)" in report
    assert "display latency subtracted from every frame: 0.000 ms (test)" in report
    assert "[simulator stripe]" in report


def test_session_counts_rejected_frames_and_closes_its_window():
    probe = LatencyProbe({"left": TOPICS["left"]}, START_NS)
    probe.open_window(START_NS, START_NS + 10 * 10**9)
    _feed(probe, "left", 12, 35 * MS)
    t1, t2 = START_NS, START_NS + 16_666_667
    torn = np.vstack([render_screen_code(t1, 640, 480)[:260], render_screen_code(t2, 640, 480)[260:]])
    probe.on_frame("left", START_NS + 5 * 10**9, t2 + 35 * MS, torn)
    probe.on_frame("left", START_NS + 5 * 10**9, t2 + 35 * MS, np.full((240, 320), 128, np.uint8))
    probe.on_frame("left", START_NS + 11 * 10**9, t2, np.full((240, 320), 128, np.uint8))  # after the end
    tally = probe.tallies()["left"]
    assert (tally.received, tally.decoded, tally.check_failed, tally.not_found) == (14, 12, 1, 1)
    assert tally.counts_text() == "12/14 decoded (1 without a code, 1 failing the check)"
    probe.close_window(START_NS)
    probe.on_frame("left", START_NS + 6 * 10**9, t2, np.full((240, 320), 128, np.uint8))
    assert probe.tallies()["left"].received == 14


def test_session_errors_are_one_line_per_camera_with_the_fix():
    probe = LatencyProbe({"left": "/l", "right": "/r", "side": "/s", "extra": "/e"}, START_NS)
    probe.open_window(START_NS)
    assert probe.silence_errors(START_NS + 4 * 10**9) == []
    blank = np.full((240, 320), 90, np.uint8)
    _feed(probe, "left", 15, 35 * MS, image=blank)
    _feed(probe, "right", 3, 35 * MS)
    _feed(probe, "side", 20, -2 * MS)
    assert probe.silence_errors(START_NS + 5 * 10**9) == [
        "extra: no message on /e in 5 s: is the camera publishing? (rostopic hz /e; other names: "
        "--cameras extra=TOPIC)"]
    with pytest.raises(ProbeError) as info:
        probe.results()
    lines = info.value.lines
    assert len(lines) == 4 and str(info.value) == "\n".join(lines)
    assert lines[0].startswith("left: no decodable frame from /l, 0/15 decoded (15 without a code, "
                               "0 failing the check): point the camera at the screen: the code must "
                               "fill at least 1/4 of the image")
    assert lines[1].startswith("right: only 3/3 decoded") and "--duration-s" in lines[1]
    assert lines[2].startswith("side: mean latency -2.000 ms is negative: the images are stamped by "
                               "another clock than the display's")
    assert lines[3].startswith("extra: no message on /e")


def test_a_camera_locked_to_the_refresh_is_warned_about():
    free = estimate.summarize((35 * MS + np.linspace(0, 16_666_667, 200)).astype(np.int64).tolist())
    locked = estimate.summarize([35 * MS + (k % 3) * 100_000 for k in range(200)])
    warnings = locked_rate_warnings({"left": free, "side": locked}, 16_666_667)
    assert len(warnings) == 1 and warnings[0].startswith("side: std 0.082 ms is below the 4.8 ms")
    assert "mean may be off by up to +-8.3 ms" in warnings[0] and "75 or 144 Hz" in warnings[0]
    assert locked_rate_warnings({"side": locked}, None) == []  # no display: nothing to say
    report = format_report({"side": locked}, {"side": LatencyProbe({"side": "/s"}, 0).tallies()["side"]},
                           8.333, "half", warnings[:1])
    assert report.splitlines()[-1] == f"warning: {warnings[0]}"


def test_camera_topics_follow_the_recorders_conventions():
    assert camera_topics(["left", "right", "side"]) == {
        "left": "/endoscope/left/image_raw", "right": "/endoscope/right/image_raw", "side": "/side/image_raw"}
    assert camera_topics(["left right,side"], "/ecm/", "/usb", "compressed") == {
        "left": "/ecm/left/image_raw/compressed", "right": "/ecm/right/image_raw/compressed",
        "side": "/usb/image_raw/compressed"}
    assert camera_topics(["scope=/cam/image_raw"]) == {"scope": "/cam/image_raw"}
    for entries, message in [(["front"], "unknown camera 'front': give its topic"),
                             (["left", "left"], "given twice"), ([], "no camera given"),
                             (["=/x"], "bad camera entry"), (["x="], "bad camera entry")]:
        with pytest.raises(ValueError, match=message):
            camera_topics(entries)


# --- the latency file -------------------------------------------------------------------------

RECORDS = {"left": CameraLatency(36.0123456, 0.5811, 36.98, 298), "right": CameraLatency(35.9, 0.6, 37.0, 300),
           "side": CameraLatency(71.0, 0.0, 71.0, 1)}


def test_latency_file_round_trip(tmp_path):
    path = estimate.write_latency_file(tmp_path / "sub" / "latency.json", RECORDS)
    assert json.loads(path.read_text()) == {
        "left": {"latency_ms": 36.012, "std_ms": 0.581, "p99_ms": 36.98, "n": 298},
        "right": {"latency_ms": 35.9, "std_ms": 0.6, "p99_ms": 37.0, "n": 300},
        "side": {"latency_ms": 71.0, "std_ms": 0.0, "p99_ms": 71.0, "n": 1}}
    assert estimate.read_latency_file(path) == {"left": 36.012, "right": 35.9, "side": 71.0}
    assert estimate.read_latency_records(path)["left"] == CameraLatency(36.012, 0.581, 36.98, 298)
    assert sorted(p.name for p in path.parent.iterdir()) == ["latency.json"]  # no temp file left
    estimate.write_latency_file(path, {"left": RECORDS["left"]})  # replaced as a whole
    assert list(estimate.read_latency_file(path)) == ["left"]


def test_latency_file_ignores_extra_keys_of_an_entry(tmp_path):
    path = tmp_path / "latency.json"
    path.write_text(json.dumps({"left": {"latency_ms": 30, "std_ms": 1, "p99_ms": 33, "n": 5, "note": "x"}}))
    assert estimate.read_latency_records(path) == {"left": CameraLatency(30.0, 1.0, 33.0, 5)}


def test_default_latency_path_is_under_ros_home(monkeypatch, tmp_path):
    monkeypatch.setenv("ROS_HOME", str(tmp_path))
    assert estimate.default_latency_path() == tmp_path / "surgsync_camera_latency.json"
    monkeypatch.delenv("ROS_HOME")
    assert estimate.default_latency_path() == estimate.pathlib.Path.home() / ".ros" / "surgsync_camera_latency.json"


ENTRY = {"latency_ms": 30.0, "std_ms": 1.0, "p99_ms": 33.0, "n": 5}


@pytest.mark.parametrize("content,message", [
    (None, "no camera latency file; measure it with `rosrun surgsync latency_probe.py`"),
    ("{left: 3}", "not a JSON camera latency file"),
    ("[]", "expected a JSON object of cameras"),
    ("{}", "expected a JSON object of cameras"),
    (json.dumps({"left": 35.0}), "camera 'left' must map to an object with latency_ms, std_ms, p99_ms, n"),
    (json.dumps({"left": {k: v for k, v in ENTRY.items() if k != "p99_ms"}}), "camera 'left' has no 'p99_ms'"),
    (json.dumps({"left": dict(ENTRY, latency_ms="35")}), "latency_ms must be a number, not '35'"),
    (json.dumps({"left": dict(ENTRY, latency_ms=True)}), "latency_ms must be a number"),
    (json.dumps({"left": dict(ENTRY, n=5.0)}), "n must be an integer, not 5.0"),
    ('{"left": {"latency_ms": NaN, "std_ms": 1, "p99_ms": 3, "n": 5}}', "latency_ms must be finite"),
    (json.dumps({"left": dict(ENTRY, n=0)}), "std_ms must be >= 0 and n >= 1"),
    (json.dumps({"left": dict(ENTRY, std_ms=-1)}), "std_ms must be >= 0 and n >= 1"),
])
def test_bad_latency_files_are_refused_by_message(tmp_path, content, message):
    path = tmp_path / "latency.json"
    if content is not None:
        path.write_text(content)
    with pytest.raises(LatencyFileError, match=message.replace("(", r"\(").replace(")", r"\)")) as info:
        estimate.read_latency_file(path)
    assert str(path) in str(info.value)


def test_writing_a_bad_record_is_refused(tmp_path):
    with pytest.raises(ValueError, match="not a valid latency entry"):
        estimate.write_latency_file(tmp_path / "x.json", {"left": CameraLatency(float("nan"), 0.0, 1.0, 3)})
    with pytest.raises(ValueError, match="no camera"):
        estimate.write_latency_file(tmp_path / "x.json", {})
    assert not (tmp_path / "x.json").exists()


# --- the window, offscreen --------------------------------------------------------------------

@pytest.fixture(scope="module")
def qt_app():
    os.environ["QT_QPA_PLATFORM"] = "offscreen"
    from PyQt5 import QtWidgets
    return QtWidgets.QApplication.instance() or QtWidgets.QApplication(["test_latency_probe"])


def _grab_grey(widget):
    from PyQt5 import QtGui
    image = widget.grab().toImage().convertToFormat(QtGui.QImage.Format_Grayscale8)
    data = np.array(image.constBits().asarray(image.bytesPerLine() * image.height()), np.uint8)
    return data.reshape(image.height(), image.bytesPerLine())[:, :image.width()]


def test_window_repaints_and_shows_the_time_of_its_paint(qt_app):
    from surgsync.latency import display
    closed = []
    window = display.create_code_window(on_close=lambda: closed.append(True))
    display.show_on_screen(window, None, False, [960, 540])
    window.set_status("left: 12/13 decoded\nEsc: stop now")
    before_ns = time.time_ns()
    deadline = time.monotonic() + 0.5
    while time.monotonic() < deadline:
        qt_app.processEvents()
    assert len(window.paint_log.painted_ns) >= 10
    shown = probe_code.decode_display_time_ns(_grab_grey(window))
    assert shown in set(window.paint_log.painted_ns) and shown >= before_ns
    grabbed = _grab_grey(window)
    x, y, w, h = screen_layout(960, 540).field_rect  # the same picture as render_screen_code
    np.testing.assert_array_equal(
        grabbed[y:y + h, x:x + w] < 128,
        render_screen_code(window.paint_log.painted_ns[-1], 960, 540)[y:y + h, x:x + w] < 128)
    period_ns = window.refresh_period_ns()
    assert period_ns is not None and 4 * MS < period_ns < 50 * MS
    with pytest.raises(ValueError, match="screen 5 does not exist"):
        display.show_on_screen(window, 5, True)
    from PyQt5 import QtCore
    from PyQt5.QtTest import QTest
    QTest.keyClick(window, QtCore.Qt.Key_Escape)
    qt_app.processEvents()
    assert closed == [True] and not window.isVisible()


def test_paint_log_period_is_the_median_interval():
    from surgsync.latency.display import PaintLog
    log = PaintLog()
    for k in range(5):
        log.painted_ns.append(k * 16 * MS)
    assert log.median_interval_ns() is None  # too few paints
    for k in range(5, 40):
        log.painted_ns.append(k * 16 * MS + (3 * MS if k == 20 else 0))
    assert log.median_interval_ns() == 16 * MS and log.first_paint_ns == 0
