"""Repair a clip cut short by a crash (SIGKILL, power loss): the recorder's own finalization, re-run.

``rosrun surgsync repair_clip.py <clip>...`` (logic here, no ROS). A frame is complete when each of
its per-frame files (schema.frame_folders of the clip's variant, the ones the clip has) is there,
non-empty and readable: a PNG ending in IEND, JSON that parses, a time_syn with its left stamp.
Incomplete frames are removed; the complete ones are renumbered 0..n-1 in left-stamp order, every
annotation folder along; meta_data.json and hand_eye_calibration/ are made where missing, as the
writer does; recording_report.json (the recorder's, or a new one) gets ``cut_short: true`` and a
``repair`` section; the in-progress marker goes last. camera_calibration/ is kept as it is (without
left.yaml and right.yaml the clip cannot be repaired), and a complete frame is never deleted.

Crash safety: the plan goes to ``.repair_journal.json`` (fsynced) before any change, and a re-run
finishes a journal it finds. Files are renamed in two passes through hidden staging names
(``.repair-<new>.<ext>``, which readers and the validator skip), each pass recorded in the journal, so
a renumbering that is not monotonic never overwrites a frame.
"""
from __future__ import annotations

import argparse
import json
import os
import pathlib
import re
import sys
import time
from typing import Any, Dict, List, NamedTuple, Optional, Tuple

from .. import __version__
from . import schema
from .errors import ClipError, ClipFormatError
from .io import atomic_write_text, read_json
from .validate import errors as error_issues, png_header, validate_clip

#: The online recorder's report name (sync_report reads it too): updated if there, else written new.
REPORT_FILE = "recording_report.json"
JOURNAL_FILE = ".repair_journal.json"
STAGING_PREFIX = ".repair-"
TOOL = f"surgsync {__version__} repair_clip"
#: A clip with a folder changed this recently may still be being recorded: it is left alone.
IDLE_S = 10.0
#: Removed frames and renumbered runs printed before the rest are only counted.
LISTED = 20
_INDEX_NAME = re.compile(r"^(0|[1-9][0-9]*)\.(json|png)$")


class RepairError(ClipError):
    """The clip cannot be repaired as it is; nothing was changed."""


class NotAClipError(RepairError):
    """The path is not a clip folder <data_root>/<online*|offline*>/<index>/."""


class CalibrationMissingError(RepairError):
    """camera_calibration/left.yaml or right.yaml is missing; a repair cannot make them."""


class Removal(NamedTuple):
    what: Any       # a frame index (before the repair), or a file relative to the clip
    reason: str


class RepairPlan(NamedTuple):
    """What a repair does, stored as it is in the journal. ``phase``: new, planned, staged, renamed."""

    clip: pathlib.Path
    folders: Tuple[str, ...]                  # per-frame folders, annotation ones included
    removed: Tuple[Removal, ...]              # incomplete frames
    removed_files: Tuple[Removal, ...]        # partial writes, unreadable optional gesture files
    renumbered: Tuple[Tuple[int, int], ...]   # (index before, index after) where they differ
    frames_before: int
    frames_after: int
    marker: Optional[str]                     # the in-progress marker's text; None: absent
    write_meta: bool
    make_hand_eye: bool
    report: Optional[Dict[str, Any]]          # written to REPORT_FILE; None: the one there is kept
    phase: str = "new"

    @property
    def changes_frames(self) -> bool:
        return bool(self.removed or self.removed_files or self.renumbered or self.write_meta)

    @property
    def nothing_to_do(self) -> bool:
        return self.phase == "new" and not (self.changes_frames or self.make_hand_eye or self.marker is not None)


