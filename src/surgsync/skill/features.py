"""Per-frame feature streams of a clip, read through surgsync.dataset, and their segments.

- kinematics (14-D): both PSMs' tool-tip positions (measured_cp, 2 x 3, m), measured Cartesian
  velocities (measured_cv linear, 2 x 3, m/s) and jaw openings (jaw measured_js, 2 x 1, rad);
  a frame without a sample of a stream keeps the previous frame's value (zeros before the first);
- gestures (14-D): one-hot of the 14 JIGSAWS gestures (G1..G15 without G7) of either PSM where
  the clip has gesture annotations, zeros where it has none (the simulated study has none);
- visual (2048-D for ResNet-101): global-average-pooled ResNet features of the left images,
  only with a checkpoint (no weights are downloaded), cached per clip in
  ``<clip>/preprocess/skill_visual/<arch>_<checkpoint digest>.npy``.

Segments: runs of equal phase, step or gesture labels (the first kind a clip annotates), else
windows of ``window_frames``; the model trains on random crops and scores whole clips.
"""
from __future__ import annotations

import dataclasses
import hashlib
import pathlib
from typing import List, Optional, Sequence, Tuple

import numpy as np

from surgsync.clip.errors import ClipError
from surgsync.dataset import ClipDataset

PSMS = ("PSM1", "PSM2")
KINEMATIC_FIELDS = ("measured_cp.position", "measured_cv.linear", "jaw_measured_js.position")
KINEMATIC_DIM = 14
JIGSAWS_GESTURES = tuple(f"G{k}" for k in range(1, 16) if k != 7)
PREPROCESS_DIR = "preprocess"


class FeatureError(ClipError):
    """A clip whose streams cannot be built."""


@dataclasses.dataclass
class ClipStreams:
    path: pathlib.Path
    kinematics: np.ndarray           # (frames, 14) float32
    gestures: np.ndarray             # (frames, 14) float32
    visual: Optional[np.ndarray]     # (frames, D) float32 or None
    segments: List[Tuple[int, int]]  # [start, end) frame ranges
    segment_source: str              # phase | step | gesture | window
    gestures_annotated: bool
    fps: float


def _fill_forward(values: np.ndarray) -> np.ndarray:
    out = values.copy()
    last = np.zeros(values.shape[1])
    for i in range(len(out)):
        row = out[i]
        bad = ~np.isfinite(row)
        row[bad] = last[bad]
        last = row
    return out


def kinematic_stream(data: ClipDataset) -> np.ndarray:
    columns = {arm: data.kinematics_array(arm) for arm in PSMS}
    parts = [columns[arm][f] for f in KINEMATIC_FIELDS[:2] for arm in PSMS]
    parts += [columns[arm][KINEMATIC_FIELDS[2]] for arm in PSMS]
    stream = np.concatenate([p.reshape(len(p), -1) for p in parts], axis=1)
    assert stream.shape[1] == KINEMATIC_DIM
    return _fill_forward(stream).astype(np.float32)


MOTION_CHANNELS = ("PSM1.speed", "PSM2.speed", "PSM1.dv", "PSM2.dv", "PSM1.djaw", "PSM2.djaw")


def motion_channels(kinematics: np.ndarray) -> np.ndarray:
    """Per-frame magnitudes the kinematic path sees beside the 14-D stream (frames, 6): each tip's
    speed |v|, the change of its velocity since the previous frame |dv| and the jaw's |d opening|
    (0 for the first frame). They are functions of the 14 columns, given to the encoder because
    a linear layer cannot form a norm, and pauses (|v| ~ 0), tremor (|dv|) and repeated grasps
    (|d jaw|) are what the simulated profiles vary."""
    velocity = kinematics[:, 6:12].reshape(len(kinematics), 2, 3)
    speed = np.linalg.norm(velocity, axis=2)
    dv = np.zeros_like(speed)
    dv[1:] = np.linalg.norm(np.diff(velocity, axis=0), axis=2)
    djaw = np.zeros((len(kinematics), 2), kinematics.dtype)
    djaw[1:] = np.abs(np.diff(kinematics[:, 12:14], axis=0))
    return np.concatenate([speed, dv, djaw], axis=1).astype(np.float32)


def _gesture_slot(label) -> Optional[int]:
    text = str(label).strip().upper()
    if not text.startswith("G"):
        text = "G" + text.lstrip("0")
    return JIGSAWS_GESTURES.index(text) if text in JIGSAWS_GESTURES else None


def label_streams(data: ClipDataset):
    """(gesture one-hot (frames, 14), per-frame phase, step and gesture keys, any gesture file)."""
    clip = data.clip
    frames = len(data.indices)
    onehot = np.zeros((frames, len(JIGSAWS_GESTURES)), np.float32)
    keys = {"phase": [], "step": [], "gesture": []}
    annotated = False
    for row, index in enumerate(data.indices):
        keys["phase"].append(clip.phase(index))
        keys["step"].append(clip.step(index))
        gesture = clip.gesture(index)
        annotated = annotated or gesture is not None
        labels = [g for g in (gesture or {}).values() if g is not None]
        keys["gesture"].append(tuple(sorted(map(str, labels))) or None)
        for label in labels:
            slot = _gesture_slot(label)
            if slot is not None:
                onehot[row, slot] = 1.0
    return onehot, keys, annotated


