"""sync_report: latency/frequency statistics with known answers, drops, the paper table, the PNGs."""
import json

import numpy as np
import pytest

import clip_factory as factory
from surgsync import sync_report

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def test_latency_summary_is_of_absolute_offsets_in_ms():
    summary = sync_report.latency_summary([-1_000_000, 2_000_000, 3_000_000, -4_000_000])
    assert summary["count"] == 4
    assert summary["mean_ms"] == pytest.approx(2.5) and summary["median_ms"] == pytest.approx(2.5)
    assert summary["std_ms"] == pytest.approx(np.std([1, 2, 3, 4])) and summary["max_ms"] == pytest.approx(4.0)
    assert summary["p99_ms"] == pytest.approx(np.percentile([1, 2, 3, 4], 99))
    assert sync_report.latency_summary([]) == {"count": 0}


def test_frequency_from_left_stamps():
    summary = sync_report.frequency_summary(np.array([0, 100_000_000, 300_000_000, 400_000_000, 1_000_000_000]))
    # intervals 0.1, 0.2, 0.1, 0.6 s: rates 10, 5, 10, 1.667 Hz
    rates = [10, 5, 10, 1 / 0.6]
    assert summary["mean_hz"] == pytest.approx(np.mean(rates)) and summary["std_hz"] == pytest.approx(np.std(rates))
    assert summary["overall_hz"] == pytest.approx(4.0) and summary["long_intervals"] == 1


def test_drop_counts_finds_drop_and_miss_entries_at_any_depth():
    report = {"frames_written": 10, "dropped": 2, "streams": {"left": {"queue_overflows": 1, "rate_hz": 30},
                                                              "PSM1": {"misses": 3}}, "label": "dropped"}
    assert sync_report.drop_counts(report) == {"dropped": 2, "streams.left.queue_overflows": 1,
                                               "streams.PSM1.misses": 3}


def test_clip_report_has_every_topic_the_paper_table_and_plots(tmp_path, capsys):
    clip = factory.make_clip(tmp_path, frames=4, side=True, period_ns=[33_000_000, 34_000_000, 33_000_000])
    (clip / "recording_report.json").write_text(json.dumps({"reference_frames_dropped": 5}))
    assert sync_report.main([str(clip)]) == 0
    out = clip / "preprocess/sync_report"
    report = json.loads((out / "sync_report.json").read_text())["variants"]["online"]
    per_topic = report["latency"]["per_topic"]
    assert per_topic["PSM2/setpoint_cp"]["mean_ms"] == pytest.approx(0.7)
    assert per_topic["ECM/measured_js"]["max_ms"] == pytest.approx(0.2)
    assert per_topic["image_side"]["median_ms"] == pytest.approx(5.0)
    assert "ECM/jaw_measured_js" not in per_topic and per_topic["image_right"]["count"] == 4
    expected_all = [0.001, 5.0] + [abs(v) / 1e6 for v in factory.KINEMATIC_OFFSET_NS.values()] * 2 + \
        [abs(v) / 1e6 for k, v in factory.KINEMATIC_OFFSET_NS.items() if not k.startswith("jaw")]
    assert report["latency"]["all_topics"]["mean_ms"] == pytest.approx(np.mean(expected_all))
    rates = [1e9 / p for p in (33_000_000, 34_000_000, 33_000_000)]
    assert report["frequency"]["mean_hz"] == pytest.approx(np.mean(rates))
    assert report["drops"] == [{"reference_frames_dropped": 5}]
    assert "ground_truth_error" not in report  # the factory's images carry no simulator time code
    for name in ("latency_histogram.png", "latency_over_time.png"):
        data = (out / name).read_bytes()
        assert data.startswith(PNG_SIGNATURE) and len(data) > 5000
    printed = capsys.readouterr().out
    assert "6.36 ± 4.72" in printed and "1.35 ± 0.81" in printed and "this online" in printed
    assert "reference_frames_dropped: 5" in printed and str(out) in printed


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
