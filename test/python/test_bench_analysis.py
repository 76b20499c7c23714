"""surgsync.bench.analysis on synthetic publish logs, recordings and bag stamps (no processes)."""
import pathlib

import numpy as np
import pytest

from surgsync.bench import analysis
from surgsync.bench.runner import ProcessRun, ScenarioRuns
from surgsync.bench.scenarios import parse_config
from surgsync.sim.publish_log import RECORD_DTYPE

MS = 1_000_000
S = 1_000_000_000
T0 = 1_700_000_000 * S
LEFT, RIGHT, KIN = "/endoscope/left/image_raw", "/endoscope/right/image_raw", "/PSM1/measured_js"


def published(stamps_ns, capture_ns=None):
    stamps = np.asarray(stamps_ns, dtype=np.int64)
    records = np.zeros(stamps.size, dtype=RECORD_DTYPE)
    records["stamp_ns"] = stamps
    records["sample_ns"] = stamps if capture_ns is None else capture_ns
    records["publish_wall_ns"] = stamps + MS
    records["pixel_ns"] = records["sample_ns"]  # what the pixels show: the capture time (not replayed)
    records["loop_index"] = -1
    return records


def scenario_runs(tmp_path, stereo_rate_hz=60):
    config = parse_config({"durations_s": {"full": 4}, "scenarios": [{
        "name": "t", "sim": {"arms": "PSM1", "stereo_rate_hz": stereo_rate_hz, "enable_side": False},
        "recorder": {"arms": "PSM1"}}]})
    return ScenarioRuns(config.scenarios[0], tmp_path, {})


def process_run(tmp_path):
    return ProcessRun("rosbag", 0, 5.0, 2.0, 300_000_000, {1: "record"}, tmp_path / "log", T0,
                      output=tmp_path / "x.bag", disk={"allocated": 40_000_000, "apparent": 39_000_000, "files": 1})


def test_a_recorder_that_loses_every_second_frame_and_no_sample(tmp_path):
    capture = T0 + (np.arange(600) * S) // 60
    pub = {LEFT: published(capture + 20 * MS, capture), RIGHT: published(capture + 20 * MS, capture),
           KIN: published(T0 + np.arange(10_000) * MS), "/IO/IO1/PSM1_contact": published([T0 + 5 * S])}
    recorded = {LEFT: pub[LEFT]["stamp_ns"][60:360:2], RIGHT: pub[RIGHT]["stamp_ns"][60:360],
                KIN: pub[KIN]["stamp_ns"][1000:6000]}
    result = analysis.analyse_recorded_streams(scenario_runs(tmp_path), "rosbag", process_run(tmp_path), pub,
                                               recorded, tolerance=0.95, duration_s=4.0)
    assert result["missing_topics"] == []
    assert result["frames"]["per_topic"][LEFT]["fraction"] == pytest.approx(0.5, abs=0.01)
    assert result["frames"]["per_topic"][RIGHT]["fraction"] == 1.0
    assert result["samples"]["fraction"] == 1.0 and result["samples"]["worst_topic"] == KIN
    assert result["output_rate_hz"][LEFT] == pytest.approx(30.0, abs=0.5)
    assert result["source"]["kept_up"] and result["source"]["image_hz"][LEFT] == pytest.approx(60, abs=1)
    assert result["usage"]["cpu_s_per_recorded_s"] == 0.5 and result["usage"]["bytes_per_recorded_s"] == 1e7


def test_a_topic_missing_from_disk_counts_as_lost_and_a_slow_source_is_marked(tmp_path):
    capture = T0 + (np.arange(300) * S) // 30  # the source only managed 30 of the nominal 60 Hz
    pub = {LEFT: published(capture + 20 * MS, capture), RIGHT: published(capture + 20 * MS, capture),
           KIN: published(T0 + np.arange(10_000) * MS)}
    recorded = {LEFT: pub[LEFT]["stamp_ns"][30:200], KIN: pub[KIN]["stamp_ns"][1000:6000]}
    result = analysis.analyse_recorded_streams(scenario_runs(tmp_path), "rosbag", process_run(tmp_path), pub,
                                               recorded, tolerance=0.95, duration_s=4.0)
    assert result["missing_topics"] == [RIGHT]
    assert result["frames"]["per_topic"][RIGHT]["recorded"] == 0
    assert result["frames"]["worst_topic"] == RIGHT and result["frames"]["worst_fraction"] == 0.0
    assert not result["source"]["kept_up"]
    assert {s["topic"] for s in result["source"]["shortfalls"]} == {LEFT, RIGHT}


