"""The lag of one camera: coarse search, template tracking, sub-frame least-squares fit, block bootstrap.

Model, per PSM a and frame i of the camera (stamp s_i): the tracked tool position m_ai equals the
kinematic projection at the frame's capture time, q_a(s_i - L), plus a constant offset b_a (hand-eye
error, the template's anchor). The lag L minimizes C(L) = sum_a sum_i |m_ai - q_a(s_i - L) - b_a(L)|^2
with b_a(L) the mean residual of arm a (a constant offset explains nothing about time). L is searched
on a fine grid around the coarse lag and refined by a parabola through the three best grid points.
"""
from __future__ import annotations

import dataclasses
from typing import Callable, Dict, Optional, Tuple

import cv2
import numpy as np

from . import track as tracking
from .errors import SyncAuditError
from .tool_path import ToolPath


@dataclasses.dataclass(frozen=True)
class AuditSettings:
    """Every knob of the audit, with its default (the CLI exposes the first ones)."""

    max_lag_ms: float = 1000.0      # lags searched: -max .. +max
    coarse_step_ms: float = 10.0    # grid of the coarse (image-consistency) search
    fine_step_ms: float = 0.5       # grid of the least-squares fit, refined by a parabola
    fine_half_width_ms: float = 50.0  # the fit searches coarse lag +- this
    work_width_px: int = 640        # frames wider than this are scaled down first
    tool_radius_m: float = 0.009    # half-size of the image patch around the tip, metres at its depth
    min_frames: int = 30            # tracked (frame, tool) pairs needed
    min_motion_px_s: float = 3.0    # RMS variation of the projected tool's image velocity needed
    min_ncc: float = 0.6            # a template match weaker than this is no detection
    max_ci_ms: float = 20.0         # a 95 % interval wider than this: not identifiable
    bootstrap: int = 200            # block-bootstrap replicates
    block_s: float = 1.0            # bootstrap block length (frames within it move together)
    passes: int = 2                 # template re-stacked at the refined lag this many times
    registration: str = "translation"  # per-PSM nuisance of the fit: "offset" (image) or "translation" (3-D)
    seed: int = 0                   # bootstrap random generator

    def __post_init__(self):
        for name in ("max_lag_ms", "coarse_step_ms", "fine_step_ms", "fine_half_width_ms", "tool_radius_m",
                     "max_ci_ms", "block_s"):
            if not getattr(self, name) > 0:
                raise SyncAuditError(f"sync audit setting {name} must be positive, got {getattr(self, name)!r}")
        if self.fine_half_width_ms < 2 * self.coarse_step_ms:
            raise SyncAuditError("fine_half_width_ms must be at least twice coarse_step_ms")
        if self.registration not in ("offset", "translation"):
            raise SyncAuditError(f"sync audit setting registration must be offset or translation, got {self.registration!r}")
        if self.bootstrap < 20 or self.min_frames < 3 or self.passes < 1 or self.work_width_px < 64:
            raise SyncAuditError("bootstrap >= 20, min_frames >= 3, passes >= 1 and work_width_px >= 64 are needed")


@dataclasses.dataclass
class CameraLag:
    """The audit of one camera. ``lag_ms`` and ``ci_ms`` are None unless ``identifiable``."""

    camera: str
    identifiable: bool
    lag_ms: Optional[float] = None
    ci_ms: Optional[Tuple[float, float]] = None
    reason: Optional[str] = None
    details: Dict = dataclasses.field(default_factory=dict)
    coarse: Optional[Tuple[np.ndarray, np.ndarray]] = None   # lags (ms), normalized consistency cost
    fine: Optional[Tuple[np.ndarray, np.ndarray]] = None     # lags (ms), RMS residual (px)
    replicates_ms: Optional[np.ndarray] = None               # bootstrap lags, one per weight row

    def summary(self) -> Dict:
        return {"lag_ms": self.lag_ms, "ci_ms": list(self.ci_ms) if self.ci_ms else None,
                "identifiable": self.identifiable}


def block_bootstrap_weights(frames: int, block: int, replicates: int, seed: int) -> np.ndarray:
    """(replicates, frames) counts of a moving-block bootstrap: ceil(frames / block) blocks of
    ``block`` consecutive frames drawn with replacement. One matrix serves every camera, so that
    differences between cameras are bootstrapped in pairs."""
    block = max(1, min(block, frames))
    count = int(np.ceil(frames / block))
    rng = np.random.default_rng(seed)
    starts = rng.integers(0, frames - block + 1, size=(replicates, count))
    members = (starts[..., None] + np.arange(block)).reshape(replicates, -1)
    weights = np.zeros((replicates, frames))
    for row, picked in enumerate(members):
        weights[row] = np.bincount(picked, minlength=frames)[:frames]
    return weights


