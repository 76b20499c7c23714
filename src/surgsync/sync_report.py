"""``sync_report.py <clip or data_root>``: how well a recording is synchronized.

Per topic, the latency to the master clock (|stamp of the matched sample - image_left_stamp|, the
SurgSync paper's definition) from time_syn: mean, std, median, p99 and max in ms; the recording
frequency from the left image stamps; drops from the recorder's report when the clip has one; the
paper's recorder-comparison table (its Table III) with its numbers beside, both columns: online
matching (the nearest sample) and offline matching over the k closest samples of each kinematic
topic (time_syn's ``k_closest_stamps``, written by detached_match.py --k; the paper used k = 5); the
latency histogram of those columns (the paper's Fig. 5; its counts also in sync_report.json) and a
latency-over-time plot (PNG). Frames that carry the simulator's time code also give the
ground-truth synchronization error (true capture time of each stream minus the left image's).

    python3 -m surgsync.sync_report <clip> [--out DIR]
    python3 -m surgsync.sync_report <data_root> [--out DIR]     # every clip, pooled per variant
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import pathlib
import sys
from typing import Any, Callable, Dict, Iterable, List, Mapping, Optional, Sequence, Tuple

import numpy as np

from .clip import RawClip, schema
from .clip.errors import ClipError
from .sim.publish_log import PublishLogError
from .clip.io import atomic_write_bytes, read_json
from .clip.order import index_gap_problem, stamp_order_problem
from .latency.plots import latency_histogram, plot_latencies, table_iii_series
from .latency.summary import latency_summary
from .units import ns_to_s

#: The recorder's own report at the clip root (drops, queue overflows); optional.
RECORDING_REPORT_FILES = ("recording_report.json", "meta/recording_report.json")
REPORT_FOLDER = "sync_report"
FREQUENCY_WINDOW_NS = 1_000_000_000
#: The SurgSync paper's recorder comparison (its table of online- against offline-matching figures).
PAPER_FIGURES = {
    "online": {"latency_mean_ms": 6.36, "latency_std_ms": 4.72, "latency_median_ms": 5.58,
               "frequency_mean_hz": 4.04, "frequency_std_hz": 1.69},
    "offline": {"latency_mean_ms": 1.35, "latency_std_ms": 0.81, "latency_median_ms": 1.33,
                "frequency_mean_hz": 10.0, "frequency_std_hz": None},
}
#: The paper's offline latency is over the 5 closest samples of each topic.
PAPER_OFFLINE_K = 5


def topic_names(parsed_time_syn: Mapping[str, Any]) -> Iterable[Tuple[str, int]]:
    """(topic label, stamp_ns) of every stamp of a frame except the master clock itself.

    Labels: ``image_right``, ``image_side``, ``<ARM>/<topic>`` with topic a schema.KINEMATIC_TOPICS key.
    """
    for stream, stamp_ns in parsed_time_syn["images"].items():
        if stream != "left":
            yield f"image_{stream}", stamp_ns
    for arm, topics in parsed_time_syn["kinematics"].items():
        for topic, stamp_ns in topics.items():
            yield f"{arm}/{topic}", stamp_ns


@dataclasses.dataclass
class ClipStamps:
    """The stamps of one clip: left image stamps and, per topic, (frame position, stamp - left) in ns."""

    variant: str
    left_ns: np.ndarray
    offsets_ns: Dict[str, List[Tuple[int, int]]]
    #: Ground truth from the simulator's time code: topic -> (frame position, error_ns); empty otherwise.
    truth_error_ns: Dict[str, List[Tuple[int, int]]]
    report: Optional[Dict[str, Any]]
    #: Index gaps and left stamps going back (surgsync.clip.order): warned about, not hidden.
    order_problems: List[str] = dataclasses.field(default_factory=list)
    #: The capture latency the recorder removed from each camera's stamps (time_syn's
    #: camera_latency_ms); a camera not in it was matched at its header stamps (uncalibrated).
    camera_latency_ms: Dict[str, float] = dataclasses.field(default_factory=dict)
    #: sync_audit.py's residual lag per camera (preprocess/sync_audit/sync_audit.json), if audited.
    audit: Dict[str, Any] = dataclasses.field(default_factory=dict)
    #: Offline clips: per topic, stamp - left of each of the k closest samples of every frame (a
    #: camera: its one matched frame); None for a clip matched online (one sample per topic).
    k_closest_offsets_ns: Optional[Dict[str, List[int]]] = None
    #: The k of those k closest samples (the most any topic of the clip holds; 1 without the block).
    k: Optional[int] = None


def _decoder() -> Optional[Callable[[np.ndarray], Optional[int]]]:
    try:
        from .sim.ground_truth import decode_capture_time_ns
    except ImportError:
        return None
    return decode_capture_time_ns


def _true_capture_ns(decode, clip: RawClip, stream: str, index: int) -> Optional[int]:
    try:
        value = decode(clip.read_image(stream, index))
    except (ClipError, ValueError):
        return None
    return None if value is None else int(value)


def _publish_log_truth(camera_log, clip: RawClip) -> Callable[[str, int, Mapping[str, Any]], Optional[int]]:
    """(camera, frame index, time_syn) -> the frame's true capture time from camera_sim's publish
    log, looked up by the frame's header stamp: the ground truth of replayed (compressed) frames,
    whose time code is the loop frame's, not the capture time."""
    from .sim.publish_log import FrameTruthError, read_publish_log

    log = read_publish_log(camera_log)

    def topic_of(camera: str) -> Optional[str]:
        marker = "/side" if camera == "side" else f"/{camera}/"
        return next((t for t in log.topics if (t.startswith(marker) if camera == "side" else marker in t)
                     and "camera_info" not in t), None)

    def truth(camera: str, index: int, parsed: Mapping[str, Any]) -> Optional[int]:
        header = ((parsed.get("raw") or {}).get("image_header_stamps") or {}).get(camera)
        stamp_ns = schema.stamp_from_dict(header) if isinstance(header, dict) else parsed["images"][camera]
        topic = topic_of(camera)
        if topic is None:
            return None
        try:
            return log.true_capture_ns(topic, stamp_ns)
        except FrameTruthError:
            return None
    return truth