def test_bag_stamps_become_sync_report_statistics():
    capture = T0 + (np.arange(60) * S) // 60
    bag = {"stamps": {LEFT: capture + 20 * MS, RIGHT: capture + 20 * MS + 200_000,
                      KIN: T0 + np.arange(1200) * MS, "/PSM1/contact": np.array([T0]),
                      "/endoscope/left/camera_info": capture + 20 * MS},
           "true": {LEFT: capture, RIGHT: capture}}
    report = analysis.sync_statistics(analysis.bag_sync_stamps(bag))
    assert set(report["latency"]["per_topic"]) == {"image_right", "PSM1/measured_js"}
    assert report["latency"]["per_topic"]["image_right"]["mean_ms"] == pytest.approx(0.2)
    assert report["latency"]["kinematic_topics"]["max_ms"] <= 0.5
    assert report["ground_truth_error"]["image_topics"]["max_ms"] == 0.0
    assert report["ground_truth_error"]["kinematic_topics"]["mean_ms"] == pytest.approx(20.0, abs=0.5)
    assert analysis.bag_sync_stamps({"stamps": {KIN: np.array([T0])}, "true": {}}) is None


def test_recorder_reports_give_what_reached_the_recorder_and_what_it_dropped():
    online = {"wall_time_s": 5.0, "packets_written": 50, "drops": {"match_total": 76, "queue_overflow": 2},
              "streams": [{"topic": LEFT, "messages": 150}, {"topic": KIN, "messages": 5000}]}
    assert analysis.online_intake(online) == {"received_hz": {LEFT: 30.0}, "written_hz": {LEFT: 10.0},
                                              "dropped_in_recorder": {"match": 76, "queue": 2}}
    offline = {"wall_time_s": 2.0, "cameras": {
        "left": {"topic": LEFT, "frames_received": 120, "frames_written": 117, "frames_dropped": 3},
        "right": {"topic": RIGHT, "frames_received": 116, "frames_written": 115, "frames_dropped": 1}}}
    assert analysis.offline_intake(offline) == {"received_hz": {LEFT: 60.0, RIGHT: 58.0},
                                                "written_hz": {LEFT: 58.5, RIGHT: 57.5},
                                                "dropped_in_recorder": {"queue": 4}}


def test_a_missing_recorder_report_leaves_the_loss_unattributed(tmp_path):
    assert analysis.offline_intake_of(tmp_path) is None
    assert analysis.offline_report_figures(tmp_path) is None


CLEFT, CRIGHT = LEFT + "/compressed", RIGHT + "/compressed"


def test_compressed_camera_topics_are_cameras_too(tmp_path):
    capture = T0 + (np.arange(600) * S) // 60
    pub = {CLEFT: published(capture + 20 * MS, capture), CRIGHT: published(capture + 20 * MS, capture),
           KIN: published(T0 + np.arange(10_000) * MS)}
    recorded = {CLEFT: pub[CLEFT]["stamp_ns"][60:360], CRIGHT: pub[CRIGHT]["stamp_ns"][60:360:3],
                KIN: pub[KIN]["stamp_ns"][1000:6000]}
    result = analysis.analyse_recorded_streams(scenario_runs(tmp_path), "offline", process_run(tmp_path), pub,
                                               recorded, tolerance=0.95, duration_s=4.0)
    assert set(result["frames"]["per_topic"]) == {CLEFT, CRIGHT}
    assert result["frames"]["per_topic"][CRIGHT]["fraction"] == pytest.approx(1 / 3, abs=0.01)
    assert set(result["samples"]["per_topic"]) == {KIN}
    assert set(result["source"]["image_hz"]) == {CLEFT, CRIGHT}
    online = {"wall_time_s": 5.0, "packets_written": 50, "drops": {},
              "streams": [{"topic": CLEFT, "messages": 300}, {"topic": KIN, "messages": 5000}]}
    assert analysis.online_intake(online)["received_hz"] == {CLEFT: 60.0}


