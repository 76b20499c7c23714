"""Bags -> one offline raw log (docs/raw_log_format.md), as if raw_logger had recorded them.

Receive times are the bag's record times (when rosbag received each message: the logger's
receive_ns), stamps the header stamps. Frames and samples are written in record-time order over all
bags. A cut or unindexed bag gives a raw log without meta/end_times.json, so detached_match.py
treats it as a log whose recorder was killed and says so.
"""
from __future__ import annotations

import dataclasses
import pathlib
import time
from typing import Callable, Dict, List, Optional, Sequence

from ..clip import schema
from ..clip.io import atomic_write_json
from ..rawlog.writer import RawLogWriter, estimate_missing_frames, rate_hz
from . import bags as bagio
from . import messages
from .errors import BagImportError
from .streams import choose_streams, recorded_topics

RECORDER_NAME = "surgsync bag_to_raw"


@dataclasses.dataclass
class ImportOptions:
    camera_ns: str = "/endoscope"
    side_ns: str = "/side"
    arms: Optional[Sequence[str]] = None  # None: every arm with a topic in the bags
    image_transport: Optional[str] = None  # None: as the bags hold the left camera
    side_image_transport: Optional[str] = None
    side_camera: Optional[bool] = None  # None: when the bags hold it
    contact: bool = True
    jpeg_quality: int = 90
    calibration_dir: str = ""
    hand_eye_dir: str = ""
    meta: Dict[str, object] = dataclasses.field(default_factory=dict)  # user_id, skill_level, case_type, tools, task
    tmp_dir: Optional[str] = None


@dataclasses.dataclass
class ImportResult:
    raw_dir: pathlib.Path
    complete: bool  # every bag read to its end as written
    notes: List[str]
    report: dict


class _Counter:
    """Rejected messages per stream, with the first reason (said once per stream)."""

    def __init__(self):
        self.counts: Dict[str, int] = {}
        self.first_reason: Dict[str, str] = {}

    def add(self, stream_id: str, reason: str) -> None:
        self.counts[stream_id] = self.counts.get(stream_id, 0) + 1
        self.first_reason.setdefault(stream_id, reason)


def convert_bags(paths: Sequence[str], data_root, options: ImportOptions,
                 say: Callable[[str], None] = lambda line: None) -> ImportResult:
    """Writes <data_root>/offline_raw/<n>/ from the bags; `say` gets each note as it arises.
    BagImportError (one line) when nothing can be converted."""
    started_wall = time.monotonic()
    started_cpu = time.process_time()
    notes: List[str] = []

    def note(line: str) -> None:
        notes.append(line)
        say(line)

    meta_data = _meta_data(options.meta)  # checked before anything is written
    with bagio.temporary_dir(options.tmp_dir) as work_dir:
        open_notes: List[str] = []
        opened = bagio.open_bags(paths, pathlib.Path(work_dir), open_notes)
        for line in open_notes:
            note(line)
        try:
            choice = choose_streams(bagio.all_topics(opened), options.camera_ns, options.side_ns, options.arms,
                                    options.image_transport, options.side_image_transport, options.side_camera,
                                    contact=options.contact)
            for line in choice.notes:
                note(line)
            writer = RawLogWriter(data_root, choice.manifest)
            result = _convert(opened, writer, options, meta_data, note)
        finally:
            bagio.close_bags(opened)
    result.report.update(wall_time_s=time.monotonic() - started_wall, cpu_time_s=time.process_time() - started_cpu)
    result.report["cpu_cores_used"] = (result.report["cpu_time_s"] / result.report["wall_time_s"]
                                       if result.report["wall_time_s"] > 0 else 0.0)
    result.report["notes"] = notes
    atomic_write_json(writer.meta("recording_report.json"), result.report)
    result.notes = notes
    return result


def _meta_data(meta: Dict[str, object]) -> dict:
    try:
        return schema.meta_data_record(user_id=meta.get("user_id"), skill_level=meta.get("skill_level"),
                                       case_type=meta.get("case_type"), tools=meta.get("tools") or {},
                                       task=meta.get("task") or None, recorder=RECORDER_NAME)
    except schema.ClipFormatError as err:
        raise BagImportError(str(err)) from err


