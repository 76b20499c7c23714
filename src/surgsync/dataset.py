"""Load clips for training and analysis: typed frame records, kinematics as named-field arrays.

    from surgsync.dataset import open_dataset
    data = open_dataset("/data/online_lab/3", arms=["PSM1"], cameras=["left"])
    frame = data[0]                      # FrameRecord
    frame.images["left"]                 # BGR uint8, read from disk on first access
    frame.kinematics["PSM1"]["measured_cp.position"]   # (3,) float64, NaN where absent
    data.export_kinematics("psm1.csv")   # one row per frame (parquet with pyarrow, if importable)

``open_dataset`` takes a clip folder or a data root (every clip of every online*/offline* dataset,
in order). Datasets follow the PyTorch map-style protocol (``__len__``, ``__getitem__``) so a
``torch.utils.data.DataLoader`` takes them as they are; torch itself is imported only by
``as_torch_dataset``. Run ``python3 -m surgsync.dataset <clip> --export out.csv`` from a shell.
"""
from __future__ import annotations

import argparse
import bisect
import csv
import dataclasses
import pathlib
import sys
from typing import Any, Callable, Dict, Iterator, List, Mapping, NamedTuple, Optional, Sequence

import numpy as np

from .clip import RawClip, schema
from .clip.errors import ClipError
from .clip.order import frame_order_problems

CAMERAS = ("left", "right", "side")


class KinematicField(NamedTuple):
    """One named field of an arm's kinematic record: ``<topic>.<component>``, e.g. measured_cp.position."""

    name: str
    topic: str        # key of schema.KINEMATIC_TOPICS
    component: str    # position, velocity, effort, orientation, linear, angular
    length: int

    @property
    def row(self) -> schema.KinematicTopic:
        """The topic table's row of this field."""
        return schema.KINEMATIC_TOPICS[self.topic]


def kinematic_fields(arm: str) -> List[KinematicField]:
    """Every field an arm's records have, derived from the topic table (clip/topics.py)."""
    fields = []
    for topic in schema.topics_of(arm):
        # The clip keeps only the jaw's position (kinematic_record drops velocity and effort).
        components = ("position",) if topic.block is schema.ArmBlock.JAW else topic.kind.fields
        lengths = topic.group_lengths(arm)
        fields += [KinematicField(f"{topic.name}.{c}", topic.name, c, lengths[c]) for c in components]
    return fields


def select_fields(arm: str, names: Optional[Sequence[str]]) -> List[KinematicField]:
    available = kinematic_fields(arm)
    if names is None:
        return available
    by_name = {f.name: f for f in available}
    unknown = [n for n in names if n not in by_name]
    if unknown:
        raise ClipError(f"unknown kinematic field(s) {unknown} for {arm}; available: {', '.join(by_name)}")
    return [by_name[n] for n in names]


def kinematic_dtype(fields: Sequence[KinematicField]) -> np.dtype:
    return np.dtype([(f.name, np.float64, (f.length,)) for f in fields])


def kinematic_values(record: Mapping[str, Any], fields: Sequence[KinematicField]) -> np.ndarray:
    """A parsed kinematic record (schema.parse_kinematic_record) as one structured value; NaN where absent."""
    value = np.full((), np.nan, dtype=kinematic_dtype(fields))
    for field in fields:
        numbers = (field.row.values_in(record) or {}).get(field.component)
        if numbers is not None and len(numbers) == field.length:
            value[field.name] = numbers
    return value


class LazyImages(Mapping):
    """Camera name -> image, read on first access and kept for the record's lifetime."""

    def __init__(self, clip: RawClip, index: int, cameras: Sequence[str]):
        self._clip, self._index, self._cameras = clip, index, tuple(cameras)
        self._loaded: Dict[str, np.ndarray] = {}

    def __getitem__(self, camera: str) -> np.ndarray:
        if camera not in self._cameras:
            raise KeyError(f"camera {camera!r} not selected (selected: {list(self._cameras)})")
        if camera not in self._loaded:
            self._loaded[camera] = self._clip.read_image(camera, self._index)
        return self._loaded[camera]

    def __iter__(self) -> Iterator[str]:
        return iter(self._cameras)

    def __len__(self) -> int:
        return len(self._cameras)

    def path(self, camera: str) -> pathlib.Path:
        return self._clip.image_path(camera, self._index)


