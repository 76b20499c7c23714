"""Check a clip against every **must** rule of the raw clip format.

``validate_clip`` returns findings with stable codes instead of printing, so tests and tools decide
what to do with them. ``rosrun surgsync validate_clip.py <clip>`` (or ``python3 -m surgsync.clip
<clip>``) prints a report and exits 1 on errors.
"""
from __future__ import annotations

import argparse
import enum
import math
import pathlib
import re
import struct
import sys
from typing import Dict, Iterable, List, NamedTuple, Optional

from . import annotations, schema
from .annotations import AnnotationKind
from .calibration import read_camera_yaml
from .errors import ClipError, ClipFormatError
from .io import read_json
from .order import index_gap_problem, stamp_order_problem

_INDEX_NAME = re.compile(r"^(0|[1-9][0-9]*)\.(json|png)$")
_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
_PNG_END = b"\x00\x00\x00\x00IEND\xaeB`\x82"  # the IEND chunk: length 0, type, CRC


class Severity(enum.Enum):
    ERROR = "error"
    WARNING = "warning"


class ValidationIssue(NamedTuple):
    severity: Severity
    code: str
    message: str

    def __str__(self) -> str:
        return f"{self.severity.value}: {self.code}: {self.message}"


class _Findings:
    def __init__(self):
        self.issues: List[ValidationIssue] = []
        self._seen: Dict[str, int] = {}

    def add(self, code: str, message: str, severity: Severity = Severity.ERROR, limit: int = 5) -> None:
        """Record a finding; a code repeated over many frames is reported ``limit`` times then summed."""
        count = self._seen.get(code, 0) + 1
        self._seen[code] = count
        if count <= limit:
            self.issues.append(ValidationIssue(severity, code, message))
        elif count == limit + 1:
            self.issues.append(ValidationIssue(severity, code, "further occurrences not listed"))


def png_header(path: pathlib.Path):
    """(width, height, bit_depth, colour_type) from the IHDR chunk, without decoding the image.

    The file must also end in the IEND chunk: a PNG cut short (full disk, interrupted copy) fails.
    """
    with open(path, "rb") as handle:
        head = handle.read(33)
        handle.seek(0, 2)
        size = handle.tell()
        handle.seek(max(0, size - len(_PNG_END)))
        tail = handle.read()
    if len(head) < 33 or head[:8] != _PNG_SIGNATURE or head[12:16] != b"IHDR":
        raise ClipFormatError(f"{path} is not a PNG file")
    if tail != _PNG_END:
        raise ClipFormatError(f"{path} is cut short (no IEND chunk at its end)")
    width, height, depth, colour = struct.unpack(">IIBB", head[16:26])
    return width, height, depth, colour


def _check_folder_names(clip: pathlib.Path, folder: str, out: _Findings) -> List[int]:
    directory = clip / folder
    indices = []
    for entry in directory.iterdir():
        if entry.name.startswith(".") and entry.name.endswith(".tmp"):
            out.add("E_PARTIAL_FILE", f"{folder}/{entry.name}: a partial file was left behind")
        elif _INDEX_NAME.match(entry.name):
            indices.append(int(entry.name.split(".")[0]))
        elif entry.stem.isdigit():
            out.add("E_PADDED_INDEX", f"{folder}/{entry.name}: frame indices must be unpadded decimals")
    return sorted(indices)


