"""The raw clip format as data: folder names, JSON keys and pure record builders/parsers (no I/O).

Field by field this follows the raw clip format of the released SurgSync dataset and its public
post-processing toolbox.
Units: positions in metres, angles in radians, quaternions x, y, z, w, stamps in integer nanoseconds
(on disk as ``{"sec", "nsec"}`` header stamps).
"""
from __future__ import annotations

import enum
import math
from typing import Any, Dict, Iterable, Mapping, Optional, Sequence, Tuple

from .errors import ClipFormatError
from .topics import (CAMERAS, CAMERAS_BY_NAME, KINEMATIC_TABLE, KINEMATIC_TOPICS, JOINT_COUNT,  # noqa: F401
                     ArmBlock, KinematicTopic, MessageKind, topics_of)
from ..units import NS_PER_S

#: Every stamp of a frame must lie this close to image_left_stamp (the toolbox stores int32 ns deltas).
STAMP_WINDOW_NS = 2_100_000_000

REQUIRED_ARMS = ("ECM", "PSM1", "PSM2")
PSM_ARMS = ("PSM1", "PSM2", "PSM3")
ALL_ARMS = ("ECM", "PSM1", "PSM2", "PSM3")
CONTACT_ARMS = ("PSM1", "PSM2")

SKILL_LEVELS = ("Expert", "Intermediate", "Novice", "Others")
CASE_TYPES = ("Clinical", "Ex-vivo", "Table-Top Phantom", "Digital Simulation",
              "Physical Simulation", "Others")
TOOLS = ("Large_Needle_Driver", "Prograsp_Forceps", "Maryland_Bipolar_Forceps", "Curved_Scissors",
         "Others")

#: Per-frame folders every clip has (gesture may be partial, so it is listed apart).
FRAME_FOLDERS = ("image/left", "image/right", "time_syn", "annotation/contact_detection",
                 "annotation/phase", "annotation/step") + tuple(f"kinematic/{a}" for a in REQUIRED_ARMS)
GESTURE_FOLDER = "annotation/gesture"
CALIBRATION_FOLDER = "camera_calibration"
HAND_EYE_FOLDER = "hand_eye_calibration"
META_FILE = "meta_data.json"
#: Present while a recorder is still writing the clip; removed when the clip is finalized.
IN_PROGRESS_MARKER = ".recording_in_progress"


class Variant(enum.Enum):
    """Online clips come from the online recorder, offline ones from detached matching."""

    ONLINE = "online"
    OFFLINE = "offline"

    @classmethod
    def from_dataset_name(cls, dataset: str) -> "Variant":
        for variant in cls:
            if dataset.startswith(variant.value):
                return variant
        raise ClipFormatError(
            f"dataset folder {dataset!r} must start with 'online' or 'offline' (the variant is read from it)")


def image_folder(stream: str, variant: Variant) -> str:
    """Folder of a camera stream: the side camera is image/side online and image/side1 offline."""
    camera = CAMERAS_BY_NAME[stream]
    return camera.online_folder if variant is Variant.ONLINE else camera.offline_folder


def frame_folders(variant: Variant) -> Tuple[str, ...]:
    """Every folder a frame of ``variant`` can have a file in, the optional gesture folder aside:
    FRAME_FOLDERS, then the side camera's and kinematic/PSM3 (there only when recorded)."""
    return FRAME_FOLDERS + (image_folder("side", variant), "kinematic/PSM3")


def frame_file_suffix(folder: str) -> str:
    """A per-frame folder's file suffix: ``.png`` under image/, ``.json`` elsewhere."""
    return ".png" if folder.startswith("image/") else ".json"


# --- stamps -----------------------------------------------------------------------------------

def stamp_to_dict(stamp_ns: int) -> Dict[str, int]:
    """Integer nanoseconds -> the header-stamp dict of time_syn."""
    if stamp_ns < 0:
        raise ClipFormatError(f"negative stamp {stamp_ns} ns")
    sec, nsec = divmod(int(stamp_ns), NS_PER_S)
    return {"sec": sec, "nsec": nsec}


def stamp_from_dict(stamp: Mapping[str, Any]) -> int:
    """The header-stamp dict of time_syn -> integer nanoseconds."""
    try:
        return int(stamp["sec"]) * NS_PER_S + int(stamp["nsec"])
    except (KeyError, TypeError, ValueError, OverflowError) as err:
        raise ClipFormatError(f"not a stamp {{'sec', 'nsec'}}: {stamp!r}") from err


# --- kinematics -------------------------------------------------------------------------------

# The kinematic topics, their kinds and their places in the clip are the table of clip/topics.py
# (KINEMATIC_TOPICS: clip key -> KinematicTopic); builders, parsers and time_syn all derive from it.
JOINT_FIELDS = MessageKind.JOINT_STATE.fields
POSE_FIELDS = MessageKind.POSE.fields
TWIST_FIELDS = MessageKind.TWIST.fields