def test_bag_truth_comes_from_the_publish_log_by_stamp():
    """Replayed frames show the loop frame's time code: only the log knows their capture time."""
    capture = T0 + (np.arange(60) * S) // 60
    pub = {LEFT: published(capture + 20 * MS, capture), RIGHT: published(capture + 20 * MS, capture + 3 * MS)}
    bag = {"stamps": {LEFT: capture + 20 * MS, RIGHT: capture + 20 * MS, KIN: T0 + np.arange(1200) * MS},
           "true": {LEFT: np.full(60, T0), RIGHT: np.full(60, T0)}}  # what decoded pixels of a loop would say
    report = analysis.sync_statistics(analysis.bag_sync_stamps(bag, pub))
    assert report["ground_truth_error"]["image_topics"]["mean_ms"] == pytest.approx(3.0)
    assert report["ground_truth_error"]["kinematic_topics"]["mean_ms"] == pytest.approx(20.0, abs=0.5)


def test_bag_pixels_are_checked_against_what_camera_sim_put_under_each_stamp():
    pub = {LEFT: published([T0 + 20 * MS, T0 + 37 * MS], [T0, T0 + 17 * MS])}
    pub[LEFT]["pixel_ns"] = [T0 - 5 * S, T0]  # replayed: the loop frames' times
    pixels = {LEFT: np.array([[T0 + 20 * MS, T0 - 5 * S], [T0 + 37 * MS, T0 + 17 * MS], [T0 + 37 * MS, -1]])}
    check = analysis.bag_pixel_check(pixels, pub)
    assert (check["checked"], check["mismatched"], check["unreadable"]) == (2, 1, 1)
    assert "shows" in check["problems"][0]


def online_report(**changes):
    report = {"started_ns": T0, "cutoff_ns": T0 + 10 * S, "wall_time_s": 10.5, "packets_admitted": 570,
              "packets_written": 300, "references_received": 600,
              "drops": {"reference_before_stream_start": 6, "queue_overflow": 270, "match_total": 24},
              "png": {"encoder": "fast", "packets_at_effort": {"2": 100, "0": 200}}, "disk_mb_per_s": 200.0,
              "synced": {"published": 280, "offered": 570, "dropped_queue_full": 290, "without_subscriber": 0,
                         "latency_ms": {"count": 280, "median_ms": 1.2, "p99_ms": 8.0, "max_ms": 20.0, "mean_ms": 1.5}}}
    report.update(changes)
    return report


def test_matched_left_images_count_what_was_published_while_recording():
    left = published(T0 - S + (np.arange(720) * S) // 60)  # 1 s before the start to 11 s: 600 inside
    figures = analysis.online_figures(online_report(), left)
    assert figures["left_published_while_recording"] == 600
    assert figures["matched_fraction"] == pytest.approx(570 / 594)
    assert figures["matched_of_received"] == pytest.approx(570 / 594)
    assert figures["synced"]["latency_ms"]["median_ms"] == 1.2 and figures["queue_overflow"] == 270
    lost_in_transport = analysis.online_figures(online_report(references_received=400, packets_admitted=394), left)
    assert lost_in_transport["matched_of_received"] == 1.0
    assert lost_in_transport["matched_fraction"] == pytest.approx(394 / 594)
    assert analysis.online_figures(online_report())["matched_fraction"] == pytest.approx(570 / 594)


def test_pixel_check_reads_time_codes_of_a_clip_against_the_publish_log(tmp_path):
    from clip_factory import SIM_LATENCY_NS, make_sim_clip
    from surgsync.sim.publish_log import PublishLog
    clip = make_sim_clip(tmp_path, frames=4)
    start, step = 1_000_000_000_000, 700_000_000
    capture = start + np.arange(4) * step
    records = np.concatenate([published(capture + SIM_LATENCY_NS, capture) for _ in range(2)])
    records["topic_id"][4:] = 1
    log = PublishLog((CLEFT, CRIGHT), records, 0)
    check = analysis.pixel_check(clip, log, frames_per_camera=3)
    assert (check["checked"], check["mismatched"], check["unreadable"]) == (6, 0, 0)
    records["pixel_ns"][1] += MS  # camera_sim put other pixels under the left frame 1's stamp
    records["pixel_ns"][3] += MS
    check = analysis.pixel_check(clip, PublishLog((CLEFT, CRIGHT), records, 0), frames_per_camera=4)
    assert check["checked"] == 8 and check["mismatched"] == 2 and "time code" in check["problems"][0]
