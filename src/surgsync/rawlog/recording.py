"""An offline raw log folder (docs/raw_log_format.md) opened and checked as a whole.

``RawRecording.open(raw_dir)`` reads the stream manifest, every kinematic log and every camera's
timetable, checks that each video holds the frames its timetable lists, and collects what a crash
cut (``notes``) instead of failing on it. Bad input raises RawLogError with one line naming the
file and the problem.
"""
from __future__ import annotations

import dataclasses
import json
import math
import pathlib
from typing import Dict, List, Mapping, Optional

import cv2
import numpy as np

from .reader import KinLog, RawLogError, Timetable, first_non_monotonic, read_kin_log, read_timetable

STREAMS_FILE = "meta/streams.json"
REPORT_FILE = "meta/recording_report.json"
END_TIMES_FILE = "meta/end_times.json"
JPEG_END_OF_IMAGE = b"\xff\xd9"
# A kinematic sample whose transport delay (receive - stamp) is this much below the log's shortest
# usual one (its 5th percentile, which absorbs a clock offset between machines; delays under load
# only grow) was stamped ahead of its time: a clock jump, dropped.
STAMP_AHEAD_LIMIT_NS = 500_000_000
USUAL_DELAY_PERCENTILE = 5
# Out-of-order, duplicated and jumped samples are dropped with a note while they are at most this
# share of a log (or MAX_DROPPED_SAMPLES_ANYWAY); more means a corrupt log or mixed-up files.
MAX_DROPPED_FRACTION = 0.05
MAX_DROPPED_SAMPLES_ANYWAY = 10


#: latency_source of a camera with no latency in the raw log nor on the command line.
UNCALIBRATED = "uncalibrated"


@dataclasses.dataclass(frozen=True)
class CameraStream:
    name: str  # clip stream name: left, right, side
    topic: str
    video_path: pathlib.Path
    codec: str
    timetable: Timetable  # cut to the frames the video really holds
    latency_ns: int = 0  # the camera's capture latency: header stamp - capture time
    latency_source: str = UNCALIBRATED  # where latency_ns came from

    @property
    def stamps_ns(self) -> np.ndarray:
        """Capture times: the header stamps less the camera's latency (what matching uses)."""
        if not self.latency_ns:
            return self.timetable.stamps_ns
        return self.timetable.stamps_ns - np.int64(self.latency_ns)

    @property
    def header_stamps_ns(self) -> np.ndarray:
        """The frames' header stamps as received (the timetable's)."""
        return self.timetable.stamps_ns


@dataclasses.dataclass(frozen=True)
class KinStream:
    id: str  # "PSM1/measured_js"
    arm: str
    clip_topic: str  # key of surgsync.clip.schema.KINEMATIC_TOPICS, or "contact"
    topic: str
    log: KinLog

    @property
    def stamps_ns(self) -> np.ndarray:
        return self.log.stamps_ns


