"""Label tracks (one value per frame) and the per-frame annotation files they live in.

One table, ``LABEL_FILES``, names every annotation folder with its tracks and record builder; the
loader, the saver, the backups and the timeline rows all derive from it.
"""
from __future__ import annotations

import dataclasses
from typing import Any, Callable, List, Optional, Sequence, Tuple

from surgsync.clip import annotations, schema
from surgsync.clip.annotations import AnnotationKind

CONTACT, PHASE, STEP, GESTURE = "contact", "phase", "step", "gesture"
ARMS = schema.CONTACT_ARMS


@dataclasses.dataclass(frozen=True)
class Track:
    """One labelled quantity over the frames: contact or gesture of one PSM, the phase, the step."""

    kind: str
    arm: Optional[str] = None

    @property
    def name(self) -> str:
        return f"{self.kind}.{self.arm}" if self.arm else self.kind

    def __str__(self) -> str:
        return self.name


CONTACT_TRACKS = tuple(Track(CONTACT, arm) for arm in ARMS)
PHASE_TRACK = Track(PHASE)
STEP_TRACK = Track(STEP)
GESTURE_TRACKS = tuple(Track(GESTURE, arm) for arm in ARMS)
TRACKS = CONTACT_TRACKS + (PHASE_TRACK, STEP_TRACK) + GESTURE_TRACKS
TRACKS_BY_NAME = {t.name: t for t in TRACKS}


# Parsing is clip/annotations.py's (shared with the reader and the validator); these turn its
# typed values into one value per track.
def _contact_values(record: Any) -> Tuple[int, ...]:
    states = annotations.parse_contact(record)
    return tuple(states[arm] for arm in ARMS)


def _single_label(kind: AnnotationKind) -> Callable[[Any], Tuple[Optional[str]]]:
    def parse(record: Any) -> Tuple[Optional[str]]:
        return (annotations.parse_label(kind, record),)
    return parse


def _gesture_values(record: Any) -> Tuple[Optional[str], ...]:
    labels = annotations.parse_gesture(record)
    return tuple(labels[arm] for arm in ARMS)


@dataclasses.dataclass(frozen=True)
class LabelFile:
    """An annotation folder: ``<folder>/<i>.json`` holds the values of ``tracks`` at frame i."""

    kind: str                                   # key used in messages and backups
    folder: str                                 # relative to the clip
    tracks: Tuple[Track, ...]
    empty: Tuple[Any, ...]                      # values of a frame without labels
    build: Callable[[Sequence[Any]], dict]      # track values -> JSON record
    parse: Callable[[Any], Tuple[Any, ...]]     # JSON record -> track values (raises ClipFormatError)
    optional: bool = False                      # a missing file means empty labels, not a problem


LABEL_FILES = (
    LabelFile(AnnotationKind.CONTACT.value, AnnotationKind.CONTACT.folder, CONTACT_TRACKS, (0, 0),
              lambda v: schema.contact_record(dict(zip(ARMS, v))), _contact_values),
    LabelFile(AnnotationKind.PHASE.value, AnnotationKind.PHASE.folder, (PHASE_TRACK,), (None,),
              lambda v: schema.phase_record(v[0]), _single_label(AnnotationKind.PHASE)),
    LabelFile(AnnotationKind.STEP.value, AnnotationKind.STEP.folder, (STEP_TRACK,), (None,),
              lambda v: schema.step_record(v[0]), _single_label(AnnotationKind.STEP)),
    LabelFile(AnnotationKind.GESTURE.value, AnnotationKind.GESTURE.folder, GESTURE_TRACKS, (None, None),
              lambda v: schema.gesture_record(dict(zip(ARMS, v))), _gesture_values,
              optional=AnnotationKind.GESTURE.optional),
)
LABEL_FILES_BY_KIND = {f.kind: f for f in LABEL_FILES}
CONTACT_FILE = LABEL_FILES_BY_KIND["contact_detection"]
#: Where the contact sensor's own labels are kept the first time they are corrected
#: (read by contact_accuracy.py: keep the name).
CONTACT_SENSOR_BACKUP_FOLDER = "annotation/contact_detection_sensor"
#: Where an unreadable annotation file is copied before it is replaced by labels started empty.
UNREADABLE_BACKUP_FOLDER = "annotation/unreadable"
META_KIND = "meta_data"


def file_of_track(track: Track) -> LabelFile:
    return next(f for f in LABEL_FILES if track in f.tracks)


Run = Tuple[int, int, Any]


def runs(values: Sequence[Any]) -> List[Run]:
    """Maximal stretches of equal values as (first_frame, last_frame, value), both ends inclusive."""
    out: List[Run] = []
    start = 0
    for index in range(1, len(values) + 1):
        if index == len(values) or values[index] != values[start]:
            out.append((start, index - 1, values[start]))
            start = index
    return out
