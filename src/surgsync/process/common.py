"""Helpers every stage shares: the output layout under <clip>/preprocess/, the completion marker,
image I/O and a per-worker-thread cache for things a worker builds once (rectification maps, models)."""
from __future__ import annotations

import json
import pathlib
import threading
from typing import Any, Callable, Dict

import cv2
import numpy as np

from ..clip.io import atomic_write_bytes, atomic_write_json, read_json
from .errors import ProcessError, StageInputError

PREPROCESS_FOLDER = "preprocess"
#: Written last by a stage that finished; readers trust a stage folder only when it holds this file.
COMPLETE_MARKER = ".complete.json"

#: Per thread, not just per process: OpenCV matchers (DIS, SGBM) are not thread-safe, and a dask
#: worker runs several tasks at once in threads of one process.
_thread_cache = threading.local()


def stage_dir(clip_path, stage: str) -> pathlib.Path:
    return pathlib.Path(clip_path) / PREPROCESS_FOLDER / stage


def read_marker(clip_path, stage: str):
    """The completion record of a finished stage, or None when the stage has not finished."""
    path = stage_dir(clip_path, stage) / COMPLETE_MARKER
    return read_json(path) if path.is_file() else None


def write_marker(clip_path, stage: str, record: Dict[str, Any]) -> None:
    atomic_write_json(stage_dir(clip_path, stage) / COMPLETE_MARKER, record, fsync=True)


def require_finished(clip_path, stage: str, needed_by: str) -> pathlib.Path:
    folder = stage_dir(clip_path, stage)
    if read_marker(clip_path, stage) is None:
        raise StageInputError(f"the {needed_by} stage needs the finished {stage} stage; run with --stages {stage},{needed_by}")
    return folder


def frame_file(folder: pathlib.Path, index: int, suffix: str) -> pathlib.Path:
    folder.mkdir(parents=True, exist_ok=True)
    return folder / f"{int(index)}{suffix}"


def write_png(path: pathlib.Path, image: np.ndarray, compression: int = 1) -> None:
    ok, buffer = cv2.imencode(".png", image, [cv2.IMWRITE_PNG_COMPRESSION, int(compression)])
    if not ok:
        raise ProcessError(f"PNG encoding failed for {path}")
    atomic_write_bytes(path, buffer.tobytes(), fsync=False)


def write_npy(path: pathlib.Path, array: np.ndarray) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    with open(tmp, "wb") as handle:
        np.save(handle, array)
    tmp.replace(path)


def has_images(clip, camera: str) -> bool:
    """Whether the clip has this camera's images (the writer creates image/right even without them)."""
    return camera in clip.streams() and bool(clip.indices) and clip.image_path(camera, clip.indices[0]).is_file()


def read_image(path: pathlib.Path) -> np.ndarray:
    if not pathlib.Path(path).is_file():  # checked first: cv2.imread would print its own warning line
        raise ProcessError(f"image {path} is missing")
    image = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if image is None:
        raise ProcessError(f"cannot read image {path}")
    return image


def to_gray(image: np.ndarray) -> np.ndarray:
    return image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)


def cached(key: Any, build: Callable[[], Any]) -> Any:
    """Build once per worker thread: a worker reuses maps and models over all of its frames."""
    store: Dict[Any, Any] = _thread_cache.__dict__.setdefault("store", {})
    if key not in store:
        store[key] = build()
    return store[key]


def write_summary(folder: pathlib.Path, name: str, summary: Dict[str, Any]) -> None:
    atomic_write_bytes(folder / name, json.dumps(summary, indent=1, allow_nan=False).encode(), fsync=False)