def segments_from_labels(keys: dict, frames: int, window_frames: int):
    """Runs of one label kind (phase, then step, then gesture); fixed windows when none is set."""
    for kind in ("phase", "step", "gesture"):
        labels = keys[kind]
        if any(v is not None for v in labels):
            runs, start = [], 0
            for i in range(1, frames + 1):
                if i == frames or labels[i] != labels[start]:
                    if labels[start] is not None:
                        runs.append((start, i))
                    start = i
            return runs, kind
    step = max(1, window_frames)
    return [(s, min(frames, s + step)) for s in range(0, frames, step)], "window"


def clip_fps(data: ClipDataset) -> float:
    stamps = np.array([data.clip.time_syn(i)["images"]["left"] for i in data.indices], np.float64)
    if len(stamps) < 2:
        return 0.0
    return float((len(stamps) - 1) / ((stamps[-1] - stamps[0]) * 1e-9))


def load_clip(path, window_frames: int = 60, visual=None) -> ClipStreams:
    """Every stream of one clip; ``visual``: a VisualEncoder or None (no visual path)."""
    path = pathlib.Path(path)
    data = ClipDataset(path, arms=list(PSMS), cameras=["left"], fields=list(KINEMATIC_FIELDS))
    if len(data) < 2:
        raise FeatureError(f"{path}: {len(data)} frame(s), too few for skill assessment")
    kinematics = kinematic_stream(data)
    gestures, keys, annotated = label_streams(data)
    segments, source = segments_from_labels(keys, len(data), window_frames)
    features = visual.clip_features(data) if visual is not None else None
    return ClipStreams(path, kinematics, gestures, features, segments, source, annotated,
                       clip_fps(data))


class VisualEncoder:
    """torchvision ResNet without its classifier, weights from a local checkpoint only."""

    def __init__(self, checkpoint, arch: str = "resnet101", image_size: int = 224,
                 batch_size: int = 16, device: str = "cpu"):
        import torch
        import torchvision
        self.checkpoint = pathlib.Path(checkpoint)
        if not self.checkpoint.is_file():
            raise FeatureError(f"{self.checkpoint}: no such ResNet checkpoint")
        if not hasattr(torchvision.models, arch) or not arch.startswith("resnet"):
            raise FeatureError(f"unknown ResNet architecture {arch!r} (e.g. resnet101, resnet18)")
        model = getattr(torchvision.models, arch)()
        state = torch.load(self.checkpoint, map_location="cpu")
        state = state.get("state_dict", state) if isinstance(state, dict) else state
        try:
            model.load_state_dict(state)
        except (RuntimeError, TypeError) as err:
            raise FeatureError(f"{self.checkpoint} is not a {arch} state dict: "
                               f"{str(err).splitlines()[0]}") from None
        model.fc = torch.nn.Identity()
        self.model = model.eval().to(device)
        self.arch, self.image_size, self.batch_size, self.device = arch, image_size, batch_size, device
        digest = hashlib.sha1()
        with open(self.checkpoint, "rb") as handle:
            for block in iter(lambda: handle.read(1 << 20), b""):
                digest.update(block)
        self.tag = f"{arch}_{digest.hexdigest()[:12]}"

    def cache_path(self, clip_path: pathlib.Path) -> pathlib.Path:
        return clip_path / PREPROCESS_DIR / "skill_visual" / f"{self.tag}.npy"

    def _encode(self, images: Sequence[np.ndarray]) -> np.ndarray:
        import cv2
        import torch
        mean = np.array([0.485, 0.456, 0.406], np.float32)
        std = np.array([0.229, 0.224, 0.225], np.float32)
        batch = []
        for bgr in images:
            rgb = cv2.cvtColor(cv2.resize(bgr, (self.image_size, self.image_size)),
                               cv2.COLOR_BGR2RGB).astype(np.float32) / 255.0
            batch.append(((rgb - mean) / std).transpose(2, 0, 1))
        with torch.no_grad():
            out = self.model(torch.from_numpy(np.stack(batch)).to(self.device))
        return out.cpu().numpy().astype(np.float32)

    def clip_features(self, data: ClipDataset) -> np.ndarray:
        cache = self.cache_path(data.clip.path)
        if cache.is_file():
            cached = np.load(cache)
            if len(cached) == len(data):
                return cached
        chunks = []
        for start in range(0, len(data), self.batch_size):
            frames = data.indices[start:start + self.batch_size]
            chunks.append(self._encode([data.clip.read_image("left", i) for i in frames]))
        features = np.concatenate(chunks)
        cache.parent.mkdir(parents=True, exist_ok=True)
        temporary = cache.with_name("." + cache.name + ".tmp")
        with open(temporary, "wb") as handle:  # through a hidden file and a rename, as clip files
            np.save(handle, features)
        temporary.replace(cache)
        return features