def finite_list(values: Iterable[float], what: str, length: Optional[int] = None) -> list:
    """Floats as plain Python floats (json writes the shortest round-trip repr); never NaN/Inf."""
    out = [float(v) for v in values]
    if any(not math.isfinite(v) for v in out):
        raise ClipFormatError(f"{what} holds NaN or Infinity: {out}")
    if length is not None and len(out) != length:
        raise ClipFormatError(f"{what} has {len(out)} values, expected {length}")
    return out


def _fields(sample: Mapping[str, Sequence[float]], names: Sequence[str], what: str,
            lengths: Mapping[str, int]) -> dict:
    return {n: finite_list(sample[n], f"{what}.{n}", lengths.get(n)) for n in names if n in sample}


def kinematic_record(arm: str, topics: Mapping[str, Mapping[str, Sequence[float]]],
                     measured_frequency_hz: Optional[float] = None) -> list:
    """Build kinematic/<ARM>/<i>.json from one sample per topic.

    ``topics`` maps a key of KINEMATIC_TOPICS to the sample's fields: joint states have
    position/velocity/effort, poses position (3) / orientation (4, xyzw), twists linear/angular.
    Topics that are absent are left out (readers accept a missing block).
    """
    if arm not in ALL_ARMS:
        raise ClipFormatError(f"unknown arm {arm!r}; expected one of {ALL_ARMS}")
    arm_block: Dict[str, dict] = {ArmBlock.MEASURED.value: {}, ArmBlock.SETPOINT.value: {}}
    jaw_block: Dict[str, dict] = {}
    for name, sample in topics.items():
        if name not in KINEMATIC_TOPICS:
            raise ClipFormatError(f"unknown kinematic topic {name!r}; expected one of {list(KINEMATIC_TOPICS)}")
        topic = KINEMATIC_TOPICS[name]
        what = f"{arm}.{name}"
        # Joint states take any joint count (a record may come from another dVRK setup).
        lengths = {} if topic.kind is MessageKind.JOINT_STATE else topic.group_lengths(arm)
        value = _fields(sample, topic.kind.fields, what, lengths)
        if topic.block is ArmBlock.JAW:
            jaw_block[topic.json_key] = {"position": value.get("position", [])}
        else:
            arm_block[topic.block.value][topic.json_key] = value
    measured = arm_block["measured_data"]
    if "measured_cp" in measured and "measured_cv" in measured:
        cv = measured["measured_cv"]
        measured["measured_cp"]["velocity"] = cv.get("linear", []) + cv.get("angular", [])
    record: Dict[str, Any] = {"arm": arm_block}
    if arm in PSM_ARMS:
        record["jaw"] = jaw_block
        if measured_frequency_hz is not None:
            record["measured_frequency"] = finite_list([measured_frequency_hz], "measured_frequency")[0]
    return [record]


def parse_kinematic_record(obj: Any) -> Dict[str, Any]:
    """Normalize kinematic/<ARM>/<i>.json to {"arm": {...}, "jaw": {...} or None, "measured_frequency"}.

    Accepts both placements of ``jaw``/``measured_frequency`` (beside ``arm``, as surgsync writes,
    or inside it, as released offline clips have) and missing blocks.
    """
    if not isinstance(obj, list) or len(obj) != 1 or not isinstance(obj[0], dict):
        raise ClipFormatError("a kinematic file must be a one-element list holding a dict")
    element = obj[0]
    if "arm" not in element or not isinstance(element["arm"], dict):
        raise ClipFormatError("a kinematic record must have the key 'arm'")
    arm = dict(element["arm"])
    jaw = element.get("jaw", arm.pop("jaw", None))
    frequency = element.get("measured_frequency", arm.pop("measured_frequency", None))
    return {"arm": arm, "jaw": jaw, "measured_frequency": frequency}


# --- time_syn ---------------------------------------------------------------------------------

IMAGE_STAMP_KEYS = {camera.name: camera.stamp_key for camera in CAMERAS}


def time_syn_record(image_stamps_ns: Mapping[str, int],
                    kinematic_stamps_ns: Mapping[str, Mapping[str, int]],
                    extra: Optional[Mapping[str, Any]] = None) -> dict:
    """Build time_syn/<i>.json: the header stamps of every message that went into the frame.

    ``image_stamps_ns`` has "left" (required: the master clock) and optionally "right", "side";
    ``kinematic_stamps_ns`` maps arm -> {KINEMATIC_TOPICS key: stamp_ns}. ``extra`` keys of
    surgsync's own (contact stamps, receive times, residuals) are added at the top level.
    """
    if "left" not in image_stamps_ns:
        raise ClipFormatError("time_syn needs the left image stamp (the master clock)")
    left_ns = int(image_stamps_ns["left"])

    def checked(stamp_ns: int, what: str) -> dict:
        if abs(int(stamp_ns) - left_ns) > STAMP_WINDOW_NS:
            raise ClipFormatError(
                f"{what} stamp is {(int(stamp_ns) - left_ns) / 1e9:+.3f} s from image_left_stamp; "
                "stamps must lie within 2.1 s (leave the stream out of the frame instead)")
        return stamp_to_dict(stamp_ns)

    record: Dict[str, Any] = {}
    for stream, key in IMAGE_STAMP_KEYS.items():
        if stream in image_stamps_ns:
            record[key] = checked(image_stamps_ns[stream], key)
    kin: Dict[str, dict] = {}
    for arm, stamps in kinematic_stamps_ns.items():
        arm_stamps: Dict[str, dict] = {}
        for name, stamp_ns in stamps.items():
            topic = KINEMATIC_TOPICS[name]
            arm_stamps.setdefault(topic.block.value, {})[topic.stamp_key] = checked(stamp_ns, f"{arm}.{name}")
        kin[arm] = arm_stamps
    record["Kinematics_set_1"] = kin
    if extra:
        record.update(extra)
    return record


