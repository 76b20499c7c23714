"""Every kinematic sample of a raw log, per topic, beside the clip matched from it.

A clip holds kinematics only at its frames (30 Hz); the raw log holds them at the arm's rate
(1 kHz). ``export_kinematics`` writes, per topic, one table of every sample the raw log kept (the
samples RawRecording checked: the ones it noted as zero-stamped or out of order are left out, as in
the match) to ``<clip>/kinematics_full/<ARM>_<topic>.csv`` or ``.parquet``, with columns

    stamp_ns       int64   the sample's header stamp
    receive_ns     int64   the logger's clock when it arrived
    frame          int64   the first clip frame whose time_syn names this sample (-1: none does)
    nearest_frame  int64   the clip frame whose left stamp (the master clock) is nearest
    <group>_<i>    float64 the values: position_0.. velocity_.. effort_.. (joints),
                           position_x.. orientation_x..w (poses), linear_x.. angular_x.. (twists),
                           state (contact); NaN where the message did not carry the group

``frame`` comes from the clip's own time_syn files (the stamp each frame used; contact: the held
state's ``contact_stamps``), so it holds for any clip matched from this raw log.
"""
from __future__ import annotations

import pathlib
from typing import Dict, List, Sequence, Tuple

import numpy as np

from ..clip import schema
from ..clip.errors import ClipError
from ..clip.reader import RawClip
from ..rawlog.reader import GROUP_NAMES, KinMessageType
from ..rawlog.recording import KinStream, RawRecording
from .options import MatchError

FORMATS = ("csv", "parquet")
EXPORT_FOLDER = "kinematics_full"
INDEX_COLUMNS = ("stamp_ns", "receive_ns", "frame", "nearest_frame")
_AXES = {(KinMessageType.POSE, "position"): "xyz", (KinMessageType.POSE, "orientation"): "xyzw",
         (KinMessageType.TWIST, "linear"): "xyz", (KinMessageType.TWIST, "angular"): "xyz"}


def value_columns(message_type: KinMessageType, group_counts: Sequence[int]) -> List[str]:
    """Column names of a log's values, in record order."""
    names = []
    for group, count in zip(GROUP_NAMES[message_type], group_counts):
        axes = _AXES.get((message_type, group))
        if message_type is KinMessageType.CONTACT and count == 1:
            names.append(group)
        elif axes is not None and len(axes) == count:
            names.extend(f"{group}_{axis}" for axis in axes)
        else:
            names.extend(f"{group}_{i}" for i in range(count))
    return names


def _frame_stamps(clip: RawClip) -> Tuple[np.ndarray, Dict[str, List[Tuple[int, int]]]]:
    """(left stamps per frame position, stream id -> [(clip frame index, stamp_ns)]) from time_syn."""
    left, used = [], {}
    for index in clip.indices:
        parsed = clip.time_syn(index)
        left.append(parsed["images"]["left"])
        for arm, topics in parsed["kinematics"].items():
            for topic, stamp_ns in topics.items():
                used.setdefault(f"{arm}/{topic}", []).append((index, stamp_ns))
        for arm, stamp in (parsed["raw"].get("contact_stamps") or {}).items():
            used.setdefault(f"{arm}/contact", []).append((index, schema.stamp_from_dict(stamp)))
    return np.asarray(left, dtype=np.int64), used


def _frames_of(stream: KinStream, used: List[Tuple[int, int]]) -> np.ndarray:
    """Per sample, the first frame whose time_syn names its stamp, else -1."""
    frames = np.full(len(stream.stamps_ns), -1, dtype=np.int64)
    for index, stamp_ns in sorted(used, reverse=True):  # the first frame wins: written last
        at = int(np.searchsorted(stream.stamps_ns, stamp_ns))
        if at < len(frames) and stream.stamps_ns[at] == stamp_ns:
            frames[at] = index
    return frames


def _nearest_frames(stamps_ns: np.ndarray, left_ns: np.ndarray, indices: Sequence[int]) -> np.ndarray:
    after = np.clip(np.searchsorted(left_ns, stamps_ns), 1, len(left_ns) - 1) if len(left_ns) > 1 else \
        np.zeros(len(stamps_ns), dtype=np.int64)
    if len(left_ns) > 1:
        before = after - 1
        after = np.where(np.abs(left_ns[after] - stamps_ns) < np.abs(stamps_ns - left_ns[before]), after, before)
    return np.asarray(indices, dtype=np.int64)[after]


def topic_table(stream: KinStream, left_ns: np.ndarray, indices: Sequence[int],
                used: List[Tuple[int, int]]) -> Dict[str, np.ndarray]:
    """The columns of one topic's table (INDEX_COLUMNS, then value_columns)."""
    log = stream.log  # RawRecording's checked log: stamps, receive times and values agree
    values = np.asarray(log.values, dtype=np.float64)
    columns = {"stamp_ns": np.asarray(log.stamps_ns, dtype=np.int64),
               "receive_ns": np.asarray(log.receive_ns, dtype=np.int64),
               "frame": _frames_of(stream, used),
               "nearest_frame": _nearest_frames(stream.stamps_ns, left_ns, indices)}
    for k, name in enumerate(value_columns(log.message_type, log.group_counts)):
        columns[name] = values[:, k]
    return columns


def _write_csv(path: pathlib.Path, columns: Dict[str, np.ndarray]) -> None:
    names = list(columns)
    # int64 columns as integers (exact beyond 2**53), floats with 17 significant digits (repr
    # precision): both read back bit for bit
    texts = [columns[n].astype(str) if columns[n].dtype.kind == "i" else
             np.char.mod("%.17g", columns[n]) for n in names]
    with open(path, "w") as out:
        out.write(",".join(names) + "\n")
        for row in zip(*texts):
            out.write(",".join(row) + "\n")


def _pyarrow():
    try:
        import pyarrow
        import pyarrow.parquet  # noqa: F401 (the submodule write_table lives in)
    except ImportError as err:
        raise MatchError(f"--export-kinematics parquet needs pyarrow ({err}): run `make deps` (build/venv) "
                         "or use csv") from err
    return pyarrow


def _write_parquet(path: pathlib.Path, columns: Dict[str, np.ndarray]) -> None:
    pyarrow = _pyarrow()
    pyarrow.parquet.write_table(pyarrow.table(dict(columns)), path)


def check_format(fmt: str) -> None:
    """A MatchError for a format this cannot write (parquet without pyarrow included)."""
    if fmt not in FORMATS:
        raise MatchError(f"--export-kinematics must be one of {FORMATS}, got {fmt!r}")
    if fmt == "parquet":
        _pyarrow()


def export_kinematics(recording: RawRecording, clip_dir, fmt: str = "csv") -> List[pathlib.Path]:
    """Write every topic's table under <clip_dir>/kinematics_full/; returns the files written."""
    check_format(fmt)  # before any file is written
    try:
        clip = RawClip(clip_dir)
        left_ns, used = _frame_stamps(clip)
    except ClipError as err:
        raise MatchError(f"cannot read the clip {clip_dir}: {err}") from err
    folder = pathlib.Path(clip_dir) / EXPORT_FOLDER
    folder.mkdir(exist_ok=True)
    written = []
    streams = list(recording.kinematics) + [recording.contacts[arm] for arm in sorted(recording.contacts)]
    for stream in streams:
        columns = topic_table(stream, left_ns, clip.indices, used.get(stream.id, []))
        path = folder / f"{stream.id.replace('/', '_')}.{fmt}"
        (_write_csv if fmt == "csv" else _write_parquet)(path, columns)
        written.append(path)
    return written
