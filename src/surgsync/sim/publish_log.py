"""Reader of the simulator publish log (``~publish_log`` of dvrk_sim and camera_sim).

Format version 2, little-endian (writer: src/sim/publish_log.cpp):
  header : b"SSPUBLOG", uint32 version, uint32 topic_count, then per topic uint16 length + UTF-8
           name (a record's topic_id is the index of its topic here)
  records: 40 bytes each: uint32 topic_id, int64 stamp_ns (header.stamp as published; 0 for an
           injected zero stamp, and for contact events unless contact_fill_stamp), int64
           sample_ns (true sample time of kinematics, true capture time t_c of a frame),
           int64 publish_wall_ns (system clock just before publish), int64 pixel_ns (the
           capture time a frame's pixels show and its time code encodes: sample_ns, except for
           camera_sim's replayed JPEG frames), int32 loop_index (replayed frames: the loop frame
           published; else -1)
Version 1 (still read) had 28-byte records without the last two fields; they read as
pixel_ns = sample_ns, loop_index = -1.
A file whose record section is not a multiple of the record size ends in a truncated record (the
node was killed mid-write): it is reported in ``truncated_bytes`` and ignored.

Ground truth of a frame: its true capture time is ``sample_ns`` of the record with its header
stamp (``PublishLog.true_capture_ns``); the time code decoded from its pixels must equal that
record's ``pixel_ns``, which proves that the pixels belong to that stamp.
"""
from __future__ import annotations

import dataclasses
import pathlib
import struct
from typing import Dict, Optional, Tuple

import numpy as np

MAGIC = b"SSPUBLOG"
VERSION = 2
VERSIONS = (1, 2)
RECORD_DTYPE = np.dtype([("topic_id", "<u4"), ("stamp_ns", "<i8"), ("sample_ns", "<i8"),
                         ("publish_wall_ns", "<i8"), ("pixel_ns", "<i8"), ("loop_index", "<i4")])
assert RECORD_DTYPE.itemsize == 40
RECORD_DTYPE_V1 = np.dtype([("topic_id", "<u4"), ("stamp_ns", "<i8"), ("sample_ns", "<i8"),
                            ("publish_wall_ns", "<i8")])
assert RECORD_DTYPE_V1.itemsize == 28


class PublishLogError(ValueError):
    """Not a publish log, or one of another version."""


class FrameTruthError(ValueError):
    """A frame's pixels do not belong to the stamp it was recorded with (or the stamp was never
    published)."""


@dataclasses.dataclass(frozen=True)
class PublishLog:
    topics: Tuple[str, ...]
    records: np.ndarray  # structured array of RECORD_DTYPE, in publication order
    truncated_bytes: int

    def topic_records(self, topic: str) -> np.ndarray:
        """The records of one topic (KeyError naming the known topics when absent)."""
        if topic not in self.topics:
            raise KeyError(f"{topic!r} not in publish log (topics: {', '.join(self.topics)})")
        return self.records[self.records["topic_id"] == self.topics.index(topic)]

    def counts(self) -> Dict[str, int]:
        ids, counts = np.unique(self.records["topic_id"], return_counts=True)
        return {self.topics[i]: int(c) for i, c in zip(ids, counts)}

    def nearest_stamp_ns(self, topic: str, t_ns: int,
                         published_before_wall_ns: Optional[int] = None) -> int:
        """The published, non-zero header stamp of ``topic`` nearest to t_ns; optionally only
        among messages published before a wall time (what a recorder could have had)."""
        rec = self.topic_records(topic)
        stamps = rec["stamp_ns"][rec["stamp_ns"] != 0]
        if published_before_wall_ns is not None:
            stamps = rec["stamp_ns"][(rec["stamp_ns"] != 0)
                                     & (rec["publish_wall_ns"] < published_before_wall_ns)]
        if stamps.size == 0:
            raise KeyError(f"{topic!r} has no usable sample in the publish log")
        return int(stamps[np.argmin(np.abs(stamps - int(t_ns)))])


    def true_capture_ns(self, topic: str, stamp_ns: int, pixel_ns: Optional[int] = None) -> int:
        """The true capture time of the frame of ``topic`` published with header stamp
        ``stamp_ns``. With ``pixel_ns`` (the time code decoded from the recorded pixels) it is
        checked to be what camera_sim put in that frame: FrameTruthError otherwise (the recorder
        stored another frame's pixels under this stamp)."""
        rec = self.topic_records(topic)
        hits = np.nonzero(rec["stamp_ns"] == int(stamp_ns))[0]
        if hits.size == 0:
            raise FrameTruthError(f"{topic}: no frame stamped {int(stamp_ns)} ns was published")
        record = rec[hits[0]]
        if pixel_ns is not None and int(pixel_ns) != int(record["pixel_ns"]):
            raise FrameTruthError(
                f"{topic}: the frame stamped {int(stamp_ns)} ns shows time code {int(pixel_ns)} ns, "
                f"but camera_sim published pixels of {int(record['pixel_ns'])} ns with that stamp")
        return int(record["sample_ns"])


def read_publish_log(path) -> PublishLog:
    data = pathlib.Path(path).read_bytes()
    if len(data) < 16 or data[:8] != MAGIC:
        raise PublishLogError(f"{path}: not a surgsync publish log (no SSPUBLOG magic)")
    version, topic_count = struct.unpack_from("<II", data, 8)
    if version not in VERSIONS:
        raise PublishLogError(f"{path}: publish log version {version}, this reader reads "
                              f"{', '.join(map(str, VERSIONS))}: record it again with this simulator")
    offset = 16
    topics = []
    for _ in range(topic_count):
        if offset + 2 > len(data):
            raise PublishLogError(f"{path}: header truncated")
        (length,) = struct.unpack_from("<H", data, offset)
        topics.append(data[offset + 2:offset + 2 + length].decode("utf-8"))
        offset += 2 + length
    body = len(data) - offset
    dtype = RECORD_DTYPE if version == 2 else RECORD_DTYPE_V1
    truncated = body % dtype.itemsize
    records = np.frombuffer(data, dtype=dtype, count=body // dtype.itemsize, offset=offset)
    if version == 1:
        upgraded = np.zeros(records.size, dtype=RECORD_DTYPE)
        for name in RECORD_DTYPE_V1.names:
            upgraded[name] = records[name]
        upgraded["pixel_ns"] = records["sample_ns"]
        upgraded["loop_index"] = -1
        records = upgraded
    if records.size and int(records["topic_id"].max()) >= topic_count:
        raise PublishLogError(f"{path}: record with unknown topic id")
    return PublishLog(tuple(topics), records, truncated)
