"""sync_report: latency/frequency statistics with known answers, drops, the paper table, the PNGs."""
import json

import numpy as np
import pytest

import clip_factory as factory
import raw_log_factory
import sync_clip_factory
from surgsync import sync_report
from surgsync.clip import RawClip
from surgsync.detached_match import MatchOptions, run_match
from surgsync.latency.plots import HISTOGRAM_BINS
from surgsync.latency.summary import latency_summary
from surgsync.rawlog import reader as rawlog

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def test_latency_summary_is_of_absolute_offsets_in_ms():
    summary = sync_report.latency_summary([-1_000_000, 2_000_000, 3_000_000, -4_000_000])
    assert summary["count"] == 4
    assert summary["mean_ms"] == pytest.approx(2.5) and summary["median_ms"] == pytest.approx(2.5)
    assert summary["std_ms"] == pytest.approx(np.std([1, 2, 3, 4])) and summary["max_ms"] == pytest.approx(4.0)
    assert summary["p99_ms"] == pytest.approx(np.percentile([1, 2, 3, 4], 99))
    assert sync_report.latency_summary([]) == {"count": 0, "mean_ms": None, "std_ms": None, "median_ms": None,
                                               "p99_ms": None, "max_ms": None}


def test_frequency_counts_frames_per_complete_second():
    seconds = [0.0, 0.1, 0.3, 0.4, 1.0, 1.5, 2.2]
    summary = sync_report.frequency_summary(np.array([int(t * 1e9) for t in seconds]))
    assert summary["window_counts"] == [4, 2]  # [0, 1) s and [1, 2) s; [2, 2.2] is incomplete
    assert summary["mean_hz"] == pytest.approx(3.0) and summary["std_hz"] == pytest.approx(1.0)
    assert summary["overall_hz"] == pytest.approx(6 / 2.2)
    assert summary["long_intervals"] == 2  # 0.6 and 0.7 s against a median interval of 0.35 s
    assert sync_report.frequency_summary(np.array([0, 100_000_000]))["mean_hz"] is None  # under a second


def test_drop_counts_takes_the_drops_block_and_drop_keys_elsewhere():
    report = {"frames": 10, "drops": {"queue_overflow": 2, "match_by_stream": {"right": {"missing": 1}}},
              "optional_absent": {"PSM1/contact": {"missing": 18}}, "writer": {"frames_dropped": 3},
              "label": "dropped"}
    assert sync_report.drop_counts(report) == {"drops.queue_overflow": 2, "drops.match_by_stream.right.missing": 1,
                                               "writer.frames_dropped": 3}


def test_clip_report_has_every_topic_the_paper_table_and_plots(tmp_path, capsys):
    clip = factory.make_clip(tmp_path, frames=5, side=True, period_ns=[300_000_000, 400_000_000, 400_000_000, 500_000_000])
    (clip / "recording_report.json").write_text(json.dumps({"drops": {"reference_evicted": 5, "queue_overflow": 0}}))
    assert sync_report.main([str(clip)]) == 0
    out = clip / "preprocess/sync_report"
    report = json.loads((out / "sync_report.json").read_text())["variants"]["online"]
    per_topic = report["latency"]["per_topic"]
    assert per_topic["PSM2/setpoint_cp"]["mean_ms"] == pytest.approx(0.7)
    assert per_topic["ECM/measured_js"]["max_ms"] == pytest.approx(0.2)
    assert per_topic["image_side"]["median_ms"] == pytest.approx(5.0)
    assert "ECM/jaw_measured_js" not in per_topic and per_topic["image_right"]["count"] == 5
    expected_all = [0.001, 5.0] + [abs(v) / 1e6 for v in factory.KINEMATIC_OFFSET_NS.values()] * 2 + \
        [abs(v) / 1e6 for k, v in factory.KINEMATIC_OFFSET_NS.items() if not k.startswith("jaw")]
    assert report["latency"]["all_topics"]["mean_ms"] == pytest.approx(np.mean(expected_all))
    # stamps 0, 0.3, 0.7, 1.1, 1.6 s: one complete second, [0, 1) s, holding 3 frames
    assert report["frequency"]["per_clip"][0]["window_counts"] == [3]
    assert report["frequency"]["mean_hz"] == pytest.approx(3.0) and report["frequency"]["overall_hz"] == pytest.approx(4 / 1.6)
    assert report["drops"] == [{"drops.reference_evicted": 5, "drops.queue_overflow": 0}]
    assert "ground_truth_error" not in report  # the factory's images carry no simulator time code
    for name in ("latency_histogram.png", "latency_over_time.png"):
        data = (out / name).read_bytes()
        assert data.startswith(PNG_SIGNATURE) and len(data) > 5000
    printed = capsys.readouterr().out
    assert "6.36 ± 4.72" in printed and "1.35 ± 0.81" in printed and "this online, nearest" in printed
    assert "latency_k_closest" not in report  # online matching keeps one sample per topic
    assert "drops.reference_evicted: 5" in printed and "queue_overflow" not in printed and str(out) in printed


