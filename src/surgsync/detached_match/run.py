"""run_match: a raw log -> a clip under <data_root>/offline_data/<n>/ (the I/O of the match)."""
from __future__ import annotations

import concurrent.futures
import dataclasses
import multiprocessing
import pathlib
import time
from typing import Callable, Optional

from ..clip import schema
from ..clip.errors import ClipError
from ..clip.io import atomic_write_json
from ..clip.writer import ClipWriter, next_clip_dir
from ..rawlog.reader import RawLogError
from ..rawlog.recording import RawRecording
from . import kinematics_export, output
from .options import OFFLINE_DATASET, REPORT_FILE, SOURCE_FILE, MatchError, MatchOptions
from .plan import plan_frame, plan_match
from .records import LatencyStatistics, arm_rates_hz, frame_records


@dataclasses.dataclass
class MatchResult:
    clip_dir: pathlib.Path
    frames: int
    resumed_frames: int
    report: dict


@dataclasses.dataclass
class _Clip:
    """The clip being written and what its report names."""

    path: pathlib.Path
    writer: ClipWriter
    resumed_frames: int
    done: set
    calibration: list
    hand_eye: list


def _open_recording(raw_dir: pathlib.Path, options: MatchOptions, log: Callable[[str], None]) -> RawRecording:
    recording = RawRecording.open(raw_dir, latency_ms=dict(options.latency_ms))
    for note in recording.notes:
        log(f"note: {note}")
    if recording.uncalibrated_cameras:
        log(f"note: camera latency uncalibrated for {', '.join(recording.uncalibrated_cameras)}: taken as 0 ms, "
            "so images are matched at their header stamps (arrival, not capture); calibrate with "
            "latency_probe.py or pass --latency-ms CAMERA=MS")
    for stream_id in recording.empty_streams:
        log(f"warning: {stream_id} recorded nothing; it is absent from the clip")
    return recording


def _open_clip(recording: RawRecording, raw_dir: pathlib.Path, data_root: pathlib.Path, options: MatchOptions,
               frames: int, log: Callable[[str], None]) -> _Clip:
    """A new clip folder, or the unfinished one of the same raw log and options (resumed)."""
    calibration_source = output.calibration_source(recording)
    clip_dir = output.find_resumable(data_root, raw_dir, options)
    resumed = clip_dir is not None
    try:
        if clip_dir is None:
            clip_dir = next_clip_dir(data_root, OFFLINE_DATASET)
        writer = ClipWriter(clip_dir, variant=schema.Variant.OFFLINE, png_compression=options.png_compression,
                            resume=resumed)
    except (ClipError, OSError) as err:
        raise MatchError(f"cannot create the clip under {data_root}: {err}") from err
    atomic_write_json(clip_dir / SOURCE_FILE, {"raw_dir": str(raw_dir.resolve()), "options": options.identity()})
    calibration = output.copy_calibration(calibration_source, writer)
    hand_eye = sorted((recording.path / "hand_eye_calibration").glob("*.json"))
    writer.copy_hand_eye(hand_eye)
    done = writer.complete_frames()
    resumed_frames = len(done & set(range(frames)))
    if resumed:
        log(f"resuming {clip_dir}: {resumed_frames} of {frames} frames already written")
    return _Clip(clip_dir, writer, resumed_frames, done, calibration, hand_eye)


def _frame_images(recording: RawRecording, frame, decoders) -> dict:
    """camera -> (mjpeg path, byte offset, size) for a worker to decode, or the decoded frame."""
    images = {}
    for name, number in frame.frames.items():
        camera = recording.cameras[name]
        if camera.codec == "mjpeg":
            table = camera.timetable
            images[name] = (str(camera.video_path), int(table.byte_offsets[number]), int(table.byte_sizes[number]))
        else:
            images[name] = decoders[name].frame(number)
    return images


