"""From what a scenario wrote to the benchmark's numbers (one JSON-able dict per recorder).

Reads the simulator's publish logs (what was published), the recorders' outputs (online clip,
offline raw log + detached_match clip, bag) and combines them with the pure functions of
surgsync.bench.metrics; latency and ground-truth statistics are surgsync.sync_report's.
"""
from __future__ import annotations

from typing import Any, Dict, Mapping, Optional

import numpy as np

from ..clip.io import read_json
from ..raw_recording import RawRecording
from ..sim.publish_log import PublishLog, read_publish_log
from ..sync_report import ClipStamps, read_clip_stamps, report_for
from . import metrics
from .metrics import Delivery, RecordedStream, Window
from .runner import ProcessRun, ScenarioRuns
from .scenarios import Scenario

LEFT_SUFFIX = "/left/image_raw"
ONLINE_REPORT = "recording_report.json"
OFFLINE_REPORT = "meta/recording_report.json"


def merged_publish_logs(*logs: PublishLog) -> Dict[str, np.ndarray]:
    return {topic: log.topic_records(topic) for log in logs for topic in log.topics}


def _left_topic(published: Mapping[str, np.ndarray]) -> str:
    return next(t for t in published if t.endswith(LEFT_SUFFIX))


def source_summary(scenario: Scenario, published: Mapping[str, np.ndarray], window: Window,
                   tolerance: float) -> Dict[str, Any]:
    """The simulator's achieved rates in the window, and whether it kept up with the nominal ones."""
    achieved = {t: metrics.achieved_rate_hz(r, window) for t, r in published.items()}
    nominal = {t: scenario.nominal_rate_hz(t) for t in published}
    short = metrics.source_shortfalls(achieved, nominal, tolerance)
    images = {t: v for t, v in achieved.items() if t.endswith("/image_raw")}
    kinematic = [v for t, v in achieved.items()
                 if v is not None and nominal[t] is not None and not t.endswith("/image_raw")]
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
    disk = run.disk or {}
    return {"wall_s": run.wall_s, "cpu_s": run.cpu_s, "cpu_s_per_recorded_s": run.cpu_s / recorded_s,
            "peak_rss_bytes": run.peak_rss_bytes, "processes": sorted(set(run.processes.values())),
            "bytes_on_disk": disk.get("allocated"), "bytes_apparent": disk.get("apparent"),
            "files": disk.get("files"),
            "bytes_per_recorded_s": disk["allocated"] / recorded_s if disk else None,
            "output": str(run.output) if run.output else None}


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
              if str(s.get("topic", "")).endswith("/image_raw")}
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


def analyse_online(runs: ScenarioRuns, run: ProcessRun, published, tolerance: float, duration_s: float):
    stamps = read_clip_stamps(run.output, ground_truth=True)
    left_topic = _left_topic(published)
    window = metrics.recorded_window({left_topic: published[left_topic]}, {left_topic: stamps.left_ns}, duration_s)
    result = {"recorder": "online", "window": _window_json(window, duration_s),
              "usage": _usage_json(run, duration_s), "sync": sync_statistics(stamps),
              "intake": _intake(run.output / ONLINE_REPORT, online_intake)}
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
    cameras = {t: s for t, s in in_log.items() if t.endswith("/image_raw")}
    if window is not None:
        result["output_rate_hz"] = {t: metrics.written_rate_hz(published[t], s, window) for t, s in cameras.items()}
        result["frames"] = _delivery_json({t: metrics.delivery(published[t], s, window) for t, s in cameras.items()})
        result["samples"] = _delivery_json({t: metrics.delivery(published[t], s, window)
                                            for t, s in in_log.items() if t not in cameras})
        result["source"] = source_summary(runs.scenario, published, window, tolerance)
    return result


def offline_intake_of(raw_dir) -> Optional[Dict[str, Any]]:
    return _intake(raw_dir / OFFLINE_REPORT, offline_intake)


def offline_recorded_stamps(raw_dir) -> Dict[str, np.ndarray]:
    recording = RawRecording.open(raw_dir)
    stamps = {c.topic: c.stamps_ns for c in recording.cameras.values()}
    stamps.update({k.topic: k.stamps_ns for k in recording.kinematics})
    return stamps


def bag_sync_stamps(bag: Mapping[str, Mapping[str, np.ndarray]]) -> Optional[ClipStamps]:
    """The bag's stamps as sync_report sees a clip (left image = master clock, nearest of the rest)."""
    left_topic = next((t for t in bag["stamps"] if t.endswith(LEFT_SUFFIX)), None)
    if left_topic is None:
        return None
    streams = {}
    for topic, stamps in bag["stamps"].items():
        label = metrics.topic_label(topic)
        if label is not None:
            streams[label] = RecordedStream(stamps, bag["true"].get(topic))
    left = RecordedStream(bag["stamps"][left_topic], bag["true"].get(left_topic))
    return metrics.bag_clip_stamps(left, streams)


def analyse_detached(match: ProcessRun, raw_recorded_s: Optional[float]) -> Dict[str, Any]:
    stamps = read_clip_stamps(match.output, ground_truth=True)
    recorded_s = raw_recorded_s if raw_recorded_s else None
    return {"wall_s": match.wall_s, "cpu_s": match.cpu_s, "peak_rss_bytes": match.peak_rss_bytes,
            "recorded_s": recorded_s, "wall_per_recorded_s": match.wall_s / recorded_s if recorded_s else None,
            "cpu_per_recorded_s": match.cpu_s / recorded_s if recorded_s else None,
            "frames": int(stamps.left_ns.size), "output_rate_hz": metrics.stream_rate_hz(stamps.left_ns),
            "bytes_on_disk": (match.disk or {}).get("allocated"), "sync": sync_statistics(stamps)}


def read_published(runs: ScenarioRuns) -> Dict[str, np.ndarray]:
    return merged_publish_logs(read_publish_log(runs.kin_publish_log), read_publish_log(runs.camera_publish_log))