def k_closest_offsets(parsed: Mapping[str, Any], left_ns: int) -> Iterable[Tuple[str, List[int]]]:
    """(topic label, [stamp - left of each of its k closest samples]) of one offline frame; a topic
    without a ``k_closest_stamps`` entry (k = 1, or a camera) has its one matched stamp."""
    k_closest = (parsed.get("raw") or {}).get("k_closest_stamps") or {}
    for topic, stamp_ns in topic_names(parsed):
        arm, _, name = topic.partition("/")
        listed = (k_closest.get(arm) or {}).get(name) if not topic.startswith("image_") else None
        if isinstance(listed, list) and listed:
            yield topic, [schema.stamp_from_dict(stamp) - left_ns for stamp in listed]
        else:
            yield topic, [stamp_ns - left_ns]


def read_clip_stamps(path, ground_truth: bool = True, camera_log=None) -> ClipStamps:
    """camera_log: camera_sim's publish log; when given, images' true capture times come from it
    instead of the time code in their pixels (needed for replayed compressed frames)."""
    clip = RawClip(path)
    if not clip.indices:
        raise ClipError(f"{clip.path} has no frames (time_syn/ is empty)")
    decode = _decoder() if ground_truth else None
    if decode is not None and _true_capture_ns(decode, clip, "left", clip.indices[0]) is None:
        decode = None  # not a simulator clip: its images carry no time code
    if ground_truth and camera_log is not None:
        from_log = _publish_log_truth(camera_log, clip)
        decode = None
    left, offsets, truth, latency_ms = [], {}, {}, {}
    offline = clip.variant is schema.Variant.OFFLINE
    k_offsets: Optional[Dict[str, List[int]]] = {} if offline else None
    k = 1 if offline else None
    for position, index in enumerate(clip.indices):
        parsed = clip.time_syn(index)
        if position == 0:
            applied = (parsed.get("raw") or {}).get("camera_latency_ms") or {}
            latency_ms = {str(k): float(v) for k, v in applied.items() if isinstance(v, (int, float)) and v}
        left_ns = parsed["images"]["left"]
        left.append(left_ns)
        if k_offsets is not None:
            for topic, values in k_closest_offsets(parsed, left_ns):
                k_offsets.setdefault(topic, []).extend(values)
                k = max(k, len(values))
        if ground_truth and camera_log is not None:
            def image_truth(camera, index=index, parsed=parsed):
                return from_log(camera, index, parsed)
        elif decode:
            def image_truth(camera, index=index):
                return _true_capture_ns(decode, clip, camera, index)
        else:
            image_truth = None
        true_left_ns = image_truth("left") if image_truth else None
        for topic, stamp_ns in topic_names(parsed):
            offsets.setdefault(topic, []).append((position, stamp_ns - left_ns))
            if true_left_ns is None:
                continue
            # Images: their own true capture time; kinematics: the simulator stamps a sample with
            # the time it describes, so the stamp is the truth.
            true_ns = image_truth(topic[len("image_"):]) if topic.startswith("image_") else stamp_ns
            if true_ns is not None:
                truth.setdefault(topic, []).append((position, true_ns - true_left_ns))
    report = None
    for name in RECORDING_REPORT_FILES:
        if (clip.path / name).is_file():
            report = read_json(clip.path / name)
            break
    problems = index_gap_problem(clip.indices) + stamp_order_problem(clip.indices, left)
    return ClipStamps(clip.variant.value, np.asarray(left, dtype=np.int64), offsets, truth, report, problems,
                      latency_ms, _audit_of(clip.path), k_offsets, k)


