"""Writer of the offline raw log (docs/raw_log_format.md): the C++ raw_logger's Python twin.

The one Python writer of the format: bag_to_raw.py writes through it and the tests' synthetic raw
logs (test/python/raw_log_factory.py) use its video writer. Readers: surgsync.rawlog.reader and
surgsync.rawlog.recording. Files are written as the logger writes them: kinematic logs created at
their first sample, videos as concatenated JPEGs with a JSON-lines timetable (rewritten as the
documented list on close), meta files atomically.
"""
from __future__ import annotations

import dataclasses
import json
import pathlib
import shutil
from typing import Dict, List, Optional, Sequence

import numpy as np

from ..clip.calibration import CameraCalibration, dump_camera_yaml, stereo_params_dict
from ..clip.io import atomic_write_json, atomic_write_text
from ..clip.schema import stamp_to_dict
from ..clip.writer import next_clip_dir
from ..units import ns_to_s
from .reader import KinMessageType, encode_kin_log_header, encode_kin_records

RAW_DATASET = "offline_raw"
RAW_FOLDERS = ("kin", "meta", "camera_info", "camera_calibration", "hand_eye_calibration")
JPEG_END_OF_IMAGE = b"\xff\xd9"
# Records are handed to the kernel in batches of this many bytes (the logger: every 100 ms).
KIN_FLUSH_BYTES = 1 << 20


def jpeg_length_to_end_of_image(data: bytes) -> int:
    """Bytes up to and with the last end-of-image marker (0: none): a grabber's padding after it is
    not part of the image (the C++ jpegLengthToEndOfImage)."""
    end = data.rfind(JPEG_END_OF_IMAGE)
    return end + 2 if end >= 0 else 0


