"""Detached matching: an offline raw log -> a raw clip, offline variant (the paper's Algorithm 2).

A uniform reference timeline at ``fps`` (default: the left camera's rate) runs between the latest
first stamp and the earliest last stamp of all streams (contact excluded: it is held). Each
reference time selects the left frame closest in stamp; that frame's header stamp is the clip's
master clock (``image_left_stamp``), and every other stream is matched to it: the closest right and
side frames, per kinematic topic the k closest samples and, with interpolation, the value at exactly
the reference stamp (linear; slerp for orientations), contact held. A grid time that selects the
same left frame as the previous one is skipped, so left stamps strictly increase.

Nothing stale is ever used: a right/side frame counts only within ``image_tolerance_ms`` of the
reference (default: half that camera's frame period + 5 ms), a kinematic value only when the two
samples around the reference are at most ``kinematic_max_gap_ms`` apart (without interpolation: the
closest within half of it). A topic beyond that is absent from the frame (counted per stream in the
report). A left frame without a frame of every other camera within tolerance is skipped, counted
per camera, as the online recorder drops such a packet: a clip's image folder holds every frame.

``plan_match`` and ``plan_frame`` are pure (numbers in, numbers out); ``run_match`` does the I/O: frames are decoded
once, PNGs are encoded in worker processes with a bounded number of frames in flight, and a re-run
resumes an unfinished clip of the same raw log and options.
"""
from __future__ import annotations

import concurrent.futures
import dataclasses
import json
import math
import multiprocessing
import os
import pathlib
import shutil
import time
from typing import Callable, Dict, List, Optional, Sequence, Tuple

import cv2
import numpy as np

from . import matching
from .clip import schema
from .clip.errors import ClipError
from .clip.io import atomic_write_json
from .clip.writer import ClipWriter, next_clip_dir
from .rawlog.recording import CameraStream, KinStream, RawRecording, read_mjpeg_frame
from .rawlog.reader import KinMessageType, RawLogError

OFFLINE_DATASET = "offline_data"
SOURCE_FILE = "match_source.json"
REPORT_FILE = "match_report.json"
INTERPOLATIONS = ("linear", "none")
#: Pose values are position (3) then orientation x y z w (4): the quaternion columns.
POSE_QUATERNION_COLUMNS = slice(3, 7)
#: Default image tolerance: half the camera's nominal frame period plus this (stamp jitter).
IMAGE_TOLERANCE_MARGIN_MS = 5.0
DEFAULT_KINEMATIC_MAX_GAP_MS = 50.0


class MatchError(Exception):
    """The raw log cannot be matched as asked (no overlap, bad option, existing output...)."""


@dataclasses.dataclass(frozen=True)
class MatchOptions:
    fps: Optional[float] = None  # None: the left camera's nominal rate
    k: int = 1
    interpolate: str = "linear"
    workers: int = max(1, (os.cpu_count() or 1))
    png_compression: int = 1
    image_tolerance_ms: Optional[float] = None  # None: half each camera's nominal period + margin
    camera_rates_hz: Tuple[Tuple[str, float], ...] = ()  # (camera, Hz): nominal rates, else estimated
    latency_ms: Tuple[Tuple[str, float], ...] = ()  # (camera, ms): capture latency, else the raw log's
    kinematic_max_gap_ms: float = DEFAULT_KINEMATIC_MAX_GAP_MS

    def check(self) -> None:
        if self.fps is not None and not (self.fps > 0 and math.isfinite(self.fps)):
            raise MatchError(f"--fps must be a positive number, got {self.fps}")
        if self.k < 1:
            raise MatchError(f"--k must be at least 1, got {self.k}")
        if self.interpolate not in INTERPOLATIONS:
            raise MatchError(f"--interpolate must be one of {INTERPOLATIONS}, got {self.interpolate!r}")
        if self.workers < 1:
            raise MatchError(f"--workers must be at least 1, got {self.workers}")
        for name, latency_ms in self.latency_ms:
            if not (math.isfinite(latency_ms) and abs(latency_ms) <= schema.STAMP_WINDOW_NS / 1e6):
                raise MatchError(f"--latency-ms {name}= must be a number of at most "
                                 f"{schema.STAMP_WINDOW_NS // 1_000_000} ms, got {latency_ms}")
        for name, rate_hz in self.camera_rates_hz:
            if not (rate_hz > 0 and math.isfinite(rate_hz)):
                raise MatchError(f"--camera-rate-hz {name}= must be a positive number of Hz, got {rate_hz}")
        for flag, value in (("--image-tolerance-ms", self.image_tolerance_ms),
                            ("--kinematic-max-gap-ms", self.kinematic_max_gap_ms)):
            if value is not None and not (value > 0 and math.isfinite(value)
                                          and matching.ms_to_ns(value) <= schema.STAMP_WINDOW_NS):
                raise MatchError(f"{flag} must be a positive number of at most "
                                 f"{schema.STAMP_WINDOW_NS // 1_000_000} ms, got {value}")

    def identity(self) -> dict:
        """What must agree for a re-run to resume a clip (workers and compression may change)."""
        return {"fps": self.fps, "k": self.k, "interpolate": self.interpolate,
                "image_tolerance_ms": self.image_tolerance_ms, "kinematic_max_gap_ms": self.kinematic_max_gap_ms,
                "camera_rates_hz": dict(self.camera_rates_hz), "latency_ms": dict(self.latency_ms)}