def frequency_summary(left_ns: np.ndarray) -> Dict[str, Any]:
    """Recording frequency from the left stamps: frames per one-second window from the first frame
    (complete windows only; the recorders' reports count the same way), the overall frames per
    second, and how many frame intervals are much longer than usual."""
    stamps = np.sort(np.asarray(left_ns, dtype=np.int64))
    duration_ns = int(stamps[-1] - stamps[0]) if stamps.size else 0
    windows = duration_ns // FREQUENCY_WINDOW_NS
    window_of = (stamps - stamps[0]) // FREQUENCY_WINDOW_NS if stamps.size else stamps
    counts = np.bincount(window_of[window_of < windows], minlength=windows) if windows else np.zeros(0, int)
    intervals_ns = np.diff(stamps)
    summary: Dict[str, Any] = {"frames": int(stamps.size), "window_counts": [int(c) for c in counts],
                               "mean_hz": float(counts.mean()) if counts.size else None,
                               "std_hz": float(counts.std()) if counts.size else None,
                               "overall_hz": float(intervals_ns.size / ns_to_s(duration_ns)) if duration_ns else None}
    if intervals_ns.size:
        # an interval much longer than usual is where the recorder skipped reference frames
        summary["long_intervals"] = int(np.sum(intervals_ns > 1.5 * np.median(intervals_ns)))
    return summary


def _numeric_leaves(obj: Any, where: str) -> Dict[str, float]:
    if isinstance(obj, (int, float)) and not isinstance(obj, bool):
        return {where: obj}
    found: Dict[str, float] = {}
    if isinstance(obj, dict):
        for key, value in obj.items():
            found.update(_numeric_leaves(value, f"{where}.{key}" if where else str(key)))
    return found


def drop_counts(report: Any) -> Dict[str, float]:
    """Drop counters of a recording report by key path: every number under its ``drops`` block,
    and elsewhere every number whose key names drops or overflows."""
    found: Dict[str, float] = {}
    if isinstance(report, dict):
        for key, value in report.items():
            if key == "drops":
                found.update(_numeric_leaves(value, key))
            elif isinstance(value, dict):
                found.update({f"{key}.{k}": v for k, v in drop_counts(value).items()})
            elif any(word in str(key).lower() for word in ("drop", "overflow")) and \
                    isinstance(value, (int, float)) and not isinstance(value, bool):
                found[str(key)] = value
    return found


