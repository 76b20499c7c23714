"""The one table of recorded dVRK streams in Python: per-arm kinematic topics, contact, cameras.

Each row says, once, what the recorders subscribe to (the dVRK CRTK topic), the message kind, the
raw-log file and where the values land in a raw clip (block and key of kinematic/<ARM>/<i>.json,
stamp key of time_syn/<i>.json). Builders, parsers, the dataset's fields and the validator derive
from it; nothing reads a message kind out of a topic name. It mirrors the C++ dVRK interface table
(include/surgsync/dvrk/interface.h, src/dvrk/interface.cpp) that the recorders' stream table
(src/recorder/stream_table.cpp) is built from; test_clip_topics.py checks it against what the
``stream_table`` executable prints (``stream_manifest`` builds the same stream list) and against
the C++ rows' clip keys.
"""
from __future__ import annotations

import dataclasses
import enum
from typing import Dict, List, Mapping, Optional, Sequence, Tuple

#: The arms the recorders know, in the C++ table's order (rec::knownArms()).
KNOWN_ARMS = ("PSM1", "PSM2", "PSM3", "ECM")
JOINT_COUNT = {"ECM": 4, "PSM1": 6, "PSM2": 6, "PSM3": 6}
#: A jaw is one joint.
JAW_JOINT_COUNT = 1


def is_psm(arm: str) -> bool:
    return arm in KNOWN_ARMS and arm.startswith("PSM")


class MessageKind(enum.Enum):
    """A stream's message kind; the value is the manifest's ``kind`` (C++ SampleKind's name)."""

    JOINT_STATE = "joint_state"
    POSE = "pose"
    TWIST = "twist"
    CONTACT = "contact"
    IMAGE = "image"

    @property
    def fields(self) -> Tuple[str, ...]:
        """The value groups of one sample in a kinematic record (the raw log's column groups)."""
        return _KIND_FIELDS[self]

    @property
    def code(self) -> int:
        """The raw kinematic log's message_type code (docs/raw_log_format.md; C++ dvrk::MessageKind)."""
        return _KIND_CODES[self]


_KIND_FIELDS: Dict[MessageKind, Tuple[str, ...]] = {
    MessageKind.JOINT_STATE: ("position", "velocity", "effort"),
    MessageKind.POSE: ("position", "orientation"),
    MessageKind.TWIST: ("linear", "angular"),
    MessageKind.CONTACT: ("state",),
    MessageKind.IMAGE: (),
}
_KIND_CODES: Dict[MessageKind, int] = {MessageKind.JOINT_STATE: 1, MessageKind.POSE: 2, MessageKind.TWIST: 3,
                                       MessageKind.CONTACT: 4, MessageKind.IMAGE: 5}
#: Fixed lengths of pose and twist groups (joint-state groups have one value per joint).
_GROUP_LENGTH = {(MessageKind.POSE, "position"): 3, (MessageKind.POSE, "orientation"): 4,
                 (MessageKind.TWIST, "linear"): 3, (MessageKind.TWIST, "angular"): 3}


class ArmBlock(enum.Enum):
    """Where a per-arm topic sits in kinematic/<ARM>/<i>.json and time_syn; value: the JSON key."""

    MEASURED = "measured_data"
    SETPOINT = "setpoint_data"
    JAW = "jaw"


class _PerArmTopic:
    """Names of a topic that every arm publishes under /<ARM>/<suffix> (needs ``suffix``)."""

    suffix: str

    def stream_id(self, arm: str) -> str:
        return f"{arm}/{self.suffix}"

    def topic(self, arm: str) -> str:
        return f"/{arm}/{self.suffix}"

    def raw_log_file(self, arm: str) -> str:
        """The raw logger's file of this topic: kin/<ARM>_<suffix with / as _>.bin."""
        return f"kin/{_flat(self.stream_id(arm))}.bin"


@dataclasses.dataclass(frozen=True)
class KinematicTopic(_PerArmTopic):
    """One per-arm dVRK topic the recorders log, and where it goes in a raw clip."""

    name: str              # clip key (manifest clip_topic): "local_measured_cp"
    suffix: str            # topic relative to /<ARM>/: "local/measured_cp"
    kind: MessageKind
    block: ArmBlock
    json_key: str          # key in the block: "local_measured_cp"; jaw rows: "measured_data"
    stamp_key: str         # key in time_syn's block: "local_measured_cp_stamp"
    psm_only: bool = False

    def applies_to(self, arm: str) -> bool:
        return not self.psm_only or is_psm(arm)

    def clip_folder(self, arm: str) -> str:
        return f"kinematic/{arm}"

    def group_lengths(self, arm: str) -> Dict[str, int]:
        """Value group -> number of values for ``arm`` (joints: the arm's joint count, jaw: 1)."""
        joints = JAW_JOINT_COUNT if self.block is ArmBlock.JAW else JOINT_COUNT[arm]
        return {g: _GROUP_LENGTH.get((self.kind, g), joints) for g in self.kind.fields}

    def values_in(self, record: Mapping) -> Optional[dict]:
        """This topic's value dict in a parsed kinematic record (schema.parse_kinematic_record), or None."""
        source = record.get("jaw") if self.block is ArmBlock.JAW else record.get("arm", {}).get(self.block.value)
        value = source.get(self.json_key) if isinstance(source, Mapping) else None
        return value if isinstance(value, dict) else None