def _problem(path: pathlib.Path, relative: str) -> Tuple[Optional[str], Any]:
    """(why the file is not whole, or None; its parsed JSON)."""
    try:
        if path.stat().st_size == 0:
            return f"{relative} is empty", None
        if path.suffix == ".png":
            png_header(path)  # signature, IHDR and the IEND chunk at the end
            return None, None
        value = read_json(path)
        if relative.startswith("time_syn/"):
            schema.parse_time_syn(value)
        return None, value
    except FileNotFoundError:
        return f"{relative} is missing", None
    except ClipFormatError as err:
        return str(err).replace(str(path), relative), None
    except ValueError as err:
        return f"{relative} is not valid JSON ({err})", None
    except OSError as err:
        return f"cannot read {relative}: {err.strerror}", None


def _runs(pairs) -> List[Dict[str, int]]:
    """(before, after) pairs as runs {"from", "to", "count"} of consecutive indices."""
    runs: List[Dict[str, int]] = []
    for before, after in pairs:
        last = runs[-1] if runs else {"from": -2, "to": -2, "count": 0}
        if before == last["from"] + last["count"] and after == last["to"] + last["count"]:
            last["count"] += 1
        else:
            runs.append({"from": before, "to": after, "count": 1})
    return runs


def _check_clip(clip: pathlib.Path) -> schema.Variant:
    if not clip.is_dir():
        raise NotAClipError(f"{clip} is not a folder")
    try:
        variant = schema.Variant.from_dataset_name(clip.parent.name)
    except ClipFormatError as err:
        raise NotAClipError(f"{clip} is not a clip <data_root>/<dataset>/<index>: {err}") from err
    if not clip.name.isdigit() or not (clip / "time_syn").is_dir():
        raise NotAClipError(f"{clip} is not a clip (it needs a decimal name and a time_syn/ folder)")
    return variant


def _load_journal(clip: pathlib.Path) -> RepairPlan:
    try:
        saved = read_json(clip / JOURNAL_FILE)
        return RepairPlan(clip, tuple(saved["folders"]), tuple(Removal(*r) for r in saved["removed"]),
                          tuple(Removal(*r) for r in saved["removed_files"]),
                          tuple(tuple(p) for p in saved["renumbered"]), saved["frames_before"], saved["frames_after"],
                          saved["marker"], saved["write_meta"], saved["make_hand_eye"], saved["report"], saved["phase"])
    except (ValueError, KeyError, TypeError) as err:
        raise RepairError(f"{clip / JOURNAL_FILE} is unreadable ({err}); it is written atomically, so it was edited: "
                          "restore it to finish the interrupted repair") from err


def _frame_folders(clip: pathlib.Path, variant: schema.Variant) -> Tuple[List[str], List[str]]:
    """(folders whose files make a frame, the same plus every annotation folder renumbered along)."""
    missing = [n for n in ("left.yaml", "right.yaml") if not (clip / schema.CALIBRATION_FOLDER / n).is_file()]
    if missing:
        raise CalibrationMissingError(
            f"{clip} cannot be repaired: {schema.CALIBRATION_FOLDER}/{' and '.join(missing)} missing; copy the "
            "calibration the recording used there and re-run")
    absent = [f"{f}/" for f in schema.FRAME_FOLDERS if not (clip / f).is_dir()]
    if absent:
        raise RepairError(f"{clip} cannot be repaired: {', '.join(absent)} missing (the format requires it)")
    other = schema.Variant.OFFLINE if variant is schema.Variant.ONLINE else schema.Variant.ONLINE
    if (clip / schema.image_folder("side", other)).is_dir():
        raise RepairError(f"{clip} cannot be repaired: {schema.image_folder('side', other)}/ is the other variant's "
                          "side folder; fix the dataset name or the folder, then re-run")
    required = [f for f in schema.frame_folders(variant) if (clip / f).is_dir()]
    return required, required + sorted(d.relative_to(clip).as_posix() for d in (clip / "annotation").rglob("*")
                                       if d.is_dir() and d.relative_to(clip).as_posix() not in required)


