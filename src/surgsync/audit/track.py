"""The image side of the audit: where the tool really is in the frames, near where the kinematics say.

- ``consistency_cost``: for a candidate lag L, the image patches centred on the tool tip predicted at
  each frame's capture time (stamp - L) are stacked; where L is right the tool sits at the same place
  in every patch and their mean patch shows it (it explains most of the stack's variance), where L
  is wrong the tool wanders through the patches and the mean is a blur. Insensitive to a constant
  hand-eye offset (the tool may sit off-centre, as long as it stays in the patch). Coarse:
  nearest-pixel samples on a grid.
- ``stack_template``: the per-pixel median of that stack at the coarse lag: the tool's own
  appearance (the background, different in every frame, drops out of the median).
- ``track``: normalized cross-correlation of the template in a small window around each frame's
  prediction, peak refined to sub-pixel by a parabola in x and in y;
- ``refine``: from there, Lucas-Kanade alignment of the template under a similarity warp.

The coarse cost and the correlation run on grey frames (fast), the template stack and the sub-pixel
alignment on colour (a tool and the tissue can have the same brightness: the simulator's green PSM2
marker nearly vanishes in grey, which left only its shaft to align and tripled the residual).
"""
from __future__ import annotations

import dataclasses
from typing import Optional, Sequence

import cv2
import numpy as np

from ..clip import RawClip
from .errors import SyncAuditError

#: At most this many samples per patch in the coarse cost (a stride is chosen to stay below it).
COARSE_SAMPLES = 144
#: Lags evaluated together in the coarse cost (bounds the memory of the gathered patches).
LAG_CHUNK = 16
#: The coarse cost uses every k-th frame, k chosen to use at most this many.
COARSE_FRAMES = 150


def read_frames(clip: RawClip, camera: str, indices: Sequence[int], scale: float) -> np.ndarray:
    """Colour (BGR) frames at the working resolution, (n, height, width, 3) uint8."""
    frames = None
    for position, index in enumerate(indices):
        path = clip.image_path(camera, index)
        image = cv2.imread(str(path), cv2.IMREAD_COLOR) if path.is_file() else None
        if image is None:
            raise SyncAuditError(f"cannot read {path} (missing or not an image)")
        if scale < 1.0:
            image = cv2.resize(image, (int(round(image.shape[1] * scale)), int(round(image.shape[0] * scale))),
                               interpolation=cv2.INTER_AREA)
        if frames is None:
            frames = np.empty((len(indices),) + image.shape, np.uint8)
        if image.shape != frames.shape[1:]:
            raise SyncAuditError(f"{path} is {image.shape[1]}x{image.shape[0]}, earlier {camera} frames "
                                 f"{frames.shape[2]}x{frames.shape[1]}")
        frames[position] = image
    return frames


def grey(frames: np.ndarray) -> np.ndarray:
    """(n, height, width) grey of (n, height, width, 3) BGR frames."""
    return np.asarray([cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY) for frame in frames])


def inside(uv: np.ndarray, width: int, height: int, margin: float) -> np.ndarray:
    """Finite points at least ``margin`` px inside the image."""
    with np.errstate(invalid="ignore"):
        return (np.isfinite(uv).all(axis=-1) & (uv[..., 0] >= margin) & (uv[..., 0] <= width - 1 - margin)
                & (uv[..., 1] >= margin) & (uv[..., 1] <= height - 1 - margin))