def _check_kinematics(clip: pathlib.Path, arm: str, index: int, out: _Findings) -> None:
    path = clip / "kinematic" / arm / f"{index}.json"
    try:
        record = schema.parse_kinematic_record(read_json(path))
    except (ValueError, ClipFormatError) as err:
        out.add("E_KINEMATIC_FORMAT", f"kinematic/{arm}/{index}.json: {err}")
        return
    if any(not math.isfinite(v) for v in _leaves(record)):
        out.add("E_NON_FINITE", f"kinematic/{arm}/{index}.json holds NaN or Infinity")
    for topic in schema.KINEMATIC_TABLE:
        values = topic.values_in(record)
        if topic.kind is schema.MessageKind.POSE and values is not None and len(values.get("orientation", [])) != 4:
            out.add("E_QUATERNION", f"kinematic/{arm}/{index}.json: a quaternion must have 4 entries")
    joints = (schema.KINEMATIC_TOPICS["measured_js"].values_in(record) or {}).get("position")
    if joints is not None and len(joints) != schema.JOINT_COUNT[arm]:
        out.add("W_JOINT_COUNT", f"kinematic/{arm}/{index}.json: {len(joints)} joints, expected "
                f"{schema.JOINT_COUNT[arm]}", Severity.WARNING)


def _leaves(obj):
    if isinstance(obj, dict):
        for value in obj.values():
            yield from _leaves(value)
    elif isinstance(obj, list):
        for value in obj:
            yield from _leaves(value)
    elif isinstance(obj, float):
        yield obj


def _check_time_syn(clip: pathlib.Path, index: int, out: _Findings) -> Optional[int]:
    try:
        raw = read_json(clip / "time_syn" / f"{index}.json")
        parsed = schema.parse_time_syn(raw)
    except (ValueError, ClipFormatError) as err:
        out.add("E_TIME_SYN", f"time_syn/{index}.json: {err}")
        return None
    left_ns = parsed["images"]["left"]
    stamps = [(f"image {s}", ns) for s, ns in parsed["images"].items()]
    stamps += [(f"{arm}.{topic}", ns) for arm, topics in parsed["kinematics"].items()
               for topic, ns in topics.items()]
    for name, ns in stamps:
        if abs(ns - left_ns) > schema.STAMP_WINDOW_NS:
            out.add("E_STAMP_WINDOW", f"time_syn/{index}.json: {name} is {(ns - left_ns) / 1e9:+.3f} s "
                    "from image_left_stamp (limit 2.1 s)")
        if ns == 0:
            out.add("E_ZERO_STAMP", f"time_syn/{index}.json: {name} has stamp 0 (invalid dVRK data)")
    return left_ns


#: The finding code of each annotation folder's format problems.
_ANNOTATION_CODES = {AnnotationKind.CONTACT: "E_CONTACT", AnnotationKind.PHASE: "E_LABEL",
                     AnnotationKind.STEP: "E_LABEL", AnnotationKind.GESTURE: "E_LABEL"}


def _check_annotations(clip: pathlib.Path, index: int, out: _Findings) -> None:
    # Parsed by clip/annotations.py, as the reader and the annotation tool parse them. A missing
    # file is not checked here: E_MISSING_FOLDER and E_INDEX_MISMATCH report it.
    for kind, code in _ANNOTATION_CODES.items():
        path = kind.path(clip, index)
        relative = f"{kind.folder}/{index}.json"
        try:
            annotations.parse(kind, read_json(path))
        except FileNotFoundError:
            continue
        except (OSError, ValueError, ClipFormatError) as err:
            out.add(code, f"{relative}: {err}")


def _check_meta(clip: pathlib.Path, out: _Findings) -> None:
    path = clip / schema.META_FILE
    if not path.exists():
        out.add("E_META", "meta_data.json is missing")
        return
    try:
        meta = read_json(path)
    except ValueError as err:
        out.add("E_META", f"meta_data.json: {err}")
        return
    if not isinstance(meta, dict):
        out.add("E_META", "meta_data.json must be a JSON object")
        return
    for key in ("operator_skill_level", "case_type"):
        if key not in meta or not (meta[key] is None or isinstance(meta[key], str)):
            out.add("E_META", f"meta_data.json: {key} must be a string or null")
    tools = meta.get("tool")
    if not isinstance(tools, dict) or any(
            arm not in tools or not (tools[arm] is None or isinstance(tools[arm], str)) for arm in schema.CONTACT_ARMS):
        out.add("E_META", "meta_data.json: tool.PSM1 and tool.PSM2 must be strings or null")
    for key in ("failure", "recovery"):
        pairs = meta.get(key)
        if not isinstance(pairs, list) or any(
                not isinstance(p, list) or len(p) != 2 or not all(isinstance(v, int) for v in p) for p in pairs):
            out.add("E_META", f"meta_data.json: {key} must be a list of [start_frame, end_frame] integer pairs")