def report_for(clips: Sequence[ClipStamps]) -> Dict[str, Any]:
    """Pooled statistics of clips of one variant."""
    offsets: Dict[str, List[int]] = {}
    truth: Dict[str, List[int]] = {}
    for clip in clips:
        for topic, pairs in clip.offsets_ns.items():
            offsets.setdefault(topic, []).extend(v for _, v in pairs)
        for topic, pairs in clip.truth_error_ns.items():
            truth.setdefault(topic, []).extend(v for _, v in pairs)
    frequency = [frequency_summary(clip.left_ns) for clip in clips]
    counts = np.asarray([c for f in frequency for c in f["window_counts"]], dtype=float)
    result = {
        "clips": len(clips), "frames": int(sum(c.left_ns.size for c in clips)),
        "latency": {"all_topics": latency_summary([v for values in offsets.values() for v in values]),
                    "per_topic": {topic: latency_summary(values) for topic, values in sorted(offsets.items())}},
        "frequency": {"mean_hz": float(counts.mean()) if counts.size else None,
                      "std_hz": float(counts.std()) if counts.size else None,
                      "overall_hz": float(sum(f["frames"] - 1 for f in frequency) /
                                          sum(ns_to_s(np.ptp(c.left_ns)) for c in clips))
                      if any(np.ptp(c.left_ns) for c in clips) else None,
                      "per_clip": frequency},
        "drops": [drop_counts(c.report) if c.report is not None else None for c in clips],
        "camera_latency_ms": [c.camera_latency_ms for c in clips],
        "sync_audit": [c.audit for c in clips],
    }
    k_clips = [clip for clip in clips if clip.k_closest_offsets_ns is not None]
    if k_clips:
        pooled: Dict[str, List[int]] = {}
        for clip in k_clips:
            for topic, values in clip.k_closest_offsets_ns.items():
                pooled.setdefault(topic, []).extend(values)
        result["latency_k_closest"] = {
            "k": max(clip.k for clip in k_clips),
            "all_topics": latency_summary([v for values in pooled.values() for v in values]),
            "per_topic": {topic: latency_summary(values) for topic, values in sorted(pooled.items())}}
    if truth:
        result["ground_truth_error"] = {
            "all_topics": latency_summary([v for values in truth.values() for v in values]),
            "per_topic": {topic: latency_summary(values) for topic, values in sorted(truth.items())}}
    return result


def _fmt(mean: Optional[float], std: Optional[float] = None) -> str:
    if mean is None:
        return "-"
    return f"{mean:.2f}" if std is None else f"{mean:.2f} ± {std:.2f}"


def paper_table(reports: Mapping[str, Dict[str, Any]]) -> str:
    """The paper's recorder-comparison rows: this recording's variants, then the paper's two columns."""
    def column(latency: Mapping[str, Any], r: Mapping[str, Any]) -> Dict[str, Any]:
        return {"latency_mean_ms": latency.get("mean_ms"), "latency_std_ms": latency.get("std_ms"),
                "latency_median_ms": latency.get("median_ms"), "frequency_mean_hz": r["frequency"]["mean_hz"],
                "frequency_std_hz": r["frequency"]["std_hz"], "overall_hz": r["frequency"]["overall_hz"]}

    columns = []
    for variant, r in reports.items():
        columns.append((f"this {variant}, nearest", column(r["latency"]["all_topics"], r)))
        if "latency_k_closest" in r:
            k_closest = r["latency_k_closest"]
            columns.append((f"this {variant}, {k_closest['k']} closest", column(k_closest["all_topics"], r)))
    columns += [("paper online-matching, nearest", PAPER_FIGURES["online"]),
                (f"paper offline-matching, {PAPER_OFFLINE_K} closest", PAPER_FIGURES["offline"])]
    rows = [("time latency mean ± std (ms)", lambda c: _fmt(c["latency_mean_ms"], c["latency_std_ms"])),
            ("time latency median (ms)", lambda c: _fmt(c["latency_median_ms"])),
            # frames per complete one-second window, mean ± std (the paper's offline figure has no spread)
            ("recording frequency (Hz)", lambda c: _fmt(c["frequency_mean_hz"], c["frequency_std_hz"])),
            ("frames / duration (Hz)", lambda c: _fmt(c.get("overall_hz")))]
    header = ["attribute"] + [name for name, _ in columns]
    lines = [header] + [[label] + [cell(c) for _, c in columns] for label, cell in rows]
    widths = [max(len(line[k]) for line in lines) for k in range(len(header))]
    text = [" | ".join(v.ljust(w) for v, w in zip(line, widths)) for line in lines]
    text.insert(1, "-+-".join("-" * w for w in widths))
    return "\n".join(text)


