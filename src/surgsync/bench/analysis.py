"""From what a scenario wrote to the benchmark's numbers (one JSON-able dict per recorder).

Reads the simulator's publish logs (what was published), the recorders' outputs (online clip,
offline raw log + detached_match clip, bag) and combines them with the pure functions of
surgsync.bench.metrics; latency and ground-truth statistics are surgsync.sync_report's.
"""
from __future__ import annotations

from typing import Any, Dict, Mapping, Optional, Sequence

import numpy as np

from ..clip import ClipError, RawClip
from ..clip.io import read_json
from ..clip import schema
from ..rawlog.recording import RawRecording
from ..sim.publish_log import FrameTruthError, PublishLog, read_publish_log
from ..sync_report import ClipStamps, read_clip_stamps, report_for
from . import metrics
from .metrics import Delivery, RecordedStream, Window
from .runner import ProcessRun, ScenarioRuns
from .scenarios import Scenario, camera_of, is_image_topic

ONLINE_REPORT = "recording_report.json"
OFFLINE_REPORT = "meta/recording_report.json"
#: frames per camera whose time code is decoded and checked against the publish log (a spot check:
#: the statistics take each frame's true capture time from the log by its header stamp)
PIXEL_CHECK_FRAMES = 5


def merged_publish_logs(*logs: PublishLog) -> Dict[str, np.ndarray]:
    return {topic: log.topic_records(topic) for log in logs for topic in log.topics}


def _left_topic(published: Mapping[str, np.ndarray]) -> str:
    return next(t for t in published if camera_of(t) == "left")


def source_summary(scenario: Scenario, published: Mapping[str, np.ndarray], window: Window,
                   tolerance: float) -> Dict[str, Any]:
    """The simulator's achieved rates in the window, and whether it kept up with the nominal ones."""
    achieved = {t: metrics.achieved_rate_hz(r, window) for t, r in published.items()}
    nominal = {t: scenario.nominal_rate_hz(t) for t in published}
    short = metrics.source_shortfalls(achieved, nominal, tolerance)
    images = {t: v for t, v in achieved.items() if is_image_topic(t)}
    kinematic = [v for t, v in achieved.items()
                 if v is not None and nominal[t] is not None and not is_image_topic(t)]
    return {"achieved_hz": achieved, "image_hz": images,
            "kinematic_min_hz": min(kinematic) if kinematic else None,
            "shortfalls": [{"topic": t, "achieved_hz": a, "nominal_hz": n} for t, a, n in short],
            "kept_up": not short}


def _delivery_json(deliveries: Mapping[str, Delivery]) -> Dict[str, Any]:
    pooled = metrics.pooled_delivery(deliveries.values())
    worst = min(deliveries.items(), key=lambda kv: kv[1].fraction if kv[1].fraction is not None else 1.0,
                default=(None, None))
    return {"published": pooled.published, "recorded": pooled.recorded, "fraction": pooled.fraction,
            "worst_topic": worst[0], "worst_fraction": worst[1].fraction if worst[1] else None,
            "per_topic": {t: {"published": d.published, "recorded": d.recorded, "fraction": d.fraction}
                          for t, d in deliveries.items()}}


def _usage_json(run: ProcessRun, recorded_s: float) -> Dict[str, Any]:
    """The recorder's CPU, memory and disk, and what ran beside it (run.context: the simulator, in
    nodelet scenarios the manager and camera_sim's share, the live subscriber, load averages)."""
    disk = run.disk or {}
    return {"wall_s": run.wall_s, "cpu_s": run.cpu_s, "cpu_s_per_recorded_s": run.cpu_s / recorded_s,
            "system_cpu_s": run.system_cpu_s,
            "peak_rss_bytes": run.peak_rss_bytes, "processes": sorted(set(run.processes.values())),
            "bytes_on_disk": disk.get("allocated"), "bytes_apparent": disk.get("apparent"),
            "files": disk.get("files"),
            "bytes_per_recorded_s": disk["allocated"] / recorded_s if disk else None,
            "output": str(run.output) if run.output else None, "beside": dict(run.context)}


def sync_statistics(stamps: ClipStamps) -> Dict[str, Any]:
    """sync_report's statistics plus the kinematic-only pool (the target's nearest-sample latency)."""
    report = report_for([stamps])
    report["latency"]["kinematic_topics"] = metrics.pooled_latency(stamps.offsets_ns, kinematic=True)
    report["latency"]["image_topics"] = metrics.pooled_latency(stamps.offsets_ns, kinematic=False)
    if stamps.truth_error_ns:
        report["ground_truth_error"]["kinematic_topics"] = metrics.pooled_latency(stamps.truth_error_ns, True)
        report["ground_truth_error"]["image_topics"] = metrics.pooled_latency(stamps.truth_error_ns, False)
    return report