def _check_clip_folder(clip: pathlib.Path, out: _Findings) -> schema.Variant:
    """The clip's place and state: dataset folder name (the variant), index, in-progress marker."""
    try:
        variant = schema.Variant.from_dataset_name(clip.parent.name)
    except ClipFormatError as err:
        out.add("E_DATASET_NAME", str(err))
        variant = schema.Variant.ONLINE
    if not clip.name.isdigit():
        out.add("E_CLIP_INDEX", f"clip folder name {clip.name!r} must be a decimal integer")
    if (clip / schema.IN_PROGRESS_MARKER).exists():
        out.add("E_IN_PROGRESS", "the clip was not finalized (recording still running or cut short)")
    return variant


def _check_frame_folders(clip: pathlib.Path, variant: schema.Variant, out: _Findings) -> Dict[str, List[int]]:
    """The frame indices of every per-frame folder present; each must hold time_syn/'s frames."""
    side = schema.image_folder("side", variant)
    wrong_side = schema.image_folder("side", schema.Variant.ONLINE if variant is schema.Variant.OFFLINE
                                     else schema.Variant.OFFLINE)
    if (clip / wrong_side).is_dir():
        out.add("E_SIDE_FOLDER", f"the {variant.value} variant names the side camera {side}, not {wrong_side}")
    folders = list(schema.FRAME_FOLDERS) + [f for f in (side,) if (clip / f).is_dir()]
    indices_by_folder = {}
    for folder in folders:
        if not (clip / folder).is_dir():
            out.add("E_MISSING_FOLDER", f"{folder}/ is missing")
            continue
        indices_by_folder[folder] = _check_folder_names(clip, folder, out)
    reference = indices_by_folder.get("time_syn", [])
    for problem in index_gap_problem(reference):
        out.add("E_INDEX_GAP", problem)
    for folder, indices in indices_by_folder.items():
        if indices != reference:
            missing = sorted(set(reference) - set(indices))[:5]
            extra = sorted(set(indices) - set(reference))[:5]
            out.add("E_INDEX_MISMATCH", f"{folder}/ holds other frames than time_syn/ (missing {missing}, "
                    f"extra {extra})")
    if (clip / schema.GESTURE_FOLDER).is_dir():
        extra = set(_check_folder_names(clip, schema.GESTURE_FOLDER, out)) - set(reference)
        if extra:
            out.add("E_INDEX_MISMATCH", f"{schema.GESTURE_FOLDER}/ has frames not in time_syn/: {sorted(extra)[:5]}")
    return indices_by_folder


def _check_calibration(clip: pathlib.Path, out: _Findings) -> Dict[str, tuple]:
    """Camera and hand-eye calibration; returns camera -> (width, height) of its calibration."""
    sizes = {}
    for camera in ("left", "right"):
        yaml_path = clip / schema.CALIBRATION_FOLDER / f"{camera}.yaml"
        if not yaml_path.exists():
            out.add("E_CALIBRATION", f"{schema.CALIBRATION_FOLDER}/{camera}.yaml is missing")
            continue
        try:
            calib = read_camera_yaml(yaml_path)
            sizes[camera] = (calib.width, calib.height)
            text = yaml_path.read_text()
            if "R_stereo" not in text or "T_stereo" not in text:
                out.add("E_CALIBRATION", f"{camera}.yaml lacks R_stereo/T_stereo (the toolbox rejects it)")
        except ClipError as err:
            out.add("E_CALIBRATION", str(err))
    if not (clip / schema.HAND_EYE_FOLDER).is_dir():
        out.add("E_HAND_EYE", f"{schema.HAND_EYE_FOLDER}/ must exist (it may be empty)")
    return sizes


