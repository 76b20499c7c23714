"""surgsync.bench.metrics on synthetic publish logs and recordings."""
import numpy as np
import pytest

from surgsync.bench import metrics
from surgsync.bench.metrics import Delivery, RecordedStream, Window
from surgsync.sim.publish_log import RECORD_DTYPE

MS = 1_000_000
S = 1_000_000_000
T0 = 1_700_000_000 * S


def published(stamps_ns, wall_ns=None):
    """Publish-log records of one topic (publish wall = stamp + 1 ms unless given)."""
    stamps = np.asarray(stamps_ns, dtype=np.int64)
    records = np.zeros(stamps.size, dtype=RECORD_DTYPE)
    records["stamp_ns"] = stamps
    records["sample_ns"] = stamps
    records["publish_wall_ns"] = stamps + MS if wall_ns is None else np.asarray(wall_ns, dtype=np.int64)
    return records


def test_publish_wall_of_maps_recorded_stamps_and_flags_unknown_ones():
    records = published([T0 + 2 * MS, T0, T0 + MS], wall_ns=[T0 + 7, T0 + 5, T0 + 6])
    assert metrics.publish_wall_of(records, [T0 + MS, T0 + 2 * MS, T0 + 3 * MS]).tolist() == [T0 + 6, T0 + 7, -1]


