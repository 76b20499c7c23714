"""Contact-sensor accuracy: the sensor's labels against corrected ones, per PSM.

Where the labels come from (raw clip format): the recorder writes the sensor's states to
``annotation/contact_detection/<i>.json``; the annotation GUI corrects that folder in place and,
the first time it does, keeps the sensor's originals in ``annotation/contact_detection_sensor/``
(surgsync.annotate.labels.CONTACT_SENSOR_BACKUP_FOLDER). So one corrected clip holds both; or a
sensor clip and a corrected copy can be compared folder to folder.
Positive class = contact (1).
"""
from __future__ import annotations

import dataclasses
import json
import pathlib
from typing import Dict, List, Mapping, Optional, Sequence

from surgsync.annotate.labels import CONTACT_SENSOR_BACKUP_FOLDER
from surgsync.clip import frame_indices
from surgsync.clip.errors import ClipError, ClipFormatError
from surgsync.clip.io import read_json
from surgsync.clip.schema import CONTACT_ARMS

CONTACT_FOLDER = "annotation/contact_detection"
CLASSES = (1, 0)
CLASS_NAMES = {1: "contact", 0: "no contact"}

#: PSM -> frame -> 0/1
Labels = Dict[str, Dict[int, int]]


def _ratio(numerator: int, denominator: int) -> Optional[float]:
    return numerator / denominator if denominator else None


@dataclasses.dataclass(frozen=True)
class Confusion:
    """Counts of (sensor, truth) pairs; ``matrix[truth][sensor]``."""

    matrix: Mapping[int, Mapping[int, int]]

    @classmethod
    def of(cls, sensor: Sequence[int], truth: Sequence[int]) -> "Confusion":
        if len(sensor) != len(truth):
            raise ValueError("sensor and truth label sequences differ in length")
        matrix = {t: {s: 0 for s in CLASSES} for t in CLASSES}
        for s, t in zip(sensor, truth):
            matrix[t][s] += 1
        return cls(matrix)

    def __add__(self, other: "Confusion") -> "Confusion":
        return Confusion({t: {s: self.matrix[t][s] + other.matrix[t][s] for s in CLASSES} for t in CLASSES})

    @property
    def total(self) -> int:
        return sum(self.matrix[t][s] for t in CLASSES for s in CLASSES)

    @property
    def accuracy(self) -> Optional[float]:
        return _ratio(sum(self.matrix[c][c] for c in CLASSES), self.total)

    def support(self, cls: int) -> int:
        """Frames whose true label is ``cls``."""
        return sum(self.matrix[cls].values())

    def precision(self, cls: int) -> Optional[float]:
        """Of the frames the sensor called ``cls``, the share that were."""
        return _ratio(self.matrix[cls][cls], sum(self.matrix[t][cls] for t in CLASSES))

    def recall(self, cls: int) -> Optional[float]:
        """Of the frames that were ``cls``, the share the sensor found (the class's accuracy)."""
        return _ratio(self.matrix[cls][cls], self.support(cls))


@dataclasses.dataclass(frozen=True)
class AccuracyReport:
    per_psm: Dict[str, Confusion]
    frames_compared: Dict[str, int]
    unmatched_frames: Dict[str, List[int]]   # PSM -> frames labelled on one side only

    @property
    def overall(self) -> Confusion:
        confusions = list(self.per_psm.values())
        total = confusions[0]
        for c in confusions[1:]:
            total = total + c
        return total


def read_contact_folder(folder: pathlib.Path, psms: Sequence[str]) -> Labels:
    """Per-PSM labels of every ``<i>.json`` in a contact_detection folder (values must be 0/1)."""
    if not folder.is_dir():
        raise ClipError(f"{folder} does not exist")
    labels: Labels = {p: {} for p in psms}
    for index in frame_indices(folder):
        path = folder / f"{index}.json"
        try:
            record = read_json(path)
        except (OSError, json.JSONDecodeError) as err:
            raise ClipFormatError(f"{path}: not readable JSON ({err})") from err
        for psm in psms:
            value = record.get(psm) if isinstance(record, dict) else None
            if value not in (0, 1) or isinstance(value, bool):
                raise ClipFormatError(f"{path}: {psm} must be 0 or 1, got {value!r}")
            labels[psm][index] = value
    return labels


