"""Write a clip in the raw clip format: claims a fresh clip index, writes each file atomically."""
from __future__ import annotations

import logging
import os
import pathlib
import shutil
import threading
from typing import Any, Mapping, Optional, Sequence

import cv2
import numpy as np

from . import png_codec, schema
from .calibration import CameraCalibration, dump_camera_yaml, stereo_params_dict
from .errors import ClipExistsError, ClipFormatError
from .io import atomic_write_bytes, atomic_write_json, atomic_write_text


def next_clip_dir(data_root, dataset: str) -> pathlib.Path:
    """Create and return ``<data_root>/<dataset>/<n>/`` with n the next free integer.

    ``os.mkdir`` is atomic, so two recorders started at once never share (or overwrite) a clip.
    """
    schema.Variant.from_dataset_name(dataset)
    parent = pathlib.Path(data_root) / dataset
    parent.mkdir(parents=True, exist_ok=True)
    used = [int(p.name) for p in parent.iterdir() if p.name.isdigit()]
    index = max(used) + 1 if used else 0
    while True:
        candidate = parent / str(index)
        try:
            os.mkdir(candidate)
            return candidate
        except FileExistsError:
            index += 1


log = logging.getLogger("surgsync.clip")
_fallback_lock = threading.Lock()
_fallback_logged = False


def _log_fallback_once(reason: str) -> None:
    global _fallback_logged
    with _fallback_lock:
        if _fallback_logged:
            return
        _fallback_logged = True
    log.warning("fast PNG encoder unavailable, falling back to cv2.imencode (several times slower): %s",
                reason)


def encode_png(image: np.ndarray, compression: int = 1, effort: Optional[int] = None) -> bytes:
    """8-bit, 3-channel BGR PNG, as the format requires.

    Uses the native encoder (``png_codec``, ``effort`` 0 stored / 1 fast / 2 best; by default 0
    when ``compression`` is 0, else 2) and falls back to ``cv2.imencode`` at zlib level
    ``compression`` only when the library is not found (logged once, with the reason).
    """
    if image.dtype != np.uint8 or image.ndim != 3 or image.shape[2] != 3:
        raise ClipFormatError(f"images must be 8-bit 3-channel BGR, got {image.dtype} {image.shape}")
    if effort is None:
        effort = png_codec.EFFORT_STORED if int(compression) == 0 else png_codec.DEFAULT_EFFORT
    if effort not in (png_codec.EFFORT_STORED, png_codec.EFFORT_FAST, png_codec.EFFORT_BEST):
        raise ClipFormatError(f"PNG effort must be 0 (stored), 1 (fast) or 2 (best), got {effort}")
    reason = png_codec.unavailable_reason()
    if reason is None:
        try:
            return png_codec.encode_png_bgr(image, effort)
        except png_codec.PngEncodeError as err:
            raise ClipFormatError(f"PNG encoding failed: {err}") from err
    _log_fallback_once(reason)
    ok, buffer = cv2.imencode(".png", image, [cv2.IMWRITE_PNG_COMPRESSION, int(compression)])
    if not ok:
        raise ClipFormatError("PNG encoding failed")
    return buffer.tobytes()


