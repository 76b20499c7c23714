"""A raw clip as one HDF5 file, and that file read back (``rosrun surgsync export_hdf5.py <clip>``).

Written from the finished clip's own files (surgsync.clip.RawClip), so both hold the same frames.
Layout (format ``surgsync-clip-hdf5``, version 1; N = frames, in the clip's index order):

    attributes on /:  format, format_version, meta_data (meta_data.json text), variant
    /image/<camera>                      uint8   [N, H, W, 3]  BGR as the PNG, one chunk per frame
    /time_syn/<stem>                     int64   [N]           stamp in ns, 0 = absent from the frame
                                                               (stems: left, right, side,
                                                               <ARM>_<topic>, <PSM>_contact)
    /kinematic/<ARM>/<key>/<field>       float64 [N, k]        key as in kinematic/<ARM>/<i>.json
                                                               (measured_js, setpoint_cp,
                                                               jaw_measured_data, ...), field
                                                               position, velocity, effort,
                                                               orientation, linear, angular;
                                                               NaN where the frame lacks it
    /kinematic/<PSM>/measured_frequency  float64 [N]           Hz (0 where the frame has none)
    /annotation/contact_detection/<PSM>  int8    [N]
    /camera_calibration/<file name>      string                the file's text

This is the layout the online recorder's C++ copy (``~hdf5``, removed) wrote; the toolbox writes it
now for any clip, online or offline. A reader refuses a file of another format or version.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import os
import pathlib
import sys
from typing import Dict, List, Mapping, Optional, Sequence

import numpy as np

from . import schema
from .errors import ClipError, ClipFormatError
from .reader import RawClip

FORMAT = "surgsync-clip-hdf5"
FORMAT_VERSION = 1
DEFAULT_FILE = "clip.h5"
KINEMATIC_BLOCKS = ("measured_data", "setpoint_data")


def _h5py():
    try:
        import h5py
    except ImportError as err:  # python3-h5py (deps/debian-packages.txt)
        raise ClipError(f"h5py is not installed ({err}): apt install python3-h5py") from err
    return h5py


def flatten_kinematics(record) -> Dict[str, List[float]]:
    """A kinematic/<ARM>/<i>.json record -> {"<key>/<field>": values} ("jaw_measured_data/position")."""
    element = record[0]
    flat: Dict[str, List[float]] = {}
    for block in KINEMATIC_BLOCKS:
        for key, fields in (element.get("arm", {}).get(block) or {}).items():
            for field, values in fields.items():
                flat[f"{key}/{field}"] = values
    for key, fields in (element.get("jaw") or {}).items():
        for field, values in fields.items():
            flat[f"jaw_{key}/{field}"] = values
    return flat


def _frame_stamps(parsed: Mapping) -> Dict[str, int]:
    """stem -> stamp_ns of one frame's time_syn (cameras, kinematic topics, contact)."""
    stamps = dict(parsed["images"])
    for arm, topics in parsed["kinematics"].items():
        for topic, stamp_ns in topics.items():
            stamps[f"{arm}_{topic}"] = stamp_ns
    for arm, stamp in ((parsed.get("raw") or {}).get("contact_stamps") or {}).items():
        stamps[f"{arm}_contact"] = schema.stamp_from_dict(stamp)
    return stamps


@dataclasses.dataclass
class _Columns:
    """Per-frame values gathered before they are written (one dataset each)."""

    frames: int
    stamps: Dict[str, np.ndarray] = dataclasses.field(default_factory=dict)
    kinematics: Dict[str, np.ndarray] = dataclasses.field(default_factory=dict)  # "<ARM>/<key>/<field>"
    frequency: Dict[str, np.ndarray] = dataclasses.field(default_factory=dict)
    contact: Dict[str, np.ndarray] = dataclasses.field(default_factory=dict)

    def put_kinematics(self, where: str, position: int, values: Sequence[float]) -> None:
        column = self.kinematics.get(where)
        if column is None:
            column = self.kinematics[where] = np.full((self.frames, len(values)), np.nan)
        if len(values) != column.shape[1]:
            raise ClipFormatError(f"kinematic {where} has {len(values)} values in frame position {position}, "
                                  f"{column.shape[1]} before")
        column[position] = values


def _gather(clip: RawClip) -> _Columns:
    columns = _Columns(len(clip))
    arms = clip.arms()
    for position, index in enumerate(clip.indices):
        for stem, stamp_ns in _frame_stamps(clip.time_syn(index)).items():
            columns.stamps.setdefault(stem, np.zeros(columns.frames, dtype=np.int64))[position] = stamp_ns
        for arm in arms:
            record = clip._json(f"kinematic/{arm}/{int(index)}.json")  # the file as written, not normalized
            for path, values in flatten_kinematics(record).items():
                columns.put_kinematics(f"{arm}/{path}", position, values)
            if arm in schema.PSM_ARMS:
                hz = record[0].get("measured_frequency") or 0.0
                columns.frequency.setdefault(arm, np.zeros(columns.frames))[position] = float(hz)
        for arm, value in clip.contact(index).items():
            columns.contact.setdefault(arm, np.zeros(columns.frames, dtype=np.int8))[position] = int(value)
    return columns


def _write_images(h5, clip: RawClip) -> None:
    """One chunk per frame, written frame by frame: memory stays one image per camera."""
    for camera in clip.streams():
        dataset = None
        for position, index in enumerate(clip.indices):
            image = clip.read_image(camera, index)
            if image.dtype != np.uint8 or image.ndim != 3 or image.shape[2] != 3:
                raise ClipFormatError(f"{clip.image_path(camera, index)} is not an 8-bit BGR image")
            if dataset is None:
                shape = (len(clip),) + image.shape
                dataset = h5.create_dataset(f"image/{camera}", shape=shape, dtype=np.uint8,
                                            chunks=(1,) + image.shape)
            elif image.shape != dataset.shape[1:]:
                raise ClipFormatError(f"{clip.image_path(camera, index)} differs in size from the first frame")
            dataset[position] = image