@dataclasses.dataclass(frozen=True)
class FrameRecord:
    clip: pathlib.Path
    index: int
    #: Header stamps in ns: "left" (master clock), "right", "side", "<ARM>/<topic>".
    stamps_ns: Dict[str, int]
    images: LazyImages
    #: Per arm, one structured value with the selected fields (see kinematic_fields).
    kinematics: Dict[str, np.ndarray]
    contact: Optional[Dict[str, int]]
    phase: Optional[str]
    step: Optional[str]
    gesture: Optional[Dict[str, Optional[str]]]


class ClipDataset:
    """Frames of one clip, with the arms, cameras and kinematic fields selected."""

    def __init__(self, path, arms: Optional[Sequence[str]] = None, cameras: Optional[Sequence[str]] = None,
                 fields: Optional[Sequence[str]] = None, annotations: bool = True,
                 transform: Optional[Callable[[FrameRecord], Any]] = None):
        self.clip = RawClip(path)
        if self.clip.in_progress:
            raise ClipError(f"{self.clip.path} is still being recorded ({schema.IN_PROGRESS_MARKER} exists)")
        available_arms = self.clip.arms()
        self.arms = tuple(arms) if arms is not None else tuple(available_arms)
        missing = [a for a in self.arms if a not in available_arms]
        if missing:
            raise ClipError(f"{self.clip.path} has no kinematics for {missing} (it has {available_arms})")
        streams = self.clip.streams()
        self.cameras = tuple(cameras) if cameras is not None else tuple(streams)
        missing = [c for c in self.cameras if c not in streams]
        if missing:
            raise ClipError(f"{self.clip.path} has no images of {missing} (it has {streams})")
        self.fields = {arm: select_fields(arm, fields) for arm in self.arms}
        self.annotations = annotations
        #: Index gaps and left stamps going back (the validator rejects such a clip): main() warns.
        self.order_problems = frame_order_problems(self.clip)
        self.transform = transform
        self.indices = self.clip.indices

    def __len__(self) -> int:
        return len(self.indices)

    def __iter__(self) -> Iterator[Any]:
        for position in range(len(self)):
            yield self[position]

    def __getitem__(self, position: int) -> Any:
        if not -len(self) <= position < len(self):
            raise IndexError(f"frame {position} out of range for {len(self)} frames")
        record = self.record(self.indices[position])
        return self.transform(record) if self.transform else record

    def record(self, index: int) -> FrameRecord:
        """The record of frame ``index`` (the file index, not the position)."""
        clip = self.clip
        parsed = clip.time_syn(index)
        stamps = dict(parsed["images"])
        for arm, topics in parsed["kinematics"].items():
            stamps.update({f"{arm}/{topic}": stamp_ns for topic, stamp_ns in topics.items()})
        kinematics = {arm: kinematic_values(clip.kinematics(arm, index), self.fields[arm]) for arm in self.arms}
        notes = (clip.contact(index), clip.phase(index), clip.step(index), clip.gesture(index)) \
            if self.annotations else (None, None, None, None)
        return FrameRecord(clip.path, index, stamps, LazyImages(clip, index, self.cameras), kinematics, *notes)

    def kinematics_array(self, arm: str) -> np.ndarray:
        """All frames of one arm as a structured array of shape (frames,)."""
        fields = self.fields[arm]
        return np.array([kinematic_values(self.clip.kinematics(arm, i), fields) for i in self.indices],
                        dtype=kinematic_dtype(fields))

    def kinematics_table(self) -> Dict[str, np.ndarray]:
        """Column name -> values over frames: frame, left_stamp_ns, then <ARM>.<field>.<k>."""
        columns: Dict[str, np.ndarray] = {
            "frame": np.asarray(self.indices, dtype=np.int64),
            "left_stamp_ns": np.asarray([self.clip.time_syn(i)["images"]["left"] for i in self.indices],
                                        dtype=np.int64)}
        for arm in self.arms:
            values = self.kinematics_array(arm)
            for field in self.fields[arm]:
                for k in range(field.length):
                    columns[f"{arm}.{field.name}.{k}"] = values[field.name][:, k]
        return columns

    def export_kinematics(self, path, file_format: Optional[str] = None) -> pathlib.Path:
        """Write the kinematics table to CSV, or parquet when pyarrow is importable."""
        path = pathlib.Path(path)
        file_format = file_format or path.suffix.lstrip(".").lower()
        table = self.kinematics_table()
        if file_format == "csv":
            names = list(table)
            with open(path, "w", newline="") as handle:
                writer = csv.writer(handle)
                writer.writerow(names)
                for row in zip(*(table[n] for n in names)):
                    writer.writerow([repr(float(v)) if isinstance(v, np.floating) else int(v) for v in row])
        elif file_format == "parquet":
            try:
                import pyarrow
                import pyarrow.parquet
            except ImportError as err:
                raise ClipError("parquet export needs pyarrow, which is not installed; export to .csv") from err
            pyarrow.parquet.write_table(pyarrow.table(table), path)
        else:
            raise ClipError(f"unknown export format {file_format!r}: use a .csv or .parquet file name")
        return path

    def as_torch_dataset(self):
        return _torch_wrapper(self)