def _window_json(window: Optional[Window], duration_s: float) -> Dict[str, Any]:
    if window is None:
        return {"duration_s": None}
    return {"start_ns": window.start_ns, "end_ns": window.end_ns, "duration_s": window.duration_s}


def online_intake(report: Mapping[str, Any]) -> Dict[str, Any]:
    """From the online recorder's recording_report.json, per second of its run: the messages of each
    image stream it received, the packets it wrote, and its drops by cause. What the recorder never
    received was lost in transport; what it received and did not write, it dropped itself."""
    wall_s = float(report["wall_time_s"])
    images = {s["topic"]: s["messages"] / wall_s for s in report.get("streams", [])
              if is_image_topic(str(s.get("topic", "")))}
    drops = report.get("drops") or {}
    return {"received_hz": images, "written_hz": {t: report["packets_written"] / wall_s for t in images},
            "dropped_in_recorder": {"match": drops.get("match_total"), "queue": drops.get("queue_overflow")}}


def offline_intake(report: Mapping[str, Any]) -> Dict[str, Any]:
    """From the raw logger's meta/recording_report.json, per second of its run: frames each camera
    received and wrote, and the frames its encoder queues dropped."""
    wall_s = float(report["wall_time_s"])
    cameras = report.get("cameras") or {}
    return {"received_hz": {c["topic"]: c["frames_received"] / wall_s for c in cameras.values()},
            "written_hz": {c["topic"]: c["frames_written"] / wall_s for c in cameras.values()},
            "dropped_in_recorder": {"queue": sum(int(c.get("frames_dropped") or 0) for c in cameras.values())}}


def _intake(path, reader) -> Optional[Dict[str, Any]]:
    try:
        return reader(read_json(path))
    except (OSError, ValueError, KeyError, TypeError, ZeroDivisionError):
        return None  # the report is the recorder's own; without it the loss is not attributed


def online_figures(report: Mapping[str, Any], left_published: Optional[np.ndarray] = None) -> Dict[str, Any]:
    """From the online recorder's recording_report.json: how many left images became matched
    packets, the live publication (~synced) latency, the PNG effort used, the disk rate.

    matched_fraction: packets admitted (matched; written or dropped by a full writer queue) over
    the left images the camera published while the recorder recorded (publication wall time in
    [started_ns, cutoff_ns), given left_published records), less those it received before every
    stream had started (start-up); without the records, over the left images it received."""
    drops = report.get("drops") or {}
    admitted = int(report.get("packets_admitted") or 0)
    received = int(report.get("references_received") or 0)
    before_start = int(drops.get("reference_before_stream_start") or 0)
    usable_received = received - before_start
    published = None
    if left_published is not None and report.get("started_ns") and report.get("cutoff_ns"):
        wall = left_published["publish_wall_ns"]
        published = int(np.count_nonzero((wall >= int(report["started_ns"])) & (wall < int(report["cutoff_ns"]))))
    base = (published - before_start) if published is not None else usable_received
    synced = report.get("synced") or {}
    return {"packets_admitted": admitted, "packets_written": report.get("packets_written"),
            "left_received": received, "left_published_while_recording": published,
            "left_usable_received": usable_received,
            "matched_fraction": min(1.0, admitted / base) if base and base > 0 else None,
            "matched_of_received": admitted / usable_received if usable_received > 0 else None,
            "queue_overflow": drops.get("queue_overflow"), "match_drops": drops.get("match_total"),
            "png": report.get("png"), "disk_mb_per_s": report.get("disk_mb_per_s"),
            "wall_time_s": report.get("wall_time_s"),
            "synced": {"published": synced.get("published"), "offered": synced.get("offered"),
                       "dropped_queue_full": synced.get("dropped_queue_full"),
                       "without_subscriber": synced.get("without_subscriber"),
                       "latency_ms": synced.get("latency_ms") or {},
                       **{part: synced.get(part) or {} for part in ("decision_ms", "handoff_ms", "publish_ms")}}}


