"""Label tracks (one value per frame) and the per-frame annotation files they live in.

One table, ``LABEL_FILES``, names every annotation folder with its tracks and record builder; the
loader, the saver, the backups and the timeline rows all derive from it.
"""
from __future__ import annotations

import dataclasses
from typing import Any, Callable, List, Optional, Sequence, Tuple

from surgsync.clip import schema
from surgsync.clip.errors import ClipFormatError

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


def _contact_values(record: Any) -> Tuple[int, ...]:
    if not isinstance(record, dict):
        raise ClipFormatError("must be an object {\"PSM1\": 0|1, \"PSM2\": 0|1}")
    values = []
    for arm in ARMS:
        value = record.get(arm)
        if value is None:
            raise ClipFormatError(f"{arm} is {'missing' if arm not in record else 'null'} (must be 0 or 1)")
        if value not in (0, 1):
            raise ClipFormatError(f"{arm} is {value!r} (must be 0 or 1)")
        values.append(int(value))
    return tuple(values)


def _single_label(key: str, build: Callable[[Optional[str]], dict]) -> Callable[[Any], Tuple[Optional[str]]]:
    def parse(record: Any) -> Tuple[Optional[str]]:
        if not isinstance(record, dict) or key not in record:
            raise ClipFormatError(f"must be an object {{\"{key}\": <id> or null}}")
        return (build(record[key])[key],)   # the builder rejects "None" and non-strings
    return parse


def _gesture_values(record: Any) -> Tuple[Optional[str], ...]:
    if not isinstance(record, dict) or not isinstance(record.get(GESTURE), dict):
        raise ClipFormatError("must be an object {\"gesture\": {\"PSM1\": <id> or null, \"PSM2\": ...}}")
    labels = schema.gesture_record(record[GESTURE])[GESTURE]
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
    LabelFile("contact_detection", "annotation/contact_detection", CONTACT_TRACKS, (0, 0),
              lambda v: schema.contact_record(dict(zip(ARMS, v))), _contact_values),
    LabelFile("phase", "annotation/phase", (PHASE_TRACK,), (None,),
              lambda v: schema.phase_record(v[0]), _single_label(PHASE, schema.phase_record)),
    LabelFile("step", "annotation/step", (STEP_TRACK,), (None,),
              lambda v: schema.step_record(v[0]), _single_label(STEP, schema.step_record)),
    LabelFile("gesture", schema.GESTURE_FOLDER, GESTURE_TRACKS, (None, None),
              lambda v: schema.gesture_record(dict(zip(ARMS, v))), _gesture_values, optional=True),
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