def parse_time_syn(obj: Mapping[str, Any]) -> Dict[str, Any]:
    """time_syn/<i>.json -> {"images": {stream: ns}, "kinematics": {arm: {topic: ns}}}."""
    if not isinstance(obj, Mapping):
        raise ClipFormatError(f"time_syn must be a JSON object, got {type(obj).__name__}")
    if "image_left_stamp" not in obj:
        raise ClipFormatError("time_syn has no image_left_stamp (the master clock)")
    images = {stream: stamp_from_dict(obj[key]) for stream, key in IMAGE_STAMP_KEYS.items() if key in obj}
    kinematics: Dict[str, Dict[str, int]] = {}
    arms = obj.get("Kinematics_set_1", {})
    if not isinstance(arms, Mapping):
        raise ClipFormatError("time_syn: Kinematics_set_1 must be an object of arms")
    for arm, blocks in arms.items():
        if not isinstance(blocks, Mapping) or not all(isinstance(b, Mapping) for b in blocks.values()):
            raise ClipFormatError(f"time_syn: Kinematics_set_1.{arm} must be an object of stamp blocks")
        for topic in KINEMATIC_TABLE:
            block = blocks.get(topic.block.value, {})
            if topic.stamp_key in block:
                kinematics.setdefault(arm, {})[topic.name] = stamp_from_dict(block[topic.stamp_key])
    return {"images": images, "kinematics": kinematics}


# --- annotations and meta data ----------------------------------------------------------------

def contact_record(states: Mapping[str, int]) -> dict:
    """annotation/contact_detection/<i>.json: 0/1 per PSM1/PSM2; a PSM without a sensor is 0."""
    record = {}
    for arm in CONTACT_ARMS:
        value = states.get(arm, 0)
        if value not in (0, 1, True, False):
            raise ClipFormatError(f"contact state of {arm} must be 0 or 1, got {value!r}")
        record[arm] = int(value)
    return record


def _label(value: Optional[str], what: str) -> Optional[str]:
    if value is None:
        return None
    if not isinstance(value, str) or value == "None":
        raise ClipFormatError(f"{what} label must be an id string or null, got {value!r}")
    return value


def phase_record(phase: Optional[str] = None) -> dict:
    return {"phase": _label(phase, "phase")}


def step_record(step: Optional[str] = None) -> dict:
    return {"step": _label(step, "step")}


def gesture_record(gestures: Optional[Mapping[str, Optional[str]]] = None) -> dict:
    gestures = gestures or {}
    return {"gesture": {arm: _label(gestures.get(arm), f"{arm} gesture") for arm in CONTACT_ARMS}}


def _vocabulary_value(value: Optional[str], allowed: Sequence[str], what: str) -> Optional[str]:
    if value in (None, ""):
        return None
    if value not in allowed:
        raise ClipFormatError(f"{what} {value!r} is not in the released vocabulary {list(allowed)}")
    return value


def meta_data_record(user_id: Optional[str] = None, skill_level: Optional[str] = None,
                     case_type: Optional[str] = None, tools: Optional[Mapping[str, str]] = None,
                     failure: Sequence[Sequence[int]] = (), recovery: Sequence[Sequence[int]] = (),
                     **extra: Any) -> dict:
    """meta_data.json; ``extra`` (task, site, recorder version) is kept by raw-clip readers only."""
    tools = tools or {}

    def ranges(pairs, what):
        out = []
        for pair in pairs:
            if len(pair) != 2 or not all(isinstance(v, int) for v in pair):
                raise ClipFormatError(f"{what} must be [start_frame, end_frame] integer pairs, got {pair!r}")
            out.append([int(pair[0]), int(pair[1])])
        return out

    record = {
        "user_id": None if user_id in (None, "") else str(user_id),
        "operator_skill_level": _vocabulary_value(skill_level, SKILL_LEVELS, "skill level"),
        "case_type": _vocabulary_value(case_type, CASE_TYPES, "case type"),
        "tool": {arm: _vocabulary_value(tools.get(arm), TOOLS, f"{arm} tool") for arm in CONTACT_ARMS},
        "failure": ranges(failure, "failure"),
        "recovery": ranges(recovery, "recovery"),
    }
    record.update(extra)
    return record