class ClipWriter:
    """Writes one clip. Use as a context manager; ``finalize`` runs on a clean exit.

    While the clip is being written it holds ``.recording_in_progress``; the marker goes when the
    clip is finalized, so a clip cut short by a crash says so.
    """

    def __init__(self, clip_dir, variant: Optional[schema.Variant] = None, png_compression: int = 1,
                 resume: bool = False, png_effort: Optional[int] = None):
        self.path = pathlib.Path(clip_dir)
        self.variant = variant or schema.Variant.from_dataset_name(self.path.parent.name)
        self.png_compression = png_compression
        self.png_effort = png_effort  # None: encode_png's default for png_compression
        self.path.mkdir(parents=True, exist_ok=True)
        in_progress = (self.path / schema.IN_PROGRESS_MARKER).exists()
        has_content = any(self.path.iterdir())
        if has_content and not (resume and in_progress):
            state = "an unfinished clip (pass resume)" if in_progress else "a clip"
            raise ClipExistsError(f"{self.path} already holds {state}; surgsync never overwrites one")
        atomic_write_text(self.path / schema.IN_PROGRESS_MARKER, "")
        for folder in schema.FRAME_FOLDERS + (schema.CALIBRATION_FOLDER, schema.HAND_EYE_FOLDER):
            (self.path / folder).mkdir(parents=True, exist_ok=True)

    @classmethod
    def create(cls, data_root, dataset: str, **kwargs) -> "ClipWriter":
        return cls(next_clip_dir(data_root, dataset), **kwargs)

    def __enter__(self) -> "ClipWriter":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            self.finalize()

    def _file(self, folder: str, index: int, suffix: str) -> pathlib.Path:
        directory = self.path / folder
        directory.mkdir(parents=True, exist_ok=True)
        return directory / f"{int(index)}{suffix}"

    def write_image(self, stream: str, index: int, image: np.ndarray,
                    png_bytes: Optional[bytes] = None) -> None:
        if png_bytes is None:
            png_bytes = encode_png(image, self.png_compression, self.png_effort)
        atomic_write_bytes(self._file(schema.image_folder(stream, self.variant), index, ".png"), png_bytes,
                           fsync=False)

    def write_frame(self, index: int, kinematics: Mapping[str, list], time_syn: Mapping[str, Any],
                    contact: Mapping[str, int], images: Optional[Mapping[str, np.ndarray]] = None,
                    phase: Optional[str] = None, step: Optional[str] = None,
                    gesture: Optional[Mapping[str, Optional[str]]] = None) -> None:
        """Write every per-frame file of frame ``index``; images last-but-one, time_syn last.

        time_syn (the master clock) is written last: a frame whose time_syn exists is complete.
        """
        for stream, image in (images or {}).items():
            self.write_image(stream, index, image)
        for arm, record in kinematics.items():
            atomic_write_json(self._file(f"kinematic/{arm}", index, ".json"), record)
        atomic_write_json(self._file("annotation/contact_detection", index, ".json"),
                          schema.contact_record(contact))
        atomic_write_json(self._file("annotation/phase", index, ".json"), schema.phase_record(phase))
        atomic_write_json(self._file("annotation/step", index, ".json"), schema.step_record(step))
        if gesture is not None:
            atomic_write_json(self._file(schema.GESTURE_FOLDER, index, ".json"),
                              schema.gesture_record(gesture))
        atomic_write_json(self._file("time_syn", index, ".json"), dict(time_syn))

    def complete_frames(self) -> set:
        """Indices already written whole (their time_syn exists): what a resumed writer skips."""
        folder = self.path / "time_syn"
        return {int(p.stem) for p in folder.glob("*.json") if p.stem.isdigit()}

    def write_calibration(self, left: CameraCalibration, right: Optional[CameraCalibration] = None) -> None:
        folder = self.path / schema.CALIBRATION_FOLDER
        atomic_write_text(folder / "left.yaml", dump_camera_yaml(left))
        if right is not None:
            atomic_write_text(folder / "right.yaml", dump_camera_yaml(right))
            atomic_write_json(folder / "stereo_calib_params.json", stereo_params_dict(left, right))

    def copy_hand_eye(self, files: Sequence) -> None:
        for source in files:
            shutil.copyfile(source, self.path / schema.HAND_EYE_FOLDER / pathlib.Path(source).name)

    def write_hand_eye(self, documents: Mapping[str, Any]) -> None:
        for name, document in documents.items():
            atomic_write_json(self.path / schema.HAND_EYE_FOLDER / name, document)

    def write_meta(self, meta: Mapping[str, Any]) -> None:
        atomic_write_json(self.path / schema.META_FILE, dict(meta), fsync=True)

    def finalize(self, meta: Optional[Mapping[str, Any]] = None) -> None:
        """Write meta_data.json (if given, or a null one when none exists) and drop the marker."""
        if meta is not None or not (self.path / schema.META_FILE).exists():
            self.write_meta(meta if meta is not None else schema.meta_data_record())
        marker = self.path / schema.IN_PROGRESS_MARKER
        if marker.exists():
            marker.unlink()