def pixel_check(clip_dir, camera_log: PublishLog, frames_per_camera: int = PIXEL_CHECK_FRAMES) -> Dict[str, Any]:
    """Spot check that a clip's pixels belong to its stamps: the time code decoded from a few frames
    per camera (first, last, evenly between) must be the pixel time camera_sim published under that
    frame's header stamp. Counts checked frames, mismatches and unreadable time codes."""
    from ..sim import TimeCodeError, decode_capture_time_ns
    clip = RawClip(clip_dir)
    indices = clip.indices
    picks = sorted({indices[int(round(i))] for i in np.linspace(0, len(indices) - 1, frames_per_camera)}) \
        if indices else []
    topics = {camera_of(t): t for t in camera_log.topics if camera_of(t)}
    result = {"checked": 0, "mismatched": 0, "unreadable": 0, "problems": []}
    for index in picks:
        parsed = clip.time_syn(index)
        headers = (parsed.get("raw") or {}).get("image_header_stamps") or {}
        for camera, stamp in (parsed.get("images") or {}).items():
            topic = topics.get(camera)
            if topic is None:
                continue
            header = headers.get(camera)
            stamp_ns = schema.stamp_from_dict(header) if isinstance(header, dict) else int(stamp)
            try:
                pixel_ns = decode_capture_time_ns(clip.read_image(camera, index))
            except (ClipError, TimeCodeError, ValueError):
                result["unreadable"] += 1
                continue
            result["checked"] += 1
            try:
                camera_log.true_capture_ns(topic, stamp_ns, pixel_ns=pixel_ns)
            except FrameTruthError as err:
                result["mismatched"] += 1
                result["problems"].append(str(err))
    result["problems"] = result["problems"][:5]
    return result


def _pixel_check_or_error(clip_dir, camera_log_path) -> Dict[str, Any]:
    try:
        return pixel_check(clip_dir, read_publish_log(camera_log_path))
    except (ClipError, OSError, ValueError, KeyError) as err:
        return {"error": str(err)}


def analyse_online(runs: ScenarioRuns, run: ProcessRun, published, tolerance: float, duration_s: float):
    """Ground truth of every image from camera_sim's publish log, by header stamp (replayed
    compressed frames show the loop frame's time code, not their capture time); the pixels are
    spot-checked against the log (pixel_check)."""
    stamps = read_clip_stamps(run.output, ground_truth=True, camera_log=run.camera_publish_log)
    left_topic = _left_topic(published)
    window = metrics.recorded_window({left_topic: published[left_topic]}, {left_topic: stamps.left_ns}, duration_s)
    result = {"recorder": "online", "window": _window_json(window, duration_s),
              "usage": _usage_json(run, duration_s), "sync": sync_statistics(stamps),
              "intake": _intake(run.output / ONLINE_REPORT, online_intake),
              "pixel_check": _pixel_check_or_error(run.output, run.camera_publish_log)}
    try:
        result["online"] = online_figures(read_json(run.output / ONLINE_REPORT), published[left_topic])
    except (OSError, ValueError, KeyError, TypeError) as err:
        result["online"] = {"error": f"recording_report.json: {err}"}
    if window is not None:
        result["output_rate_hz"] = {"packets": metrics.written_rate_hz(published[left_topic], stamps.left_ns, window)}
        result["frames"] = _delivery_json({left_topic: metrics.delivery(published[left_topic], stamps.left_ns, window)})
        result["source"] = source_summary(runs.scenario, published, window, tolerance)
    return result


def analyse_recorded_streams(runs: ScenarioRuns, recorder: str, run: ProcessRun, published,
                             recorded: Mapping[str, np.ndarray], tolerance: float, duration_s: float) -> Dict[str, Any]:
    """Offline raw log and bag alike: every published topic should be on disk, every message."""
    expected = [t for t in published if not t.startswith("/IO/")]  # raw contact events: the bridge's state is recorded
    empty = np.zeros(0, dtype=np.int64)
    in_log = {t: np.asarray(recorded.get(t, empty), dtype=np.int64) for t in expected}
    missing = sorted(t for t, s in in_log.items() if s.size == 0)
    window = metrics.recorded_window(published, in_log, duration_s)
    result: Dict[str, Any] = {"recorder": recorder, "window": _window_json(window, duration_s),
                              "missing_topics": missing, "usage": _usage_json(run, duration_s)}
    cameras = {t: s for t, s in in_log.items() if is_image_topic(t)}
    if window is not None:
        result["output_rate_hz"] = {t: metrics.written_rate_hz(published[t], s, window) for t, s in cameras.items()}
        result["frames"] = _delivery_json({t: metrics.delivery(published[t], s, window) for t, s in cameras.items()})
        result["samples"] = _delivery_json({t: metrics.delivery(published[t], s, window)
                                            for t, s in in_log.items() if t not in cameras})
        result["source"] = source_summary(runs.scenario, published, window, tolerance)
    return result


def offline_intake_of(raw_dir) -> Optional[Dict[str, Any]]:
    return _intake(raw_dir / OFFLINE_REPORT, offline_intake)


