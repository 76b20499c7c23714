"""Reader of the simulator publish log (``~publish_log`` of dvrk_sim and camera_sim).

Format version 1, little-endian (writer: src/sim/publish_log.cpp):
  header : b"SSPUBLOG", uint32 version, uint32 topic_count, then per topic uint16 length + UTF-8
           name (a record's topic_id is the index of its topic here)
  records: 28 bytes each: uint32 topic_id, int64 stamp_ns (header.stamp as published; 0 for an
           injected zero stamp, and for contact events unless contact_fill_stamp), int64
           sample_ns (true sample time of kinematics, true capture time t_c of a frame),
           int64 publish_wall_ns (system clock just before publish)
A file whose record section is not a multiple of 28 bytes ends in a truncated record (the node
was killed mid-write): it is reported in ``truncated_bytes`` and ignored.
"""
from __future__ import annotations

import dataclasses
import pathlib
import struct
from typing import Dict, Optional, Tuple

import numpy as np

MAGIC = b"SSPUBLOG"
VERSION = 1
RECORD_DTYPE = np.dtype([("topic_id", "<u4"), ("stamp_ns", "<i8"), ("sample_ns", "<i8"),
                         ("publish_wall_ns", "<i8")])
assert RECORD_DTYPE.itemsize == 28


class PublishLogError(ValueError):
    """Not a publish log, or one of another version."""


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


def read_publish_log(path) -> PublishLog:
    data = pathlib.Path(path).read_bytes()
    if len(data) < 16 or data[:8] != MAGIC:
        raise PublishLogError(f"{path}: not a surgsync publish log (no SSPUBLOG magic)")
    version, topic_count = struct.unpack_from("<II", data, 8)
    if version != VERSION:
        raise PublishLogError(f"{path}: publish log version {version}, this reader reads "
                              f"{VERSION}: record it again with this simulator")
    offset = 16
    topics = []
    for _ in range(topic_count):
        if offset + 2 > len(data):
            raise PublishLogError(f"{path}: header truncated")
        (length,) = struct.unpack_from("<H", data, offset)
        topics.append(data[offset + 2:offset + 2 + length].decode("utf-8"))
        offset += 2 + length
    body = len(data) - offset
    truncated = body % RECORD_DTYPE.itemsize
    records = np.frombuffer(data, dtype=RECORD_DTYPE, count=body // RECORD_DTYPE.itemsize,
                            offset=offset)
    if records.size and int(records["topic_id"].max()) >= topic_count:
        raise PublishLogError(f"{path}: record with unknown topic id")
    return PublishLog(tuple(topics), records, truncated)
