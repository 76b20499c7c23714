"""surgsync.bench.report: table cells, the marking of runs whose source fell behind, targets, ratios."""
from surgsync.bench import report, targets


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
                    "output_rate_hz": {"/endoscope/left/image_raw/compressed": 60.0, "/side/image_raw": 30.0},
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


SCENARIO = {"name": "paper", "targets": True, "image_transport": "compressed", "recorders": ["online", "offline"],
            "synced_subscriber": True, "detached_match_fps": 10.0, "cameras": ["left", "right", "side"]}


def with_online_figures(data, matched=0.995, latency=None):
    online = data["paper"]["online"]
    online["online"] = {"matched_fraction": matched,
                        "synced": {"latency_ms": latency if latency is not None else
                                   {"count": 100, "median_ms": 1.5, "p99_ms": 12.0, "max_ms": 30.0}}}
    return data


def test_targets_are_met_missed_or_not_counted():
    data = with_online_figures(results())
    data["paper"]["online"]["output_rate_hz"]["packets"] = 31.0
    rows = {r[0]: r for r in targets.targets(data, [SCENARIO])}
    assert rows["paper: online packets written per second"][2:] == ["31.00", "met"]
    assert rows["paper: online left images matched"][2:] == ["99.5 %", "met"]
    assert rows["paper: online kinematic nearest-sample latency mean (ms)"][3] == "met"
    assert rows["paper: publication latency median / p99 (ms)"][2:] == ["1.50 / 12.00", "MISSED"]
    assert rows["paper: offline frames on disk"][3] == "met"
    assert rows["paper: offline samples on disk"][3] == "MISSED"
    detached = "paper: detached_match time ÷ recorded time (10 Hz, 3 cameras)"
    assert rows[detached][1:] == ["≤ 0.5", "0.80", "MISSED"]
    short_clip = {r[0]: r for r in targets.targets(data, [dict(SCENARIO, detached_match_fps=15.0)])}
    assert short_clip[detached][3] == "MISSED (not comparable: a 9.9 Hz clip of the 15 Hz asked for)"
    behind = with_online_figures(results(online_kept_up=False))
    rows = {r[0]: r for r in targets.targets(behind, [SCENARIO])}
    assert rows["paper: online packets written per second"][3] == "MISSED (not counted: source behind)"


def test_raw_cameras_make_offline_completeness_a_best_effort_and_no_subscriber_no_latency_row():
    data = with_online_figures(results(), latency={"count": 0})
    raw = dict(SCENARIO, image_transport="raw")
    rows = {r[0]: r for r in targets.targets(data, [raw])}
    assert rows["paper: offline frames on disk"][1:] == ["best the CPU and disk allow", "100.0 %",
                                                         "best effort: see the budget"]
    assert rows["paper: publication latency median / p99 (ms)"][2:] == ["- / -", "no value"]
    rows = {r[0]: r for r in targets.targets(data, [dict(raw, synced_subscriber=False)])}
    assert "paper: publication latency median / p99 (ms)" not in rows
    assert targets.targets(data, [dict(SCENARIO, targets=False)]) == []
    failed = {"paper": {"online": {"recorder": "online", "error": "online exited with code 1"}}}
    rows = {r[0]: r for r in targets.targets(failed, [dict(SCENARIO, recorders=["online"])])}
    assert rows["paper: online packets written per second"][3] == "not measured (online exited with code 1)"


def test_cpu_rows_split_the_recorder_and_what_ran_beside_it():
    data = results()
    online = data["paper"]["online"]
    online["usage"] = {"cpu_s_per_recorded_s": 1.2, "cpu_s": 24.0, "system_cpu_s": 6.0, "wall_s": 20.0,
                       "bytes_per_recorded_s": 100e6,
                       "beside": {"load_start": "1.50 1.0 1.0", "load_end": "2.50 1.2 1.1", "machine_busy_cores": 1.9,
                                  "other_processes_cores": 0.1,
                                  "sim": {"cpu_s_by_process": {"dvrk_sim": 4.0, "nodelet": 0.1}, "monitored_s": 20.0},
                                  "manager": {"camera_sim_cpu_s_per_s": 0.01}, "subscriber": {"cores": 0.05}}}
    online["stages"] = {"cpu_ms_per_frame_received": 8.0,
                        "stages_ms_per_packet": {"decode": 28.5, "encode": 9.0, "receive_match_write": 2.0}}
    offline = data["paper"]["offline"]
    offline["usage"] = {"cpu_s_per_recorded_s": 0.3, "cpu_s": 6.0, "system_cpu_s": None, "wall_s": 20.0,
                        "beside": {"sim": {"cpu_s_by_process": {"camera_sim": 10.0, "dvrk_sim": 2.0}, "monitored_s": 20.0}}}
    offline["detached_match"].update(cpu_s=12.0, system_cpu_s=1.2, cpu_per_recorded_s=0.6, recorded_s=20.0,
                                     bytes_on_disk=400e6, stages={"cpu_ms_per_frame": 60.0,
                                     "stages_ms_per_frame": {"decode": 28.0, "encode": 27.0, "read_match_write": 5.0}})
    rows = {(r[0], r[1]): r for r in report.cpu_rows(data)}
    assert rows["paper", "online"][2:] == ["1.20", "25.0 %", "8.0", "28.5 / 9.0 / 2.0 per packet", "0.01", "0.20",
                                           "0.05", "0.10", "1.90", "1.50 → 2.50", "100.0"]
    assert rows["paper", "offline"][6:8] == ["0.50", "0.10"]  # camera_sim as a node: from the sim's processes
    assert rows["paper", "detached_match"][2:6] == ["0.60", "10.0 %", "60.0", "28.0 / 27.0 / 5.0 per clip frame"]
    assert rows["paper", "detached_match"][-1] == "20.0"
    assert "CPU ms per frame received" in report.cpu_table(data).splitlines()[0]