def consistency_cost(frames: np.ndarray, uv: np.ndarray, valid: np.ndarray, radius: int,
                     min_frames: int) -> np.ndarray:
    """For each lag: the fraction of the variance of the patch stack centred at ``uv`` (lags, frames,
    2) that its mean patch does not explain, within / (within + between pixels): near 1 where the
    patches hold no common content (the tool lies elsewhere, or nowhere), low where the tool sits at
    the same place in every patch. NaN where fewer than ``min_frames`` frames are ``valid``. Uses
    every k-th frame (at most COARSE_FRAMES) and at most COARSE_SAMPLES pixels of each patch."""
    every = max(1, int(np.ceil(frames.shape[0] / COARSE_FRAMES)))
    frames, uv, valid = frames[::every], uv[:, ::every], valid[:, ::every]
    min_frames = max(3, int(np.ceil(min_frames / every)))
    n, height, width = frames.shape
    stride = max(1, int(np.ceil((2 * radius + 1) / np.sqrt(COARSE_SAMPLES))))
    offsets = np.arange(-radius, radius + 1, stride)
    dy, dx = np.meshgrid(offsets, offsets, indexing="ij")
    dx, dy = dx.reshape(-1), dy.reshape(-1)
    flat = frames.reshape(-1)
    base = (np.arange(n) * height * width)[None, :, None]
    cost = np.full(uv.shape[0], np.nan)
    for start in range(0, uv.shape[0], LAG_CHUNK):
        block = slice(start, min(start + LAG_CHUNK, uv.shape[0]))
        ok = valid[block]
        centre = np.where(ok[..., None], np.rint(np.nan_to_num(uv[block])), radius).astype(np.int64)
        x = np.clip(centre[..., 0:1] + dx, 0, width - 1)
        y = np.clip(centre[..., 1:2] + dy, 0, height - 1)
        samples = flat[base + y * width + x].astype(np.float32)   # (lags, frames, pixels)
        count = ok.sum(axis=1)
        weight = ok[..., None].astype(np.float32)
        mean = (samples * weight).sum(axis=1) / np.maximum(count, 1)[:, None]
        within = (((samples - mean[:, None, :]) ** 2) * weight).sum(axis=(1, 2))
        grand = mean.mean(axis=1)
        total = within + count * ((mean - grand[:, None]) ** 2).sum(axis=1)
        cost[block] = np.where((count >= min_frames) & (total > 0), within / np.maximum(total, 1e-12), np.nan)
    return cost


def stack_template(frames: np.ndarray, uv: np.ndarray, valid: np.ndarray, radius: int) -> Optional[np.ndarray]:
    """Per-pixel (and channel) median of the (2 radius + 1)^2 patches at ``uv`` (frames, 2),
    sub-pixel placed."""
    size = (2 * radius + 1, 2 * radius + 1)
    patches = [cv2.getRectSubPix(frames[i], size, (float(uv[i, 0]), float(uv[i, 1])))
               for i in np.nonzero(valid)[0]]
    if not patches:
        return None
    return np.median(np.asarray(patches, np.float32), axis=0).astype(np.float32)


@dataclasses.dataclass(frozen=True)
class Track:
    """The template's position in each frame (NaN where not found) and the peak correlation."""

    uv_px: np.ndarray   # (frames, 2)
    score: np.ndarray   # (frames,) NCC peak, NaN where not searched


def _parabola(minus: float, centre: float, plus: float) -> float:
    denominator = float(minus) - 2.0 * float(centre) + float(plus)
    return 0.0 if denominator >= 0 else min(0.5, max(-0.5, 0.5 * (float(minus) - float(plus)) / denominator))


def track(frames: np.ndarray, template: np.ndarray, uv: np.ndarray, valid: np.ndarray, search: int,
          min_score: float) -> Track:
    """Find the template within ``search`` px of each valid prediction ``uv`` (frames, 2)."""
    n, height, width = frames.shape[:3]
    radius = template.shape[0] // 2
    reach = radius + search
    found = np.full((n, 2), np.nan)
    score = np.full(n, np.nan)
    for i in np.nonzero(valid)[0]:
        cx, cy = int(round(uv[i, 0])), int(round(uv[i, 1]))
        x0, y0 = cx - reach, cy - reach
        if x0 < 0 or y0 < 0 or cx + reach >= width or cy + reach >= height:
            continue
        region = frames[i, y0:cy + reach + 1, x0:cx + reach + 1].astype(np.float32)
        response = cv2.matchTemplate(region, template, cv2.TM_CCOEFF_NORMED)
        py, px = np.unravel_index(int(np.argmax(response)), response.shape)
        best = float(response[py, px])
        score[i] = best
        if best < min_score or px in (0, response.shape[1] - 1) or py in (0, response.shape[0] - 1):
            continue  # weak match, or the best is on the window's edge (the tool is further away)
        fx = _parabola(response[py, px - 1], best, response[py, px + 1])
        fy = _parabola(response[py - 1, px], best, response[py + 1, px])
        found[i] = (x0 + px + radius + fx, y0 + py + radius + fy)
    return Track(found, score)