def compare(sensor: Labels, truth: Labels) -> AccuracyReport:
    per_psm, compared, unmatched = {}, {}, {}
    for psm in sensor:
        frames = sorted(set(sensor[psm]) & set(truth[psm]))
        per_psm[psm] = Confusion.of([sensor[psm][f] for f in frames], [truth[psm][f] for f in frames])
        compared[psm] = len(frames)
        unmatched[psm] = sorted(set(sensor[psm]) ^ set(truth[psm]))
    if not any(compared.values()):
        raise ClipError("no frame is labelled in both the sensor and the corrected labels")
    return AccuracyReport(per_psm, compared, unmatched)


def sources(clip: pathlib.Path, corrected: Optional[pathlib.Path]) -> tuple:
    """(sensor folder, corrected folder) for one corrected clip or a sensor clip + corrected copy."""
    if corrected is not None:
        return clip / CONTACT_FOLDER, corrected / CONTACT_FOLDER
    backup = clip / CONTACT_SENSOR_BACKUP_FOLDER
    if not backup.is_dir():
        raise ClipError(f"{clip} has no {CONTACT_SENSOR_BACKUP_FOLDER}/: its contact labels were never "
                        "corrected in the annotation GUI; correct them first, or pass --corrected CLIP")
    return backup, clip / CONTACT_FOLDER


def clip_accuracy(clip, corrected=None, psms: Sequence[str] = CONTACT_ARMS) -> AccuracyReport:
    sensor_folder, truth_folder = sources(pathlib.Path(clip), corrected and pathlib.Path(corrected))
    return compare(read_contact_folder(sensor_folder, psms), read_contact_folder(truth_folder, psms))


def _percent(value: Optional[float]) -> str:
    return "n/a" if value is None else f"{100 * value:.1f} %"


def format_report(report: AccuracyReport) -> str:
    lines = []
    rows = list(report.per_psm.items())
    if len(rows) > 1:
        rows.append(("all", report.overall))
    for name, confusion in rows:
        frames = confusion.total
        lines.append(f"{name}: accuracy {_percent(confusion.accuracy)} over {frames} frames")
        for cls in CLASSES:
            lines.append(f"  {CLASS_NAMES[cls]:<10}  precision {_percent(confusion.precision(cls)):>8}  "
                         f"recall {_percent(confusion.recall(cls)):>8}  support {confusion.support(cls)}")
        lines.append("  confusion (rows: corrected, columns: sensor)   sensor 1   sensor 0")
        for t in CLASSES:
            lines.append(f"  {'corrected ' + str(t):<44}{confusion.matrix[t][1]:>9}{confusion.matrix[t][0]:>11}")
        unmatched = report.unmatched_frames.get(name, [])
        if unmatched:
            lines.append(f"  {len(unmatched)} frames labelled on one side only, not compared "
                         f"(first: {unmatched[:5]})")
    return "\n".join(lines)


def report_dict(report: AccuracyReport) -> dict:
    def one(confusion: Confusion) -> dict:
        return {"frames": confusion.total, "accuracy": confusion.accuracy,
                "classes": {CLASS_NAMES[c]: {"precision": confusion.precision(c), "recall": confusion.recall(c),
                                             "support": confusion.support(c)} for c in CLASSES},
                "confusion": {f"corrected_{t}": {f"sensor_{s}": confusion.matrix[t][s] for s in CLASSES}
                              for t in CLASSES}}

    out = {psm: one(c) for psm, c in report.per_psm.items()}
    out["all"] = one(report.overall)
    return out
