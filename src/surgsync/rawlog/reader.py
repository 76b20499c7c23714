"""Readers for the offline raw log: binary kinematic logs and per-camera timetables.

Format: docs/raw_log_format.md. Every reader either returns complete, checked data or raises
RawLogError with a one-line message naming the file and the problem; damage that a crash leaves
behind (a truncated last record, a partial last timetable line) is cut and reported, not raised.
"""
from __future__ import annotations

import dataclasses
import enum
import json
import pathlib
import struct
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

KIN_LOG_MAGIC = b"SSKINLOG"
KIN_LOG_VERSIONS = (1,)
_FIXED_HEADER = struct.Struct("<8sHHHHII4I")  # 40 bytes, see the format document
_MAX_GROUPS = 4
_RECORD_STAMP_BYTES = 16
_MAX_HEADER_BYTES = 40 + 65535  # fixed part + the longest topic name a uint16 header size allows


class RawLogError(Exception):
    """A raw-log file is missing, corrupt or of an unknown version."""


class KinMessageType(enum.IntEnum):
    JOINT_STATE = 1
    POSE = 2
    TWIST = 3
    CONTACT = 4


GROUP_NAMES: Dict[KinMessageType, Tuple[str, ...]] = {
    KinMessageType.JOINT_STATE: ("position", "velocity", "effort"),
    KinMessageType.POSE: ("position", "orientation"),
    KinMessageType.TWIST: ("linear", "angular"),
    KinMessageType.CONTACT: ("state",),
}


@dataclasses.dataclass(frozen=True)
class KinLog:
    """One topic's samples. stamps_ns: header stamps; receive_ns: logger clock at arrival."""

    path: pathlib.Path
    topic: str
    message_type: KinMessageType
    group_counts: Tuple[int, ...]
    stamps_ns: np.ndarray  # int64, shape (N,), in memory (searched on every match)
    receive_ns: np.ndarray  # int64, shape (N,), memory-mapped
    values: np.ndarray  # float64, shape (N, sum(group_counts)), memory-mapped (read-only)
    truncated_bytes: int  # bytes of a partial last record that were dropped (0 if clean)

    def group(self, name: str) -> np.ndarray:
        """The columns of one group (e.g. "position"), shape (N, count)."""
        names = GROUP_NAMES[self.message_type]
        if name not in names:
            raise KeyError(f"{self.message_type.name} has no group {name!r}; groups: {names}")
        index = names.index(name)
        start = sum(self.group_counts[:index])
        return self.values[:, start:start + self.group_counts[index]]

    def __len__(self) -> int:
        return int(self.stamps_ns.shape[0])


def encode_kin_log(topic: str, message_type: KinMessageType, group_counts: Sequence[int],
                   stamps_ns: Sequence[int], receive_ns: Sequence[int],
                   values: np.ndarray) -> bytes:
    """The bytes of a complete log file (the C++ writer's twin; used by tests and tools)."""
    header = encode_kin_log_header(topic, message_type, group_counts)
    value_count = int(sum(group_counts))
    return header + encode_kin_records(stamps_ns, receive_ns, values, value_count)


def encode_kin_log_header(topic: str, message_type: KinMessageType, group_counts: Sequence[int]) -> bytes:
    """The header of a log file (padded to a multiple of 8 bytes)."""
    if not 1 <= len(group_counts) <= _MAX_GROUPS:
        raise ValueError(f"1..{_MAX_GROUPS} groups, got {len(group_counts)}")
    name = topic.encode("utf-8")
    header_bytes = (_FIXED_HEADER.size + len(name) + 7) // 8 * 8
    value_count = int(sum(group_counts))
    record_bytes = _RECORD_STAMP_BYTES + 8 * value_count
    counts = list(group_counts) + [0] * (_MAX_GROUPS - len(group_counts))
    header = _FIXED_HEADER.pack(KIN_LOG_MAGIC, KIN_LOG_VERSIONS[-1], int(message_type),
                                len(group_counts), header_bytes, record_bytes, len(name), *counts)
    return (header + name).ljust(header_bytes, b"\0")


