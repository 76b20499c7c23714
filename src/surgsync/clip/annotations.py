"""The per-frame annotation files of a raw clip, read and checked in one place.

annotation/contact_detection/<i>.json ``{"PSM1": 0|1, "PSM2": 0|1}``, annotation/phase/<i>.json
``{"phase": <id> or null}``, annotation/step/<i>.json ``{"step": ...}`` and the optional, maybe
partial annotation/gesture/<i>.json ``{"gesture": {"PSM1": <id> or null, "PSM2": ...}}``.
The reader (clip/reader.py), the validator (clip/validate.py) and the annotation tool
(annotate/labels.py) all parse through ``parse``; a file that breaks the format raises
ClipFormatError with one line saying what is wrong, every problem of the file in it.
"""
from __future__ import annotations

import dataclasses
import enum
import pathlib
from typing import Any, Dict, List, Optional, Union

from . import schema
from .errors import ClipError, ClipFormatError  # noqa: F401  (ClipError: what read() raises)
from .io import read_clip_json


class AnnotationKind(enum.Enum):
    """An annotation folder; the value is the folder name under annotation/."""

    CONTACT = "contact_detection"
    PHASE = "phase"
    STEP = "step"
    GESTURE = "gesture"

    @property
    def folder(self) -> str:
        return f"annotation/{self.value}"

    @property
    def optional(self) -> bool:
        """The gesture folder may be absent or partial (not every clip has gesture labels)."""
        return self is AnnotationKind.GESTURE

    def path(self, clip: pathlib.Path, index: int) -> pathlib.Path:
        return pathlib.Path(clip) / self.folder / f"{int(index)}.json"


#: Contact states per PSM, a phase or step id (or None), per-PSM gesture ids.
Contact = Dict[str, int]
Gesture = Dict[str, Optional[str]]
Annotation = Union[Contact, Optional[str], Gesture]


@dataclasses.dataclass(frozen=True)
class FrameAnnotations:
    """Every annotation of one frame; gesture is None where the frame has no gesture file."""

    contact: Contact
    phase: Optional[str]
    step: Optional[str]
    gesture: Optional[Gesture]


CONTACT_SHAPE = "must be an object {\"PSM1\": 0|1, \"PSM2\": 0|1}"


def parse_contact(record: Any) -> Contact:
    """{"PSM1": 0|1, "PSM2": 0|1} -> the same with ints; both PSMs are required (a PSM without a
    sensor is written 0)."""
    if not isinstance(record, dict):
        raise ClipFormatError(CONTACT_SHAPE)
    problems: List[str] = []
    states: Contact = {}
    for arm in schema.CONTACT_ARMS:
        value = record.get(arm)
        if value is None:
            problems.append(f"{arm} is {'missing' if arm not in record else 'null'} (must be 0 or 1)")
        elif value not in (0, 1):
            problems.append(f"{arm} is {value!r} (must be 0 or 1)")
        else:
            states[arm] = int(value)
    if problems:
        raise ClipFormatError("; ".join(problems))
    return states


def _label_id(value: Any, what: str) -> Optional[str]:
    # The released toolbox writes JSON null for "no label"; the string "None" is a known bug.
    if value is None:
        return None
    if not isinstance(value, str) or value == "None":
        raise ClipFormatError(f"{what} label {value!r} must be an id string or JSON null")
    return value


def parse_label(kind: AnnotationKind, record: Any) -> Optional[str]:
    """{"phase": <id> or null} (or "step") -> the id or None."""
    key = kind.value
    if not isinstance(record, dict) or key not in record:
        raise ClipFormatError(f"must be an object {{\"{key}\": <id> or null}}")
    return _label_id(record[key], key)


def parse_gesture(record: Any) -> Gesture:
    """{"gesture": {"PSM1": <id> or null, "PSM2": ...}} -> per-PSM ids; a PSM left out has none."""
    if not isinstance(record, dict) or not isinstance(record.get("gesture"), dict):
        raise ClipFormatError("must be an object {\"gesture\": {\"PSM1\": <id> or null, \"PSM2\": ...}}")
    gestures = record["gesture"]
    return {arm: _label_id(gestures.get(arm), f"{arm} gesture") for arm in schema.CONTACT_ARMS}


def parse(kind: AnnotationKind, record: Any) -> Annotation:
    """One annotation file's JSON value -> its typed value (raises ClipFormatError)."""
    if kind is AnnotationKind.CONTACT:
        return parse_contact(record)
    if kind is AnnotationKind.GESTURE:
        return parse_gesture(record)
    return parse_label(kind, record)


def read(clip, kind: AnnotationKind, index: int) -> Annotation:
    """Read and parse ``<clip>/<kind folder>/<index>.json``.

    A missing file raises ClipError, bad JSON or a record the format forbids ClipFormatError,
    both naming the file.
    """
    path = kind.path(clip, index)
    record = read_clip_json(path)
    try:
        return parse(kind, record)
    except ClipFormatError as err:
        raise ClipFormatError(f"{path}: {err}") from err


def read_frame(clip, index: int) -> FrameAnnotations:
    """Every annotation of frame ``index``; the gesture only where its (optional) file exists."""
    gesture_path = AnnotationKind.GESTURE.path(clip, index)
    return FrameAnnotations(
        contact=read(clip, AnnotationKind.CONTACT, index),
        phase=read(clip, AnnotationKind.PHASE, index),
        step=read(clip, AnnotationKind.STEP, index),
        gesture=read(clip, AnnotationKind.GESTURE, index) if gesture_path.exists() else None)
