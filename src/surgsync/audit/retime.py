"""``--correct``: a re-timed copy of a clip, never an edit of the original.

Every camera with a measured lag gets its stamps corrected to the capture time, stamp - lag; the
images keep their frames (PNG bytes copied unchanged). Each frame's kinematics are re-paired to the
corrected left capture time c = left stamp - left lag: every topic of every arm is interpolated in
time between the clip's own per-frame samples of that topic (bracketing c by the topic's stamps):
joint values, positions, twists and the jaw linearly, orientations by slerp (surgsync.matching),
anything else (measured_frequency) taken from the nearer sample. Interpolation never bridges a gap
of more than ``MAX_GAP_FACTOR`` sample intervals and never extrapolates, so frames whose corrected
time lies outside the kinematics (the first lag's worth of frames, for a positive lag) are left
out and the rest renumbered from 0; meta_data.json's failure/recovery frame ranges follow.

time_syn of each frame: the corrected image stamps, every kinematic stamp = c (the time the
interpolated sample describes), and under ``ORIGINAL_KEY`` the original stamps, the source frame
index and the lags applied. ``sync_audit_retime.json`` at the clip root records the whole mapping.
"""
from __future__ import annotations

import copy
import pathlib
import shutil
from typing import Any, Dict, List, Mapping, Optional, Tuple

import numpy as np

from .. import matching
from ..clip import ClipWriter, RawClip, schema
from ..clip.errors import ClipError
from ..clip.io import atomic_write_json, read_json
from .errors import SyncAuditError
from .tool_path import MAX_GAP_FACTOR

ORIGINAL_KEY = "surgsync_sync_audit"
RETIME_FILE = "sync_audit_retime.json"


def _topic_block(record: Any, topic: str) -> Optional[dict]:
    """The dict holding ``topic``'s values in a raw kinematic file (jaw beside or inside ``arm``)."""
    element = record[0]
    row = schema.KINEMATIC_TOPICS[topic]
    if row.block is schema.ArmBlock.JAW:
        container = element.get("jaw", element["arm"].get("jaw"))
    else:
        container = element["arm"].get(row.block.value)
    value = container.get(row.json_key) if isinstance(container, dict) else None
    return value if isinstance(value, dict) else None


def _numbers(value: Any) -> bool:
    return isinstance(value, list) and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)


def interpolate_block(before: dict, after: dict, weight: float) -> dict:
    """One topic's values at ``weight`` of the way from ``before`` to ``after``: lists of numbers
    linearly (``orientation``, 4 values, by slerp), everything else from the nearer sample."""
    nearer = before if weight <= 0.5 else after
    out = copy.deepcopy(nearer)
    for field, value in before.items():
        other = after.get(field)
        if not (_numbers(value) and _numbers(other) and len(value) == len(other)) or not value:
            continue
        if field == "orientation" and len(value) == 4:
            out[field] = [float(v) for v in matching.slerp(value, other, weight)]
        else:
            out[field] = [float(v) for v in matching.lerp(value, other, weight)]
    return out


class _TopicSeries:
    """One arm's topic over the clip: the frames holding it, sorted by the topic's stamp."""

    def __init__(self, frames: List[int], stamps_ns: List[int]):
        order = np.argsort(np.asarray(stamps_ns, dtype=np.int64), kind="stable")
        self.frames = [frames[k] for k in order]
        self.stamps_ns = np.asarray(stamps_ns, dtype=np.int64)[order]
        intervals = np.diff(self.stamps_ns)
        positive = intervals[intervals > 0]
        self.max_gap_ns = MAX_GAP_FACTOR * float(np.median(positive)) if positive.size else 0.0

    def bracket(self, t_ns: int) -> Optional[Tuple[int, int, float]]:
        """(frame before, frame after, weight) around t_ns; None outside or across a gap."""
        pair = matching.bracket(self.stamps_ns, int(t_ns))
        if pair is None:
            return None
        i0, i1 = pair
        if self.stamps_ns[i1] - self.stamps_ns[i0] > self.max_gap_ns:
            return None
        weight = matching.interpolation_weight(self.stamps_ns[i0], self.stamps_ns[i1], int(t_ns))
        return self.frames[i0], self.frames[i1], weight


def _kinematic_series(records: Dict[str, Dict[int, Any]],
                      stamps: Dict[int, Dict[str, Any]]) -> Dict[Tuple[str, str], _TopicSeries]:
    series = {}
    for arm, by_frame in records.items():
        for topic in schema.KINEMATIC_TOPICS:
            frames, times = [], []
            for index, record in by_frame.items():
                if _topic_block(record, topic) is None:
                    continue
                frames.append(index)
                times.append(stamps[index]["kinematics"].get(arm, {}).get(topic, stamps[index]["images"]["left"]))
            if len(frames) >= 2:
                series[(arm, topic)] = _TopicSeries(frames, times)
    return series


def _shift_ranges(pairs: Any, first_kept: int, kept: int) -> Any:
    """failure/recovery [start, end] frame ranges after the first ``first_kept`` frames were dropped."""
    if not isinstance(pairs, list):
        return pairs
    out = []
    for pair in pairs:
        if isinstance(pair, list) and len(pair) == 2 and all(isinstance(v, int) for v in pair):
            start, end = max(0, pair[0] - first_kept), min(kept - 1, pair[1] - first_kept)
            if start <= end:
                out.append([start, end])
    return out


