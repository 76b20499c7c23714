"""The labels of one clip in memory, every edit undoable.

An edit is a list of changes (a track's values over a frame span, or the metadata before/after);
undo applies the old values back in reverse order. Nothing here reads or writes files (see
``store``), and nothing imports Qt: listeners are plain callables.
"""
from __future__ import annotations

import copy
import dataclasses
from typing import Any, Callable, Dict, List, Mapping, Optional, Sequence, Set, Tuple

from surgsync.clip import schema

from .labels import (ARMS, CONTACT, CONTACT_TRACKS, GESTURE_TRACKS, META_KIND, PHASE,
                     PHASE_TRACK, STEP, STEP_TRACK, TRACKS_BY_NAME, Track, file_of_track)
from .vocabulary import Vocabulary

#: Editable metadata fields -> the released vocabulary of their values (None: free text).
META_FIELDS = {
    "user_id": None,
    "operator_skill_level": schema.SKILL_LEVELS,
    "case_type": schema.CASE_TYPES,
    **{f"tool.{arm}": schema.TOOLS for arm in ARMS},
}
META_RANGE_KEYS = ("failure", "recovery")


class LabelError(ValueError):
    """An edit that the vocabulary or the clip does not allow; the message says why."""


@dataclasses.dataclass(frozen=True)
class TrackChange:
    track: Track
    start: int
    old: Tuple[Any, ...]
    new: Tuple[Any, ...]


@dataclasses.dataclass(frozen=True)
class MetaChange:
    old: Mapping[str, Any]
    new: Mapping[str, Any]


@dataclasses.dataclass(frozen=True)
class Edit:
    description: str
    changes: Tuple[Any, ...]


Listener = Callable[[Set[str]], None]   # receives the names of the tracks changed (and "meta_data")


def meta_get(meta: Mapping[str, Any], field: str) -> Any:
    if field.startswith("tool."):
        return (meta.get("tool") or {}).get(field.split(".", 1)[1])
    return meta.get(field)