def refine(frames: np.ndarray, template: np.ndarray, start: Track, max_shift_px: float,
           iterations: int = 15) -> Track:
    """Sub-pixel positions by inverse-compositional Lucas-Kanade alignment of the template under a
    similarity warp (shift, rotation and scale about the template's centre), from the correlation
    peaks of ``start``. The rotation and scale follow a tool shaft that pivots and a tool that
    changes depth, which a fixed template would mistake for a shift of a fraction of a pixel. A
    frame whose alignment moves further than ``max_shift_px`` or changes scale beyond [0.7, 1.4]
    is dropped. Every colour channel counts; intensities are compared after removing each
    channel's mean and the patch's contrast."""
    radius = template.shape[0] // 2
    t = template.astype(np.float64).reshape(template.shape[0], template.shape[1], -1)   # (h, w, channels)
    channels = t.shape[2]
    ys, xs = np.mgrid[-radius:radius + 1, -radius:radius + 1].astype(np.float64)
    gy, gx = np.gradient(t, axis=(0, 1))
    weight = np.ones(t.shape)
    weight[0] = weight[-1] = weight[:, 0] = weight[:, -1] = 0.0  # one-sided gradients there
    w = weight.reshape(-1)
    total = w.sum() / channels                                    # weighted pixels per channel
    found = np.full(start.uv_px.shape, np.nan)

    def centred(values: np.ndarray) -> np.ndarray:  # (pixels * channels,): each channel's mean removed
        by_channel = values.reshape(-1, channels)
        return (by_channel - (w.reshape(-1, channels) * by_channel).sum(axis=0) / total).reshape(-1)

    reference = centred(t.reshape(-1))
    spread = np.sqrt((w * reference ** 2).sum() / w.sum())
    if spread < 1e-6:
        return Track(found, start.score)
    normalized = reference / spread
    x = np.repeat(xs.reshape(-1), channels)
    y = np.repeat(ys.reshape(-1), channels)
    gx, gy = gx.reshape(-1) / spread, gy.reshape(-1) / spread
    steepest = np.stack([gx, gy, gx * x + gy * y, gy * x - gx * y], axis=1)   # d/d(tx, ty, scale, rotation)
    hessian_inv = np.linalg.inv((steepest * w[:, None]).T @ steepest)
    map_x, map_y = xs.astype(np.float32), ys.astype(np.float32)
    for i in np.nonzero(np.isfinite(start.uv_px).all(axis=1))[0]:
        # warp x -> [[a, -b], [b, a]] x + (tx, ty): a similarity stays one under composition
        a, b, tx, ty = 1.0, 0.0, float(start.uv_px[i, 0]), float(start.uv_px[i, 1])
        for _ in range(iterations):
            np.add(a * xs - b * ys, tx, out=map_x, casting="unsafe")
            np.add(b * xs + a * ys, ty, out=map_y, casting="unsafe")
            patch = centred(cv2.remap(frames[i], map_x, map_y, cv2.INTER_LINEAR).astype(np.float64).reshape(-1))
            contrast = np.sqrt((w * patch ** 2).sum() / w.sum())
            if contrast < 1e-6:
                break
            step = hessian_inv @ (steepest.T @ (w * (patch / contrast - normalized)))
            # compose with the inverse of the update u = [[s, -r], [r, s]] x + (ux, uy)
            s, r, ux, uy = 1.0 + step[2], step[3], step[0], step[1]
            norm = s * s + r * r
            si, ri = s / norm, -r / norm
            uxi, uyi = -(si * ux - ri * uy), -(ri * ux + si * uy)
            a, b, tx, ty = a * si - b * ri, b * si + a * ri, a * uxi - b * uyi + tx, b * uxi + a * uyi + ty
            if abs(step[0]) < 0.005 and abs(step[1]) < 0.005:
                break
        scale = np.hypot(a, b)
        shift = np.hypot(tx - start.uv_px[i, 0], ty - start.uv_px[i, 1])
        if shift <= max_shift_px and 0.7 <= scale <= 1.4:
            found[i] = (tx, ty)
    return Track(found, start.score)
