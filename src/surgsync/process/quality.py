"""Stage quality: image sharpness as the variance of the Laplacian of the grey image, per frame and per
clip (mean, std), the measure of the SurgSync paper's image-quality table."""
from __future__ import annotations

import csv
import dataclasses
import logging
import pathlib
from typing import Any, Dict, Sequence, Tuple

import cv2
import numpy as np

from ..clip import RawClip
from .common import has_images, read_image, to_gray, write_summary
from .errors import StageInputError
from .stage import StagePlan

NAME = "quality"
#: The SurgSync paper's sharpness of suturing sequences (as the paper reports it), for context.
PAPER_SHARPNESS = "modern endoscope 529.48 ± 23.77, stock dVRK-Si endoscope 16.93 ± 2.47"
PREREQUISITES: Tuple[str, ...] = ()
FRAMES_FILE = "sharpness.csv"
SUMMARY_FILE = "summary.json"

log = logging.getLogger("surgsync.process")


def laplacian_variance(image: np.ndarray) -> float:
    """Variance of the 3x3 Laplacian of the grey image (higher is sharper)."""
    return float(cv2.Laplacian(to_gray(image), cv2.CV_64F).var())


@dataclasses.dataclass(frozen=True)
class _Context:
    clip_path: pathlib.Path
    cameras: Tuple[str, ...]


def quality_frame(context: _Context, index: int) -> Dict[str, float]:
    clip = RawClip(context.clip_path)
    return {camera: laplacian_variance(read_image(clip.image_path(camera, index))) for camera in context.cameras}


def summarize(values: Sequence[float]) -> Dict[str, float]:
    array = np.asarray(values, dtype=float)
    return {"mean": float(array.mean()), "std": float(array.std()), "frames": int(array.size)}


def plan(clip: RawClip, config: Dict[str, Any], out_dir: pathlib.Path) -> StagePlan:
    cameras = tuple(config["cameras"])
    missing = [c for c in cameras if not has_images(clip, c)]
    if missing or not cameras:
        raise StageInputError(f"quality.cameras {list(cameras)}: the clip has no images of {missing}")

    def finish(results):
        indices = sorted(results)
        tmp = out_dir / f".{FRAMES_FILE}.tmp"
        with open(tmp, "w", newline="") as handle:
            writer = csv.writer(handle)
            writer.writerow(("frame",) + cameras)
            writer.writerows([index] + [f"{results[index][c]:.6g}" for c in cameras] for index in indices)
        tmp.replace(out_dir / FRAMES_FILE)
        summary = {camera: summarize([results[i][camera] for i in indices]) for camera in cameras}
        write_summary(out_dir, SUMMARY_FILE, summary)
        log.info("%s: sharpness (Laplacian variance) %s (paper: %s)", clip.path,
                 ", ".join(f"{c} {v['mean']:.2f} ± {v['std']:.2f}" for c, v in summary.items()), PAPER_SHARPNESS)
        return summary

    return StagePlan(function=quality_frame, context=_Context(clip.path, cameras), tasks=clip.indices, finish=finish)