@dataclasses.dataclass
class RawRecording:
    path: pathlib.Path
    cameras: Dict[str, CameraStream]
    kinematics: List[KinStream]
    contacts: Dict[str, KinStream]  # by PSM
    clean_stop: bool  # the logger wrote end_times.json (stopped normally)
    notes: List[str]  # what was cut or is missing, one line each
    empty_streams: List[str]  # listed streams that recorded nothing

    @classmethod
    def open(cls, raw_dir, latency_ms: Optional[Mapping[str, float]] = None) -> "RawRecording":
        """latency_ms: camera -> capture latency overriding the raw log's (detached_match
        --latency-ms); a camera in neither is taken as 0 ms, uncalibrated (noted)."""
        path = pathlib.Path(raw_dir)
        if not path.is_dir():
            raise RawLogError(f"{path}: no such raw log folder")
        manifest_path = path / STREAMS_FILE
        try:
            manifest = json.loads(manifest_path.read_text())
            entries = manifest["streams"]
        except FileNotFoundError as err:
            raise RawLogError(f"{manifest_path} is missing: {path} is not a raw_logger folder") from err
        except (OSError, ValueError, KeyError, TypeError) as err:
            raise RawLogError(f"{manifest_path}: corrupt stream manifest ({err})") from err
        clean_stop = (path / END_TIMES_FILE).is_file()
        recording = cls(path=path, cameras={}, kinematics=[], contacts={}, clean_stop=clean_stop, notes=[],
                        empty_streams=[])
        if not clean_stop:
            recording.notes.append("the logger did not stop cleanly (no meta/end_times.json): everything up to "
                                   "its last flush is used")
        cut_short_reason = _cut_short_reason(path / REPORT_FILE)
        if cut_short_reason:
            recording.notes.append(f"the logger was cut short ({cut_short_reason}): the log ends at its last "
                                   "flush before that")
        for entry in entries:
            try:
                if entry["kind"] == "image":
                    recording._add_camera(entry)
                else:
                    recording._add_kinematic(entry)
            except (KeyError, TypeError) as err:
                raise RawLogError(f"{manifest_path}: stream entry without {err}: {entry}") from err
        if "left" not in recording.cameras:
            raise RawLogError(f"{path}: the left camera recorded no frames; it is the reference clock, "
                              "nothing can be matched")
        recording._apply_latencies(latency_ms or {})
        return recording

    def _apply_latencies(self, override_ms: Mapping[str, float]) -> None:
        unknown = sorted(set(override_ms) - set(self.cameras))
        if unknown:
            raise RawLogError(f"latency given for camera(s) {', '.join(unknown)} that the raw log does not "
                              f"hold (cameras: {', '.join(sorted(self.cameras))})")
        for name, camera in self.cameras.items():
            if name in override_ms:
                latency_ms, source = float(override_ms[name]), "--latency-ms"
            else:
                latency_ms, source = camera.latency_ns / 1e6, camera.latency_source
            if not math.isfinite(latency_ms):
                raise RawLogError(f"camera {name}: latency {latency_ms} ms is not a number")
            self.cameras[name] = dataclasses.replace(camera, latency_ns=int(round(latency_ms * 1e6)),
                                                     latency_source=source)

    @property
    def uncalibrated_cameras(self) -> List[str]:
        """Cameras with no latency in the raw log nor given: matched at their header stamps."""
        return [name for name, camera in self.cameras.items() if camera.latency_source == UNCALIBRATED]

    def _add_camera(self, entry: dict) -> None:
        name = entry["clip_topic"]
        video_path = self.path / entry["file"]
        timetable_path = self.path / entry["timetable"]
        if not timetable_path.exists() and not video_path.exists():
            self.empty_streams.append(entry["id"])
            return
        if not timetable_path.exists():
            raise RawLogError(f"{timetable_path} is missing (the video {video_path.name} has no frame stamps)")
        if not video_path.exists():
            timetable = read_timetable(timetable_path)
            if len(timetable) == 0:
                self.empty_streams.append(entry["id"])
                return
            raise RawLogError(f"{video_path} is missing ({timetable_path.name} lists {len(timetable)} frames)")
        timetable = read_timetable(timetable_path)
        if timetable.dropped_partial_line:
            self.notes.append(f"{timetable_path.name}: a partial last line was cut")
        timetable = self._check_video(entry["codec"], video_path, timetable)
        if len(timetable) == 0:
            self.empty_streams.append(entry["id"])
            return
        _check_monotonic(timetable.stamps_ns, str(timetable_path))
        latency_ms = entry.get("latency_ms")
        if latency_ms is not None and not isinstance(latency_ms, (int, float)):
            raise RawLogError(f"stream {entry['id']}: latency_ms {latency_ms!r} is not a number")
        self.cameras[name] = CameraStream(
            name=name, topic=entry["topic"], video_path=video_path, codec=entry["codec"], timetable=timetable,
            latency_ns=int(round(float(latency_ms or 0.0) * 1e6)),
            latency_source=str(entry.get("latency_source", "raw log")) if latency_ms is not None else UNCALIBRATED)

    def _check_video(self, codec: str, video_path: pathlib.Path, timetable: Timetable) -> Timetable:
        """The timetable cut to the frames the video holds; a mismatch after a clean stop is an error."""
        if codec == "mjpeg":
            return self._check_mjpeg(video_path, timetable)
        frames = _count_frames(video_path)
        if frames == len(timetable):
            return timetable
        if timetable.finalized and self.clean_stop:
            raise RawLogError(f"{video_path}: the video has {frames} frames but its timetable lists "
                              f"{len(timetable)}: the files do not belong together or one is damaged")
        if frames > len(timetable):
            self.notes.append(f"{video_path.name}: {frames - len(timetable)} frame(s) without a timetable "
                              "entry at the end were cut")
            return timetable
        self.notes.append(f"{video_path.name}: the last {len(timetable) - frames} frame(s) listed in the "
                          "timetable were not in the video (unfinished at the crash) and were cut")
        return _cut(timetable, frames)

    def _check_mjpeg(self, video_path: pathlib.Path, timetable: Timetable) -> Timetable:
        if timetable.byte_offsets is None:
            raise RawLogError(f"{timetable.path}: an mjpeg timetable needs byte_offset/byte_size per frame")
        size = video_path.stat().st_size
        ends = timetable.byte_offsets + timetable.byte_sizes
        expected = np.concatenate([[0], ends[:-1]]) if len(ends) else ends
        if len(ends) and np.any(timetable.byte_offsets != expected):
            bad = int(np.nonzero(timetable.byte_offsets != expected)[0][0])
            raise RawLogError(f"{timetable.path}: frame {bad} does not start where frame {bad - 1} ends: "
                              "the timetable does not match the video")
        complete = int(np.searchsorted(ends, size, side="right"))
        listed_end = int(ends[-1]) if len(ends) else 0
        if complete == len(timetable) and listed_end == size:
            if len(ends):
                _check_jpeg_end(video_path, listed_end)
            return timetable
        if self.clean_stop and timetable.finalized:
            raise RawLogError(f"{video_path}: {size} bytes, but its timetable lists {len(timetable)} frames "
                              f"ending at byte {listed_end}: the timetable does not match the video's frame count")
        if complete < len(timetable):
            self.notes.append(f"{video_path.name}: the last {len(timetable) - complete} frame(s) were "
                              "unfinished at the crash and were cut")
            timetable = _cut(timetable, complete)
        if size > listed_end:
            self.notes.append(f"{video_path.name}: {size - listed_end} bytes after the last listed frame "
                              "(a frame whose timetable line was not written) were cut")
        if len(timetable):
            _check_jpeg_end(video_path, int(timetable.byte_offsets[-1] + timetable.byte_sizes[-1]))
        return timetable

    def _add_kinematic(self, entry: dict) -> None:
        log_path = self.path / entry["file"]
        if not log_path.exists():
            self.empty_streams.append(entry["id"])  # created at the first sample
            return
        log = read_kin_log(log_path)
        if log.truncated_bytes:
            self.notes.append(f"{log_path.name}: a partial last record ({log.truncated_bytes} bytes) was cut")
        if len(log) == 0:
            self.empty_streams.append(entry["id"])
            return
        zero = log.stamps_ns == 0
        if np.any(zero):  # the dVRK stamps invalid data 0: never match against it
            self.notes.append(f"{log_path.name}: {int(np.count_nonzero(zero))} sample(s) stamped 0 (invalid "
                              "dVRK data) were ignored")
            keep = ~zero
            log = dataclasses.replace(log, stamps_ns=log.stamps_ns[keep], receive_ns=log.receive_ns[keep],
                                      values=log.values[keep])
            if len(log) == 0:
                self.empty_streams.append(entry["id"])
                return
        log = self._drop_unordered_samples(log, log_path)
        stream = KinStream(id=entry["id"], arm=entry["arm"], clip_topic=entry["clip_topic"],
                           topic=entry["topic"], log=log)
        if entry["kind"] == "contact":
            self.contacts[stream.arm] = stream
        else:
            self.kinematics.append(stream)

    def _drop_unordered_samples(self, log: KinLog, log_path: pathlib.Path) -> KinLog:
        """The log without clock jumps, duplicated and out-of-order samples (one note says how many);
        RawLogError when they are too many to be dVRK glitches."""
        keep, jumped, out_of_line = ordered_sample_mask(log.stamps_ns, log.receive_ns)
        dropped = len(keep) - int(np.count_nonzero(keep))
        if dropped == 0:
            return log
        if dropped > max(MAX_DROPPED_SAMPLES_ANYWAY, MAX_DROPPED_FRACTION * len(keep)):
            bad = first_non_monotonic(log.stamps_ns)
            where = (f" at entry {bad} ({log.stamps_ns[bad - 1]} -> {log.stamps_ns[bad]} ns)"
                     if bad is not None else "")
            raise RawLogError(f"{log_path}: stamps go backwards{where}: {dropped} of {len(keep)} samples out of "
                              "order, duplicated or far ahead of their arrival: corrupt log or mixed-up files")
        self.notes.append(f"{log_path.name}: {dropped} sample(s) ignored: {jumped} stamped more than "
                          f"{STAMP_AHEAD_LIMIT_NS // 1_000_000} ms ahead of their arrival (clock jump), "
                          + (f"{out_of_line} stamped far from the samples around them, " if out_of_line else "") +
                          f"{dropped - jumped - out_of_line} not after the previous sample (duplicated or out of order)")
        return dataclasses.replace(log, stamps_ns=log.stamps_ns[keep], receive_ns=log.receive_ns[keep],
                                   values=log.values[keep])

    def spans_ns(self) -> Dict[str, tuple]:
        """(first, last) stamp of every stream that takes part in the overlap (not contact: held)."""
        spans = {f"camera {name}": (int(c.stamps_ns[0]), int(c.stamps_ns[-1])) for name, c in self.cameras.items()}
        for stream in self.kinematics:
            spans[stream.id] = (int(stream.stamps_ns[0]), int(stream.stamps_ns[-1]))
        return spans


