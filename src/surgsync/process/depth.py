"""Stage depth: disparity of the rectified pair, then depth = f * b / disparity.

f and b come from the rectify stage's calibration (P1[0, 0] and -P2[0, 3] / P2[0, 0]). Invalid or
non-positive disparity gives NaN depth, never inf. Writes ``depth/<i>.npy`` (float32 metres, left
rectified image) and ``vis/<i>.png``.

Backends: ``sgbm`` (OpenCV StereoSGBM), ``foundation_stereo`` (the paper's model: the adapter
``learned.FoundationStereoBackend`` builds it from the user's checkout and checkpoint) and
``learned``: any user-supplied model built by ``factory(checkpoint, device)`` from a local
checkpoint; it returns a callable ``(left_bgr, right_bgr) -> disparity (pixels)``. surgsync ships no
weights.
"""
from __future__ import annotations

import dataclasses
import importlib
import pathlib
from typing import Any, Callable, Dict, Optional, Sequence, Tuple

import cv2
import numpy as np

from ..clip import RawClip
from . import rectify
from .common import cached, frame_file, read_image, require_finished, to_gray, write_npy, write_png
from .errors import BackendUnavailableError, ConfigError
from .learned import FoundationStereoBackend
from .stage import StagePlan

NAME = "depth"
PREREQUISITES: Tuple[str, ...] = (rectify.NAME,)
SGBM_MODES = {"sgbm": cv2.STEREO_SGBM_MODE_SGBM, "hh": cv2.STEREO_SGBM_MODE_HH,
              "sgbm_3way": cv2.STEREO_SGBM_MODE_SGBM_3WAY}

DisparityBackend = Callable[[np.ndarray, np.ndarray], np.ndarray]


def disparity_to_depth(disparity_px: np.ndarray, focal_px: float, baseline_m: float) -> np.ndarray:
    """depth = f * b / d as float32; NaN where d is not a positive finite number."""
    disparity = np.asarray(disparity_px, dtype=np.float64)
    valid = np.isfinite(disparity) & (disparity > 0)
    depth = np.full(disparity.shape, np.nan, dtype=np.float32)
    depth[valid] = (focal_px * baseline_m / disparity[valid]).astype(np.float32)
    return depth


class SgbmBackend:
    """OpenCV StereoSGBM on the grey images; unmatched pixels are NaN disparity."""

    def __init__(self, params: Dict[str, Any]):
        if params["mode"] not in SGBM_MODES:
            raise ConfigError(f"depth.sgbm.mode must be one of {list(SGBM_MODES)}")
        if params["num_disparities"] <= 0 or params["num_disparities"] % 16:
            raise ConfigError("depth.sgbm.num_disparities must be a positive multiple of 16")
        if params["block_size"] < 1 or params["block_size"] % 2 == 0:
            raise ConfigError("depth.sgbm.block_size must be odd")
        block, channels = int(params["block_size"]), 1
        self.min_disparity = int(params["min_disparity"])
        self.matcher = cv2.StereoSGBM_create(
            minDisparity=self.min_disparity, numDisparities=int(params["num_disparities"]), blockSize=block,
            P1=8 * channels * block * block, P2=32 * channels * block * block,
            disp12MaxDiff=int(params["disp12_max_diff"]), uniquenessRatio=int(params["uniqueness_ratio"]),
            speckleWindowSize=int(params["speckle_window_size"]), speckleRange=int(params["speckle_range"]),
            mode=SGBM_MODES[params["mode"]])

    def __call__(self, left_bgr: np.ndarray, right_bgr: np.ndarray) -> np.ndarray:
        raw = self.matcher.compute(to_gray(left_bgr), to_gray(right_bgr))  # int16, 1/16 pixel
        disparity = raw.astype(np.float32) / 16.0
        disparity[raw < self.min_disparity * 16] = np.nan  # SGBM marks unmatched as (min - 1) * 16
        return disparity


