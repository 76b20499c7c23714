"""Read a clip in the raw clip format (online or offline variant, surgsync's or the released dataset's)."""
from __future__ import annotations

import functools
import pathlib
from typing import Any, Dict, List, Optional

import cv2
import numpy as np

from . import annotations, schema
from .annotations import AnnotationKind
from .calibration import CameraCalibration, read_camera_yaml
from .errors import ClipError
from .io import read_clip_json


def frame_indices(folder: pathlib.Path) -> List[int]:
    """Numerically sorted frame indices of a per-frame folder (files named <i>.<ext>)."""
    if not folder.is_dir():
        return []
    return sorted(int(p.stem) for p in folder.iterdir()
                  if p.is_file() and p.stem.isdigit() and not p.name.startswith("."))


class RawClip:
    """A clip folder ``<data_root>/<dataset>/<index>/``; files are read lazily, per frame."""

    def __init__(self, path):
        self.path = pathlib.Path(path)
        if not self.path.is_dir():
            raise ClipError(f"{self.path} is not a folder")
        self.variant = schema.Variant.from_dataset_name(self.path.parent.name)

    def __repr__(self) -> str:
        return f"RawClip({str(self.path)!r}, {self.variant.value})"

    @functools.cached_property
    def indices(self) -> List[int]:
        """Frame indices, taken from the master-clock folder time_syn (falls back to image/left)."""
        return frame_indices(self.path / "time_syn") or frame_indices(self.path / "image/left")

    def __len__(self) -> int:
        return len(self.indices)

    @property
    def in_progress(self) -> bool:
        return (self.path / schema.IN_PROGRESS_MARKER).exists()

    def _json(self, relative: str) -> Any:
        return read_clip_json(self.path / relative)

    def streams(self) -> List[str]:
        """Camera streams present: left, right, side (side1 offline)."""
        return [c.name for c in schema.CAMERAS if (self.path / schema.image_folder(c.name, self.variant)).is_dir()]

    def image_path(self, stream: str, index: int) -> pathlib.Path:
        return self.path / schema.image_folder(stream, self.variant) / f"{int(index)}.png"

    def read_image(self, stream: str, index: int) -> np.ndarray:
        path = self.image_path(stream, index)
        image = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
        if image is None:
            raise ClipError(f"cannot read image {path}")
        return image

    def arms(self) -> List[str]:
        return [a for a in schema.ALL_ARMS if (self.path / "kinematic" / a).is_dir()]

    def kinematics(self, arm: str, index: int) -> Dict[str, Any]:
        """Normalized record (see schema.parse_kinematic_record)."""
        return schema.parse_kinematic_record(self._json(f"kinematic/{arm}/{int(index)}.json"))

    def time_syn(self, index: int) -> Dict[str, Any]:
        """{"images": {stream: ns}, "kinematics": {arm: {topic: ns}}, "raw": the file as read}."""
        raw = self._json(f"time_syn/{int(index)}.json")
        parsed = schema.parse_time_syn(raw)
        parsed["raw"] = raw
        return parsed

    # Annotations are parsed by clip/annotations.py (one parser for reader, validator and annotate).
    def contact(self, index: int) -> Dict[str, int]:
        return annotations.read(self.path, AnnotationKind.CONTACT, index)

    def phase(self, index: int) -> Optional[str]:
        return annotations.read(self.path, AnnotationKind.PHASE, index)

    def step(self, index: int) -> Optional[str]:
        return annotations.read(self.path, AnnotationKind.STEP, index)

    def gesture(self, index: int) -> Optional[Dict[str, Optional[str]]]:
        """Per-PSM gesture ids, or None where the (optional, maybe partial) gesture file is absent."""
        path = AnnotationKind.GESTURE.path(self.path, index)
        return annotations.read(self.path, AnnotationKind.GESTURE, index) if path.exists() else None

    def frame_annotations(self, index: int) -> annotations.FrameAnnotations:
        """Every annotation of frame ``index`` as one typed record."""
        return annotations.read_frame(self.path, index)

    def meta(self) -> Dict[str, Any]:
        return self._json(schema.META_FILE)

    def camera_calibration(self, camera: str) -> CameraCalibration:
        return read_camera_yaml(self.path / schema.CALIBRATION_FOLDER / f"{camera}.yaml")

    def hand_eye_files(self) -> List[pathlib.Path]:
        folder = self.path / schema.HAND_EYE_FOLDER
        return sorted(folder.glob("*.json")) if folder.is_dir() else []