# --- planning (pure) ---------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class TopicMatch:
    """One kinematic topic in one frame: values to write and the stamps they came from."""

    values: np.ndarray
    stamp_ns: int  # the sample whose stamp goes into time_syn (closest; nearest of the pair)
    k_closest_ns: Tuple[int, ...]
    bracket_ns: Optional[Tuple[int, int]]  # interpolation pair, None without interpolation


@dataclasses.dataclass(frozen=True)
class FramePlan:
    index: int
    grid_ns: int
    reference_ns: int  # the left frame's stamp: the master clock
    frames: Dict[str, int]  # camera -> frame number in its video
    frame_stamps_ns: Dict[str, int]
    topics: Dict[Tuple[str, str], TopicMatch]  # (arm, clip_topic) -> match
    contact: Dict[str, int]  # PSM -> 0/1
    contact_stamps_ns: Dict[str, int]


@dataclasses.dataclass(frozen=True)
class MatchPlan:
    """The selected left frames; each frame's matches are computed on demand (bounded memory)."""

    fps: float
    start_ns: int
    end_ns: int
    grid_points: int
    grid_ns: np.ndarray  # the grid time that selected each frame
    left_frames: np.ndarray  # frame numbers in the left video, strictly increasing
    skipped_duplicates: int
    image_tolerances_ns: Dict[str, int]  # camera (not left) -> the farthest a frame may be from the reference
    skipped_without_camera: Dict[str, int]  # camera -> left frames skipped for want of one of its frames

    def __len__(self) -> int:
        return int(self.left_frames.shape[0])


def _nearest_within(stamps_ns: np.ndarray, t_ns: int, limit_ns: int) -> Optional[int]:
    index = matching.closest_index(stamps_ns, t_ns)
    return index if abs(int(stamps_ns[index]) - t_ns) <= limit_ns else None


def camera_period_ns(name: str, camera: CameraStream, options: MatchOptions) -> Optional[int]:
    """The camera's nominal frame period: from --camera-rate-hz, else its shortest common stamp
    interval (never the median, which a log that lost frames inflates)."""
    rates = dict(options.camera_rates_hz)
    if name in rates:
        return int(round(1e9 / rates[name]))
    return matching.nominal_period_ns(camera.stamps_ns)