def _write_frames(recording: RawRecording, plan, options: MatchOptions, clip: _Clip,
                  progress: Optional[Callable[[int, int], None]]):
    """Plan and write every frame not yet written; returns (latency statistics, frames per stream
    without a value). Every frame is planned, written or not, so the statistics cover the clip."""
    rates = arm_rates_hz(recording)
    decoders = {name: output.SequentialDecoder(camera) for name, camera in recording.cameras.items()
                if camera.codec != "mjpeg"}
    latency = LatencyStatistics(recording)
    absent = {stream.id: 0 for stream in recording.kinematics}
    in_flight_limit = 2 * options.workers  # bounded memory: at most this many frames' images queued
    completed = clip.resumed_frames
    output.WORKER["writer"] = clip.writer
    context = multiprocessing.get_context("fork")
    with concurrent.futures.ProcessPoolExecutor(options.workers, mp_context=context,
                                                initializer=output.worker_init) as pool:
        pending = set()
        for index in range(len(plan)):
            frame = plan_frame(recording, plan, options, index)
            latency.add(frame)
            for stream in recording.kinematics:
                if (stream.arm, stream.clip_topic) not in frame.topics:
                    absent[stream.id] += 1
            if index in clip.done:
                continue
            pending.add(pool.submit(output.worker_write, index, frame_records(recording, frame, rates),
                                    _frame_images(recording, frame, decoders)))
            if len(pending) >= in_flight_limit:
                finished, pending = concurrent.futures.wait(pending, return_when=concurrent.futures.FIRST_COMPLETED)
                completed += _collect(finished)
                if progress:
                    progress(completed, len(plan))
        for future in concurrent.futures.as_completed(pending):
            completed += _collect([future])
            if progress:
                progress(completed, len(plan))
    return latency, absent


def _report(recording: RawRecording, raw_dir, plan, options: MatchOptions, clip: _Clip, latency, absent,
            elapsed_s: float) -> dict:
    recorded_s = (plan.end_ns - plan.start_ns) / 1e9
    return {
        "raw_dir": str(raw_dir), "clip_dir": str(clip.path), "options": options.identity(),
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
        "contact_sensors": sorted(recording.contacts), "calibration_from": clip.calibration,
        "hand_eye_files": [p.name for p in clip.hand_eye],
        "latency_ms": latency.summary(),
        "elapsed_s": elapsed_s, "elapsed_per_recorded_s": elapsed_s / recorded_s if recorded_s > 0 else None,
        "resumed_frames": clip.resumed_frames, "workers": options.workers,
    }


def run_match(raw_dir, data_root, options: MatchOptions,
              progress: Optional[Callable[[int, int], None]] = None,
              log: Callable[[str], None] = print, export_kinematics: Optional[str] = None) -> MatchResult:
    """Match a raw log into <data_root>/offline_data/<n>/; progress(done, total) after each frame.

    export_kinematics "csv" or "parquet": also every raw sample per topic into the clip
    (surgsync.detached_match.kinematics_export), written before the clip is finalized."""
    options.check()
    if export_kinematics is not None:
        kinematics_export.check_format(export_kinematics)
    started = time.monotonic()
    raw_dir = pathlib.Path(raw_dir)
    recording = _open_recording(raw_dir, options, log)
    plan = plan_match(recording, options)
    for name, count in plan.skipped_without_camera.items():
        if count:
            log(f"warning: {count} left frame(s) skipped: no {name} frame within "
                f"{plan.image_tolerances_ns[name] / 1e6:.1f} ms")
    clip = _open_clip(recording, raw_dir, pathlib.Path(data_root), options, len(plan), log)
    latency, absent = _write_frames(recording, plan, options, clip, progress)
    for stream_id, count in absent.items():
        if count:
            log(f"warning: {stream_id} absent from {count} frame(s): no samples around the frame's stamp at "
                f"most {options.kinematic_max_gap_ms:g} ms apart (a pause or the stream's ends)")
    exported = []
    if export_kinematics is not None:
        exported = kinematics_export.export_kinematics(recording, clip.path, export_kinematics)
        log(f"every kinematic sample: {len(exported)} {export_kinematics} file(s) in "
            f"{clip.path / kinematics_export.EXPORT_FOLDER}")
    report = _report(recording, raw_dir, plan, options, clip, latency, absent, time.monotonic() - started)
    report["kinematics_export"] = [str(path.relative_to(clip.path)) for path in exported]
    atomic_write_json(clip.path / REPORT_FILE, report)
    clip.writer.finalize(output.clip_meta(recording))
    return MatchResult(clip_dir=clip.path, frames=len(plan), resumed_frames=clip.resumed_frames, report=report)


def _collect(futures) -> int:
    for future in futures:
        try:
            future.result()
        except (RawLogError, ClipError, OSError) as err:
            raise MatchError(str(err)) from err
        except concurrent.futures.process.BrokenProcessPool as err:
            raise MatchError(f"a PNG worker process died ({err}); run again to resume") from err
    return len(futures)