def topic_table(report: Dict[str, Any], key: str = "latency") -> str:
    lines = [f"{'topic':28s} {'n':>6s} {'mean':>8s} {'std':>8s} {'median':>8s} {'p99':>8s} {'max':>8s}  (ms)"]
    for topic, s in list(report[key]["per_topic"].items()) + [("all topics", report[key]["all_topics"])]:
        if s.get("count"):
            lines.append(f"{topic:28s} {s['count']:6d} {s['mean_ms']:8.3f} {s['std_ms']:8.3f} "
                         f"{s['median_ms']:8.3f} {s['p99_ms']:8.3f} {s['max_ms']:8.3f}")
    return "\n".join(lines)


def find_clip_folders(path: pathlib.Path) -> Tuple[List[pathlib.Path], bool]:
    """(clips, is_data_root): a clip folder itself, or every clip of a data root."""
    if (path / "time_syn").is_dir():
        return [path], False
    from .process.pipeline import find_clips
    return find_clips(path), True


AUDIT_FILE = pathlib.Path("preprocess") / "sync_audit" / "sync_audit.json"


def _audit_of(clip_path: pathlib.Path) -> Dict[str, Any]:
    """camera -> {"lag_ms", "ci_ms", "identifiable"} from a sync_audit.py run on the clip, or {}."""
    try:
        cameras = json.loads((clip_path / AUDIT_FILE).read_text())["cameras"]
    except (OSError, ValueError, KeyError, TypeError):
        return {}
    return {camera: {key: value.get(key) for key in ("lag_ms", "ci_ms", "identifiable")}
            for camera, value in cameras.items() if isinstance(value, dict)}


def audit_line(per_clip: Sequence[Mapping[str, Any]]) -> Optional[str]:
    """The residual lag sync_audit.py estimated from tool motion, where it was run."""
    parts = []
    for clip in per_clip:
        for camera, result in clip.items():
            if result.get("identifiable") and result.get("lag_ms") is not None:
                low, high = result.get("ci_ms") or (None, None)
                interval = f" [{low:.2f}, {high:.2f}]" if low is not None else ""
                parts.append(f"{camera} {result['lag_ms']:+.2f} ms{interval}")
            else:
                parts.append(f"{camera} not identifiable")
    return "residual lag (sync_audit.py, from tool motion): " + ", ".join(parts) if parts else None


def latency_applied_line(per_clip: Sequence[Mapping[str, float]]) -> str:
    """What camera latency the clips' stamps had removed (stamp-to-stamp latencies above are
    between capture times where it was, between arrival stamps where it was not)."""
    applied = sorted({f"{camera} {value:g} ms" for clip in per_clip for camera, value in clip.items()})
    if not applied:
        return ("camera latency: uncalibrated (image stamps are arrival times; the true error includes "
                "each camera's capture latency: calibrate with latency_probe.py)")
    return "camera latency removed from the image stamps: " + ", ".join(applied)