def test_window_starts_when_every_topic_is_up_and_charges_a_stall():
    # Kinematics at 1 kHz for 10 s; images at 60 Hz. The recorder starts at 1 s, its image
    # subscription connects at 1.2 s, and it stalls at 4 s although asked for 5 s.
    kin = published(T0 + np.arange(10_000) * MS)
    img = published(T0 + (np.arange(600) * S) // 60)
    recorded = {"/PSM1/measured_js": T0 + np.arange(1000, 4000) * MS,
                "/endoscope/left/image_raw": T0 + (np.arange(72, 240) * S) // 60}
    pub = {"/PSM1/measured_js": kin, "/endoscope/left/image_raw": img}
    window = metrics.recorded_window(pub, recorded, duration_s=5.0, end_margin_s=0.5)
    assert window.start_ns == T0 + (72 * S) // 60 + MS
    assert window.end_ns == T0 + 1000 * MS + MS + int(4.5 * S)
    kin_delivery = metrics.delivery(kin, recorded["/PSM1/measured_js"], window)
    # published inside: stamps 1.2 s .. 5.5 s; recorded up to 4 s
    assert kin_delivery.published == pytest.approx(4300, abs=2)
    assert kin_delivery.recorded == pytest.approx(2800, abs=2)
    assert 0.6 < kin_delivery.fraction < 0.7


def test_window_leaves_out_a_topic_that_recorded_nothing_and_none_when_nothing_was_recorded():
    pub = {"/a": published(T0 + np.arange(100) * 10 * MS), "/b": published(T0 + np.arange(100) * 10 * MS)}
    window = metrics.recorded_window(pub, {"/a": T0 + np.arange(10, 90) * 10 * MS, "/b": np.zeros(0, np.int64)}, 0.6)
    assert window == Window(T0 + 100 * MS + MS, T0 + 100 * MS + MS + int(0.1 * S))
    assert metrics.delivery(pub["/b"], np.zeros(0, np.int64), window) == Delivery(10, 0)
    assert metrics.recorded_window(pub, {"/a": np.zeros(0, np.int64)}, 1.0) is None
    assert metrics.recorded_window(pub, {"/a": T0 + np.arange(10) * 10 * MS}, 0.4, end_margin_s=0.5) is None


def test_zero_stamps_are_not_expected_on_disk():
    records = published([T0, 0, T0 + 2 * MS], wall_ns=[T0, T0 + MS, T0 + 2 * MS])
    assert metrics.published_in(records, Window(T0, T0 + 3 * MS)).tolist() == [T0, T0 + 2 * MS]


def test_pooled_delivery_and_fraction_without_publications():
    assert metrics.pooled_delivery([Delivery(10, 9), Delivery(30, 30)]) == Delivery(40, 39)
    assert Delivery(0, 0).fraction is None


def test_rates_of_source_and_output():
    img = published(T0 + (np.arange(600) * S) // 60)
    window = Window(T0 + S, T0 + 3 * S)
    assert metrics.achieved_rate_hz(img, window) == pytest.approx(60.0, abs=0.5)
    every_third = img["stamp_ns"][::3]
    assert metrics.written_rate_hz(img, every_third, window) == pytest.approx(20.0, abs=0.5)
    assert metrics.stream_rate_hz(every_third) == pytest.approx(20.0, abs=0.01)
    assert metrics.stream_rate_hz(every_third[:1]) is None


def test_source_shortfalls_list_only_slow_rated_topics():
    short = metrics.source_shortfalls({"/l": 50.0, "/k": 999.0, "/io": 0.1, "/s": None},
                                      {"/l": 60.0, "/k": 1000.0, "/io": None, "/s": 30.0}, 0.95)
    assert short == [("/l", 50.0, 60.0), ("/s", 0.0, 30.0)]


@pytest.mark.parametrize("topic, label", [
    ("/PSM1/jaw/measured_js", "PSM1/jaw_measured_js"), ("/ECM/local/measured_cp", "ECM/local_measured_cp"),
    ("/PSM2/setpoint_cp", "PSM2/setpoint_cp"), ("/endoscope/right/image_raw", "image_right"),
    ("/side/image_raw", "image_side"), ("/endoscope/left/image_raw", None), ("/PSM1/contact", None),
    ("/side/camera_info", None), ("/IO/IO1/PSM1_contact", None)])
def test_topic_labels_follow_sync_report(topic, label):
    assert metrics.topic_label(topic) == label


def test_bag_stamps_give_nearest_latency_and_ground_truth_like_a_clip():
    # Left frames captured at 60 Hz, stamped 20 ms late; the right image of each pair is stamped
    # 0.4 ms after the left but captured at the same time; kinematics at 1 kHz, stamp = true time.
    capture = T0 + (np.arange(30) * S) // 60
    left = RecordedStream(capture + 20 * MS, capture)
    right = RecordedStream(capture + 20 * MS + 400_000, capture)
    kin = RecordedStream(T0 + np.arange(1000) * MS)
    stamps = metrics.bag_clip_stamps(left, {"image_right": right, "PSM1/measured_js": kin})
    assert stamps.variant == "rosbag" and stamps.left_ns.size == 30
    right_offsets = [o for _, o in stamps.offsets_ns["image_right"]]
    assert right_offsets == [400_000] * 30
    kin_latency = metrics.pooled_latency(stamps.offsets_ns, kinematic=True)
    # left stamps fall between 1 ms samples: nearest is never further than 0.5 ms
    assert kin_latency["count"] == 30 and kin_latency["max_ms"] <= 0.5
    assert [e for _, e in stamps.truth_error_ns["image_right"]] == [0] * 30
    truth_kin = metrics.pooled_latency(stamps.truth_error_ns, kinematic=True)
    assert truth_kin["mean_ms"] == pytest.approx(20.0, abs=0.5)  # the capture-card latency


def test_bag_offsets_beyond_the_clip_limit_are_left_out():
    left = RecordedStream(np.array([T0, T0 + 10 * S]))
    kin = RecordedStream(np.array([T0 + MS]))
    stamps = metrics.bag_clip_stamps(left, {"PSM1/measured_js": kin})
    assert stamps.offsets_ns["PSM1/measured_js"] == [(0, MS)]
    assert stamps.truth_error_ns == {}


def test_ratio():
    assert metrics.ratio(3.0, 6.0) == 0.5
    assert metrics.ratio(None, 6.0) is None and metrics.ratio(1.0, 0) is None