def export_clip(clip_path, out=None) -> pathlib.Path:
    """Write the clip as HDF5 (default <clip>/clip.h5) through a temp file; returns the path."""
    h5py = _h5py()
    clip = RawClip(clip_path)
    if clip.in_progress:
        raise ClipError(f"{clip.path} is still being recorded (or was cut off): finish or repair it first")
    if not clip.indices:
        raise ClipError(f"{clip.path} has no frames (time_syn/ is empty)")
    out = pathlib.Path(out) if out is not None else clip.path / DEFAULT_FILE
    columns = _gather(clip)
    meta_text = (clip.path / schema.META_FILE).read_text() if (clip.path / schema.META_FILE).is_file() else "{}"
    tmp = out.with_name(f".{out.name}.tmp")
    try:
        with h5py.File(tmp, "w") as h5:
            h5.attrs.update({"format": FORMAT, "format_version": FORMAT_VERSION, "meta_data": meta_text,
                             "variant": clip.variant.value})
            _write_images(h5, clip)
            for stem, values in sorted(columns.stamps.items()):
                h5.create_dataset(f"time_syn/{stem}", data=values)
            for where, values in sorted(columns.kinematics.items()):
                h5.create_dataset(f"kinematic/{where}", data=values)
            for arm, values in sorted(columns.frequency.items()):
                h5.create_dataset(f"kinematic/{arm}/measured_frequency", data=values)
            for arm, values in sorted(columns.contact.items()):
                h5.create_dataset(f"annotation/contact_detection/{arm}", data=values)
            calibration = clip.path / schema.CALIBRATION_FOLDER
            for path in sorted(calibration.iterdir()) if calibration.is_dir() else []:
                if path.is_file():
                    h5.create_dataset(f"camera_calibration/{path.name}", data=path.read_text())
        os.replace(tmp, out)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return out


class Hdf5Clip:
    """A clip.h5 opened for reading (a context manager); datasets are read on access."""

    def __init__(self, path):
        h5py = _h5py()
        self.path = pathlib.Path(path)
        try:
            self._h5 = h5py.File(self.path, "r")
        except OSError as err:
            raise ClipError(f"{self.path}: cannot be opened as HDF5 ({err})") from err
        attrs = self._h5.attrs
        found = attrs.get("format")
        found = found.decode() if isinstance(found, bytes) else found
        if found != FORMAT:
            self.close()
            raise ClipFormatError(f"{self.path}: format {found!r}, not {FORMAT!r}")
        self.format_version = int(attrs.get("format_version", -1))
        if self.format_version != FORMAT_VERSION:
            self.close()
            raise ClipFormatError(f"{self.path}: format version {self.format_version}; this reader reads "
                                  f"version {FORMAT_VERSION} (surgsync.clip.hdf5)")

    def __enter__(self) -> "Hdf5Clip":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        self._h5.close()

    @property
    def frames(self) -> int:
        return int(self._h5["time_syn/left"].shape[0])

    @property
    def meta(self) -> dict:
        return json.loads(self._h5.attrs["meta_data"])

    @property
    def variant(self) -> str:
        return str(self._h5.attrs.get("variant", ""))

    def cameras(self) -> List[str]:
        return sorted(self._h5["image"]) if "image" in self._h5 else []

    def image(self, camera: str, position: int) -> np.ndarray:
        return self._h5[f"image/{camera}"][position]

    def stamps_ns(self, stem: str) -> np.ndarray:
        """time_syn stamps of one stream (stems: left, PSM1_measured_js, PSM1_contact, ...), 0 = absent."""
        return self._h5[f"time_syn/{stem}"][()]

    def stamp_stems(self) -> List[str]:
        return sorted(self._h5["time_syn"])

    def kinematics(self, arm: str) -> Dict[str, np.ndarray]:
        """"<key>/<field>" -> [N, k] values (measured_frequency: [N]) of one arm."""
        found: Dict[str, np.ndarray] = {}
        self._h5[f"kinematic/{arm}"].visititems(
            lambda name, item: found.__setitem__(name, item[()]) if hasattr(item, "shape") else None)
        return found

    def contact(self, arm: str) -> np.ndarray:
        return self._h5[f"annotation/contact_detection/{arm}"][()]

    def calibration_files(self) -> Dict[str, str]:
        group = self._h5.get("camera_calibration")
        if group is None:
            return {}
        return {name: (v.decode() if isinstance(v, bytes) else str(v))
                for name, v in ((name, group[name][()]) for name in group)}


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog="export_hdf5.py", description="A raw clip as one HDF5 file "
                                     f"({FORMAT} version {FORMAT_VERSION}; layout: surgsync.clip.hdf5)")
    parser.add_argument("clip", type=pathlib.Path, help="a finished clip folder")
    parser.add_argument("--out", type=pathlib.Path, default=None, help=f"output file (default <clip>/{DEFAULT_FILE})")
    args = parser.parse_args(argv)
    try:
        out = export_clip(args.clip, args.out)
        with Hdf5Clip(out) as h5:
            frames, cameras = h5.frames, h5.cameras()
    except (ClipError, OSError) as err:
        print(f"export_hdf5: error: {err}", file=sys.stderr)
        return 1
    print(f"export_hdf5: wrote {out}: {frames} frames, cameras {', '.join(cameras) or 'none'}")
    return 0