def image_tolerance_ns(name: str, camera: CameraStream, options: MatchOptions) -> int:
    """How far from the reference a frame of ``camera`` may be: the option, else half the camera's
    nominal frame period + IMAGE_TOLERANCE_MARGIN_MS (within the clip's stamp window)."""
    if options.image_tolerance_ms is not None:
        return matching.ms_to_ns(options.image_tolerance_ms)
    period_ns = camera_period_ns(name, camera, options) or 0
    return min(period_ns // 2 + matching.ms_to_ns(IMAGE_TOLERANCE_MARGIN_MS), schema.STAMP_WINDOW_NS)


def match_topic(stream: KinStream, t_ns: int, k: int, interpolate: str,
                max_gap_ns: int = matching.ms_to_ns(DEFAULT_KINEMATIC_MAX_GAP_MS)) -> Optional[TopicMatch]:
    """The k closest samples of one topic and its value at t_ns; None when the samples around t_ns
    are more than max_gap_ns apart (a pause: no value made up across it) or, without
    interpolation, when the closest is more than half of it away."""
    stamps = stream.stamps_ns
    nearest = _nearest_within(stamps, t_ns, max_gap_ns if interpolate == "linear" else max_gap_ns // 2)
    if nearest is None:
        return None
    k_closest = tuple(int(stamps[i]) for i in matching.k_closest_indices(stamps, t_ns, k))
    if interpolate == "linear":
        quaternions = POSE_QUATERNION_COLUMNS if stream.log.message_type is KinMessageType.POSE else None
        result = matching.interpolate_columns(stamps, stream.log.values, t_ns, quaternions)
        if result is not None and int(stamps[result.i1]) - int(stamps[result.i0]) <= max_gap_ns:
            return TopicMatch(values=result.value, stamp_ns=int(stamps[nearest]), k_closest_ns=k_closest,
                              bracket_ns=(int(stamps[result.i0]), int(stamps[result.i1])))
        return None  # outside the stream (no extrapolation) or across a gap
    return TopicMatch(values=np.array(stream.log.values[nearest], dtype=float), stamp_ns=int(stamps[nearest]),
                      k_closest_ns=k_closest, bracket_ns=None)


def plan_match(recording: RawRecording, options: MatchOptions) -> MatchPlan:
    """The reference timeline and the left frame each grid time selects."""
    spans = recording.spans_ns()
    window = matching.overlap(list(spans.values()))
    if window is None:
        detail = ", ".join(f"{name} {first / 1e9:.3f}..{last / 1e9:.3f} s" for name, (first, last) in spans.items())
        raise MatchError(f"the streams never overlap in time, nothing to match ({detail})")
    left = recording.cameras["left"]
    fps = options.fps
    if fps is None:
        period_ns = camera_period_ns("left", left, options)
        if period_ns is None or period_ns <= 0:
            raise MatchError("the left camera has fewer than 2 frames: pass --fps explicitly")
        fps = 1e9 / period_ns
    grid = matching.uniform_timeline(window[0], window[1], fps)
    # Only left frames inside the window: every other stream then has samples on both sides.
    first_in = int(np.searchsorted(left.stamps_ns, window[0], side="left"))
    last_in = int(np.searchsorted(left.stamps_ns, window[1], side="right"))
    if last_in <= first_in or not len(grid):
        raise MatchError("no left frame lies inside the overlap of all streams: nothing to match")
    left_frames = first_in + matching.closest_indices(left.stamps_ns[first_in:last_in], grid)
    # A grid time that selects the same left frame as the one before adds nothing (and left stamps
    # must strictly increase in a clip).
    keep = np.concatenate([[True], np.diff(left_frames) > 0])
    grid, left_frames, duplicates = grid[keep], left_frames[keep], int(np.count_nonzero(~keep))
    tolerances = {name: image_tolerance_ns(name, camera, options)
                  for name, camera in recording.cameras.items() if name != "left"}
    skipped = {}
    for name, camera in recording.cameras.items():
        if name == "left":
            continue
        references = left.stamps_ns[left_frames]
        nearest = camera.stamps_ns[matching.closest_indices(camera.stamps_ns, references)]
        has_frame = np.abs(nearest - references) <= tolerances[name]
        skipped[name] = int(np.count_nonzero(~has_frame))
        grid, left_frames = grid[has_frame], left_frames[has_frame]
    if not len(left_frames):
        raise MatchError("no left frame has a frame of every other camera within the image tolerance "
                         f"({', '.join(f'{n} {t / 1e6:.1f} ms' for n, t in tolerances.items())}): nothing to "
                         "match (see --image-tolerance-ms)")
    return MatchPlan(fps=fps, start_ns=window[0], end_ns=window[1], grid_points=len(grid) + duplicates
                     + sum(skipped.values()), grid_ns=grid, left_frames=left_frames,
                     skipped_duplicates=duplicates, image_tolerances_ns=tolerances,
                     skipped_without_camera=skipped)


def plan_frame(recording: RawRecording, plan: MatchPlan, options: MatchOptions, index: int) -> FramePlan:
    """Every match of clip frame ``index``: its left frame's stamp is the reference."""
    left = recording.cameras["left"]
    left_frame = int(plan.left_frames[index])
    reference_ns = int(left.stamps_ns[left_frame])
    picked = {"left": left_frame}
    picked_stamps = {"left": reference_ns}
    for name, camera in recording.cameras.items():
        if name == "left":
            continue
        number = _nearest_within(camera.stamps_ns, reference_ns, plan.image_tolerances_ns[name])
        if number is not None:
            picked[name] = number
            picked_stamps[name] = int(camera.stamps_ns[number])
    topics = {}
    for stream in recording.kinematics:
        result = match_topic(stream, reference_ns, options.k, options.interpolate,
                             matching.ms_to_ns(options.kinematic_max_gap_ms))
        if result is not None:
            topics[(stream.arm, stream.clip_topic)] = result
    contact, contact_stamps = {}, {}
    for arm, stream in recording.contacts.items():
        held = matching.held_index(stream.stamps_ns, reference_ns)
        if held is not None:
            contact[arm] = int(stream.log.values[held][0] >= 0.5)
            contact_stamps[arm] = int(stream.stamps_ns[held])
    return FramePlan(index=index, grid_ns=int(plan.grid_ns[index]), reference_ns=reference_ns, frames=picked,
                     frame_stamps_ns=picked_stamps, topics=topics, contact=contact,
                     contact_stamps_ns=contact_stamps)


# --- per-frame records --------------------------------------------------------------------------

_GROUP_FIELDS = {
    KinMessageType.JOINT_STATE: schema.JOINT_FIELDS,
    KinMessageType.POSE: schema.POSE_FIELDS,
    KinMessageType.TWIST: schema.TWIST_FIELDS,
}


def topic_fields(message_type: KinMessageType, group_counts: Sequence[int], values: np.ndarray) -> dict:
    """Record values -> the clip's field dict; a group the messages did not carry (NaN) is left out."""
    fields, start = {}, 0
    for name, count in zip(_GROUP_FIELDS[message_type], group_counts):
        group = values[start:start + count]
        start += count
        if count and np.all(np.isfinite(group)):
            fields[name] = [float(v) for v in group]
    return fields


def arm_rates_hz(recording: RawRecording) -> Dict[str, float]:
    """Each arm's observed publishing rate (measured_js), for measured_frequency."""
    rates = {}
    for stream in recording.kinematics:
        if stream.clip_topic == "measured_js":
            period_ns = matching.median_period_ns(stream.stamps_ns)
            if period_ns:
                rates[stream.arm] = 1e9 / period_ns
    return rates


def frame_records(recording: RawRecording, frame: FramePlan, rates_hz: Dict[str, float]) -> dict:
    """kinematic/<ARM>, time_syn and contact records of one frame (JSON-ready)."""
    layouts = {(s.arm, s.clip_topic): s.log for s in recording.kinematics}
    arms = sorted({s.arm for s in recording.kinematics} | set(schema.REQUIRED_ARMS))
    kinematics, stamps, extra_interp, extra_k = {}, {}, {}, {}
    for arm in arms:
        topics = {}
        for (topic_arm, topic), match in frame.topics.items():
            if topic_arm != arm:
                continue
            log = layouts[(arm, topic)]
            fields = topic_fields(log.message_type, log.group_counts, match.values)
            if fields:
                topics[topic] = fields
                stamps.setdefault(arm, {})[topic] = match.stamp_ns
                if match.bracket_ns is not None:
                    extra_interp.setdefault(arm, {})[topic] = {
                        "before_stamp": schema.stamp_to_dict(match.bracket_ns[0]),
                        "after_stamp": schema.stamp_to_dict(match.bracket_ns[1]),
                        "residual_ns": match.stamp_ns - frame.reference_ns}
                if len(match.k_closest_ns) > 1:
                    extra_k.setdefault(arm, {})[topic] = [schema.stamp_to_dict(s) for s in match.k_closest_ns]
        kinematics[arm] = schema.kinematic_record(arm, topics, rates_hz.get(arm))
    # Image stamps in the clip are capture times (header stamp - camera latency); the header
    # stamps as received stay beside them.
    header_stamps = {name: schema.stamp_to_dict(stamp + recording.cameras[name].latency_ns)
                     for name, stamp in frame.frame_stamps_ns.items()}
    extra = {"reference_grid_ns": frame.grid_ns,
             "image_header_stamps": header_stamps,
             "camera_latency_ms": {name: recording.cameras[name].latency_ns / 1e6 for name in frame.frame_stamps_ns},
             "contact_stamps": {arm: schema.stamp_to_dict(s) for arm, s in frame.contact_stamps_ns.items()}}
    if extra_interp:
        extra["interpolation"] = extra_interp
    if extra_k:
        extra["k_closest_stamps"] = extra_k
    time_syn = schema.time_syn_record(frame.frame_stamps_ns, stamps, extra)
    return {"kinematics": kinematics, "time_syn": time_syn, "contact": dict(frame.contact)}


class LatencyStatistics:
    """abs(stamp - reference) per stream, in the online recorder's report form (``latency_ms``).

    ``per_topic`` by stream id ("right", "PSM1/measured_js", ...) and ``all_topics``: count, mean,
    std, median, p99, max in ms, over every frame and each of the k closest samples; the left camera
    (the reference) and contact (held) are left out, as in the online report and the paper.
    """

    def __init__(self, recording: RawRecording):
        self._stream_ids = {(s.arm, s.clip_topic): s.id for s in recording.kinematics}
        self._deltas_ns: Dict[str, List[int]] = {}

    def add(self, frame: FramePlan) -> None:
        for name, stamp in frame.frame_stamps_ns.items():
            if name != "left":
                self._deltas_ns.setdefault(name, []).append(abs(stamp - frame.reference_ns))
        for key, match in frame.topics.items():
            self._deltas_ns.setdefault(self._stream_ids[key], []).extend(
                abs(s - frame.reference_ns) for s in match.k_closest_ns)

    @staticmethod
    def _summary(deltas_ns) -> dict:
        values_ms = np.asarray(deltas_ns, dtype=float) / 1e6
        if values_ms.size == 0:
            return {"count": 0, "mean": 0.0, "std": 0.0, "median": 0.0, "p99": 0.0, "max": 0.0}
        return {"count": int(values_ms.size), "mean": float(values_ms.mean()), "std": float(values_ms.std()),
                "median": float(np.median(values_ms)), "p99": float(np.percentile(values_ms, 99)),
                "max": float(values_ms.max())}

    def summary(self) -> dict:
        every = [np.asarray(d, dtype=np.int64) for d in self._deltas_ns.values() if d]
        return {"per_topic": {stream: self._summary(d) for stream, d in sorted(self._deltas_ns.items())},
                "all_topics": self._summary(np.concatenate(every) if every else [])}


# --- output ------------------------------------------------------------------------------------

def _find_resumable(data_root: pathlib.Path, raw_dir: pathlib.Path, options: MatchOptions) -> Optional[pathlib.Path]:
    """An unfinished clip made from the same raw log with the same options, if any."""
    parent = data_root / OFFLINE_DATASET
    if not parent.is_dir():
        return None
    wanted = {"raw_dir": str(raw_dir.resolve()), "options": options.identity()}
    for clip in sorted((p for p in parent.iterdir() if p.name.isdigit()), key=lambda p: int(p.name)):
        try:
            source = json.loads((clip / SOURCE_FILE).read_text())
        except (OSError, ValueError):
            continue
        if source == wanted:
            if (clip / schema.IN_PROGRESS_MARKER).exists():
                return clip
            raise MatchError(f"{raw_dir} was already matched with these options into {clip} (remove that clip "
                             "to match again)")
    return None


def _calibration_source(recording: RawRecording) -> pathlib.Path:
    """The raw log's calibration folder (configured files, else the received camera_info).

    Looked up before the clip folder is created, so a raw log without one leaves nothing behind."""
    for folder in ("camera_calibration", "camera_info"):
        source = recording.path / folder
        if (source / "left.yaml").is_file():
            return source
    raise MatchError(f"{recording.path}: no left.yaml in camera_calibration/ or camera_info/ (camera_info never "
                     "received?): the clip format needs the left camera's calibration")


def _copy_calibration(source: pathlib.Path, writer: ClipWriter) -> List[str]:
    """camera_calibration/ of the clip from the folder _calibration_source found."""
    copied = []
    for name in ("left.yaml", "right.yaml", "stereo_calib_params.json"):
        if (source / name).is_file():
            shutil.copyfile(source / name, writer.path / schema.CALIBRATION_FOLDER / name)
            copied.append(f"{source.name}/{name}")
    return copied


def _clip_meta(recording: RawRecording) -> dict:
    try:
        raw = json.loads((recording.path / "meta/meta_data.json").read_text())
    except (OSError, ValueError):
        raw = {}
    tools = {arm: tool for arm, tool in (raw.get("tool") or {}).items() if tool}
    extra = {key: value for key, value in raw.items()
             if key not in ("user_id", "operator_skill_level", "case_type", "tool", "failure", "recovery",
                            "recorder")}
    # The clip names both programs that made it: the logger that wrote the raw log, and this matcher.
    recorder = " + ".join(filter(None, [raw.get("recorder"), "surgsync detached_match"]))
    return schema.meta_data_record(user_id=raw.get("user_id"), skill_level=raw.get("operator_skill_level"),
                                   case_type=raw.get("case_type"), tools=tools, recorder=recorder,
                                   raw_log=str(recording.path), **extra)


# The clip writer the worker processes use: set before the pool forks, so each worker inherits it
# (constructing one per worker would race on the in-progress marker).
_WORKER: Dict[str, object] = {}


def _worker_init() -> None:
    cv2.setNumThreads(1)  # one process per core already


def _worker_write(index: int, records: dict, images: Dict[str, object]) -> int:
    """Decode (mjpeg byte ranges) or take (decoded arrays) each image, write every file of the frame."""
    writer: ClipWriter = _WORKER["writer"]
    decoded = {}
    for stream, source in images.items():
        if isinstance(source, tuple):
            path, offset, size = source
            decoded[stream] = read_mjpeg_frame(pathlib.Path(path), offset, size)
        else:
            decoded[stream] = source
    writer.write_frame(index, records["kinematics"], records["time_syn"], records["contact"], images=decoded)
    return index


class _SequentialDecoder:
    """Frames of a container video (ffv1) in increasing order, each decoded once."""

    def __init__(self, camera: CameraStream):
        self.camera = camera
        self.capture = cv2.VideoCapture(str(camera.video_path), cv2.CAP_FFMPEG)
        if not self.capture.isOpened():
            raise RawLogError(f"{camera.video_path}: cannot be opened as a video")
        self.position = -1
        self.image = None

    def frame(self, number: int) -> np.ndarray:
        while self.position < number:
            ok, self.image = self.capture.read()
            if not ok:
                raise RawLogError(f"{self.camera.video_path}: cannot decode frame {self.position + 1}")
            self.position += 1
        return self.image


@dataclasses.dataclass
class MatchResult:
    clip_dir: pathlib.Path
    frames: int
    resumed_frames: int
    report: dict


def run_match(raw_dir, data_root, options: MatchOptions,
              progress: Optional[Callable[[int, int], None]] = None,
              log: Callable[[str], None] = print) -> MatchResult:
    """Match a raw log into <data_root>/offline_data/<n>/; progress(done, total) after each frame."""
    options.check()
    started = time.monotonic()
    raw_dir = pathlib.Path(raw_dir)
    recording = RawRecording.open(raw_dir, latency_ms=dict(options.latency_ms))
    for note in recording.notes:
        log(f"note: {note}")
    if recording.uncalibrated_cameras:
        log(f"note: camera latency uncalibrated for {', '.join(recording.uncalibrated_cameras)}: taken as 0 ms, "
            "so images are matched at their header stamps (arrival, not capture); calibrate with "
            "latency_probe.py or pass --latency-ms CAMERA=MS")
    for stream_id in recording.empty_streams:
        log(f"warning: {stream_id} recorded nothing; it is absent from the clip")
    plan = plan_match(recording, options)
    for name, count in plan.skipped_without_camera.items():
        if count:
            log(f"warning: {count} left frame(s) skipped: no {name} frame within "
                f"{plan.image_tolerances_ns[name] / 1e6:.1f} ms")
    calibration_source = _calibration_source(recording)
    data_root = pathlib.Path(data_root)
    clip_dir = _find_resumable(data_root, raw_dir, options)
    resumed = clip_dir is not None
    try:
        if clip_dir is None:
            clip_dir = next_clip_dir(data_root, OFFLINE_DATASET)
        writer = ClipWriter(clip_dir, variant=schema.Variant.OFFLINE, png_compression=options.png_compression,
                            resume=resumed)
    except (ClipError, OSError) as err:
        raise MatchError(f"cannot create the clip under {data_root}: {err}") from err
    atomic_write_json(clip_dir / SOURCE_FILE, {"raw_dir": str(raw_dir.resolve()), "options": options.identity()})
    calibration = _copy_calibration(calibration_source, writer)
    hand_eye = sorted((recording.path / "hand_eye_calibration").glob("*.json"))
    writer.copy_hand_eye(hand_eye)
    done = writer.complete_frames()
    resumed_frames = len(done & set(range(len(plan))))
    if resumed:
        log(f"resuming {clip_dir}: {resumed_frames} of {len(plan)} frames already written")
    rates = arm_rates_hz(recording)
    decoders = {name: _SequentialDecoder(camera) for name, camera in recording.cameras.items()
                if camera.codec != "mjpeg"}
    latency = LatencyStatistics(recording)
    absent = {stream.id: 0 for stream in recording.kinematics}
    in_flight_limit = 2 * options.workers  # bounded memory: at most this many frames' images queued
    completed = resumed_frames
    _WORKER["writer"] = writer
    context = multiprocessing.get_context("fork")
    with concurrent.futures.ProcessPoolExecutor(options.workers, mp_context=context,
                                                initializer=_worker_init) as pool:
        pending = set()
        for index in range(len(plan)):
            frame = plan_frame(recording, plan, options, index)
            latency.add(frame)
            for stream in recording.kinematics:
                if (stream.arm, stream.clip_topic) not in frame.topics:
                    absent[stream.id] += 1
            if index in done:
                continue
            images = {}
            for name, number in frame.frames.items():
                camera = recording.cameras[name]
                if camera.codec == "mjpeg":
                    table = camera.timetable
                    images[name] = (str(camera.video_path), int(table.byte_offsets[number]),
                                    int(table.byte_sizes[number]))
                else:
                    images[name] = decoders[name].frame(number)
            pending.add(pool.submit(_worker_write, index, frame_records(recording, frame, rates), images))
            if len(pending) >= in_flight_limit:
                finished, pending = concurrent.futures.wait(pending, return_when=concurrent.futures.FIRST_COMPLETED)
                completed += _collect(finished)
                if progress:
                    progress(completed, len(plan))
        for future in concurrent.futures.as_completed(pending):
            completed += _collect([future])
            if progress:
                progress(completed, len(plan))
    for stream_id, count in absent.items():
        if count:
            log(f"warning: {stream_id} absent from {count} frame(s): no samples around the frame's stamp at "
                f"most {options.kinematic_max_gap_ms:g} ms apart (a pause or the stream's ends)")
    elapsed_s = time.monotonic() - started
    recorded_s = (plan.end_ns - plan.start_ns) / 1e9
    report = {
        "raw_dir": str(raw_dir), "clip_dir": str(clip_dir), "options": options.identity(),
        "fps": plan.fps, "frames": len(plan), "grid_points": plan.grid_points,
        "skipped_duplicate_left_frames": plan.skipped_duplicates,
        "skipped_without_camera_frame": plan.skipped_without_camera,
        "image_tolerance_ms": {name: ns / 1e6 for name, ns in plan.image_tolerances_ns.items()},
        "kinematic_max_gap_ms": options.kinematic_max_gap_ms,
        "camera_latency_ms": {name: {"latency_ms": camera.latency_ns / 1e6, "source": camera.latency_source}
                              for name, camera in recording.cameras.items()},
        "frames_without_stream": {name: count for name, count in absent.items() if count},
        "window": {"start_ns": plan.start_ns, "end_ns": plan.end_ns, "duration_s": recorded_s},
        "cut": recording.notes, "clean_stop": recording.clean_stop, "empty_streams": recording.empty_streams,
        "contact_sensors": sorted(recording.contacts), "calibration_from": calibration,
        "hand_eye_files": [p.name for p in hand_eye],
        "latency_ms": latency.summary(),
        "elapsed_s": elapsed_s, "elapsed_per_recorded_s": elapsed_s / recorded_s if recorded_s > 0 else None,
        "resumed_frames": resumed_frames, "workers": options.workers,
    }
    atomic_write_json(clip_dir / REPORT_FILE, report)
    writer.finalize(_clip_meta(recording))
    return MatchResult(clip_dir=clip_dir, frames=len(plan), resumed_frames=resumed_frames, report=report)


def _collect(futures) -> int:
    for future in futures:
        try:
            future.result()
        except (RawLogError, ClipError, OSError) as err:
            raise MatchError(str(err)) from err
        except concurrent.futures.process.BrokenProcessPool as err:
            raise MatchError(f"a PNG worker process died ({err}); run again to resume") from err
    return len(futures)