#: The dVRK CRTK topics recorded for each arm, in the C++ table's order.
KINEMATIC_TABLE: Tuple[KinematicTopic, ...] = (
    KinematicTopic("measured_js", "measured_js", MessageKind.JOINT_STATE, ArmBlock.MEASURED,
                   "measured_js", "measured_js_stamp"),
    KinematicTopic("measured_cp", "measured_cp", MessageKind.POSE, ArmBlock.MEASURED,
                   "measured_cp", "measured_cp_stamp"),
    KinematicTopic("measured_cv", "measured_cv", MessageKind.TWIST, ArmBlock.MEASURED,
                   "measured_cv", "measured_cv_stamp"),
    KinematicTopic("local_measured_cp", "local/measured_cp", MessageKind.POSE, ArmBlock.MEASURED,
                   "local_measured_cp", "local_measured_cp_stamp"),
    KinematicTopic("setpoint_js", "setpoint_js", MessageKind.JOINT_STATE, ArmBlock.SETPOINT,
                   "setpoint_js", "setpoint_js_stamp"),
    KinematicTopic("setpoint_cp", "setpoint_cp", MessageKind.POSE, ArmBlock.SETPOINT,
                   "setpoint_cp", "setpoint_cp_stamp"),
    KinematicTopic("jaw_measured_js", "jaw/measured_js", MessageKind.JOINT_STATE, ArmBlock.JAW,
                   "measured_data", "measured_stamp", psm_only=True),
    KinematicTopic("jaw_setpoint_js", "jaw/setpoint_js", MessageKind.JOINT_STATE, ArmBlock.JAW,
                   "setpoint_data", "setpoint_stamp", psm_only=True),
)
#: Clip key -> row.
KINEMATIC_TOPICS: Dict[str, KinematicTopic] = {t.name: t for t in KINEMATIC_TABLE}


def topics_of(arm: str) -> List[KinematicTopic]:
    """The rows recorded for ``arm`` (jaw rows for PSMs only)."""
    return [t for t in KINEMATIC_TABLE if t.applies_to(arm)]


@dataclasses.dataclass(frozen=True)
class ContactTopic(_PerArmTopic):
    """A PSM's contact sensor: /<PSM>/contact, optional; labels annotation/contact_detection/<i>.json."""

    name: str = "contact"
    suffix: str = "contact"
    kind: MessageKind = MessageKind.CONTACT
    clip_folder: str = "annotation/contact_detection"


CONTACT_TOPIC = ContactTopic()


@dataclasses.dataclass(frozen=True)
class Camera:
    """One camera stream: topic under its rig namespace, clip folders, raw video and time_syn key."""

    name: str               # stream id and clip_topic: left, right, side
    on_side_rig: bool       # topic under the side namespace (else the endoscope's)
    topic_prefix: str       # inside the namespace: "left/" -> <ns>/left/image_raw
    online_folder: str      # raw clip folder, online variant
    offline_folder: str     # raw clip folder, offline variant (the side camera is image/side1)
    raw_video_stem: str     # raw log video <stem>.<ext> and meta/<stem>_timetable.json
    stamp_key: str          # time_syn key
    kind: MessageKind = MessageKind.IMAGE

    @property
    def required(self) -> bool:
        return not self.on_side_rig


CAMERAS: Tuple[Camera, ...] = (
    Camera("left", False, "left/", "image/left", "image/left", "left", "image_left_stamp"),
    Camera("right", False, "right/", "image/right", "image/right", "right", "image_right_stamp"),
    Camera("side", True, "", "image/side", "image/side1", "side1", "side_image_1_stamp"),
)
CAMERAS_BY_NAME: Dict[str, Camera] = {c.name: c for c in CAMERAS}


def _flat(text: str) -> str:
    return text.replace("/", "_")


def _join_topic(ns: str, name: str) -> str:
    """As rec::joinTopic: an absolute namespace with one slash before the relative name."""
    head = ns if ns.startswith("/") else "/" + ns
    head = head.rstrip("/") or "/"
    return (head if head == "/" else head + "/") + name.lstrip("/")


def stream_manifest(arms: Sequence[str] = ("PSM1", "PSM2", "ECM"), contact_arms: Sequence[str] = (),
                    camera_ns: str = "/endoscope", mono: bool = False, side_camera: bool = False,
                    side_ns: str = "/side", image_transport: str = "raw",
                    side_image_transport: Optional[str] = None) -> List[dict]:
    """The streams of a recording as the raw logger's meta/streams.json lists them (codec fields aside),
    in the recorders' order: cameras (left first), each arm's rows, then contact."""
    side_image_transport = side_image_transport or image_transport
    streams: List[dict] = []
    for camera in CAMERAS:
        if (camera.name == "right" and mono) or (camera.on_side_rig and not side_camera):
            continue
        transport = side_image_transport if camera.on_side_rig else image_transport
        ns = side_ns if camera.on_side_rig else camera_ns
        suffix = "/compressed" if transport == "compressed" else ""
        streams.append({"id": camera.name, "topic": _join_topic(ns, camera.topic_prefix + "image_raw" + suffix),
                        "kind": camera.kind.value, "arm": "", "required": camera.required,
                        "clip_topic": camera.name, "image_transport": transport,
                        "info_topic": _join_topic(ns, camera.topic_prefix + "camera_info"),
                        "timetable": f"meta/{camera.raw_video_stem}_timetable.json"})
    for arm in arms:
        for row in topics_of(arm):
            streams.append({"id": row.stream_id(arm), "topic": row.topic(arm), "kind": row.kind.value, "arm": arm,
                            "required": True, "clip_topic": row.name, "file": row.raw_log_file(arm)})
    for arm in contact_arms:
        streams.append({"id": CONTACT_TOPIC.stream_id(arm), "topic": CONTACT_TOPIC.topic(arm),
                        "kind": CONTACT_TOPIC.kind.value, "arm": arm, "required": False,
                        "clip_topic": CONTACT_TOPIC.name, "file": CONTACT_TOPIC.raw_log_file(arm)})
    return streams
