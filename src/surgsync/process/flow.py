"""Stage flow: dense optical flow between consecutive frames of each configured camera.

``flow/<camera>/flow/<i>.npy`` is the (H, W, 2) float32 flow (dx, dy in pixels) from frame i to frame
i + 1 (the last frame has none), after the magnitude-aware filter that zeroes vectors shorter than
``min_magnitude_px`` (sensor noise and compression flicker on a still scene); ``vis/<i>.png`` is
its HSV colour coding. Backends: OpenCV DIS (default) and torchvision RAFT (small or large) with a
local weights file (``learned.RaftBackend``).
"""
from __future__ import annotations

import dataclasses
import pathlib
from typing import Any, Dict, Optional, Tuple

import cv2
import numpy as np

from ..clip import RawClip
from .common import has_images, cached, frame_file, read_image, to_gray, write_npy, write_png
from .errors import ConfigError, StageInputError
from .learned import RaftBackend
from .stage import StagePlan

NAME = "flow"
PREREQUISITES: Tuple[str, ...] = ()
DIS_PRESETS = {"ultrafast": cv2.DISOPTICAL_FLOW_PRESET_ULTRAFAST, "fast": cv2.DISOPTICAL_FLOW_PRESET_FAST,
               "medium": cv2.DISOPTICAL_FLOW_PRESET_MEDIUM}


def filter_by_magnitude(flow: np.ndarray, min_magnitude_px: float) -> np.ndarray:
    """Zero every vector shorter than ``min_magnitude_px`` (a copy; 0 keeps everything)."""
    filtered = np.array(flow, dtype=np.float32, copy=True)
    if min_magnitude_px > 0:
        filtered[np.hypot(filtered[..., 0], filtered[..., 1]) < min_magnitude_px] = 0.0
    return filtered


def flow_visualization(flow: np.ndarray, max_magnitude_px: Optional[float] = None) -> np.ndarray:
    """HSV coding as BGR: hue = direction, value = magnitude (full at ``max_magnitude_px``)."""
    magnitude, angle = cv2.cartToPolar(flow[..., 0].astype(np.float32), flow[..., 1].astype(np.float32))
    top = float(max_magnitude_px) if max_magnitude_px else float(magnitude.max())
    hsv = np.zeros(flow.shape[:2] + (3,), dtype=np.uint8)
    hsv[..., 0] = np.rint(angle * (90.0 / np.pi)).astype(np.uint8) % 180  # OpenCV hue is 0..179
    hsv[..., 1] = 255
    hsv[..., 2] = np.rint(np.clip(magnitude / top, 0, 1) * 255).astype(np.uint8) if top > 0 else 0
    return cv2.cvtColor(hsv, cv2.COLOR_HSV2BGR)


class DisBackend:
    def __init__(self, preset: str):
        if preset not in DIS_PRESETS:
            raise ConfigError(f"flow.dis_preset must be one of {list(DIS_PRESETS)}")
        self.dis = cv2.DISOpticalFlow_create(DIS_PRESETS[preset])

    def __call__(self, first_bgr: np.ndarray, second_bgr: np.ndarray) -> np.ndarray:
        return self.dis.calc(to_gray(first_bgr), to_gray(second_bgr), None)


def make_backend(config: Dict[str, Any]):
    if config["backend"] == "dis":
        return DisBackend(config["dis_preset"])
    if config["backend"] == "raft":
        return RaftBackend(config["raft"])
    raise ConfigError(f"flow.backend must be dis or raft, got {config['backend']!r}")


@dataclasses.dataclass(frozen=True)
class _Context:
    clip_path: pathlib.Path
    out_dir: pathlib.Path
    config: Dict[str, Any]


def flow_frame(context: _Context, task: Tuple[str, int, int]) -> Dict[str, float]:
    """Flow of ``camera`` from frame ``index`` to frame ``next_index``, stored under ``index``."""
    camera, index, next_index = task
    backend = cached(("flow", str(context.out_dir)), lambda: make_backend(context.config))
    clip = RawClip(context.clip_path)
    first = read_image(clip.image_path(camera, index))
    second = read_image(clip.image_path(camera, next_index))
    flow = filter_by_magnitude(backend(first, second), float(context.config["min_magnitude_px"]))
    folder = context.out_dir / camera
    write_npy(frame_file(folder / "flow", index, ".npy"), flow)
    if context.config["save_visualization"]:
        write_png(frame_file(folder / "vis", index, ".png"),
                  flow_visualization(flow, context.config["visualization_max_px"]))
    magnitude = np.hypot(flow[..., 0], flow[..., 1])
    return {"mean_magnitude_px": float(magnitude.mean()), "moving_fraction": float((magnitude > 0).mean())}


def plan(clip: RawClip, config: Dict[str, Any], out_dir: pathlib.Path) -> StagePlan:
    cameras = list(config["cameras"])
    missing = [c for c in cameras if not has_images(clip, c)]
    if missing or not cameras:
        raise StageInputError(f"flow.cameras {cameras}: the clip has no images of {missing}")
    if float(config["min_magnitude_px"]) < 0:
        raise ConfigError("flow.min_magnitude_px must be >= 0")
    make_backend(config)  # a missing library or weights file fails here, before any frame
    indices = clip.indices
    tasks = [(camera, a, b) for camera in cameras for a, b in zip(indices, indices[1:])]

    def finish(results):
        return {camera: {"pairs": sum(1 for t in results if t[0] == camera),
                         "mean_magnitude_px": float(np.mean([r["mean_magnitude_px"] for t, r in results.items()
                                                             if t[0] == camera] or [0.0]))}
                for camera in cameras}

    return StagePlan(function=flow_frame, context=_Context(clip.path, out_dir, config), tasks=tasks, finish=finish)