def build_report(target, out_dir=None, plots: bool = True, ground_truth: bool = True,
                 camera_log=None) -> Tuple[Dict[str, Any], str, pathlib.Path]:
    """Read, summarize and write the report of a clip or a data root; returns (report, text, out_dir)."""
    target = pathlib.Path(target)
    if not target.is_dir():
        raise ClipError(f"{target} is not a folder")
    paths, is_root = find_clip_folders(target)
    if not paths:
        raise ClipError(f"{target} is neither a clip (no time_syn/) nor a data root with clips")
    clips_by_variant: Dict[str, List[ClipStamps]] = {}
    for path in paths:
        if (path / schema.IN_PROGRESS_MARKER).exists():
            print(f"sync_report: {path} is still being recorded, left out", file=sys.stderr)
            continue
        stamps = read_clip_stamps(path, ground_truth=ground_truth, camera_log=camera_log)
        for problem in stamps.order_problems:
            print(f"sync_report: warning: {path}: {problem} (the validator rejects it; its latencies "
                  "are reported as they are)", file=sys.stderr)
        clips_by_variant.setdefault(stamps.variant, []).append(stamps)
    if not clips_by_variant:
        raise ClipError(f"{target}: every clip is still being recorded")
    reports = {variant: report_for(clips) for variant, clips in clips_by_variant.items()}
    out_dir = pathlib.Path(out_dir) if out_dir else (target / REPORT_FOLDER if is_root
                                                     else target / "preprocess" / REPORT_FOLDER)
    out_dir.mkdir(parents=True, exist_ok=True)
    sections = [paper_table(reports)]
    for variant, report in reports.items():
        sections.append(f"{variant}: {report['clips']} clip(s), {report['frames']} frames, nearest sample\n"
                        + topic_table(report))
        if "latency_k_closest" in report:
            sections.append(f"{variant}: over the {report['latency_k_closest']['k']} closest samples of each "
                            "kinematic topic (offline matching, Table III)\n" + topic_table(report, "latency_k_closest"))
        sections.append(f"{variant}: " + latency_applied_line(report["camera_latency_ms"]))
        audited = audit_line(report["sync_audit"])
        if audited:
            sections.append(f"{variant}: {audited}")
        if "ground_truth_error" in report:
            source = "simulator publish log" if camera_log is not None else "simulator time code"
            sections.append(f"{variant}: ground-truth synchronization error ({source})\n"
                            + topic_table(report, "ground_truth_error"))
        counters = [d for d in report["drops"] if d is not None]
        if counters:
            nonzero = [f"  {k}: {v}" for d in counters for k, v in d.items() if v]
            total = sum(len(d) for d in counters)
            sections.append(f"{variant}: drops from {len(counters)} recording report(s): "
                            + ("\n" + "\n".join(nonzero) if nonzero else f"none ({total} counters, all zero)"))
    text = "\n\n".join(sections)
    histogram = latency_histogram(table_iii_series(clips_by_variant))
    written = plot_latencies(clips_by_variant, out_dir, histogram) if plots else []
    atomic_write_bytes(out_dir / "sync_report.json",
                       json.dumps({"target": str(target), "variants": reports, "latency_histogram": histogram},
                                  indent=1).encode(), fsync=False)
    atomic_write_bytes(out_dir / "sync_report.txt", (text + "\n").encode(), fsync=False)
    return {"variants": reports, "latency_histogram": histogram, "plots": [str(p) for p in written]}, text, out_dir


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog="sync_report.py", description=__doc__.split("\n\n")[0])
    parser.add_argument("target", help="a clip folder or a data root")
    parser.add_argument("--out", help="output folder (default <clip>/preprocess/sync_report or <root>/sync_report)")
    parser.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    parser.add_argument("--no-ground-truth", action="store_true",
                        help="do not decode the simulator's time code from the images (faster)")
    parser.add_argument("--camera-publish-log", default=None, metavar="FILE",
                        help="camera_sim's publish log: the images' true capture times from it (by header "
                             "stamp) instead of their time code; needed for replayed compressed frames")
    args = parser.parse_args(argv)
    try:
        _, text, out_dir = build_report(args.target, args.out, plots=not args.no_plots,
                                        ground_truth=not args.no_ground_truth, camera_log=args.camera_publish_log)
    except PublishLogError as err:
        print(f"sync_report: error: {err}", file=sys.stderr)
        return 1
    except ClipError as err:
        print(f"sync_report: error: {err}", file=sys.stderr)
        return 1
    print(text)
    print(f"\nsync_report: written to {out_dir}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