#: A sample is out of line when its stamp is this far from where its neighbours in arrival order
#: put it (at least OUT_OF_LINE_MIN_NS, or OUT_OF_LINE_STEPS median sample periods).
OUT_OF_LINE_MIN_NS = 50_000_000
OUT_OF_LINE_STEPS = 20
OUT_OF_LINE_HALF_WINDOW = 5


def out_of_line_mask(stamps_ns: np.ndarray) -> np.ndarray:
    """True for samples whose stamp is far from the ones received around them: the median of the
    2 x OUT_OF_LINE_HALF_WINDOW neighbours, each shifted by its distance in samples times the
    median period. A single sample stamped ahead (under the clock-jump limit) or behind is out of
    line; a pause or a burst is not (the neighbours on either side agree with each other)."""
    n = len(stamps_ns)
    half = OUT_OF_LINE_HALF_WINDOW
    if n < 2 * half + 1:
        return np.zeros(n, dtype=bool)
    steps = np.diff(stamps_ns)
    step_ns = float(np.median(steps[steps > 0])) if np.any(steps > 0) else 0.0
    detrended = stamps_ns.astype(np.float64) - step_ns * np.arange(n)
    padded = np.concatenate([np.full(half, detrended[0]), detrended, np.full(half, detrended[-1])])
    windows = np.lib.stride_tricks.sliding_window_view(padded, 2 * half + 1)
    neighbours = np.delete(windows, half, axis=1)  # the sample itself does not vote
    expected = np.median(neighbours, axis=1)
    return np.abs(detrended - expected) > max(OUT_OF_LINE_MIN_NS, OUT_OF_LINE_STEPS * step_ns)