def encode_kin_records(stamps_ns: Sequence[int], receive_ns: Sequence[int], values: np.ndarray,
                       value_count: int) -> bytes:
    """The records of a log file (appended after its header)."""
    values = np.asarray(values, dtype="<f8").reshape(len(stamps_ns), value_count)
    records = np.zeros(len(stamps_ns), dtype=_record_dtype(value_count))
    records["stamp_ns"] = stamps_ns
    records["receive_ns"] = receive_ns
    records["values"] = values
    return records.tobytes()


def _record_dtype(value_count: int) -> np.dtype:
    return np.dtype([("stamp_ns", "<i8"), ("receive_ns", "<i8"), ("values", "<f8", (value_count,))])


def read_kin_log(path: pathlib.Path) -> KinLog:
    """Reads and checks a kinematic log; a truncated last record is dropped and counted.

    The records are memory-mapped, not loaded: hours of 1 kHz logs cost address space, not RAM.
    """
    path = pathlib.Path(path)
    try:
        file_size = path.stat().st_size
        with open(path, "rb") as handle:
            data = handle.read(_MAX_HEADER_BYTES)
    except OSError as err:
        raise RawLogError(f"{path}: cannot read kinematic log ({err.strerror})") from err
    if len(data) < _FIXED_HEADER.size:
        raise RawLogError(f"{path}: {len(data)} bytes, shorter than the {_FIXED_HEADER.size}-byte "
                          "header: not a kinematic log, or cut before its header was written")
    (magic, version, type_code, group_count, header_bytes, record_bytes, name_length,
     *counts) = _FIXED_HEADER.unpack_from(data)
    if magic != KIN_LOG_MAGIC:
        raise RawLogError(f"{path}: bad magic {magic!r} (expected {KIN_LOG_MAGIC!r}): not a "
                          "surgsync kinematic log")
    if version not in KIN_LOG_VERSIONS:
        raise RawLogError(f"{path}: format version {version}; this reader knows versions "
                          f"{list(KIN_LOG_VERSIONS)}: update surgsync to read it")
    try:
        message_type = KinMessageType(type_code)
    except ValueError as err:
        raise RawLogError(f"{path}: unknown message type {type_code}") from err
    if not 1 <= group_count <= _MAX_GROUPS or any(counts[group_count:]):
        raise RawLogError(f"{path}: corrupt header (group count {group_count}, counts {counts})")
    if group_count != len(GROUP_NAMES[message_type]):
        raise RawLogError(f"{path}: corrupt header ({message_type.name} has "
                          f"{len(GROUP_NAMES[message_type])} groups, header says {group_count})")
    group_counts = tuple(counts[:group_count])
    value_count = sum(group_counts)
    if record_bytes != _RECORD_STAMP_BYTES + 8 * value_count:
        raise RawLogError(f"{path}: corrupt header (record size {record_bytes} does not match "
                          f"{value_count} values)")
    if header_bytes % 8 or header_bytes < _FIXED_HEADER.size + name_length or header_bytes > len(data):
        raise RawLogError(f"{path}: corrupt header (header size {header_bytes}, topic name length "
                          f"{name_length}, file size {file_size})")
    name_start = _FIXED_HEADER.size
    try:
        topic = data[name_start:name_start + name_length].decode("utf-8")
    except UnicodeDecodeError as err:
        raise RawLogError(f"{path}: corrupt header (topic name is not UTF-8)") from err
    record_count, truncated_bytes = divmod(file_size - header_bytes, record_bytes)
    dtype = _record_dtype(value_count)
    if record_count:
        records = np.memmap(path, dtype=dtype, mode="r", offset=header_bytes, shape=(record_count,))
    else:
        records = np.zeros(0, dtype=dtype)
    return KinLog(path=path, topic=topic, message_type=message_type, group_counts=group_counts,
                  stamps_ns=np.ascontiguousarray(records["stamp_ns"], dtype=np.int64),
                  receive_ns=records["receive_ns"],
                  values=records["values"].reshape(record_count, value_count),
                  truncated_bytes=truncated_bytes)


