"""Load a clip's annotations into an AnnotationDocument and save them back, file by file, atomically.

Rules (issue 9): a kind whose files are missing or malformed is reported and shown read-only; it is
never written unless the user chose to start those labels empty, and then each unreadable file is
first copied to ``annotation/unreadable/<kind>/``. The first save that changes contact labels keeps
the sensor's labels, as loaded, in ``annotation/contact_detection_sensor/``. Only frames whose
labels differ from the files on disk are rewritten, so an autosave of a 10,000-frame clip is cheap.
"""
from __future__ import annotations

import dataclasses
import os
import pathlib
import shutil
from typing import Any, Callable, Dict, List, Optional, Tuple

from surgsync.clip import RawClip, schema
from surgsync.clip.errors import ClipError, ClipFormatError
from surgsync.clip.io import atomic_write_bytes, atomic_write_json, read_json

from .document import AnnotationDocument
from .labels import (TRACKS, CONTACT_FILE, CONTACT_SENSOR_BACKUP_FOLDER, LABEL_FILES, LABEL_FILES_BY_KIND, META_KIND,
                     UNREADABLE_BACKUP_FOLDER, LabelFile)
from .vocabulary import Vocabulary

#: Problem messages listed per kind before the rest are only counted.
LISTED_PROBLEMS = 3


@dataclasses.dataclass(frozen=True)
class LoadProblem:
    """Files of one kind that could not be read: ``missing`` and ``malformed`` frame indices."""

    kind: str
    folder: str
    missing: Tuple[int, ...]
    malformed: Tuple[int, ...]
    details: Tuple[str, ...] = ()   # the first few per-file messages, "<i>.json: <reason>"
    note: str = ""                  # instead of details: what is wrong with the whole kind

    def __str__(self) -> str:
        counts = " and ".join(f"{len(frames)} {what}" for frames, what in
                              ((self.missing, "missing"), (self.malformed, "malformed")) if frames)
        if self.note:
            listed = self.note
        else:
            more = len(self.missing) + len(self.malformed) - len(self.details)
            listed = "; ".join(self.details) + (f"; and {more} more" if more > 0 else "")
        return f"{self.folder}: {counts} ({listed})" if counts else f"{self.folder}: {listed}"

    @property
    def frames(self) -> Tuple[int, ...]:
        return tuple(sorted(self.missing + self.malformed))


def _read_label_file(clip: RawClip, label_file: LabelFile, frame_count: int):
    """(values per track, LoadProblem or None) for every frame of one annotation folder."""
    columns = [list(label_file.empty[i:i + 1]) * frame_count for i in range(len(label_file.tracks))]
    missing, malformed, details = [], [], []
    folder = clip.path / label_file.folder
    if not folder.is_dir():
        if label_file.optional:
            return columns, None
        return columns, LoadProblem(label_file.kind, label_file.folder, tuple(range(frame_count)), (),
                                    note=f"the folder {label_file.folder}/ does not exist")
    for frame in range(frame_count):
        path = folder / f"{frame}.json"
        if not path.exists():
            if not label_file.optional:
                missing.append(frame)
                if len(details) < LISTED_PROBLEMS:
                    details.append(f"{frame}.json is missing")
            continue
        try:
            values = label_file.parse(read_json(path))
        except (OSError, ValueError, ClipError) as err:   # bad JSON, or a record the format forbids
            malformed.append(frame)
            if len(details) < LISTED_PROBLEMS:
                details.append(f"{frame}.json: {err}")
            continue
        for column, value in zip(columns, values):
            column[frame] = value
    problem = None
    if missing or malformed:
        problem = LoadProblem(label_file.kind, label_file.folder, tuple(missing), tuple(malformed), tuple(details))
    return columns, problem


def parse_meta(meta: Any) -> Dict[str, Any]:
    """meta_data.json as read -> the record the format requires (raises ClipFormatError)."""
    if not isinstance(meta, dict):
        raise ClipFormatError("must be a JSON object")
    known = ("user_id", "operator_skill_level", "case_type", "tool", "failure", "recovery")
    tools = meta.get("tool") or {}
    if not isinstance(tools, dict):
        raise ClipFormatError("tool must be an object {\"PSM1\": ..., \"PSM2\": ...}")
    try:
        return schema.meta_data_record(
            user_id=meta.get("user_id"), skill_level=meta.get("operator_skill_level"),
            case_type=meta.get("case_type"), tools=tools, failure=meta.get("failure") or [],
            recovery=meta.get("recovery") or [], **{k: v for k, v in meta.items() if k not in known})
    except (TypeError, ValueError, ClipFormatError) as err:
        raise ClipFormatError(str(err)) from err


