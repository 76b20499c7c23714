"""surgsync.bench.report: table cells, the marking of runs whose source fell behind, targets, ratios."""
from surgsync.bench import report


def latency(mean, std=0.1, median=None, p99=None, maximum=None, count=100):
    return {"count": count, "mean_ms": mean, "std_ms": std, "median_ms": median or mean,
            "p99_ms": p99 or mean, "max_ms": maximum or mean}


def sync(kin_mean, truth_kin=20.0, truth_img=0.0):
    return {"latency": {"kinematic_topics": latency(kin_mean), "all_topics": latency(kin_mean * 2),
                        "per_topic": {"PSM1/measured_js": latency(kin_mean)}},
            "ground_truth_error": {"kinematic_topics": latency(truth_kin), "image_topics": latency(truth_img),
                                   "all_topics": latency(truth_kin), "per_topic": {}}}


def source(kept_up=True):
    shortfalls = [] if kept_up else [{"topic": "/endoscope/left/image_raw", "achieved_hz": 40.0, "nominal_hz": 60.0}]
    return {"kept_up": kept_up, "shortfalls": shortfalls}


def usage():
    return {"cpu_s_per_recorded_s": 0.8, "peak_rss_bytes": 300e6, "bytes_per_recorded_s": 50e6}


def results(online_kept_up=True):
    return {"paper": {
        "online": {"recorder": "online", "source": source(online_kept_up), "output_rate_hz": {"packets": 14.0},
                   "frames": {"fraction": 14 / 60}, "usage": usage(), "sync": sync(0.3)},
        "offline": {"recorder": "offline", "source": source(), "usage": usage(),
                    "output_rate_hz": {"/endoscope/left/image_raw": 60.0, "/side/image_raw": 30.0},
                    "frames": {"fraction": 1.0}, "samples": {"fraction": 0.999},
                    "detached_match": {"wall_per_recorded_s": 0.8, "output_rate_hz": 9.9, "sync": sync(0.25)}},
        "rosbag": {"recorder": "rosbag", "error": "rosbag exited with code 1"}}}


def test_rows_show_each_column_and_mark_runs_whose_source_fell_behind():
    table = report.main_table(results(online_kept_up=False))
    lines = table.splitlines()
    assert lines[0].count("|") == len(report.COLUMNS) + 1
    online, offline, rosbag = lines[2:5]
    assert "BEHIND (/endoscope/left/image_raw 40.0/60 Hz)" in online and "(14.00)" in online
    assert "(0.300 ± 0.100)" in online
    assert "| ok |" in offline and "L 60.0 / S 30.0" in offline and "100.0 %" in offline and "99.9 %" in offline
    assert "0.250 ± 0.100" in offline and "0.80 x (9.9 Hz clip)" in offline and "| 300 |" in offline and "| 50.0 |" in offline
    assert "FAILED: rosbag exited with code 1" in rosbag


def test_targets_are_met_missed_or_not_counted():
    rows = {r[0]: r for r in report.targets(results(), ["paper"])}
    assert rows["paper: online kinematic nearest-sample latency mean (ms)"][3] == "met"
    assert rows["paper: online output rate (packets/s)"][3] == "met"
    assert rows["paper: offline frames on disk (fraction)"][3] == "met"
    assert rows["paper: offline samples on disk (fraction)"][3] == "MISSED"
    assert rows["paper: detached_match time ÷ recorded time"][3] == "met"
    short_clip = {r[0]: r for r in report.targets(results(), ["paper"], detached_fps=15.0)}
    assert short_clip["paper: detached_match time ÷ recorded time"][3] == \
        "met (not comparable: a 9.9 Hz clip of the 15 Hz asked for)"
    assert {r[0]: r for r in report.targets(results(), ["paper"], detached_fps=10.0)}[
        "paper: detached_match time ÷ recorded time"][3] == "met"
    behind = {r[0]: r for r in report.targets(results(online_kept_up=False), ["paper"])}
    assert behind["paper: online output rate (packets/s)"][3] == "met (not counted: source behind)"


def test_paper_comparison_gives_ours_over_paper():
    text = report.paper_comparison("paper", results()["paper"], side_camera=True)
    row = next(line for line in text.splitlines() if line.startswith("| online: recording frequency"))
    assert "| 4.04 | 14.000 | 3.465 |" in row
    row = next(line for line in text.splitlines() if line.startswith("| offline: left frames on disk"))
    assert "| 10 | 60.000 | 6.000 |" in row
    assert "| offline: detached matching time ÷ recorded time | 3-5 | 0.800 | 0.160-0.267 |" in text
    no_side = report.paper_comparison("no-side", results()["paper"], side_camera=False)
    assert "| offline: left frames on disk per s (Hz) | 15 | 60.000 | 4.000 |" in no_side


def test_intake_rows_put_published_received_and_written_side_by_side():
    data = results()
    data["paper"]["offline"]["source"]["image_hz"] = {"/endoscope/left/image_raw": 59.0}
    data["paper"]["offline"]["intake"] = {"received_hz": {"/endoscope/left/image_raw": 40.0},
                                          "written_hz": {"/endoscope/left/image_raw": 39.0},
                                          "dropped_in_recorder": {"queue": 0}}
    data["paper"]["online"]["intake"] = {"received_hz": {"/endoscope/left/image_raw": 55.0},
                                         "written_hz": {"/endoscope/left/image_raw": 14.0},
                                         "dropped_in_recorder": {"match": 12, "queue": None}}
    rows = report.intake_rows(data)
    assert ["paper", "online", "L", "-", "55.0", "14.0", "match 12"] in rows
    assert ["paper", "offline", "L", "59.0", "40.0", "39.0", "queue 0"] in rows