def _velocity_variation(path: ToolPath, stamps_s: np.ndarray, in_view: np.ndarray) -> float:
    """RMS deviation of the projected image velocity from its mean over the frames in view (px/s)."""
    dt = 0.005
    velocity = (path.at(stamps_s + dt) - path.at(stamps_s - dt)) / (2 * dt)
    ok = in_view & np.isfinite(velocity).all(axis=1)
    if ok.sum() < 3:
        return 0.0
    deviation = velocity[ok] - velocity[ok].mean(axis=0)
    return float(np.sqrt((deviation ** 2).sum(axis=1).mean()))


def _separated(predictions: Dict[str, np.ndarray], arm: str, distance_px: float) -> np.ndarray:
    """Frames where no other tool is predicted within ``distance_px`` of this one."""
    own = predictions[arm]
    ok = np.ones(own.shape[:-1], bool)
    for other, uv in predictions.items():
        if other != arm:
            with np.errstate(invalid="ignore"):
                ok &= ~(np.linalg.norm(own - uv, axis=-1) < distance_px)
    return ok


def _coarse_minimum(lags_ms: np.ndarray, cost: np.ndarray, max_lag_ms: float, step_ms: float):
    """(index of the best lag, why it cannot be trusted or None)."""
    finite = np.isfinite(cost)
    if finite.sum() < 5:
        return None, "too few frames show a tool at the lags searched"
    best = int(np.nanargmin(cost))
    base = float(np.median(cost[finite]))
    depth = base - cost[best]
    if depth < 0.05 * base:
        return best, (f"no lag within +-{max_lag_ms:g} ms lines the tool up in the images better than the others "
                      "(flat cost; if the lag may be larger, raise --max-lag-ms)")
    if abs(lags_ms[best]) > max_lag_ms - 1.5 * step_ms:
        return best, f"the best lag lies at the edge of the search range (+-{max_lag_ms:g} ms): raise --max-lag-ms"
    lo = hi = best
    while lo > 0 and finite[lo - 1] and cost[lo - 1] < cost[best] + 0.5 * depth:
        lo -= 1
    while hi < len(cost) - 1 and finite[hi + 1] and cost[hi + 1] < cost[best] + 0.5 * depth:
        hi += 1
    padded = np.concatenate([[np.inf], np.where(finite, cost, np.inf), [np.inf]])
    local = (padded[1:-1] <= padded[:-2]) & (padded[1:-1] <= padded[2:])
    local[max(0, lo - 1):hi + 2] = False
    rivals = np.nonzero(local & (np.where(finite, cost, np.inf) < cost[best] + 0.25 * depth))[0]
    if rivals.size:
        return best, (f"two lags line the tool up about equally well ({lags_ms[best]:.0f} ms and "
                      f"{lags_ms[rivals[0]]:.0f} ms): the motion is too repetitive")
    return best, None


def _parabolic_min(values: np.ndarray, k: int) -> float:
    """Offset (in grid steps, |offset| <= 0.5) of the minimum of a parabola through k - 1, k, k + 1."""
    if k <= 0 or k >= len(values) - 1:
        return 0.0
    minus, centre, plus = values[k - 1], values[k], values[k + 1]
    denominator = minus - 2 * centre + plus
    return 0.0 if denominator <= 0 else float(np.clip(0.5 * (minus - plus) / denominator, -0.5, 0.5))