def _check_frames(clip: pathlib.Path, indices_by_folder: Dict[str, List[int]], out: _Findings) -> None:
    """Each frame's time_syn, kinematics and annotations; left stamps must go forward."""
    stamped_indices, left_stamps_ns = [], []
    for index in indices_by_folder.get("time_syn", []):
        left_ns = _check_time_syn(clip, index, out)
        if left_ns is not None:
            stamped_indices.append(index)
            left_stamps_ns.append(left_ns)
        for arm in schema.REQUIRED_ARMS:
            if index in indices_by_folder.get(f"kinematic/{arm}", []):
                _check_kinematics(clip, arm, index, out)
        _check_annotations(clip, index, out)
    for problem in stamp_order_problem(stamped_indices, left_stamps_ns):
        out.add("E_STAMP_ORDER", problem)


def _check_images(clip: pathlib.Path, variant: schema.Variant, indices_by_folder: Dict[str, List[int]],
                  sizes: Dict[str, tuple], out: _Findings) -> None:
    """PNG headers: 8-bit 3-channel, one size per camera, the size its calibration states."""
    for folder in ("image/left", "image/right", schema.image_folder("side", variant)):
        camera = folder.split("/")[1]
        first = None
        for index in indices_by_folder.get(folder, []):
            try:
                width, height, depth, colour = png_header(clip / folder / f"{index}.png")
            except (OSError, ClipFormatError) as err:
                out.add("E_IMAGE_FORMAT", str(err))
                continue
            if depth != 8 or colour != 2:
                out.add("E_IMAGE_FORMAT", f"{folder}/{index}.png must be 8-bit 3-channel (got depth "
                        f"{depth}, colour type {colour})")
            first = first or (width, height)
            if (width, height) != first:
                out.add("E_IMAGE_SIZE", f"{folder}/{index}.png is {width}x{height}, earlier frames {first}")
            if camera in sizes and (width, height) != sizes[camera]:
                out.add("E_IMAGE_SIZE", f"{folder}/{index}.png is {width}x{height} but {camera}.yaml says "
                        f"{sizes[camera][0]}x{sizes[camera][1]}")


def validate_clip(path, check_images: bool = True) -> List[ValidationIssue]:
    """Every finding for the clip at ``path`` (empty list: the clip follows the format)."""
    clip = pathlib.Path(path)
    out = _Findings()
    if not clip.is_dir():
        out.add("E_NOT_A_CLIP", f"{clip} is not a folder")
        return out.issues
    variant = _check_clip_folder(clip, out)
    indices_by_folder = _check_frame_folders(clip, variant, out)
    sizes = _check_calibration(clip, out)
    _check_meta(clip, out)
    _check_frames(clip, indices_by_folder, out)
    if check_images:
        _check_images(clip, variant, indices_by_folder, sizes, out)
    return out.issues


def errors(issues: Iterable[ValidationIssue]) -> List[ValidationIssue]:
    return [i for i in issues if i.severity is Severity.ERROR]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description="Check clips against the raw clip format.")
    parser.add_argument("clips", nargs="+", help="clip folders <data_root>/<dataset>/<index>")
    parser.add_argument("--no-images", action="store_true", help="skip the PNG header checks")
    args = parser.parse_args(argv)
    status = 0
    for clip in args.clips:
        issues = validate_clip(clip, check_images=not args.no_images)
        for issue in issues:
            print(f"{clip}: {issue}")
        n_errors = len(errors(issues))
        print(f"{clip}: {'valid' if not n_errors else f'{n_errors} errors'}"
              f"{f', {len(issues) - n_errors} warnings' if len(issues) - n_errors else ''}")
        status = status or (1 if n_errors else 0)
    return status


if __name__ == "__main__":
    sys.exit(main())