class AnnotationStore:
    """The annotations of one clip: the document being edited and what is on disk."""

    def __init__(self, clip: RawClip, document: AnnotationDocument, problems: List[LoadProblem]):
        self.clip = clip
        self.document = document
        self.problems = problems
        # What each kind's files hold now (per track name), to rewrite only changed frames.
        self._on_disk: Dict[str, List[Any]] = {t.name: list(document.values(t)) for t in TRACKS}
        self._meta_on_disk = dict(document.meta)
        self._sensor_contact = {t.name: list(document.values(t)) for t in CONTACT_FILE.tracks}
        # kind -> frames whose files could not be read and will be replaced once started empty.
        self._unreadable: Dict[str, Tuple[int, ...]] = {}

    @classmethod
    def load(cls, clip_dir, vocabulary: Vocabulary) -> "AnnotationStore":
        clip = RawClip(clip_dir)
        frame_count = len(clip)
        if frame_count == 0:
            raise ClipError(f"{clip.path} has no frames (time_syn/ and image/left/ are empty or missing)")
        values, problems, editable = {}, [], {}
        for label_file in LABEL_FILES:
            columns, problem = _read_label_file(clip, label_file, frame_count)
            for track, column in zip(label_file.tracks, columns):
                values[track.name] = column
            if problem:
                problems.append(problem)
                editable[label_file.kind] = False
        meta = schema.meta_data_record()
        meta_path = clip.path / schema.META_FILE
        try:
            meta = parse_meta(read_json(meta_path))
        except FileNotFoundError:
            problems.append(LoadProblem(META_KIND, schema.META_FILE, (), (), note="the file is missing"))
            editable[META_KIND] = False
        except (OSError, ValueError, ClipError) as err:
            problems.append(LoadProblem(META_KIND, schema.META_FILE, (), (), note=str(err)))
            editable[META_KIND] = False
        document = AnnotationDocument(frame_count, vocabulary, values, meta, editable)
        return cls(clip, document, problems)

    # --- problems --------------------------------------------------------------------------------
    def unreadable_kinds(self) -> List[str]:
        return [p.kind for p in self.problems if not self.document.is_editable(p.kind)]

    def start_empty(self, kind: str) -> None:
        """Let the user label a kind whose files could not be read, from empty labels on those frames.

        Frames that were read keep their labels; the unreadable files are kept aside at the first save."""
        problem = next(p for p in self.problems if p.kind == kind)
        if kind == META_KIND:
            self.document.meta = schema.meta_data_record()
            self._meta_on_disk = None
        else:
            label_file = LABEL_FILES_BY_KIND[kind]
            for track, empty in zip(label_file.tracks, label_file.empty):
                self.document.replace_track_values(track, problem.frames, empty)
            self._unreadable[kind] = problem.malformed
            for track in label_file.tracks:  # what is on disk at those frames is unknown
                for frame in problem.frames:
                    self._on_disk[track.name][frame] = _UNKNOWN
        self.document.editable[kind] = True

    # --- saving ----------------------------------------------------------------------------------
    def _differs(self, label_file: LabelFile) -> bool:
        # List comparison runs in C: cheap enough to call after every edit on a 10,000-frame clip.
        return any(self.document.values(t) != self._on_disk[t.name] for t in label_file.tracks)

    def changed_frames(self, label_file: LabelFile) -> List[int]:
        if not self._differs(label_file):
            return []
        current = [self.document.values(t) for t in label_file.tracks]
        disk = [self._on_disk[t.name] for t in label_file.tracks]
        return [i for i in range(self.document.frame_count) if any(c[i] != d[i] for c, d in zip(current, disk))]

    @property
    def has_unsaved_changes(self) -> bool:
        return (any(self.document.is_editable(f.kind) and self._differs(f) for f in LABEL_FILES)
                or (self.document.is_editable(META_KIND) and self.document.meta != self._meta_on_disk))

    def save(self) -> Dict[str, int]:
        """Write every changed file now; returns the number of files written per kind."""
        plan = self.prepare_save()
        plan.write()
        self.commit(plan)
        return plan.written

    def prepare_save(self) -> "SavePlan":
        """What a save must write, taken from the labels as they are now.

        ``SavePlan.write`` touches no shared state, so it may run in another thread while the user
        goes on labelling; ``commit`` (back in the labelling thread) then records what reached disk."""
        plan = SavePlan()
        for label_file in LABEL_FILES:
            if not self.document.is_editable(label_file.kind):
                continue   # never overwrite labels that could not be read
            frames = self.changed_frames(label_file)
            if not frames:
                continue
            if label_file is CONTACT_FILE and not (self.clip.path / CONTACT_SENSOR_BACKUP_FOLDER).exists():
                plan.backups.append(self._sensor_contact_backup())
            if self._unreadable.get(label_file.kind):
                plan.backups.append(self._unreadable_backup(label_file, self._unreadable[label_file.kind]))
                plan.unreadable_kept.append(label_file.kind)
            folder = self.clip.path / label_file.folder
            columns = [self.document.values(t) for t in label_file.tracks]
            for frame in frames:
                values = [c[frame] for c in columns]
                plan.files.append((folder / f"{frame}.json", label_file.build(values)))
                for track, value in zip(label_file.tracks, values):
                    plan.disk_values.setdefault(track.name, {})[frame] = value
            plan.written[label_file.kind] = len(frames)
        if self.document.is_editable(META_KIND) and self.document.meta != self._meta_on_disk:
            plan.meta = parse_meta(self.document.meta)   # validated again: never write a bad file
            plan.meta_path = self.clip.path / schema.META_FILE
            plan.written[META_KIND] = 1
        return plan

    def commit(self, plan: "SavePlan") -> None:
        """Record that ``plan`` was written (call after ``plan.write()`` returned)."""
        for name, frames in plan.disk_values.items():
            for frame, value in frames.items():
                self._on_disk[name][frame] = value
        for kind in plan.unreadable_kept:
            self._unreadable.pop(kind, None)
        if plan.meta is not None:
            self._meta_on_disk = dict(plan.meta)

    def _sensor_contact_backup(self) -> Callable[[], None]:
        """First correction: the sensor's labels, as loaded, into contact_detection_sensor/.

        Written into a hidden folder and renamed, so the backup is complete or absent."""
        backup = self.clip.path / CONTACT_SENSOR_BACKUP_FOLDER
        not_read = {f for p in self.problems if p.kind == CONTACT_FILE.kind for f in p.frames}
        columns = [self._sensor_contact[t.name] for t in CONTACT_FILE.tracks]   # never modified
        frame_count = self.document.frame_count

        def write() -> None:
            if backup.exists():
                return
            partial = backup.with_name(f".{backup.name}.tmp")
            shutil.rmtree(partial, ignore_errors=True)
            partial.mkdir(parents=True)
            for frame in range(frame_count):
                if frame not in not_read:   # no sensor label was read there (an unreadable file is kept apart)
                    atomic_write_json(partial / f"{frame}.json", CONTACT_FILE.build([c[frame] for c in columns]))
            os.rename(partial, backup)
        return write

    def _unreadable_backup(self, label_file: LabelFile, frames: Tuple[int, ...]) -> Callable[[], None]:
        """Copy the unreadable files, byte for byte, before labels started empty replace them."""
        source_folder = self.clip.path / label_file.folder
        backup = self.clip.path / UNREADABLE_BACKUP_FOLDER / label_file.kind

        def write() -> None:
            backup.mkdir(parents=True, exist_ok=True)
            for frame in frames:
                source, target = source_folder / f"{frame}.json", backup / f"{frame}.json"
                if source.exists() and not target.exists():
                    atomic_write_bytes(target, source.read_bytes())
        return write