def test_budget_rows_say_what_each_target_needs():
    data = results()
    data["paper"]["online"]["budget"] = {"packets_hz": 30.0, "rest_cores": 0.2, "decode_cores": 0.85,
                                         "available_cores": 1.7,
                                         "rest_cores_scaled": 0.25,
                                         "by_effort": {"2": {"cores": 1.9, "cores_scaled": 1.95, "disk_mb_per_s": 178.0},
                                                       "0": {"cores": 1.3, "disk_mb_per_s": 560.0}}}
    data["paper"]["offline"]["detached_match"]["budget"] = {"cpu_per_recorded_s": 1.7, "best_wall_ratio": 0.85,
                                                            "cores_for_target": 3.4, "cores": 2, "target": 0.5}
    rows = report.budget_rows(data, [SCENARIO])
    assert rows[0][1] == "online: 30 packets/s"
    assert "receive/match/write 0.20-0.25 + JPEG decode 0.85" in rows[0][2]
    assert "effort 2: 1.90-1.95 cores, 178 MB/s; effort 0: 1.30 cores, 560 MB/s" in rows[0][2]
    assert rows[0][3] == "1.70"
    assert rows[1][2] == "1.70 CPU-s per recorded s: at best 0.85x on 2 cores; 3.4 cores for 0.5x"


def test_online_rows_and_codec_text():
    data = with_online_figures(results())
    data["paper"]["online"]["online"].update(packets_admitted=570, packets_written=300, matched_of_received=0.99,
                                             match_drops=3, queue_overflow=270, disk_mb_per_s=200.0,
                                             png={"packets_at_effort": {"2": 100, "0": 200}})
    data["paper"]["online"]["online"]["synced"].update(published=280, offered=570, decision_ms={"p99_ms": 0.5},
                                                       handoff_ms={"p99_ms": 7.25}, publish_ms={"p99_ms": 1.0})
    data["paper"]["online"]["pixel_check"] = {"checked": 15, "mismatched": 0}
    row = report.online_rows(data)[0]
    assert row[1:4] == ["570", "300", "99.5 %"] and row[7] == "100 / 0 / 200" and row[8] == "280 / 570"
    assert row[9] == "1.50 / 12.00 / 30.00" and row[10] == "0.50 / 7.25 / 1.00" and row[-1] == "15 ok, 0 wrong"
    text = report.codec_text({"png_ms_by_effort": {"2": 9.4, "0": 2.4}, "png_ratio_by_effort": {"2": 3.1, "0": 1.0},
                              "jpeg_decode_ms": 9.5, "jpeg_encode_ms": 7.6, "writer_jpeg_decode_ms": 6.3},
                             {"png": True, "jpeg_as_published": True})
    assert "| PNG encode, fast encoder, effort 2 | 9.40 | ratio 3.10 |" in text
    assert "| JPEG decode, online writer (libjpeg-turbo to RGB, accurate) | 6.30 |" in text
    assert "| JPEG decode (cv2.imdecode, detached_match) | 9.50 | JPEG as camera_sim published it |" in text
    assert "failed" in report.codec_text(None, None)


def test_paper_comparison_gives_ours_over_paper():
    text = targets.paper_comparison("paper", results()["paper"], side_camera=True)
    row = next(line for line in text.splitlines() if line.startswith("| online: recording frequency"))
    assert "| 4.04 | 14.000 | 3.465 |" in row
    row = next(line for line in text.splitlines() if line.startswith("| offline: left frames on disk"))
    assert "| 10 | 60.000 | 6.000 |" in row
    assert "| offline: detached matching time ÷ recorded time | 3-5 | 0.800 | 0.160-0.267 |" in text
    no_side = targets.paper_comparison("no-side", results()["paper"], side_camera=False)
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


def test_pixel_checks_of_every_clip_and_bag_are_summed():
    data = results()
    data["paper"]["online"]["pixel_check"] = {"checked": 15, "mismatched": 1, "unreadable": 0,
                                              "problems": ["left: the frame stamped 5 shows 7"]}
    data["paper"]["offline"]["detached_match"]["pixel_check"] = {"checked": 15, "mismatched": 0, "unreadable": 2}
    text = report.pixel_check_text(data)
    assert "time code of 30 frames" in text and "1 wrong, 2 unreadable" in text and "shows 7" in text