def estimate_missing_frames(stamps_ns: Sequence[int]) -> int:
    """Frames that never arrived, from gaps in the stamps (the C++ estimateMissingFrames): the
    period is the 10th-percentile interval, each gap of n periods counts n - 1."""
    if len(stamps_ns) < 3:
        return 0
    intervals = np.diff(np.asarray(stamps_ns, dtype=np.int64))
    period_ns = float(np.partition(intervals, len(intervals) // 10)[len(intervals) // 10])
    if period_ns <= 0:
        return 0
    periods = np.round(intervals / period_ns).astype(np.int64)
    return int(np.sum(periods[periods > 1] - 1))


def rate_hz(count: int, first_ns: int, last_ns: int) -> float:
    """(n - 1) intervals over last - first, as the logger's report."""
    if count < 2 or last_ns <= first_ns:
        return 0.0
    return (count - 1) / ns_to_s(last_ns - first_ns)


class KinLogWriter:
    """kin/<stream>.bin: created at the first sample, whose group lengths it fixes; a later sample
    with a shorter group is padded with NaN, a longer one cut (counted as a length mismatch)."""

    def __init__(self, path: pathlib.Path, topic: str, message_type: KinMessageType):
        self.path = pathlib.Path(path)
        self.topic = topic
        self.message_type = message_type
        self.group_counts: Optional[tuple] = None
        self.samples = 0
        self.bytes = 0
        self.length_mismatches = 0
        self.first_stamp_ns = 0
        self.last_stamp_ns = 0
        self._file = None
        self._pending: List[tuple] = []

    def append(self, stamp_ns: int, receive_ns: int, groups: Sequence[Sequence[float]]) -> bool:
        """False when a group's length differs from the first sample's (the values are padded/cut)."""
        if self._file is None:
            self.group_counts = tuple(len(group) for group in groups)
            self._file = open(self.path, "wb")
            header = encode_kin_log_header(self.topic, self.message_type, self.group_counts)
            self._file.write(header)
            self.bytes += len(header)
        row: List[float] = []
        matched = True
        for group, count in zip(groups, self.group_counts):
            values = [float(v) for v in group[:count]]
            matched = matched and len(group) == count
            row.extend(values + [float("nan")] * (count - len(values)))
        if not matched:
            self.length_mismatches += 1
        if self.samples == 0:
            self.first_stamp_ns = int(stamp_ns)
        self.last_stamp_ns = int(stamp_ns)
        self.samples += 1
        self._pending.append((int(stamp_ns), int(receive_ns), row))
        if len(self._pending) * (16 + 8 * len(row)) >= KIN_FLUSH_BYTES:
            self.flush()
        return matched

    def flush(self) -> None:
        if self._file is None or not self._pending:
            return
        stamps, receives, rows = zip(*self._pending)
        data = encode_kin_records(stamps, receives, np.array(rows, dtype=float), sum(self.group_counts))
        self._file.write(data)
        self._file.flush()
        self.bytes += len(data)
        self._pending = []

    def close(self) -> None:
        self.flush()
        if self._file is not None:
            self._file.close()
            self._file = None


class MjpegVideoWriter:
    """<camera>.mjpeg (concatenated JPEGs) and meta/<camera>_timetable.json, both created at the
    first frame. The timetable is written as JSON lines while frames come (an interrupted writer
    leaves a readable log) and rewritten as the documented list by close()."""

    def __init__(self, video_path: pathlib.Path, timetable_path: pathlib.Path):
        self.video_path = pathlib.Path(video_path)
        self.timetable_path = pathlib.Path(timetable_path)
        self.entries: List[dict] = []
        self.bytes = 0
        self.width = 0
        self.height = 0
        self._video = None
        self._timetable = None

    @property
    def stamps_ns(self) -> List[int]:
        return [entry["timestamp_ns"] for entry in self.entries]

    def append(self, jpeg: bytes, stamp_ns: int, receive_ns: int) -> None:
        if self._video is None:
            self._video = open(self.video_path, "wb")
            self._timetable = open(self.timetable_path, "w", encoding="utf-8")
        entry = {"frame": len(self.entries), "timestamp_ns": int(stamp_ns), "receive_ns": int(receive_ns),
                 "byte_offset": self.bytes, "byte_size": len(jpeg)}
        self._video.write(jpeg)
        self._timetable.write(json.dumps(entry) + "\n")
        self._timetable.flush()
        self.entries.append(entry)
        self.bytes += len(jpeg)

    def close(self, finalize: bool = True) -> None:
        if self._video is None:
            return
        self._video.close()
        self._timetable.close()
        self._video = self._timetable = None
        if finalize:
            atomic_write_text(self.timetable_path, json.dumps(self.entries))


def stereo_from_camera_info(left: CameraCalibration, right: CameraCalibration):
    """(R_stereo, T_stereo) of the right camera from the two camera_info messages (the C++
    stereoFromCameraInfo): R = R_right^T R_left, T = R_right^T (P_right[0,3] / fx, 0, 0)."""
    rotation = right.R.T @ left.R
    fx = right.P[0, 0]
    tx = right.P[0, 3] / fx if fx != 0 else 0.0
    return rotation, right.R.T @ np.array([tx, 0.0, 0.0])


class RawLogWriter:
    """One raw log folder <data_root>/offline_raw/<n>/ (the next free n), its meta files and the
    per-stream writers for the entries of a stream manifest (meta/streams.json)."""

    def __init__(self, data_root, manifest: dict):
        self.path = next_clip_dir(data_root, RAW_DATASET)
        for folder in RAW_FOLDERS:
            (self.path / folder).mkdir(exist_ok=True)
        self.manifest = manifest
        self.kin: Dict[str, KinLogWriter] = {}
        self.videos: Dict[str, MjpegVideoWriter] = {}
        self.camera_infos: Dict[str, CameraCalibration] = {}
        self.dropped: Dict[str, List[dict]] = {}
        for entry in manifest["streams"]:
            if entry["kind"] == "image":
                self.videos[entry["id"]] = MjpegVideoWriter(self.path / entry["file"], self.path / entry["timetable"])
            else:
                self.kin[entry["id"]] = KinLogWriter(self.path / entry["file"], entry["topic"],
                                                     KinMessageType[entry["kind"].upper()])

    def meta(self, name: str) -> pathlib.Path:
        return self.path / "meta" / name

    def write_start_files(self, start_ns: int, meta_data: dict, config: dict) -> None:
        atomic_write_json(self.meta("streams.json"), self.manifest)
        atomic_write_json(self.meta("start_times.json"), {"recording": stamp_to_dict(start_ns)})
        atomic_write_json(self.meta("meta_data.json"), meta_data)
        atomic_write_json(self.meta("config.json"), config)

    def write_camera_info(self, camera: str, calibration: CameraCalibration) -> None:
        """camera_info/<camera>.yaml (left, right, side), right with R_stereo/T_stereo from the pair;
        stereo_calib_params.json once both stereo cameras are known. Written at the first message."""
        self.camera_infos[camera] = calibration
        left, right = self.camera_infos.get("left"), self.camera_infos.get("right")
        for name, calib in self.camera_infos.items():
            if name == "right" and left is not None:
                rotation, translation = stereo_from_camera_info(left, calib)
                calib = _with_stereo(calib, rotation, translation)
            atomic_write_text(self.path / "camera_info" / f"{name}.yaml", dump_camera_yaml(calib))
        if left is not None and right is not None:
            rotation, translation = stereo_from_camera_info(left, right)
            if np.linalg.norm(translation) > 0:
                atomic_write_json(self.path / "camera_info" / "stereo_calib_params.json",
                                  stereo_params_dict(left, _with_stereo(right, rotation, translation)))

    def copy_calibration(self, calibration_dir: Optional[str], hand_eye_dir: Optional[str]) -> None:
        """camera_calibration/ from calibration_dir, else from camera_info/; hand_eye_calibration/
        the *.json of hand_eye_dir (as the logger does at stop and start)."""
        source = pathlib.Path(calibration_dir) if calibration_dir else self.path / "camera_info"
        for path in sorted(source.glob("*")):
            if path.suffix in (".yaml", ".json") and path.is_file():
                shutil.copy2(path, self.path / "camera_calibration" / path.name)
        if hand_eye_dir:
            for path in sorted(pathlib.Path(hand_eye_dir).glob("*.json")):
                shutil.copy2(path, self.path / "hand_eye_calibration" / path.name)

    def drop_frame(self, stream_id: str, stamp_ns: int, reason: str) -> None:
        """A frame that was not written: one entry of meta/<camera>_dropped.json."""
        self.dropped.setdefault(stream_id, []).append({"timestamp_ns": int(stamp_ns), "reason": reason})

    def close(self, clean: bool, end_ns: int) -> None:
        """Closes every file; clean: also the end files (first and last stamp of each stream, end_ns
        the recording's end), whose absence tells detached_match.py that the source was cut."""
        for writer in self.kin.values():
            writer.close()
        for writer in self.videos.values():
            writer.close()
        for entry in self.manifest["streams"]:
            if entry["kind"] == "image":
                stem = pathlib.Path(entry["file"]).stem
                atomic_write_json(self.meta(f"{stem}_dropped.json"), self.dropped.get(entry["id"], []))
        if not clean:
            return
        starts = json.loads(self.meta("start_times.json").read_text())
        starts["streams"] = {}
        ends = {"recording": stamp_to_dict(end_ns), "streams": {}}
        for stream_id, first, last in self.stream_spans():
            starts["streams"][stream_id] = stamp_to_dict(first)
            ends["streams"][stream_id] = stamp_to_dict(last)
        atomic_write_json(self.meta("start_times.json"), starts)
        atomic_write_json(self.meta("end_times.json"), ends)

    def stream_spans(self):
        """(id, first stamp, last stamp) of every stream that holds something, in manifest order."""
        for entry in self.manifest["streams"]:
            if entry["kind"] == "image":
                stamps = self.videos[entry["id"]].stamps_ns
                if stamps:
                    yield entry["id"], stamps[0], stamps[-1]
            else:
                writer = self.kin[entry["id"]]
                if writer.samples:
                    yield entry["id"], writer.first_stamp_ns, writer.last_stamp_ns


def _with_stereo(calib: CameraCalibration, rotation: np.ndarray, translation: np.ndarray) -> CameraCalibration:
    return dataclasses.replace(calib, R_stereo=rotation, T_stereo=translation)