def ordered_sample_mask(stamps_ns: np.ndarray, receive_ns: np.ndarray):
    """(keep mask, number of jumped samples, number out of line): a sample is kept when its stamp is
    not far ahead of its arrival (delay STAMP_AHEAD_LIMIT_NS below the usual shortest), not out of
    line with its neighbours (out_of_line_mask), and above every kept stamp before it."""
    delays_ns = receive_ns.astype(np.int64) - stamps_ns
    jumped = delays_ns < np.percentile(delays_ns, USUAL_DELAY_PERCENTILE) - STAMP_AHEAD_LIMIT_NS
    out_of_line = out_of_line_mask(stamps_ns) & ~jumped
    candidates = np.where(jumped | out_of_line, np.iinfo(np.int64).min, stamps_ns)
    # Kept: strictly above the running maximum of the (plausible) stamps before it.
    previous_max = np.concatenate([[np.iinfo(np.int64).min], np.maximum.accumulate(candidates)[:-1]])
    keep = ~jumped & ~out_of_line & (stamps_ns > previous_max)
    return keep, int(np.count_nonzero(jumped)), int(np.count_nonzero(out_of_line))


def _cut_short_reason(report_path: pathlib.Path) -> str:
    """The logger's stop reason when its report says a write error (disk full) cut it short, else ''."""
    try:
        report = json.loads(report_path.read_text())
    except (OSError, ValueError):
        return ""
    if isinstance(report, dict) and report.get("cut_short") is True:
        return str(report.get("stop_reason", "write error"))
    return ""


