"""What run_match writes besides the frames: resuming, calibration, meta data; the PNG worker
processes and the sequential decoder of container videos."""
from __future__ import annotations

import json
import pathlib
import shutil
from typing import Dict, List, Optional

import cv2
import numpy as np

from ..clip import schema
from ..clip.writer import ClipWriter
from ..rawlog.reader import RawLogError
from ..rawlog.recording import CameraStream, RawRecording, read_mjpeg_frame
from .options import OFFLINE_DATASET, SOURCE_FILE, MatchError, MatchOptions


def find_resumable(data_root: pathlib.Path, raw_dir: pathlib.Path, options: MatchOptions) -> Optional[pathlib.Path]:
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


def calibration_source(recording: RawRecording) -> pathlib.Path:
    """The raw log's calibration folder (configured files, else the received camera_info).

    Looked up before the clip folder is created, so a raw log without one leaves nothing behind."""
    for folder in ("camera_calibration", "camera_info"):
        source = recording.path / folder
        if (source / "left.yaml").is_file():
            return source
    raise MatchError(f"{recording.path}: no left.yaml in camera_calibration/ or camera_info/ (camera_info never "
                     "received?): the clip format needs the left camera's calibration")


def copy_calibration(source: pathlib.Path, writer: ClipWriter) -> List[str]:
    """camera_calibration/ of the clip from the folder calibration_source found."""
    copied = []
    for name in ("left.yaml", "right.yaml", "stereo_calib_params.json"):
        if (source / name).is_file():
            shutil.copyfile(source / name, writer.path / schema.CALIBRATION_FOLDER / name)
            copied.append(f"{source.name}/{name}")
    return copied


def clip_meta(recording: RawRecording) -> dict:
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
WORKER: Dict[str, object] = {}


def worker_init() -> None:
    cv2.setNumThreads(1)  # one process per core already


def worker_write(index: int, records: dict, images: Dict[str, object]) -> int:
    """Decode (mjpeg byte ranges) or take (decoded arrays) each image, write every file of the frame."""
    writer: ClipWriter = WORKER["writer"]
    decoded = {}
    for stream, source in images.items():
        if isinstance(source, tuple):
            path, offset, size = source
            decoded[stream] = read_mjpeg_frame(pathlib.Path(path), offset, size)
        else:
            decoded[stream] = source
    writer.write_frame(index, records["kinematics"], records["time_syn"], records["contact"], images=decoded)
    return index


class SequentialDecoder:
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