class _Fit:
    """Least-squares cost of every arm on a grid of lags (seconds), from per-frame terms, so that any
    weighting of the frames (the bootstrap's) costs only matrix products.

    Per arm the residual r_i(L) = m_i - q(s_i - L) is explained by a nuisance A_i theta fitted at each
    lag: ``registration="offset"``: A_i = I (a constant image offset); ``"translation"``: also the
    tip's pixel Jacobian, A_i = [I | J_i] (the offset plus a constant 3-D translation of the
    registration, whose image effect changes with depth and position). The cost is what the best
    theta leaves: sum_i |r_i|^2 - c^T N^-1 c with c = sum_i A_i^T r_i, N = sum_i A_i^T A_i."""

    def __init__(self, lags_s: np.ndarray, measured: Dict[str, np.ndarray], paths: Dict[str, ToolPath],
                 stamps_s: np.ndarray, masks: Dict[str, np.ndarray], centre_s: float, registration: str):
        self.lags_s = lags_s
        self.arms = [arm for arm in measured if masks[arm].any()]
        self.residuals, self.masks, self.design, self._cache = {}, {}, {}, {}
        for arm in self.arms:
            predicted = paths[arm].at(stamps_s[None, :] - lags_s[:, None])          # (lags, frames, 2)
            mask = masks[arm] & np.isfinite(predicted).all(axis=2).all(axis=0) & np.isfinite(measured[arm]).all(axis=1)
            self.residuals[arm] = np.where(mask[None, :, None], measured[arm][None] - predicted, 0.0)
            self.masks[arm] = mask
            design = np.broadcast_to(np.eye(2), (len(stamps_s), 2, 2))
            if registration == "translation":
                jacobian = np.nan_to_num(paths[arm].jacobian_at(stamps_s - centre_s))
                design = np.concatenate([design, jacobian], axis=2)
            self.design[arm] = np.where(mask[:, None, None], design, 0.0)          # (frames, 2, p)

    def frames_used(self) -> int:
        return int(sum(mask.sum() for mask in self.masks.values()))

    def _per_frame(self, arm: str):
        """Per-frame terms of an arm, independent of the weights: |r_i|^2 (frames, K),
        A_i^T r_i (frames, K * p), A_i^T A_i (frames, p * p); recomputed when the masks change."""
        if arm not in self._cache:
            r, a = self.residuals[arm], self.design[arm]
            frames, lags, p = r.shape[1], r.shape[0], a.shape[2]
            self._cache[arm] = ((r ** 2).sum(axis=2).T, np.einsum("fcp,kfc->fkp", a, r).reshape(frames, lags * p),
                                np.einsum("fcp,fcq->fpq", a, a).reshape(frames, p * p))
        return self._cache[arm]

    def _terms(self, arm: str, w: np.ndarray):
        """(sum w |r|^2 (B, K), c (B, K, p), N (B, p, p)) for weight rows w (B, frames)."""
        square, projected, normal = self._per_frame(arm)
        wm = w * self.masks[arm][None, :]
        p = self.design[arm].shape[2]
        c = (wm @ projected).reshape(len(w), -1, p)
        normal = (wm @ normal).reshape(len(w), p, p)
        ridge = 1e-9 * np.trace(normal, axis1=1, axis2=2)[:, None, None] * np.eye(p) + 1e-12 * np.eye(p)
        return wm @ square, c, normal + ridge

    def cost(self, weights: Optional[np.ndarray] = None) -> np.ndarray:
        """C(lag) for one weight vector (frames,) or (replicates, lags) for a matrix of them."""
        w = np.ones((1, len(next(iter(self.masks.values()))))) if weights is None else np.atleast_2d(weights)
        total = np.zeros((w.shape[0], len(self.lags_s)))
        for arm in self.arms:
            square, c, normal = self._terms(arm, w)
            theta = np.linalg.solve(normal[:, None], c[..., None])[..., 0]          # (B, K, p)
            total += square - (c * theta).sum(axis=2)
        return total[0] if weights is None or np.ndim(weights) == 1 else total

    def best(self, cost: np.ndarray) -> Tuple[int, float]:
        """(grid index, lag in s) of the minimum, refined by a parabola."""
        k = int(np.argmin(cost))
        step = self.lags_s[1] - self.lags_s[0]
        return k, float(self.lags_s[k] + _parabolic_min(cost, k) * step)

    def errors(self, k: int) -> Dict[str, np.ndarray]:
        """Per arm, (frames, 2) residuals at lag index k once the nuisance is removed."""
        found = {}
        for arm in self.arms:
            _, c, normal = self._terms(arm, np.ones((1, len(self.masks[arm]))))
            theta = np.linalg.solve(normal[0], c[0, k])
            found[arm] = self.residuals[arm][k] - self.design[arm] @ theta
        return found

    def offsets(self, k: int) -> Dict[str, np.ndarray]:
        """Mean residual of each arm at lag index k (the image offset between tool and prediction)."""
        return {arm: self.residuals[arm][k][self.masks[arm]].mean(axis=0) for arm in self.arms}

    def reject_outliers(self, k: int) -> None:
        """Drop frames whose residual at lag index k is far beyond the arm's robust spread."""
        for arm, residual in self.errors(k).items():
            error = np.linalg.norm(residual, axis=1)
            spread = 1.4826 * np.median(error[self.masks[arm]])
            self.masks[arm] = self.masks[arm] & (error <= max(4.0 * spread, 1.0))
            self.design[arm] = np.where(self.masks[arm][:, None, None], self.design[arm], 0.0)
            self.residuals[arm] = np.where(self.masks[arm][None, :, None], self.residuals[arm], 0.0)
            self._cache.pop(arm, None)