def _scan(clip: pathlib.Path, required: List[str], folders: List[str]):
    """(frame indices found, incomplete frames, (left_ns, index) of complete ones, files to remove)."""
    files: Dict[str, set] = {}
    removed_files = []
    for folder in folders:
        files[folder] = set()
        for entry in sorted((clip / folder).iterdir()):
            if entry.name.startswith(STAGING_PREFIX):
                raise RepairError(f"{entry} is a frame an interrupted repair was moving, but {JOURNAL_FILE} is "
                                  "gone: the renumbering cannot be finished safely; restore the journal")
            if entry.name.startswith(".") and entry.name.endswith(".tmp"):
                removed_files.append(Removal(f"{folder}/{entry.name}", "partial file of an interrupted write"))
            elif _INDEX_NAME.match(entry.name) and entry.name.endswith(schema.frame_file_suffix(folder)):
                files[folder].add(int(entry.name.split(".")[0]))
    candidates = sorted(set().union(*files.values()))
    removed, complete = [], []
    for index in candidates:
        problems, left_ns = [], None
        for folder in required:
            relative = f"{folder}/{index}{schema.frame_file_suffix(folder)}"
            problem, value = _problem(clip / relative, relative)
            problems += [problem] if problem else []
            if folder == "time_syn" and not problem:
                left_ns = schema.parse_time_syn(value)["images"]["left"]
        if problems:
            more = f" (+{len(problems) - 3} more)" if len(problems) > 3 else ""
            removed.append(Removal(index, "; ".join(problems[:3]) + more))
            continue
        complete.append((left_ns, index))
        relative = f"{schema.GESTURE_FOLDER}/{index}.json"
        problem = _problem(clip / relative, relative)[0] if index in files.get(schema.GESTURE_FOLDER, ()) else None
        if problem:
            removed_files.append(Removal(relative, f"{problem} (the frame is kept, without gesture labels)"))
    return candidates, removed, complete, removed_files


def plan_repair(path, idle_s: Optional[float] = None) -> RepairPlan:
    """What a repair of the clip at ``path`` does (the journal's plan, if a repair was interrupted).

    Raises NotAClipError, CalibrationMissingError or RepairError (nothing to keep, a clip written to
    less than ``idle_s`` (default IDLE_S) seconds ago: the recorder may still be running)."""
    clip = pathlib.Path(path)
    variant = _check_clip(clip)
    if (clip / JOURNAL_FILE).exists():
        return _load_journal(clip)
    required, folders = _frame_folders(clip, variant)
    candidates, removed, complete, removed_files = _scan(clip, required, folders)
    marker_path = clip / schema.IN_PROGRESS_MARKER
    marker = marker_path.read_text(errors="replace").strip() if marker_path.exists() else None
    if not complete and (candidates or marker is not None):
        raise RepairError(f"{clip} cannot be repaired: it holds no complete frame ({len(candidates)} incomplete), "
                          "there is nothing to keep (delete the clip)")
    kept = [index for _, index in sorted(complete)]
    renumbered = tuple((before, after) for after, before in enumerate(kept) if before != after)
    meta_problem = _problem(clip / schema.META_FILE, schema.META_FILE)[0]
    plan = RepairPlan(clip, tuple(folders), tuple(removed), tuple(removed_files), renumbered, len(candidates),
                      len(kept), marker, meta_problem is not None, not (clip / schema.HAND_EYE_FOLDER).is_dir(), None)
    wait_s = IDLE_S if idle_s is None else idle_s
    if not plan.nothing_to_do and time.time() - max((clip / f).stat().st_mtime for f in folders) < wait_s:
        raise RepairError(f"{clip} was written to less than {wait_s:g} s ago: is the recorder still running? "
                          "Stop it (or wait) and re-run")
    return plan._replace(report=_report(plan, meta_problem))