class AnnotationDocument:
    """Per-frame label tracks plus the clip's metadata, with an undo and a redo stack."""

    def __init__(self, frame_count: int, vocabulary: Vocabulary,
                 values: Optional[Mapping[str, Sequence[Any]]] = None,
                 meta: Optional[Mapping[str, Any]] = None, editable: Optional[Mapping[str, bool]] = None):
        self.frame_count = int(frame_count)
        self.vocabulary = vocabulary
        self._values: Dict[str, List[Any]] = {}
        for name, track in TRACKS_BY_NAME.items():
            empty = file_of_track(track).empty[file_of_track(track).tracks.index(track)]
            given = list((values or {}).get(name, [empty] * self.frame_count))
            if len(given) != self.frame_count:
                raise ValueError(f"track {name} has {len(given)} values for {self.frame_count} frames")
            self._values[name] = given
        self.meta: Dict[str, Any] = copy.deepcopy(dict(meta)) if meta else schema.meta_data_record()
        #: kind (LabelFile.kind or META_KIND) -> whether it may be edited (False: it could not be read)
        self.editable: Dict[str, bool] = dict(editable or {})
        self._undo: List[Edit] = []
        self._redo: List[Edit] = []
        self._listeners: List[Listener] = []

    # --- reading -------------------------------------------------------------------------------
    def values(self, track: Track) -> List[Any]:
        """The track's per-frame values (a view: do not modify)."""
        return self._values[track.name]

    def value(self, track: Track, frame: int) -> Any:
        return self._values[track.name][frame]

    def is_editable(self, kind: str) -> bool:
        return self.editable.get(kind, True)

    @property
    def can_undo(self) -> bool:
        return bool(self._undo)

    @property
    def can_redo(self) -> bool:
        return bool(self._redo)

    def undo_text(self) -> Optional[str]:
        return self._undo[-1].description if self._undo else None

    def redo_text(self) -> Optional[str]:
        return self._redo[-1].description if self._redo else None

    def subscribe(self, listener: Listener) -> None:
        self._listeners.append(listener)

    # --- what may be labelled --------------------------------------------------------------------
    def _span(self, start: int, end: int) -> Tuple[int, int]:
        start, end = sorted((int(start), int(end)))
        if start < 0 or end >= self.frame_count:
            raise LabelError(f"frames {start}..{end} lie outside the clip (0..{self.frame_count - 1})")
        return start, end

    def phases_in(self, start: int, end: int) -> List[Optional[str]]:
        """Distinct phase labels over the span, in order of appearance."""
        start, end = self._span(start, end)
        return list(dict.fromkeys(self._values[PHASE_TRACK.name][start:end + 1]))

    def valid_ids(self, kind: str, start: int, end: int) -> Dict[str, str]:
        """Ids that may be given to frames start..end: any phase; a step or gesture valid in every
        phase labelled over the span (none where a frame has no phase yet)."""
        if kind == PHASE:
            return {pid: p.description for pid, p in self.vocabulary.phases.items()}
        phases = self.phases_in(start, end)
        if None in phases:
            return {}
        tables = [(self.vocabulary.steps_for if kind == STEP else self.vocabulary.gestures_for)(p)
                  for p in phases]
        return {i: text for i, text in tables[0].items() if all(i in t for t in tables[1:])}

    def _check_editable(self, kind: str) -> None:
        if not self.is_editable(kind):
            raise LabelError(f"the {kind} labels of this clip could not be read; they are shown "
                             "read-only (reopen and start them empty to relabel)")

    # --- edits ---------------------------------------------------------------------------------
    def _change(self, track: Track, start: int, new_values: Sequence[Any]) -> Optional[TrackChange]:
        old = tuple(self._values[track.name][start:start + len(new_values)])
        new = tuple(new_values)
        return TrackChange(track, start, old, new) if old != new else None

    def _commit(self, description: str, changes: Sequence[Any]) -> bool:
        changes = tuple(c for c in changes if c is not None)
        if not changes:
            return False
        edit = Edit(description, changes)
        self._apply(edit, undo=False)
        self._undo.append(edit)
        self._redo.clear()
        return True

    def set_label(self, track: Track, start: int, end: int, label: Optional[str]) -> bool:
        """Give frames start..end (inclusive) the phase/step/gesture ``label`` (None clears it).

        Setting a phase also clears the steps and gestures of the span that the new phase does not
        allow, in the same edit. Returns False when nothing changed."""
        start, end = self._span(start, end)
        if track.kind == CONTACT:
            if label not in (0, 1):
                raise LabelError(f"contact is 0 or 1, not {label!r}")
        elif label is not None:
            allowed = self.valid_ids(track.kind, start, end)
            if label not in allowed:
                raise LabelError(self._why_not(track.kind, label, start, end))
        self._check_editable(file_of_track(track).kind)
        length = end - start + 1
        changes = [self._change(track, start, [label] * length)]
        if track == PHASE_TRACK:   # steps/gestures the new phase (or no phase) does not allow go
            for dependent, table in ((STEP_TRACK, self.vocabulary.steps_for(label)),) + tuple(
                    (g, self.vocabulary.gestures_for(label)) for g in GESTURE_TRACKS):
                if not self.is_editable(file_of_track(dependent).kind):
                    continue
                old = self._values[dependent.name][start:end + 1]
                changes.append(self._change(dependent, start, [v if v in table else None for v in old]))
        what = f"{track.name} {label if label is not None else 'cleared'}"
        return self._commit(f"{what} on frames {start}..{end}" if end > start else f"{what} on frame {start}",
                            changes)

    def _why_not(self, kind: str, label: str, start: int, end: int) -> str:
        phases = self.phases_in(start, end)
        if None in phases:
            return f"label the phase of frames {start}..{end} before their {kind}"
        return (f"{kind} {label!r} is not valid in phase{'s' if len(phases) > 1 else ''} "
                f"{', '.join(repr(p) for p in phases)} (see the vocabulary {self.vocabulary.source})")

    def toggle_contact(self, arm: str, start: int, end: int) -> bool:
        """Over a span: contact everywhere unless it is already in contact everywhere, then none."""
        start, end = self._span(start, end)
        track = CONTACT_TRACKS[ARMS.index(arm)]
        current = self._values[track.name][start:end + 1]
        return self.set_label(track, start, end, 0 if all(v == 1 for v in current) else 1)

    def set_meta(self, field: str, value: Any) -> bool:
        """Set one metadata field of META_FIELDS; a vocabulary field takes one of its values or None."""
        if field not in META_FIELDS:
            raise LabelError(f"unknown metadata field {field!r}; expected one of {list(META_FIELDS)}")
        allowed = META_FIELDS[field]
        value = None if value in (None, "") else value
        if value is not None and allowed is not None and value not in allowed:
            raise LabelError(f"{field} {value!r} is not in the released vocabulary {list(allowed)}")
        self._check_editable(META_KIND)
        new = copy.deepcopy(self.meta)
        if field.startswith("tool."):
            new.setdefault("tool", {})[field.split(".", 1)[1]] = value
        else:
            new[field] = None if value is None else str(value)
        return self._commit(f"{field} = {value}", [self._meta_change(new)])

    def add_meta_range(self, key: str, start: int, end: int) -> bool:
        """Append a [start, end] frame range to meta_data "failure" or "recovery"."""
        if key not in META_RANGE_KEYS:
            raise LabelError(f"ranges are kept for {META_RANGE_KEYS}, not {key!r}")
        start, end = self._span(start, end)
        self._check_editable(META_KIND)
        new = copy.deepcopy(self.meta)
        new[key] = sorted(list(new.get(key) or []) + [[start, end]])
        return self._commit(f"{key} range {start}..{end} added", [self._meta_change(new)])

    def remove_meta_range(self, key: str, frame: int) -> bool:
        """Remove the failure/recovery ranges that contain ``frame``."""
        self._check_editable(META_KIND)
        new = copy.deepcopy(self.meta)
        kept = [r for r in new.get(key) or [] if not r[0] <= frame <= r[1]]
        if len(kept) == len(new.get(key) or []):
            return False
        new[key] = kept
        return self._commit(f"{key} range at frame {frame} removed", [self._meta_change(new)])

    def _meta_change(self, new: Mapping[str, Any]) -> Optional[MetaChange]:
        return MetaChange(copy.deepcopy(self.meta), new) if new != self.meta else None

    def undo(self) -> Optional[str]:
        """Undo the last edit; returns its description (None when there is nothing to undo)."""
        if not self._undo:
            return None
        edit = self._undo.pop()
        self._apply(edit, undo=True)
        self._redo.append(edit)
        return edit.description

    def redo(self) -> Optional[str]:
        if not self._redo:
            return None
        edit = self._redo.pop()
        self._apply(edit, undo=False)
        self._undo.append(edit)
        return edit.description

    def _apply(self, edit: Edit, undo: bool) -> None:
        changed: Set[str] = set()
        for change in (reversed(edit.changes) if undo else edit.changes):
            if isinstance(change, MetaChange):
                self.meta = copy.deepcopy(dict(change.old if undo else change.new))
                changed.add(META_KIND)
            else:
                values = change.old if undo else change.new
                self._values[change.track.name][change.start:change.start + len(values)] = list(values)
                changed.add(change.track.name)
        for listener in self._listeners:
            listener(changed)

    def replace_track_values(self, track: Track, frames: Sequence[int], value: Any) -> None:
        """Set frames without recording an edit (used when labels that could not be read start empty)."""
        for frame in frames:
            self._values[track.name][frame] = value