def test_data_root_pools_clips_per_variant(tmp_path):
    factory.make_clip(tmp_path, frames=3)
    factory.make_clip(tmp_path, frames=2)
    factory.make_clip(tmp_path, frames=2, dataset="offline_x", kinematic_offset_ns={"measured_js": 3_000_000})
    report, text, out = sync_report.build_report(tmp_path, plots=False)
    assert out == tmp_path / "sync_report"
    assert report["variants"]["online"]["clips"] == 2 and report["variants"]["online"]["frames"] == 5
    assert report["variants"]["offline"]["latency"]["per_topic"]["PSM1/measured_js"]["mean_ms"] == pytest.approx(3.0)
    assert "this offline" in text and "this online" in text


def test_a_folder_that_is_no_clip_is_a_one_line_error(tmp_path, capsys):
    (tmp_path / "photos").mkdir()
    assert sync_report.main([str(tmp_path / "photos")]) == 1
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "neither a clip" in err


def test_ground_truth_can_be_left_out(tmp_path):
    clip = factory.make_sim_clip(tmp_path, frames=2)
    report, _, _ = sync_report.build_report(clip, out_dir=tmp_path / "out", plots=False, ground_truth=False)
    assert "ground_truth_error" not in report["variants"]["online"]


def test_the_applied_camera_latency_is_stated():
    assert sync_report.latency_applied_line([{}, {}]).startswith("camera latency: uncalibrated")
    line = sync_report.latency_applied_line([{"left": 35.0, "right": 35.0}, {"left": 35.0, "side": 70.5}])
    assert line == "camera latency removed from the image stamps: left 35 ms, right 35 ms, side 70.5 ms"


def test_the_audit_residual_lag_is_stated_where_the_clip_was_audited(tmp_path):
    clip = tmp_path / "clip"
    (clip / "preprocess" / "sync_audit").mkdir(parents=True)
    (clip / "preprocess" / "sync_audit" / "sync_audit.json").write_text(json.dumps({"cameras": {
        "left": {"lag_ms": 0.04, "ci_ms": [-0.09, 0.25], "identifiable": True},
        "side": {"lag_ms": None, "ci_ms": None, "identifiable": False}}}))
    audit = sync_report._audit_of(clip)
    assert sync_report.audit_line([audit]) == ("residual lag (sync_audit.py, from tool motion): "
                                               "left +0.04 ms [-0.09, 0.25], side not identifiable")
    assert sync_report._audit_of(tmp_path / "not_audited") == {}
    assert sync_report.audit_line([{}]) is None


def _k_closest_distances_ns(stamps_ns, reference_ns, k):
    """The k smallest |stamp - reference|, by brute force (the test's own computation)."""
    return np.sort(np.abs(np.asarray(stamps_ns, dtype=np.int64) - reference_ns))[:k]