@dataclasses.dataclass(frozen=True)
class Timetable:
    """Per-frame stamps of one camera's video; frame i of the video is entry i."""

    path: pathlib.Path
    stamps_ns: np.ndarray  # int64 header stamps
    receive_ns: np.ndarray  # int64 logger clock at arrival (-1 where the file has none)
    byte_offsets: Optional[np.ndarray]  # int64 (mjpeg only)
    byte_sizes: Optional[np.ndarray]
    finalized: bool  # True: the list written on a clean stop; False: JSON lines (crash or running)
    dropped_partial_line: bool  # a crash cut the last line; it was dropped

    def __len__(self) -> int:
        return int(self.stamps_ns.shape[0])


def read_timetable(path: pathlib.Path) -> Timetable:
    """Reads a timetable in either form (finalized JSON list, or JSON lines left by a crash)."""
    path = pathlib.Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as err:
        raise RawLogError(f"{path}: cannot read timetable ({err.strerror})") from err
    except UnicodeDecodeError as err:
        raise RawLogError(f"{path}: timetable is not UTF-8 text") from err
    dropped_partial = False
    if text.lstrip().startswith("["):
        finalized = True
        try:
            entries = json.loads(text)
        except json.JSONDecodeError as err:
            raise RawLogError(f"{path}: corrupt timetable ({err.msg} at line {err.lineno})") from err
    else:
        finalized = False
        entries = []
        lines = text.split("\n")
        for number, line in enumerate(lines, start=1):
            if not line.strip():
                continue
            try:
                entries.append(json.loads(line))
            except json.JSONDecodeError as err:
                # Only the very last line may be partial (the writer flushes whole lines).
                is_last = all(not rest.strip() for rest in lines[number:])
                if is_last and not text.endswith("\n"):
                    dropped_partial = True
                    break
                raise RawLogError(f"{path}: corrupt timetable line {number} ({err.msg})") from err
    return _timetable_from_entries(path, entries, finalized, dropped_partial)


def _timetable_from_entries(path: pathlib.Path, entries: List[dict], finalized: bool,
                            dropped_partial: bool) -> Timetable:
    if not isinstance(entries, list):
        raise RawLogError(f"{path}: timetable must be a list of frame entries")
    try:
        frames = [int(entry["frame"]) for entry in entries]
        stamps = np.array([int(entry["timestamp_ns"]) for entry in entries], dtype=np.int64)
        receive = np.array([int(entry.get("receive_ns", -1)) for entry in entries], dtype=np.int64)
        has_bytes = bool(entries) and all("byte_offset" in entry for entry in entries)
        offsets = (np.array([int(entry["byte_offset"]) for entry in entries], dtype=np.int64)
                   if has_bytes else None)
        sizes = (np.array([int(entry["byte_size"]) for entry in entries], dtype=np.int64)
                 if has_bytes else None)
    except (KeyError, TypeError, ValueError) as err:
        raise RawLogError(f"{path}: timetable entry without a valid {err} field") from err
    except OverflowError as err:  # a stamp or offset beyond int64 (or Infinity): corrupt, not a crash
        raise RawLogError(f"{path}: timetable value out of the int64 range ({err})") from err
    if frames != list(range(len(frames))):
        first_bad = next(i for i, frame in enumerate(frames) if frame != i)
        raise RawLogError(f"{path}: frame numbers are not 0, 1, 2, ... (entry {first_bad} is frame "
                          f"{frames[first_bad]})")
    return Timetable(path=path, stamps_ns=stamps, receive_ns=receive, byte_offsets=offsets,
                     byte_sizes=sizes, finalized=finalized, dropped_partial_line=dropped_partial)


def first_non_monotonic(stamps_ns: np.ndarray) -> Optional[int]:
    """Index of the first stamp earlier than its predecessor, or None (equal stamps are allowed)."""
    bad = np.nonzero(np.diff(stamps_ns) < 0)[0]
    return int(bad[0]) + 1 if bad.size else None