class DataRootDataset:
    """Every clip of a data root in order, as one sequence of frames."""

    def __init__(self, root, **options):
        from .process.pipeline import find_clips
        paths = [p for p in find_clips(root) if not (p / schema.IN_PROGRESS_MARKER).exists()]
        if not paths:
            raise ClipError(f"no finished clips under {root} (expected <root>/<online*|offline*>/<index>/)")
        self.clips = [ClipDataset(p, **options) for p in paths]
        self._starts = list(np.cumsum([0] + [len(c) for c in self.clips]))

    def __len__(self) -> int:
        return int(self._starts[-1])

    def __getitem__(self, position: int) -> Any:
        if position < 0:
            position += len(self)
        if not 0 <= position < len(self):
            raise IndexError(f"frame {position} out of range for {len(self)} frames")
        clip = bisect.bisect_right(self._starts, position) - 1
        return self.clips[clip][position - self._starts[clip]]

    def __iter__(self) -> Iterator[Any]:
        for clip in self.clips:
            yield from clip

    def as_torch_dataset(self):
        return _torch_wrapper(self)


def _torch_wrapper(dataset):
    """A torch.utils.data.Dataset subclass around ``dataset`` (imports torch, only here)."""
    try:
        from torch.utils.data import Dataset
    except ImportError as err:
        raise ClipError("as_torch_dataset needs torch, which is not installed; the dataset itself already "
                        "works with any loader that uses len() and indexing") from err

    class TorchDataset(Dataset):
        def __len__(self):
            return len(dataset)

        def __getitem__(self, position):
            return dataset[position]

    return TorchDataset()


def open_dataset(path, **options):
    """A ClipDataset for a clip folder, a DataRootDataset for a data root; options as ClipDataset's."""
    path = pathlib.Path(path)
    if not path.is_dir():
        raise ClipError(f"{path} is not a folder")
    return ClipDataset(path, **options) if (path / "time_syn").is_dir() else DataRootDataset(path, **options)


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog="python3 -m surgsync.dataset",
                                     description="Summarize a clip or export its kinematics.")
    parser.add_argument("clip")
    parser.add_argument("--export", metavar="FILE", help="write the kinematics table (.csv or .parquet)")
    parser.add_argument("--arms", help="comma-separated arms (default: all)")
    parser.add_argument("--fields", help="comma-separated fields, e.g. measured_cp.position,jaw_measured_js.position")
    args = parser.parse_args(argv)
    split = lambda text: [s for s in text.split(",") if s] if text else None  # noqa: E731
    try:
        data = ClipDataset(args.clip, arms=split(args.arms), fields=split(args.fields), annotations=False)
        for problem in data.order_problems:
            print(f"dataset: warning: {data.clip.path}: {problem} (the validator rejects it)", file=sys.stderr)
        if args.export:
            print(f"wrote {data.export_kinematics(args.export)} ({len(data)} frames)")
        else:
            print(f"{data.clip.path}: {len(data)} frames, arms {list(data.arms)}, cameras {list(data.cameras)}")
    except ClipError as err:
        print(f"dataset: error: {err}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