def test_offline_clip_gives_both_table_iii_columns_and_the_fig5_histogram(tmp_path):
    raw = raw_log_factory.make_raw_log(tmp_path, duration_s=0.5)
    result = run_match(raw, tmp_path, MatchOptions(k=5, workers=1), log=lambda line: None)
    report, text, _ = sync_report.build_report(result.clip_dir, out_dir=tmp_path / "out", plots=True,
                                               ground_truth=False)
    offline = report["variants"]["offline"]
    k_closest = offline["latency_k_closest"]
    assert k_closest["k"] == 5
    # Known offsets: the raw log's 1 kHz samples and the clip's left stamps, the 5 closest by hand.
    clip = RawClip(result.clip_dir)
    left_ns = [clip.time_syn(i)["images"]["left"] for i in clip.indices]
    psm1 = rawlog.read_kin_log(raw / "kin" / "PSM1_measured_js.bin").stamps_ns
    expected = np.concatenate([_k_closest_distances_ns(psm1, t, 5) for t in left_ns])
    assert k_closest["per_topic"]["PSM1/measured_js"] == pytest.approx(latency_summary(expected))
    nearest = np.concatenate([_k_closest_distances_ns(psm1, t, 1) for t in left_ns])
    assert offline["latency"]["per_topic"]["PSM1/measured_js"] == pytest.approx(latency_summary(nearest))
    assert k_closest["per_topic"]["PSM1/measured_js"]["mean_ms"] > offline["latency"]["per_topic"][
        "PSM1/measured_js"]["mean_ms"]
    # A camera has one matched frame: the same in both columns.
    assert k_closest["per_topic"]["image_right"] == offline["latency"]["per_topic"]["image_right"]
    # The same column detached_match computed from its plan in memory, here read back from time_syn.
    matched = result.report["latency_ms"]["all_topics"]
    assert k_closest["all_topics"]["count"] == matched["count"]
    assert k_closest["all_topics"]["mean_ms"] == pytest.approx(matched["mean_ms"])
    assert k_closest["all_topics"]["p99_ms"] == pytest.approx(matched["p99_ms"])
    histogram = report["latency_histogram"]
    assert len(histogram["bin_edges_ms"]) == HISTOGRAM_BINS + 1
    assert sum(histogram["counts"]["offline, 5 closest"]) == k_closest["all_topics"]["count"]
    assert sum(histogram["counts"]["offline, nearest"]) == offline["latency"]["all_topics"]["count"]
    assert histogram["bin_edges_ms"][-1] == pytest.approx(k_closest["all_topics"]["max_ms"])
    assert "this offline, 5 closest" in text and "paper offline-matching, 5 closest" in text
    assert "over the 5 closest samples" in text
    written = json.loads((tmp_path / "out" / "sync_report.json").read_text())
    assert written["latency_histogram"] == histogram
    assert (tmp_path / "out" / "latency_histogram.png").read_bytes().startswith(PNG_SIGNATURE)


def test_online_column_of_a_clip_with_known_camera_offsets(tmp_path):
    spec = sync_clip_factory.make_sync_clip(tmp_path, latency_ms=45.0, seconds=0.5, size=(64, 48), hand_eye=False)
    report, _, _ = sync_report.build_report(spec.path, plots=False, ground_truth=False)
    online = report["variants"]["online"]["latency"]["per_topic"]
    frames = report["variants"]["online"]["frames"]
    # right is genlocked to left, side captured SIDE_PHASE_NS later, both with the same latency
    assert online["image_right"] == pytest.approx({"count": frames, "mean_ms": 0.0, "std_ms": 0.0,
                                                   "median_ms": 0.0, "p99_ms": 0.0, "max_ms": 0.0})
    assert online["image_side"]["mean_ms"] == pytest.approx(sync_clip_factory.SIDE_PHASE_NS / 1e6)
    assert online["image_side"]["std_ms"] == pytest.approx(0.0)
    # kinematics: the 1 kHz tick nearest the left stamp, so at most half a period away
    assert 0 < online["PSM1/measured_js"]["max_ms"] <= 0.5
    assert "latency_k_closest" not in report["variants"]["online"]
    assert list(report["latency_histogram"]["counts"]) == ["online, nearest"]