def _report(plan: RepairPlan, meta_problem: Optional[str]) -> Optional[Dict[str, Any]]:
    try:
        existing = read_json(plan.clip / REPORT_FILE)
    except (ValueError, OSError):
        existing = None
    existing = existing if isinstance(existing, dict) else None
    if plan.nothing_to_do or (existing and "repair" in existing and not plan.changes_frames):
        return None  # nothing to record, or a repair stopped after writing its report: keep that
    report = dict(existing) if existing else {
        "clip": str(plan.clip), "stop_reason": "the recorder did not finalize the clip (crash, SIGKILL or power "
        "loss); see repair"}
    section = {
        "tool": TOOL, "repaired_unix_ns": time.time_ns(), "in_progress_marker": plan.marker,
        "frames_before": plan.frames_before, "frames_after": plan.frames_after,
        "removed": [{"index": r.what, "reason": r.reason} for r in plan.removed],
        "removed_files": [{"file": r.what, "reason": r.reason} for r in plan.removed_files],
        "renumbered": _runs(plan.renumbered),
        "meta_data_written": f"{meta_problem}: written with null fields" if plan.write_meta else None,
    }
    if existing and "repair" in existing:
        section["previous"] = existing["repair"]
    report.update(cut_short=True, frames=plan.frames_after, repair=section)
    return report


# --- applying a plan: every change goes through these three, so a test can interrupt any of them ---

def _rename(source: pathlib.Path, target: pathlib.Path) -> None:
    os.rename(source, target)


def _unlink(path: pathlib.Path) -> None:
    path.unlink(missing_ok=True)


def _write(path: pathlib.Path, text: str) -> None:
    atomic_write_text(path, text, fsync=True)


def _fsync_dir(directory: pathlib.Path) -> None:
    handle = os.open(directory, os.O_RDONLY)
    try:
        os.fsync(handle)
    finally:
        os.close(handle)


def _save_phase(plan: RepairPlan, phase: str) -> None:
    journal = {k: v for k, v in plan._asdict().items() if k != "clip"}
    _write(plan.clip / JOURNAL_FILE, json.dumps(dict(journal, phase=phase), allow_nan=False))
    _fsync_dir(plan.clip)


def _move_all(plan: RepairPlan, to_staging: bool) -> None:
    for folder in plan.folders:
        directory, suffix = plan.clip / folder, schema.frame_file_suffix(folder)
        for before, after in plan.renumbered:
            staged = directory / f"{STAGING_PREFIX}{after}{suffix}"
            source, target = ((directory / f"{before}{suffix}", staged) if to_staging
                              else (staged, directory / f"{after}{suffix}"))
            if not source.exists():
                continue  # moved before an interruption, or a partial folder without this frame
            if target.exists():
                raise RepairError(f"{target} exists already: the clip changed after {JOURNAL_FILE} was written")
            _rename(source, target)
        _fsync_dir(directory)


def apply_repair(plan: RepairPlan) -> None:
    """Carry out ``plan`` (from plan_repair); re-running an interrupted one finishes it."""
    clip, phase = plan.clip, plan.phase
    if phase == "new":
        phase = "planned"
        _save_phase(plan, phase)
    if phase == "planned":  # no frame has its new name yet: an old name is still the frame it was
        for folder in plan.folders:
            for removal in plan.removed:
                _unlink(clip / folder / f"{removal.what}{schema.frame_file_suffix(folder)}")
        for removal in plan.removed_files:
            _unlink(clip / removal.what)
        _move_all(plan, to_staging=True)
        phase = "staged"
        _save_phase(plan, phase)
    if phase == "staged":
        _move_all(plan, to_staging=False)
        _save_phase(plan, "renamed")
    if plan.write_meta:
        _write(clip / schema.META_FILE, json.dumps(schema.meta_data_record()))
    if plan.make_hand_eye:
        (clip / schema.HAND_EYE_FOLDER).mkdir(exist_ok=True)
    if plan.report is not None:
        _write(clip / REPORT_FILE, json.dumps(plan.report, indent=2, allow_nan=False) + "\n")
    _unlink(clip / JOURNAL_FILE)
    _fsync_dir(clip)
    _unlink(clip / schema.IN_PROGRESS_MARKER)
    _fsync_dir(clip)