def _cut(timetable: Timetable, count: int) -> Timetable:
    return dataclasses.replace(
        timetable, stamps_ns=timetable.stamps_ns[:count], receive_ns=timetable.receive_ns[:count],
        byte_offsets=None if timetable.byte_offsets is None else timetable.byte_offsets[:count],
        byte_sizes=None if timetable.byte_sizes is None else timetable.byte_sizes[:count])


def _check_monotonic(stamps_ns: np.ndarray, what: str) -> None:
    bad = first_non_monotonic(stamps_ns)
    if bad is not None:
        raise RawLogError(f"{what}: stamps go backwards at entry {bad} ({stamps_ns[bad - 1]} -> "
                          f"{stamps_ns[bad]} ns): clock jump or mixed-up files")


def _check_jpeg_end(video_path: pathlib.Path, end: int) -> None:
    with open(video_path, "rb") as handle:
        handle.seek(end - 2)
        if handle.read(2) != JPEG_END_OF_IMAGE:
            raise RawLogError(f"{video_path}: the frame ending at byte {end} has no JPEG end marker: corrupt video")


def _count_frames(video_path: pathlib.Path) -> int:
    """Frames OpenCV can demux from a container video (one pass; used for ffv1 only)."""
    capture = cv2.VideoCapture(str(video_path), cv2.CAP_FFMPEG)
    if not capture.isOpened():
        raise RawLogError(f"{video_path}: cannot be opened as a video (corrupt or empty)")
    count = 0
    while capture.grab():
        count += 1
    capture.release()
    return count


def read_mjpeg_frame(video_path: pathlib.Path, offset: int, size: int) -> np.ndarray:
    """Decode one frame of an mjpeg raw video by its byte range (from the timetable)."""
    with open(video_path, "rb") as handle:
        handle.seek(offset)
        data = handle.read(size)
    image = cv2.imdecode(np.frombuffer(data, dtype=np.uint8), cv2.IMREAD_COLOR)
    if image is None:
        raise RawLogError(f"{video_path}: the frame at byte {offset} ({size} bytes) is not a decodable JPEG")
    return image
