"""Clips -> a LeRobot dataset v3.0 (rosrun surgsync export_lerobot.py <clip or data_root>... --out DIR).

One episode per clip, one frame per clip frame (the left camera is the master clock). Layout:
meta/info.json, meta/stats.json, meta/tasks.parquet, meta/episodes/chunk-000/file-000.parquet,
data/chunk-CCC/file-FFF.parquet and videos/<key>/chunk-CCC/file-FFF.mp4, episodes concatenated
inside each file until it reaches its size limit. docs/lerobot_export.md maps every feature.

LeRobot puts frame k of an episode at timestamp k/fps; the clip's true left stamps are kept beside
it in ``left_stamp_ns``. The dataset is written to a sibling folder and renamed into place at the
end, so a failed export leaves no half dataset and --overwrite replaces the old one only then.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import os
import pathlib
import shutil
import sys
from typing import Dict, List, Optional, Sequence

import cv2
import numpy as np

from ..clip.errors import ClipError
from . import stats as stats_mod
from . import tables
from .features import ACTION_SOURCES, STATE_SOURCES, VectorLayout, common_arms
from .source import ClipFrames, collect_clips, dataset_fps, read_clip
from .video import PRESETS, VideoFileWriter, resolve_preset, video_info

CODEBASE_VERSION = "v3.0"
ROBOT_TYPE = "dvrk"
DATA_PATH = "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"
VIDEO_PATH = "videos/{video_key}/chunk-{chunk_index:03d}/file-{file_index:03d}.mp4"
EPISODES_PATH = "meta/episodes/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"
CHUNKS_SIZE = 1000
DATA_FILE_SIZE_MB = 100
VIDEO_FILE_SIZE_MB = 200
MIB = 1024 * 1024
CAMERA_KEYS = {"left": "observation.images.left", "right": "observation.images.right",
               "side": "observation.images.side"}
INDEX_FEATURES = ("timestamp", "frame_index", "episode_index", "index", "task_index")


@dataclasses.dataclass
class ExportOptions:
    fps: Optional[int] = None
    video_codec: str = "h264"
    cameras: Optional[Sequence[str]] = None
    task: Optional[str] = None
    overwrite: bool = False
    data_file_size_mb: float = DATA_FILE_SIZE_MB
    video_file_size_mb: float = VIDEO_FILE_SIZE_MB
    chunks_size: int = CHUNKS_SIZE


@dataclasses.dataclass
class ExportSummary:
    out: pathlib.Path
    episodes: int
    frames: int
    fps: int
    cameras: List[str]
    video: str
    warnings: List[str]


class FileSlot:
    """The chunk/file a kind of file is at, moved on as LeRobot does (file 0..chunks_size-1, then next chunk)."""

    def __init__(self, chunks_size: int):
        self.chunk, self.file, self.chunks_size = 0, 0, chunks_size

    def advance(self) -> None:
        self.file += 1
        if self.file == self.chunks_size:
            self.chunk, self.file = self.chunk + 1, 0


def _check_out(out: pathlib.Path, clips, overwrite: bool) -> None:
    if out.exists() and not out.is_dir():
        raise ClipError(f"--out {out} exists and is not a folder")
    if out.is_dir() and any(out.iterdir()) and not overwrite:
        raise ClipError(f"--out {out} exists and is not empty: pass --overwrite to replace it")
    resolved = out.resolve()
    for clip in clips:
        source = clip.path.resolve()
        if resolved == source or resolved in source.parents or source in resolved.parents:
            raise ClipError(f"--out {out} overlaps the clip {clip.path}: choose a folder outside the data")


def _features(state: VectorLayout, action: VectorLayout, cameras: Dict[str, tuple]) -> Dict[str, dict]:
    features = {
        "observation.state": {"dtype": "float32", "shape": [state.size], "names": state.names},
        "action": {"dtype": "float32", "shape": [action.size], "names": action.names},
        # Not under observation.: LeRobot feeds every observation.* key to a policy as state.
        "contact": {"dtype": "int64", "shape": [2], "names": ["PSM1", "PSM2"]},
        "left_stamp_ns": {"dtype": "int64", "shape": [1], "names": None},
    }
    for camera, (height, width) in cameras.items():
        features[CAMERA_KEYS[camera]] = {"dtype": "video", "shape": [height, width, 3],
                                         "names": ["height", "width", "channels"], "info": None}
    for key in INDEX_FEATURES:
        features[key] = {"dtype": "float32" if key == "timestamp" else "int64", "shape": [1], "names": None}
    return features


def _missing_fields(frames: Sequence[ClipFrames], layout: VectorLayout, warn) -> VectorLayout:
    """Drop the parts no frame of any clip has (released offline clips lack setpoint_cp); warn of gaps."""
    dropped = []
    for arm, field in layout.parts:
        absent = [int(np.isnan(np.stack([v[arm][field.name] for v in clip.values])).any(axis=-1).sum())
                  for clip in frames]
        total = sum(len(clip.values) for clip in frames)
        if sum(absent) == total:
            dropped.append((arm, field.name))
            warn(f"no clip has {arm} {field.name}: left out of the vector")
        elif sum(absent):
            worst = max(range(len(frames)), key=lambda k: absent[k])
            warn(f"{arm} {field.name} is absent in {sum(absent)} of {total} frames (most in {frames[worst].clip.path}): "
                 "written as NaN there")
    return layout.without(dropped)


def _image_sizes(frames: Sequence[ClipFrames], cameras: Sequence[str]) -> Dict[str, tuple]:
    sizes = {}
    for camera in cameras:
        first = frames[0].clip
        image = first.read_image(camera, first.indices[0])
        if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8:
            raise ClipError(f"{first.image_path(camera, first.indices[0])}: expected an 8-bit 3-channel image, "
                            f"got shape {image.shape} {image.dtype}")
        sizes[camera] = image.shape[:2]
    return sizes


def _choose_cameras(clips, wanted: Optional[Sequence[str]], warn) -> List[str]:
    per_clip = [set(clip.streams()) for clip in clips]
    common = [c for c in CAMERA_KEYS if all(c in streams for streams in per_clip)]
    if wanted is None:
        for camera in sorted(set().union(*per_clip) - set(common)):
            warn(f"camera {camera} is missing from some clips: left out (LeRobot has one set of features)")
        return common
    missing = [c for c in wanted if c not in common]
    if missing:
        raise ClipError(f"--cameras {','.join(missing)}: not in every clip (every clip has {common})")
    return list(wanted)


def export_lerobot(inputs: Sequence, out, options: Optional[ExportOptions] = None, warn=None) -> ExportSummary:
    """Write the clips of ``inputs`` (clip folders or data roots) as a LeRobot v3.0 dataset at ``out``."""
    options = options or ExportOptions()
    warnings: List[str] = []

    def note(message: str) -> None:
        warnings.append(message)
        if warn:
            warn(message)

    tables.import_pyarrow()
    preset = resolve_preset(options.video_codec)
    if preset.encoder != PRESETS[options.video_codec].encoder:
        note(f"no {PRESETS[options.video_codec].encoder} encoder in this FFmpeg: videos are {preset.encoder}")
    if options.chunks_size < 1 or options.data_file_size_mb < 0 or options.video_file_size_mb < 0:
        raise ClipError("--chunks-size must be >= 1 and the file sizes >= 0")
    out = pathlib.Path(out)
    clips = collect_clips(inputs, note)
    _check_out(out, clips, options.overwrite)
    arms = common_arms([clip.arms() for clip in clips])
    if not arms:
        raise ClipError("the clips share no arm with kinematics")
    state = VectorLayout.build(arms, STATE_SOURCES)
    action = VectorLayout.build(arms, ACTION_SOURCES)
    frames = [read_clip(clip, arms, (state, action), options.task, note) for clip in clips]
    state, action = _missing_fields(frames, state, note), _missing_fields(frames, action, note)
    fps = dataset_fps(frames, options.fps)
    cameras = _choose_cameras(clips, options.cameras, note)
    features = _features(state, action, _image_sizes(frames, cameras))

    staging = out.with_name(f".{out.name}.partial-{os.getpid()}")
    shutil.rmtree(staging, ignore_errors=True)
    try:
        _write(staging, frames, features, state, action, cameras, fps, preset, options)
        if out.exists():
            shutil.rmtree(out)
        staging.rename(out)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return ExportSummary(out=out, episodes=len(frames), frames=sum(len(f.indices) for f in frames), fps=fps,
                         cameras=cameras, video=f"{preset.encoder} {preset.pix_fmt}", warnings=warnings)


def _write(root: pathlib.Path, frames: Sequence[ClipFrames], features, state, action, cameras, fps, preset,
           options: ExportOptions) -> None:
    tasks: List[str] = []
    data_slot, data_tables, data_bytes = FileSlot(options.chunks_size), [], 0
    video_slots = {c: FileSlot(options.chunks_size) for c in cameras}
    writers: Dict[str, Optional[VideoFileWriter]] = {c: None for c in cameras}
    episodes, columns_all, histograms_all = [], [], {c: np.zeros((3, 256), np.int64) for c in cameras}
    total = 0
    for episode_index, clip_frames in enumerate(frames):
        if clip_frames.task not in tasks:
            tasks.append(clip_frames.task)
        length = len(clip_frames.indices)
        frame_index = np.arange(length, dtype=np.int64)
        columns = {"observation.state": clip_frames.vectors(state).astype(np.float32),
                   "action": clip_frames.vectors(action).astype(np.float32),
                   "contact": clip_frames.contact, "left_stamp_ns": clip_frames.left_stamp_ns,
                   "timestamp": (frame_index / fps).astype(np.float32), "frame_index": frame_index,
                   "episode_index": np.full(length, episode_index, np.int64),
                   "index": np.arange(total, total + length, dtype=np.int64),
                   "task_index": np.full(length, tasks.index(clip_frames.task), np.int64)}
        table = tables.frames_table(columns, features)
        # A new data file once this episode would take the current one past its size (LeRobot's rule).
        if data_tables and data_bytes + table.nbytes > options.data_file_size_mb * MIB:
            tables.write_tables(data_tables, root / DATA_PATH.format(chunk_index=data_slot.chunk,
                                                                     file_index=data_slot.file))
            data_slot.advance()
            data_tables, data_bytes = [], 0
        data_tables.append(table)
        data_bytes += table.nbytes
        row = {"episode_index": episode_index, "tasks": [clip_frames.task], "length": length,
               "data/chunk_index": data_slot.chunk, "data/file_index": data_slot.file,
               "dataset_from_index": total, "dataset_to_index": total + length}
        episode_stats = {key: stats_mod.vector_stats(values) for key, values in columns.items()}
        for camera in cameras:
            key = CAMERA_KEYS[camera]
            writer = writers[camera]
            if writer is not None and writer.encoded_bytes >= options.video_file_size_mb * MIB:
                writer.close()
                video_slots[camera].advance()
                writer = None
            if writer is None:
                height, width = features[key]["shape"][:2]
                slot = video_slots[camera]
                path = root / VIDEO_PATH.format(video_key=key, chunk_index=slot.chunk, file_index=slot.file)
                writer = writers[camera] = VideoFileWriter(path, preset, fps, width, height)
            from_s = writer.duration_s
            histogram = np.zeros((3, 256), np.int64)
            clip = clip_frames.clip
            for index in clip_frames.indices:
                rgb = cv2.cvtColor(clip.read_image(camera, index), cv2.COLOR_BGR2RGB)  # clips are BGR
                writer.add(rgb)
                histogram += stats_mod.channel_histogram(rgb)
            histograms_all[camera] += histogram
            episode_stats[key] = stats_mod.image_stats(histogram, length)
            row.update({f"videos/{key}/chunk_index": video_slots[camera].chunk,
                        f"videos/{key}/file_index": video_slots[camera].file,
                        f"videos/{key}/from_timestamp": float(from_s),
                        f"videos/{key}/to_timestamp": float(writer.duration_s)})
        for key in features:
            for stat, value in episode_stats[key].items():
                row[f"stats/{key}/{stat}"] = np.asarray(value)
        row.update({"meta/episodes/chunk_index": 0, "meta/episodes/file_index": 0,
                    "surgsync/clip": str(clip_frames.clip.path)})
        episodes.append(row)
        columns_all.append(columns)
        total += length
    tables.write_tables(data_tables, root / DATA_PATH.format(chunk_index=data_slot.chunk, file_index=data_slot.file))
    for writer in writers.values():
        writer.close()
    tables.write_tables([tables.episodes_table(episodes)], root / EPISODES_PATH.format(chunk_index=0, file_index=0))
    tables.write_tasks(tasks, root / "meta/tasks.parquet")
    dataset_stats = {}
    for key, feature in features.items():
        if feature["dtype"] == "video":
            camera = next(c for c in cameras if CAMERA_KEYS[c] == key)
            dataset_stats[key] = stats_mod.image_stats(histograms_all[camera], total)
            feature["info"] = video_info(root / VIDEO_PATH.format(video_key=key, chunk_index=0, file_index=0))
        else:
            dataset_stats[key] = stats_mod.vector_stats(np.concatenate([c[key] for c in columns_all]))
    _write_json(root / "meta/stats.json", {k: stats_mod.to_json(v) for k, v in dataset_stats.items()})
    info = {"codebase_version": CODEBASE_VERSION, "robot_type": ROBOT_TYPE, "total_episodes": len(frames),
            "total_frames": total, "total_tasks": len(tasks), "chunks_size": options.chunks_size,
            "data_files_size_in_mb": options.data_file_size_mb, "video_files_size_in_mb": options.video_file_size_mb,
            "fps": fps, "splits": {"train": f"0:{len(frames)}"}, "data_path": DATA_PATH,
            "video_path": VIDEO_PATH if cameras else None, "features": features}
    _write_json(root / "meta/info.json", info)


def _write_json(path: pathlib.Path, value) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    # allow_nan: a field no frame of an episode has gets NaN statistics (warned about when read).
    path.write_text(json.dumps(value, indent=4) + "\n")


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog="export_lerobot.py",
                                     description="Write clips as a LeRobot dataset v3.0 (one episode per clip).")
    parser.add_argument("inputs", nargs="+", metavar="CLIP_OR_DATA_ROOT")
    parser.add_argument("--out", required=True, help="dataset folder to write (must be empty or absent)")
    parser.add_argument("--overwrite", action="store_true", help="replace --out if it holds anything")
    parser.add_argument("--fps", type=int, help="the dataset's frame rate (default: the clips' camera rate)")
    parser.add_argument("--video-codec", choices=sorted(PRESETS), default="h264",
                        help="h264 (default, libx264 CRF 18), av1 (LeRobot's default), lossless (bit-exact)")
    parser.add_argument("--cameras", help="comma-separated cameras (default: every camera all clips have)")
    parser.add_argument("--task", help="task of every episode (default: the clip's meta_data.json task, "
                                       "else its most common phase's task)")
    parser.add_argument("--data-file-size-mb", type=float, default=DATA_FILE_SIZE_MB)
    parser.add_argument("--video-file-size-mb", type=float, default=VIDEO_FILE_SIZE_MB)
    parser.add_argument("--chunks-size", type=int, default=CHUNKS_SIZE, help="files per chunk folder")
    args = parser.parse_args(argv)
    options = ExportOptions(fps=args.fps, video_codec=args.video_codec, task=args.task, overwrite=args.overwrite,
                            cameras=[c for c in args.cameras.split(",") if c] if args.cameras else None,
                            data_file_size_mb=args.data_file_size_mb, video_file_size_mb=args.video_file_size_mb,
                            chunks_size=args.chunks_size)
    try:
        summary = export_lerobot(args.inputs, args.out, options,
                                 warn=lambda m: print(f"export_lerobot: warning: {m}", file=sys.stderr))
    except (ClipError, OSError) as err:
        print(f"export_lerobot: error: {err}", file=sys.stderr)
        return 1
    print(f"export_lerobot: wrote {summary.out}: {summary.episodes} episodes, {summary.frames} frames at "
          f"{summary.fps} fps, cameras {', '.join(summary.cameras) or 'none'} ({summary.video})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
