"""The clip records of one planned frame (kinematic/<ARM>, time_syn, contact) and the latency
statistics of the whole match."""
from __future__ import annotations

from typing import Dict, List, Sequence

import numpy as np

from .. import matching
from ..clip import schema
from ..latency.summary import latency_summary
from ..rawlog.reader import KinMessageType
from ..rawlog.recording import RawRecording
from .plan import FramePlan


_GROUP_FIELDS = {
    KinMessageType.JOINT_STATE: schema.JOINT_FIELDS,
    KinMessageType.POSE: schema.POSE_FIELDS,
    KinMessageType.TWIST: schema.TWIST_FIELDS,
}


def topic_fields(message_type: KinMessageType, group_counts: Sequence[int], values: np.ndarray) -> dict:
    """Record values -> the clip's field dict; a group the messages did not carry (NaN) is left out."""
    fields, start = {}, 0
    for name, count in zip(_GROUP_FIELDS[message_type], group_counts):
        group = values[start:start + count]
        start += count
        if count and np.all(np.isfinite(group)):
            fields[name] = [float(v) for v in group]
    return fields


def arm_rates_hz(recording: RawRecording) -> Dict[str, float]:
    """Each arm's observed publishing rate (measured_js), for measured_frequency."""
    rates = {}
    for stream in recording.kinematics:
        if stream.clip_topic == "measured_js":
            period_ns = matching.median_period_ns(stream.stamps_ns)
            if period_ns:
                rates[stream.arm] = 1e9 / period_ns
    return rates


def frame_records(recording: RawRecording, frame: FramePlan, rates_hz: Dict[str, float]) -> dict:
    """kinematic/<ARM>, time_syn and contact records of one frame (JSON-ready)."""
    layouts = {(s.arm, s.clip_topic): s.log for s in recording.kinematics}
    arms = sorted({s.arm for s in recording.kinematics} | set(schema.REQUIRED_ARMS))
    kinematics, stamps, extra_interp, extra_k = {}, {}, {}, {}
    for arm in arms:
        topics = {}
        for (topic_arm, topic), match in frame.topics.items():
            if topic_arm != arm:
                continue
            log = layouts[(arm, topic)]
            fields = topic_fields(log.message_type, log.group_counts, match.values)
            if fields:
                topics[topic] = fields
                stamps.setdefault(arm, {})[topic] = match.stamp_ns
                if match.bracket_ns is not None:
                    extra_interp.setdefault(arm, {})[topic] = {
                        "before_stamp": schema.stamp_to_dict(match.bracket_ns[0]),
                        "after_stamp": schema.stamp_to_dict(match.bracket_ns[1]),
                        "residual_ns": match.stamp_ns - frame.reference_ns}
                if len(match.k_closest_ns) > 1:
                    extra_k.setdefault(arm, {})[topic] = [schema.stamp_to_dict(s) for s in match.k_closest_ns]
        kinematics[arm] = schema.kinematic_record(arm, topics, rates_hz.get(arm))
    # Image stamps in the clip are capture times (header stamp - camera latency); the header
    # stamps as received stay beside them.
    header_stamps = {name: schema.stamp_to_dict(stamp + recording.cameras[name].latency_ns)
                     for name, stamp in frame.frame_stamps_ns.items()}
    extra = {"reference_grid_ns": frame.grid_ns,
             "image_header_stamps": header_stamps,
             "camera_latency_ms": {name: recording.cameras[name].latency_ns / 1e6 for name in frame.frame_stamps_ns},
             "contact_stamps": {arm: schema.stamp_to_dict(s) for arm, s in frame.contact_stamps_ns.items()}}
    if extra_interp:
        extra["interpolation"] = extra_interp
    if extra_k:
        extra["k_closest_stamps"] = extra_k
    time_syn = schema.time_syn_record(frame.frame_stamps_ns, stamps, extra)
    return {"kinematics": kinematics, "time_syn": time_syn, "contact": dict(frame.contact)}


class LatencyStatistics:
    """abs(stamp - reference) per stream, summarized as every report does (surgsync.latency.summary).

    ``per_topic`` by stream id ("right", "PSM1/measured_js", ...) and ``all_topics``, over every frame
    and each of the k closest samples; the left camera (the reference) and contact (held) are left
    out, as in the online report and the paper.
    """

    def __init__(self, recording: RawRecording):
        self._stream_ids = {(s.arm, s.clip_topic): s.id for s in recording.kinematics}
        self._deltas_ns: Dict[str, List[int]] = {}

    def add(self, frame: FramePlan) -> None:
        for name, stamp in frame.frame_stamps_ns.items():
            if name != "left":
                self._deltas_ns.setdefault(name, []).append(abs(stamp - frame.reference_ns))
        for key, match in frame.topics.items():
            self._deltas_ns.setdefault(self._stream_ids[key], []).extend(
                abs(s - frame.reference_ns) for s in match.k_closest_ns)

    def summary(self) -> dict:
        every = [np.asarray(d, dtype=np.int64) for d in self._deltas_ns.values() if d]
        return {"per_topic": {stream: latency_summary(d) for stream, d in sorted(self._deltas_ns.items())},
                "all_topics": latency_summary(np.concatenate(every) if every else [])}