def learned_backend(params: Dict[str, Any]) -> DisparityBackend:
    """Build a user-supplied learned stereo model; clear errors for a missing checkpoint or factory."""
    checkpoint = params["checkpoint"]
    if not checkpoint:
        raise BackendUnavailableError("depth backend 'learned' needs depth.learned.checkpoint: the path of a "
                                      "local weights file (surgsync ships none)")
    if not pathlib.Path(checkpoint).is_file():
        raise BackendUnavailableError(f"depth.learned.checkpoint {checkpoint} does not exist")
    factory = params["factory"]
    if not factory or ":" not in str(factory):
        raise BackendUnavailableError("depth backend 'learned' needs depth.learned.factory as 'module:function'")
    module_name, function_name = str(factory).split(":", 1)
    try:
        build = getattr(importlib.import_module(module_name), function_name)
    except (ImportError, AttributeError) as err:
        raise BackendUnavailableError(f"cannot load depth.learned.factory {factory}: {err}") from err
    return build(str(checkpoint), params["device"])


def make_backend(config: Dict[str, Any]) -> DisparityBackend:
    if config["backend"] == "sgbm":
        return SgbmBackend(config["sgbm"])
    if config["backend"] == "foundation_stereo":
        return FoundationStereoBackend(config["foundation_stereo"])
    if config["backend"] == "learned":
        return learned_backend(config["learned"])
    raise ConfigError(f"depth.backend must be sgbm, foundation_stereo or learned, got {config['backend']!r}")


def depth_visualization(depth_m: np.ndarray, range_m: Optional[Sequence[float]] = None) -> np.ndarray:
    """Colour map (near = red end of TURBO); NaN pixels black."""
    valid = np.isfinite(depth_m)
    if range_m is not None:
        near, far = (float(v) for v in range_m)
    elif valid.any():
        near, far = np.percentile(depth_m[valid], [2, 98])
    else:
        near, far = 0.0, 1.0
    scale = max(far - near, 1e-9)
    normalized = np.clip((far - np.where(valid, depth_m, far)) / scale, 0, 1)
    colour = cv2.applyColorMap(np.rint(normalized * 255).astype(np.uint8), cv2.COLORMAP_TURBO)
    colour[~valid] = 0
    return colour


@dataclasses.dataclass(frozen=True)
class _Context:
    rectified_dir: pathlib.Path
    out_dir: pathlib.Path
    config: Dict[str, Any]
    focal_px: float
    baseline_m: float


def depth_frame(context: _Context, index: int) -> Dict[str, float]:
    backend = cached(("depth", str(context.out_dir)), lambda: make_backend(context.config))
    left = read_image(context.rectified_dir / "left" / f"{index}.png")
    right = read_image(context.rectified_dir / "right" / f"{index}.png")
    disparity = np.asarray(backend(left, right), dtype=np.float32)
    if disparity.shape != left.shape[:2]:
        raise ConfigError(f"the depth backend returned a {disparity.shape} disparity for a {left.shape[:2]} image")
    depth = disparity_to_depth(disparity, context.focal_px, context.baseline_m)
    write_npy(frame_file(context.out_dir / "depth", index, ".npy"), depth)
    if context.config["save_visualization"]:
        write_png(frame_file(context.out_dir / "vis", index, ".png"),
                  depth_visualization(depth, context.config["visualization_range_m"]))
    valid = np.isfinite(depth)
    return {"valid_fraction": float(valid.mean()),
            "median_depth_m": float(np.median(depth[valid])) if valid.any() else None}


def plan(clip: RawClip, config: Dict[str, Any], out_dir: pathlib.Path) -> StagePlan:
    rectified_dir = require_finished(clip.path, rectify.NAME, NAME)
    model = rectify.read_rectified(clip.path)
    make_backend(config)  # a bad backend or missing checkpoint fails here, before any frame
    context = _Context(rectified_dir, out_dir, config, model.focal_px, model.baseline_m)

    def finish(results):
        fractions = [r["valid_fraction"] for r in results.values()]
        return {"focal_px": model.focal_px, "baseline_m": model.baseline_m,
                "mean_valid_fraction": float(np.mean(fractions)) if fractions else 0.0}

    return StagePlan(function=depth_frame, context=context, tasks=clip.indices, finish=finish)