def _convert(opened, writer: RawLogWriter, options: ImportOptions, meta_data: dict, note) -> ImportResult:
    manifest = writer.manifest
    by_topic = {entry["topic"]: entry for entry in manifest["streams"]}
    info_of = {entry["info_topic"]: entry["id"] for entry in manifest["streams"] if entry["kind"] == "image"}
    start_ns = min((bag.start_ns for bag in opened if bag.start_ns), default=0)
    config = {"bags": [str(bag.path) for bag in opened], "camera_ns": options.camera_ns, "side_ns": options.side_ns,
              "jpeg_quality": options.jpeg_quality, "codec": "mjpeg", "contact": options.contact,
              "calibration_dir": options.calibration_dir, "hand_eye_dir": options.hand_eye_dir,
              "resolved_data_root": str(writer.path.parent.parent)}
    writer.write_start_files(start_ns, meta_data, config)
    rejected = _Counter()
    received: Dict[str, int] = {}
    last_ns = start_ns
    for receive_ns, topic, message in bagio.merged_messages(opened, recorded_topics(manifest)):
        last_ns = max(last_ns, receive_ns)
        if topic in info_of:
            camera = info_of[topic]
            calibration = messages.camera_calibration(message)
            if calibration is not None and camera not in writer.camera_infos:
                writer.write_camera_info(camera, calibration)  # at the first message, as the logger
            continue
        entry = by_topic[topic]
        received[entry["id"]] = received.get(entry["id"], 0) + 1
        try:
            if entry["kind"] == "image":
                _write_frame(writer, entry, message, receive_ns, options.jpeg_quality)
            else:
                groups = messages.kinematic_groups(entry["kind"], message)
                writer.kin[entry["id"]].append(messages.stamp_ns(message), receive_ns, groups)
        except messages.Rejected as err:
            rejected.add(entry["id"], str(err))
            if entry["kind"] == "image":
                writer.drop_frame(entry["id"], messages.stamp_ns_or_zero(message), "rejected")
    complete = True
    for bag in opened:
        if bag.read_error:
            complete = False
            note(f"{bag.path}: reading stopped after {bag.messages_read} messages ({bag.read_error}); "
                 "what was read is kept")
        elif not bag.complete:
            complete = False
    for stream_id, count in rejected.counts.items():
        note(f"{stream_id}: {count} message(s) not converted: {rejected.first_reason[stream_id]}")
    for stream_id, kin in writer.kin.items():
        if kin.length_mismatches:
            note(f"{stream_id}: {kin.length_mismatches} message(s) with other lengths than the first "
                 "(missing values are NaN, extra ones cut)")
    writer.close(clean=complete, end_ns=last_ns)
    writer.copy_calibration(options.calibration_dir, options.hand_eye_dir)
    report = _report(writer, received, rejected, complete, opened)
    return ImportResult(raw_dir=writer.path, complete=complete, notes=[], report=report)


def _write_frame(writer: RawLogWriter, entry: dict, message, receive_ns: int, jpeg_quality: int) -> None:
    video = writer.videos[entry["id"]]
    if entry["image_transport"] == "compressed":
        jpeg, width, height = messages.compressed_jpeg(message)  # stored byte for byte
    else:
        image = messages.raw_bgr(message)
        height, width = image.shape[:2]
        jpeg = messages.encode_jpeg(image, jpeg_quality)
    if video.entries and (width, height) != (video.width, video.height):
        raise messages.Rejected(f"frame of {width}x{height} in a {video.width}x{video.height} video")
    video.width, video.height = width, height
    video.append(jpeg, messages.stamp_ns(message), receive_ns)


def _report(writer: RawLogWriter, received: Dict[str, int], rejected: _Counter, complete: bool, opened) -> dict:
    """meta/recording_report.json with the logger's fields (docs/raw_log_format.md), plus the bags."""
    cameras, topics = {}, {}
    total_bytes = 0
    for entry in writer.manifest["streams"]:
        stream_id = entry["id"]
        if entry["kind"] == "image":
            video = writer.videos[stream_id]
            stamps = video.stamps_ns
            total_bytes += video.bytes
            cameras[pathlib.Path(entry["file"]).stem] = {
                "topic": entry["topic"], "frames_received": received.get(stream_id, 0),
                "frames_written": len(stamps), "frames_dropped": rejected.counts.get(stream_id, 0),
                "frames_missing_upstream": estimate_missing_frames(stamps), "bytes": video.bytes,
                "width": video.width, "height": video.height, "received_rate_hz": 0.0,
                "written_rate_hz": rate_hz(len(stamps), stamps[0], stamps[-1]) if stamps else 0.0,
                "encode_ms_per_frame": 0.0, "max_queue_depth": 0,
                "messages_rejected": rejected.counts.get(stream_id, 0)}
        else:
            kin = writer.kin[stream_id]
            total_bytes += kin.bytes
            topics[stream_id] = {"topic": entry["topic"], "file": entry["file"], "samples": kin.samples,
                                 "bytes": kin.bytes, "rate_hz": rate_hz(kin.samples, kin.first_stamp_ns,
                                                                        kin.last_stamp_ns),
                                 "length_mismatches": kin.length_mismatches, "samples_lost": 0,
                                 "messages_rejected": rejected.counts.get(stream_id, 0)}
    silent = [entry["topic"] for entry in writer.manifest["streams"] if not received.get(entry["id"])]
    return {"raw_dir": str(writer.path), "stop_reason": "end of the bags" if complete else "bags cut short",
            "codec": "mjpeg", "camera_latency_ms": {}, "total_bytes": total_bytes, "cameras": cameras,
            "topics": topics, "silent_topics": silent, "cut_short": False,
            "bags": [{"path": str(bag.path), "complete": bag.complete and not bag.read_error,
                      "messages_read": bag.messages_read, "read_error": bag.read_error} for bag in opened]}