def describe(plan: RepairPlan) -> List[str]:
    """The plan, one change a line, each starting with its verb."""
    lines = [f"finish the interrupted repair in {JOURNAL_FILE} (at phase {plan.phase})"] if plan.phase != "new" else []
    lines += [f"remove frame {r.what}: {r.reason}" for r in plan.removed[:LISTED]]
    lines += [f"remove {len(plan.removed) - LISTED} more incomplete frames"] if len(plan.removed) > LISTED else []
    lines += [f"remove {r.what}: {r.reason}" for r in plan.removed_files]
    runs = _runs(plan.renumbered)
    lines += [f"renumber frame {r['from']} -> {r['to']}" if r["count"] == 1 else
              f"renumber frames {r['from']}..{r['from'] + r['count'] - 1} -> {r['to']}..{r['to'] + r['count'] - 1}"
              for r in runs[:LISTED]]
    lines += [f"renumber {len(runs) - LISTED} more runs of frames"] if len(runs) > LISTED else []
    lines += [f"write {schema.META_FILE} with null fields (fill it in with the annotation GUI)"] \
        if plan.write_meta else []
    lines += [f"create the empty {schema.HAND_EYE_FOLDER}/ folder"] if plan.make_hand_eye else []
    lines.append(f"write {REPORT_FILE} (cut_short: true, a repair section)" if plan.report is not None
                 else f"keep {REPORT_FILE} (it records the repair already)")
    lines += [f"remove {schema.IN_PROGRESS_MARKER}"] if plan.marker is not None else []
    return lines


_PAST = {"finish": "finished", "remove": "removed", "renumber": "renumbered", "write": "wrote",
         "create": "created", "keep": "kept"}


def _repair_one(clip: pathlib.Path, dry_run: bool) -> int:
    try:
        plan = plan_repair(clip)
        if plan.nothing_to_do:
            print(f"{clip}: nothing to do ({plan.frames_after} complete frames, finalized)")
        elif dry_run:
            print("\n".join(f"{clip}: would {line}" for line in describe(plan)) + f"\n{clip}: dry run, nothing changed")
            return 0
        else:
            apply_repair(plan)
            for verb, rest in (line.split(" ", 1) for line in describe(plan)):
                print(f"{clip}: {_PAST[verb]} {rest}")
            print(f"{clip}: repaired: {plan.frames_after} of {plan.frames_before} frames kept, "
                  f"{len(plan.removed)} incomplete removed, {len(plan.renumbered)} renumbered")
    except RepairError as err:
        print(f"repair_clip: error: {err}", file=sys.stderr)
        return 2 if isinstance(err, (NotAClipError, CalibrationMissingError)) else 1
    except OSError as err:
        print(f"repair_clip: error: {clip}: repair stopped: {err}; fix that and re-run to finish it", file=sys.stderr)
        return 1
    remaining = error_issues(validate_clip(clip))
    for issue in remaining:
        print(f"{clip}: {issue}")
    if remaining:
        print(f"repair_clip: error: {clip} still does not validate: {len(remaining)} errors a repair does not fix",
              file=sys.stderr)
    return 1 if remaining else 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        prog="repair_clip.py", description="Finalize clips cut short by a crash: remove incomplete frames, renumber "
        "the rest, mark the report cut_short, remove the in-progress marker.",
        epilog="Exit status: 0 repaired or nothing to do, 1 a clip could not be repaired, 2 usage (not a clip, "
               "or its calibration missing).")
    parser.add_argument("clips", nargs="+", help="clip folders <data_root>/<dataset>/<index>")
    parser.add_argument("--dry-run", action="store_true", help="print the plan, change nothing")
    args = parser.parse_args(argv)
    return max([_repair_one(pathlib.Path(clip), args.dry_run) for clip in args.clips])


if __name__ == "__main__":
    sys.exit(main())