def audit_camera(camera: str, load_frames: Callable[[], np.ndarray], stamps_s: np.ndarray,
                 paths: Dict[str, ToolPath], size: Tuple[int, int], focal_px: float, settings: AuditSettings,
                 weights: np.ndarray) -> CameraLag:
    """Lag of one camera from its frames (loaded only when the kinematics show enough motion)."""
    width, height = size
    details: Dict = {"frames": int(np.isfinite(stamps_s).sum()), "arms": {}}
    radius = {}
    for arm, path in paths.items():
        depths = path.depth_m[np.isfinite(path.depth_m)]
        depth = float(np.median(depths)) if depths.size else np.nan
        radius[arm] = int(np.clip(round(focal_px * settings.tool_radius_m / depth), 6, 60)) if depth > 0 else 6
    search = {arm: max(4, r // 3) for arm, r in radius.items()}
    in_view = {arm: tracking.inside(path.at(stamps_s), width, height, radius[arm] + search[arm] + 1)
               for arm, path in paths.items()}
    seen = int(np.any(list(in_view.values()), axis=0).sum()) if in_view else 0
    details["frames_in_view"] = seen
    motion = {arm: _velocity_variation(paths[arm], stamps_s, in_view[arm]) for arm in paths}
    details["motion_px_s"] = {arm: round(value, 3) for arm, value in motion.items()}
    if seen < settings.min_frames:
        return CameraLag(camera, False, reason=f"too few visible frames: the kinematics put a tool inside the "
                         f"{camera} image in {seen} frames (need {settings.min_frames})", details=details)
    moving = [arm for arm in paths if motion[arm] >= settings.min_motion_px_s and in_view[arm].sum() >= 3]
    if not moving:
        best = max(motion.values()) if motion else 0.0
        return CameraLag(camera, False, reason=f"too little tool motion: the projected tool's image velocity "
                         f"varies by {best:.2f} px/s RMS (need {settings.min_motion_px_s:g} px/s; a lag shows "
                         "only where a tool changes speed or direction)", details=details)
    frames = load_frames()
    grey_frames = tracking.grey(frames)

    # Coarse: image consistency of the tool-centred patches over the whole lag range.
    lags_s = np.arange(-settings.max_lag_ms, settings.max_lag_ms + 1e-9, settings.coarse_step_ms) / 1e3
    costs = []
    for arm in moving:
        uv = paths[arm].at(stamps_s[None, :] - lags_s[:, None])
        valid = tracking.inside(uv, width, height, radius[arm] + 1)
        cost = tracking.consistency_cost(grey_frames, uv, valid, radius[arm], max(3, settings.min_frames // 2))
        if np.isfinite(cost).any():
            costs.append(cost)
    stacked = np.asarray(costs) if costs else np.full((1, len(lags_s)), np.nan)
    counted = np.isfinite(stacked).sum(axis=0)
    coarse = np.where(counted > 0, np.nansum(stacked, axis=0) / np.maximum(counted, 1), np.nan)  # mean over arms
    lags_ms = lags_s * 1e3
    result = CameraLag(camera, False, details=details, coarse=(lags_ms, coarse))
    best, problem = _coarse_minimum(lags_ms, coarse, settings.max_lag_ms, settings.coarse_step_ms)
    if problem:
        result.reason = problem
        return result
    lag_s = float(lags_s[best])
    details["coarse_lag_ms"] = round(lag_s * 1e3, 3)

    # Fine: track a template stacked at the current lag, fit, re-stack at the fitted lag.
    half = settings.fine_half_width_ms / 1e3
    fine_step = settings.fine_step_ms / 1e3
    fit, centre_s = None, lag_s
    for number in range(settings.passes):
        predictions = {arm: paths[arm].at(stamps_s - lag_s) for arm in moving}
        measured, masks, scores = {}, {}, {}
        for arm in moving:
            centres = predictions[arm]
            valid = (tracking.inside(centres, width, height, radius[arm] + search[arm] + 1)
                     & _separated(predictions, arm, 2 * radius[arm] + 1))
            template = tracking.stack_template(frames, centres, valid, radius[arm])
            if template is None or float(template.std()) < 1e-3:
                masks[arm] = np.zeros(len(stamps_s), bool)
                measured[arm] = np.full((len(stamps_s), 2), np.nan)
                continue
            grey_template = cv2.cvtColor(template, cv2.COLOR_BGR2GRAY) if template.ndim == 3 else template
            found = tracking.track(grey_frames, grey_template, centres, valid, search[arm], settings.min_ncc)
            if number == settings.passes - 1:  # the last pass: sub-pixel alignment (the costly part)
                found = tracking.refine(frames, template, found, search[arm])
            measured[arm], masks[arm], scores[arm] = found.uv_px, np.isfinite(found.uv_px).all(axis=1), found.score
        for _attempt in range(3):
            grid = centre_s + np.arange(-half, half + fine_step / 2, fine_step)
            fit = _Fit(grid, measured, paths, stamps_s, masks, centre_s, settings.registration)
            if fit.frames_used() < settings.min_frames:
                break
            k, lag_s = fit.best(fit.cost())
            for _ in range(2):
                fit.reject_outliers(k)
                k, lag_s = fit.best(fit.cost())
            if 0 < k < len(grid) - 1:
                break
            centre_s = float(grid[k])  # the minimum is on the window's edge: move the window there
        centre_s = lag_s
    used = fit.frames_used() if fit is not None else 0
    details["frames_used"] = used
    if used < settings.min_frames:
        result.reason = (f"too few visible frames: the tool was found in {used} (frame, tool) pairs of the {camera} "
                         f"images (need {settings.min_frames}; match score >= {settings.min_ncc:g})")
        return result
    cost = fit.cost()
    k, lag_s = fit.best(cost)
    result.fine = (fit.lags_s * 1e3, np.sqrt(np.maximum(cost, 0) / used))
    if not 0 < k < len(fit.lags_s) - 1:
        result.reason = "the fitted lag does not settle (its minimum stays on the edge of the fit window)"
        return result
    offsets, residuals = fit.offsets(k), fit.errors(k)
    for arm in fit.arms:
        error = np.linalg.norm(residuals[arm], axis=1)[fit.masks[arm]]
        details["arms"][arm] = {"frames": int(fit.masks[arm].sum()), "offset_px": [round(float(v), 3) for v in offsets[arm]],
                                "rms_residual_px": round(float(np.sqrt((error ** 2).mean())), 4),
                                "median_match_score": round(float(np.median(scores[arm][fit.masks[arm]])), 4),
                                "patch_radius_px": radius[arm]}
    step = fit.lags_s[1] - fit.lags_s[0]
    curvature = (cost[k - 1] - 2 * cost[k] + cost[k + 1]) / step ** 2
    nuisance = sum(fit.design[arm].shape[2] for arm in fit.arms)
    sigma2 = cost[k] / max(1, 2 * used - nuisance - 1)
    details["se_curvature_ms"] = round(float(np.sqrt(2 * sigma2 / curvature) * 1e3), 4) if curvature > 0 else None
    replicate_costs = fit.cost(weights)
    replicates = np.array([fit.best(row)[1] for row in replicate_costs]) * 1e3
    lo, hi = np.percentile(replicates, [2.5, 97.5])
    result.replicates_ms = replicates
    if hi - lo > settings.max_ci_ms:
        result.reason = (f"no clear minimum: the 95 % interval of the lag is [{lo:.1f}, {hi:.1f}] ms, wider than "
                         f"{settings.max_ci_ms:g} ms")
        return result
    result.identifiable = True
    result.lag_ms = round(lag_s * 1e3, 3)
    result.ci_ms = (round(float(lo), 3), round(float(hi), 3))
    return result


def relative_lag(camera: CameraLag, reference: CameraLag) -> CameraLag:
    """camera - reference (e.g. side vs left), with a paired bootstrap interval."""
    name = f"{camera.camera}-{reference.camera}"
    if not (camera.identifiable and reference.identifiable):
        missing = [c.camera for c in (camera, reference) if not c.identifiable]
        return CameraLag(name, False, reason=f"{' and '.join(missing)} not identifiable")
    difference = camera.replicates_ms - reference.replicates_ms
    lo, hi = np.percentile(difference, [2.5, 97.5])
    return CameraLag(name, True, lag_ms=round(camera.lag_ms - reference.lag_ms, 3),
                     ci_ms=(round(float(lo), 3), round(float(hi), 3)), replicates_ms=difference)