def offline_report_figures(raw_dir) -> Optional[Dict[str, Any]]:
    """From the raw logger's report: per camera frames received/written/dropped and its encode time
    per frame, the logger's own CPU figure and the bytes it wrote."""
    try:
        report = read_json(raw_dir / OFFLINE_REPORT)
    except (OSError, ValueError):
        return None
    keep = ("topic", "frames_received", "frames_written", "frames_dropped", "frames_missing_upstream",
            "encode_ms_per_frame", "max_queue_depth", "bytes")
    cameras = {name: {k: c.get(k) for k in keep} for name, c in (report.get("cameras") or {}).items()}
    return {"cameras": cameras, "cpu_cores_used": report.get("cpu_cores_used"), "codec": report.get("codec"),
            "total_bytes": report.get("total_bytes"), "wall_time_s": report.get("wall_time_s"),
            "samples_lost": sum(int(t.get("samples_lost") or 0) for t in (report.get("topics") or {}).values())}


def offline_recorded_stamps(raw_dir) -> Dict[str, np.ndarray]:
    """Header stamps per topic (as published; camera latency is not taken off here)."""
    recording = RawRecording.open(raw_dir)
    stamps = {c.topic: c.header_stamps_ns for c in recording.cameras.values()}
    stamps.update({k.topic: k.stamps_ns for k in recording.kinematics})
    return stamps


def bag_sync_stamps(bag: Mapping[str, Mapping[str, np.ndarray]],
                    published: Optional[Mapping[str, np.ndarray]] = None) -> Optional[ClipStamps]:
    """The bag's stamps as sync_report sees a clip (left image = master clock, nearest of the rest).
    Images' true capture times: from the publish log records by header stamp when published is
    given, else bag["true"] (time codes decoded by bag_stamps.py)."""
    left_topic = next((t for t in bag["stamps"] if camera_of(t) == "left"), None)
    if left_topic is None:
        return None

    def truth(topic):
        if published is not None and is_image_topic(topic) and topic in published:
            return metrics.true_capture_of(published[topic], bag["stamps"][topic])
        return (bag.get("true") or {}).get(topic)

    streams = {}
    for topic, stamps in bag["stamps"].items():
        label = metrics.topic_label(topic)
        if label is not None:
            streams[label] = RecordedStream(stamps, truth(topic))
    left = RecordedStream(bag["stamps"][left_topic], truth(left_topic))
    return metrics.bag_clip_stamps(left, streams)


def bag_pixel_check(pixels: Mapping[str, np.ndarray], published: Mapping[str, np.ndarray]) -> Dict[str, Any]:
    """bag_stamps.py's (stamp, decoded time code) pairs against the pixel time camera_sim published
    under each stamp: checked, mismatched (another frame's pixels, or a stamp never published),
    unreadable."""
    result = {"checked": 0, "mismatched": 0, "unreadable": 0, "problems": []}
    for topic, pairs in pixels.items():
        records = published.get(topic)
        for stamp_ns, pixel_ns in np.asarray(pairs, dtype=np.int64).reshape(-1, 2):
            if pixel_ns < 0:
                result["unreadable"] += 1
                continue
            result["checked"] += 1
            expected = metrics.pixel_time_of(records, np.array([stamp_ns]))[0] if records is not None else -1
            if expected != pixel_ns:
                result["mismatched"] += 1
                result["problems"].append(f"{topic}: stamp {int(stamp_ns)} shows {int(pixel_ns)}, "
                                          f"published with {int(expected)}")
    result["problems"] = result["problems"][:5]
    return result


def analyse_detached(match: ProcessRun, raw_recorded_s: Optional[float], camera_log=None,
                     cameras: Sequence[str] = ()) -> Dict[str, Any]:
    """detached_match's clip: wall and CPU over the recorded span, rate, sync statistics (images'
    ground truth from camera_log, camera_sim's publish log, when given)."""
    stamps = read_clip_stamps(match.output, ground_truth=True, camera_log=camera_log)
    recorded_s = raw_recorded_s if raw_recorded_s else None
    frames = int(stamps.left_ns.size)
    result = {"wall_s": match.wall_s, "cpu_s": match.cpu_s, "system_cpu_s": match.system_cpu_s,
              "peak_rss_bytes": match.peak_rss_bytes,
              "recorded_s": recorded_s, "wall_per_recorded_s": match.wall_s / recorded_s if recorded_s else None,
              "cpu_per_recorded_s": match.cpu_s / recorded_s if recorded_s else None,
              "frames": frames, "cameras": list(cameras), "output_rate_hz": metrics.stream_rate_hz(stamps.left_ns),
              "cpu_ms_per_frame": 1000 * match.cpu_s / frames if frames else None,
              "bytes_on_disk": (match.disk or {}).get("allocated"), "sync": sync_statistics(stamps),
              "beside": dict(match.context)}
    if camera_log is not None:
        result["pixel_check"] = _pixel_check_or_error(match.output, camera_log)
    return result


def read_published(run: ProcessRun) -> Dict[str, np.ndarray]:
    """What the simulator published during this recorder's run (its own simulator run)."""
    return merged_publish_logs(read_publish_log(run.kin_publish_log), read_publish_log(run.camera_publish_log))