@dataclasses.dataclass
class SavePlan:
    """The files one save writes, in order: backups first, then labels, then meta_data.json."""

    backups: List[Callable[[], None]] = dataclasses.field(default_factory=list)
    files: List[Tuple[pathlib.Path, Any]] = dataclasses.field(default_factory=list)
    meta: Optional[Dict[str, Any]] = None
    meta_path: Optional[pathlib.Path] = None
    written: Dict[str, int] = dataclasses.field(default_factory=dict)
    disk_values: Dict[str, Dict[int, Any]] = dataclasses.field(default_factory=dict)
    unreadable_kept: List[str] = dataclasses.field(default_factory=list)

    @property
    def empty(self) -> bool:
        return not self.written

    def write(self) -> None:
        for backup in self.backups:
            backup()
        for folder in {path.parent for path, _ in self.files}:
            folder.mkdir(parents=True, exist_ok=True)
        for path, document in self.files:
            atomic_write_json(path, document)
        if self.meta is not None:
            atomic_write_json(self.meta_path, self.meta, fsync=True)


class _Unknown:
    """On-disk value of a frame whose file could not be read: differs from every label."""

    def __eq__(self, other) -> bool:
        return False

    def __ne__(self, other) -> bool:
        return True

    __hash__ = None


_UNKNOWN = _Unknown()