def write_retimed(clip_path, lags_ms: Mapping[str, float], data_root) -> pathlib.Path:
    """Write the re-timed copy as a new clip ``<data_root>/<dataset>/<next index>/`` (the source's
    dataset name, so the same variant) and return its folder. ``lags_ms``: the lag of each camera
    to correct (left required; a camera not named keeps its stamps)."""
    clip = RawClip(clip_path)
    if "left" not in lags_ms:
        raise SyncAuditError(f"{clip.path}: no lag for the left camera: the kinematics are re-paired to the left "
                             "camera's capture time, so it must be identifiable to write a corrected copy")
    lag_ns = {camera: int(round(float(value) * 1e6)) for camera, value in lags_ms.items()}
    stamps = {index: clip.time_syn(index) for index in clip.indices}
    records = {arm: {index: read_json(clip.path / "kinematic" / arm / f"{index}.json")
                     for index in clip.indices if (clip.path / "kinematic" / arm / f"{index}.json").is_file()}
               for arm in clip.arms()}
    series = _kinematic_series(records, stamps)
    plan = []   # (source index, corrected left time, {(arm, topic): bracket})
    for index in clip.indices:
        corrected_ns = stamps[index]["images"]["left"] - lag_ns["left"]
        brackets = {key: s.bracket(corrected_ns) for key, s in series.items()
                    if _topic_block(records[key[0]].get(index, [{"arm": {}}]), key[1]) is not None}
        if brackets and all(b is not None for b in brackets.values()):
            plan.append((index, corrected_ns, brackets))
    if len(plan) < 2:
        raise SyncAuditError(f"{clip.path}: after correcting by {lags_ms['left']:g} ms only {len(plan)} frames "
                             "have kinematics on both sides of their capture time: nothing to write")
    kept_sources = [index for index, _, _ in plan]
    first_kept = clip.indices.index(kept_sources[0])
    streams = clip.streams()
    try:
        writer = ClipWriter.create(data_root, clip.path.parent.name)
    except ClipError as err:
        raise SyncAuditError(f"cannot create the corrected copy under {data_root}: {err}") from err
    with writer:
        for new_index, (index, corrected_ns, brackets) in enumerate(plan):
            for stream in streams:
                source = clip.image_path(stream, index)
                if source.is_file():
                    writer.write_image(stream, new_index, None, png_bytes=source.read_bytes())
            kinematics = {}
            for arm, by_frame in records.items():
                if index not in by_frame:
                    continue
                record = copy.deepcopy(by_frame[index])
                for (series_arm, topic), (before, after, weight) in brackets.items():
                    if series_arm != arm:
                        continue
                    value = interpolate_block(_topic_block(records[arm][before], topic),
                                              _topic_block(records[arm][after], topic), weight)
                    target = _topic_block(record, topic)
                    target.clear()
                    target.update(value)
                kinematics[arm] = record
            raw = {key: value for key, value in stamps[index]["raw"].items() if key != ORIGINAL_KEY}
            time_syn = copy.deepcopy(raw)
            for camera, key in schema.IMAGE_STAMP_KEYS.items():
                if key in raw and camera in lag_ns:
                    time_syn[key] = schema.stamp_to_dict(stamps[index]["images"][camera] - lag_ns[camera])
            for (arm, topic) in brackets:
                row = schema.KINEMATIC_TOPICS[topic]
                arm_stamps = time_syn.setdefault("Kinematics_set_1", {}).setdefault(arm, {})
                arm_stamps.setdefault(row.block.value, {})[row.stamp_key] = schema.stamp_to_dict(corrected_ns)
            time_syn[ORIGINAL_KEY] = {
                "source_frame": index, "lag_ms": {camera: float(v) for camera, v in lags_ms.items()},
                "original": {key: raw[key] for key in list(schema.IMAGE_STAMP_KEYS.values()) + ["Kinematics_set_1"]
                             if key in raw}}
            writer.write_frame(new_index, kinematics=kinematics, time_syn=time_syn, contact=clip.contact(index),
                               phase=clip.phase(index), step=clip.step(index), gesture=clip.gesture(index))
        for folder in (schema.CALIBRATION_FOLDER, schema.HAND_EYE_FOLDER):
            for source in sorted((clip.path / folder).glob("*")) if (clip.path / folder).is_dir() else []:
                if source.is_file() and not source.name.startswith("."):
                    shutil.copyfile(source, writer.path / folder / source.name)
        for source in sorted(clip.path.iterdir()):
            if source.is_file() and not source.name.startswith(".") and source.name not in (schema.META_FILE, RETIME_FILE):
                shutil.copyfile(source, writer.path / source.name)
        meta = clip.meta() if (clip.path / schema.META_FILE).is_file() else schema.meta_data_record()
        for key in ("failure", "recovery"):
            meta[key] = _shift_ranges(meta.get(key, []), first_kept, len(plan))
        dropped = sorted(set(clip.indices) - set(kept_sources))
        atomic_write_json(writer.path / RETIME_FILE, {
            "source": str(clip.path), "lag_ms": {camera: float(v) for camera, v in lags_ms.items()},
            "frames": len(plan), "dropped_source_frames": dropped,
            "source_frame_of": kept_sources,
            "note": "images keep their frames; stamps are capture times (stamp - lag); kinematics interpolated "
                    "at each frame's corrected left capture time"})
        writer.finalize(meta)
    return writer.path
