"""Learned backends that need torch: RAFT optical flow (torchvision) and the FoundationStereo adapter.

torch is imported only when one of them is built, so the rest of the toolbox runs without it; a
missing library, weights file or checkout is one ``BackendUnavailableError`` line. Nothing is
downloaded: weights are local files the user provides (docs/toolbox.md, "Learned backends").

Padding: both networks need image sizes divisible by a multiple (RAFT 8, FoundationStereo 32). The
images are padded by edge replication, symmetrically as the FoundationStereo demo does (for RAFT too:
any placement works, symmetric keeps the border effects balanced), and the output is cropped back to
the input size, so a pixel of the output belongs to the same pixel of the input.
"""
from __future__ import annotations

import importlib
import pathlib
import sys
from typing import Any, Dict, Tuple

import cv2
import numpy as np

from .errors import BackendUnavailableError, ConfigError

RAFT_MODELS = ("small", "large")
RAFT_MULTIPLE_PX = 8
#: torchvision's RAFT returns NaN for inputs under about 120 px (measured: 104 px NaN, 120 px finite):
#: its coarsest correlation level degenerates. Smaller images are padded up to this.
RAFT_MIN_SIZE_PX = 128
#: FoundationStereo's demo pads to a multiple of 32 (InputPadder(divis_by=32)).
FOUNDATION_STEREO_MULTIPLE_PX = 32
#: Module and class of the NVlabs/FoundationStereo checkout the adapter builds.
FOUNDATION_STEREO_ENTRY = ("core.foundation_stereo", "FoundationStereo")


def import_torch(backend: str):
    try:
        import torch
        return torch
    except ImportError as err:
        raise BackendUnavailableError(f"{backend} needs torch and torchvision, which are not installed "
                                      "(Debian: apt-get install python3-torch python3-torchvision)") from err


def padding(height: int, width: int, multiple: int, minimum: int = 0) -> Tuple[int, int, int, int]:
    """(top, bottom, left, right) rows/columns that make the size a multiple of ``multiple`` and at
    least ``minimum``."""
    pad_h = max((-height) % multiple, minimum - height + (-minimum) % multiple)
    pad_w = max((-width) % multiple, minimum - width + (-minimum) % multiple)
    return pad_h // 2, pad_h - pad_h // 2, pad_w // 2, pad_w - pad_w // 2


def pad_image(image: np.ndarray, pads: Tuple[int, int, int, int]) -> np.ndarray:
    return cv2.copyMakeBorder(image, *pads, cv2.BORDER_REPLICATE)


def unpad(array: np.ndarray, pads: Tuple[int, int, int, int]) -> np.ndarray:
    """Crop a padded (H, W, ...) array back to the input size."""
    top, bottom, left, right = pads
    return array[top:array.shape[0] - bottom, left:array.shape[1] - right]


def load_weights(torch, path: str, what: str):
    if not path or not pathlib.Path(path).is_file():
        raise BackendUnavailableError(f"{what} needs a local weights file (got {path!r}); surgsync ships none")
    try:
        return torch.load(path, map_location="cpu")
    except Exception as err:  # a truncated or foreign file: pickle, zip and torch all raise their own types
        raise BackendUnavailableError(f"cannot read the {what} weights {path}: {err}") from err


def load_state(model, state: Dict[str, Any], path: str, what: str) -> None:
    try:
        model.load_state_dict(state)
    except (RuntimeError, KeyError, TypeError) as err:  # wrong model size or another network's file
        first = str(err).strip().splitlines()[0] if str(err).strip() else repr(err)
        raise BackendUnavailableError(f"{path} does not fit the {what} model: {first}") from err


class RaftBackend:
    """torchvision RAFT (small or large) from a local state dict; (first_bgr, second_bgr) -> (H, W, 2)."""

    def __init__(self, params: Dict[str, Any]):
        torch = import_torch("flow backend 'raft'")
        try:
            from torchvision.models.optical_flow import raft_large, raft_small
        except ImportError as err:  # torchvision older than 0.12 has no RAFT
            raise BackendUnavailableError("flow backend 'raft' needs torchvision with RAFT (0.12 or newer): "
                                          f"{err}") from err
        if params["model"] not in RAFT_MODELS:
            raise ConfigError(f"flow.raft.model must be small or large, got {params['model']!r}")
        what = f"flow backend 'raft' (RAFT-{params['model']}, flow.raft.weights)"
        state = load_weights(torch, params["weights"], what)
        self.torch = torch
        self.device = torch.device(params["device"])
        self.model = (raft_small if params["model"] == "small" else raft_large)(weights=None, progress=False)
        load_state(self.model, state, params["weights"], f"RAFT-{params['model']}")
        self.model.to(self.device).eval()
        self.iterations = int(params["iterations"])
        if self.iterations < 1:
            raise ConfigError("flow.raft.iterations must be at least 1")

    def _tensor(self, image_bgr: np.ndarray):
        rgb = np.ascontiguousarray(image_bgr[..., ::-1], dtype=np.float32) / 127.5 - 1.0  # RAFT wants [-1, 1]
        return self.torch.from_numpy(rgb).permute(2, 0, 1)[None].to(self.device)

    def __call__(self, first_bgr: np.ndarray, second_bgr: np.ndarray) -> np.ndarray:
        pads = padding(first_bgr.shape[0], first_bgr.shape[1], RAFT_MULTIPLE_PX, RAFT_MIN_SIZE_PX)
        with self.torch.no_grad():
            flows = self.model(self._tensor(pad_image(first_bgr, pads)), self._tensor(pad_image(second_bgr, pads)),
                               num_flow_updates=self.iterations)
        return np.ascontiguousarray(unpad(flows[-1][0].permute(1, 2, 0).cpu().numpy(), pads), dtype=np.float32)


class _Args(dict):
    """FoundationStereo reads its configuration as attributes (an OmegaConf object in its demo)."""

    def __getattr__(self, name):
        try:
            return self[name]
        except KeyError as err:
            raise AttributeError(name) from err


def _foundation_stereo_class(checkout: pathlib.Path):
    """The FoundationStereo class of the user's checkout (``core/foundation_stereo.py``)."""
    module_name, class_name = FOUNDATION_STEREO_ENTRY
    if not (checkout / "core" / "foundation_stereo.py").is_file():
        raise BackendUnavailableError(f"depth.foundation_stereo.checkout {checkout} is not a FoundationStereo "
                                      "checkout (no core/foundation_stereo.py); clone "
                                      "github.com/NVlabs/FoundationStereo")
    loaded = sys.modules.get("core")
    if loaded is not None and checkout not in pathlib.Path(getattr(loaded, "__file__", "/") or "/").resolve().parents:
        for name in [n for n in sys.modules if n == "core" or n.startswith("core.")]:
            del sys.modules[name]  # another package's "core" (or another checkout) must not answer
    if str(checkout) not in sys.path:
        sys.path.insert(0, str(checkout))  # the repository imports itself as top-level "core", "Utils"
    try:
        return getattr(importlib.import_module(module_name), class_name)
    except Exception as err:  # its own dependencies (timm, omegaconf...) may be missing: say which
        raise BackendUnavailableError(f"cannot import {module_name}.{class_name} from {checkout}: "
                                      f"{type(err).__name__}: {err}") from err


def _foundation_stereo_args(checkpoint: pathlib.Path, params: Dict[str, Any]):
    """The model configuration as the demo builds it: cfg.yaml beside the checkpoint, vit_size vitl
    by default, then the run's own settings (valid_iters, hiera)."""
    import yaml
    cfg_path = checkpoint.parent / "cfg.yaml"
    if not cfg_path.is_file():
        raise BackendUnavailableError(f"{cfg_path} is missing: FoundationStereo reads its model configuration "
                                      "from the cfg.yaml that comes with each checkpoint folder")
    cfg = yaml.safe_load(cfg_path.read_text()) or {}
    cfg.setdefault("vit_size", "vitl")
    cfg.update(valid_iters=int(params["valid_iters"]), hiera=int(bool(params["hierarchical"])))
    try:
        from omegaconf import OmegaConf
        return OmegaConf.create(cfg)
    except ImportError:
        return _Args(cfg)


class FoundationStereoBackend:
    """NVlabs/FoundationStereo from the user's checkout and checkpoint; (left_bgr, right_bgr) -> disparity."""

    def __init__(self, params: Dict[str, Any]):
        torch = import_torch("depth backend 'foundation_stereo'")
        if not params["checkout"]:
            raise BackendUnavailableError("depth backend 'foundation_stereo' needs depth.foundation_stereo.checkout: "
                                          "the folder of a clone of github.com/NVlabs/FoundationStereo")
        checkout = pathlib.Path(params["checkout"]).resolve()
        what = "depth backend 'foundation_stereo' (depth.foundation_stereo.checkpoint)"
        state = load_weights(torch, params["checkpoint"], what)
        checkpoint = pathlib.Path(params["checkpoint"]).resolve()
        model_class = _foundation_stereo_class(checkout)
        self.model = model_class(_foundation_stereo_args(checkpoint, params))
        load_state(self.model, state["model"] if isinstance(state, dict) and "model" in state else state,
                   str(checkpoint), "FoundationStereo")
        self.torch = torch
        self.device = torch.device(params["device"])
        self.model.to(self.device).eval()
        self.iterations = int(params["valid_iters"])
        self.hierarchical = bool(params["hierarchical"])
        self.small_ratio = float(params["small_ratio"])

    def _tensor(self, image_bgr: np.ndarray):
        rgb = np.ascontiguousarray(image_bgr[..., ::-1], dtype=np.float32)  # the demo feeds RGB 0..255
        return self.torch.from_numpy(rgb).permute(2, 0, 1)[None].to(self.device)

    def __call__(self, left_bgr: np.ndarray, right_bgr: np.ndarray) -> np.ndarray:
        pads = padding(left_bgr.shape[0], left_bgr.shape[1], FOUNDATION_STEREO_MULTIPLE_PX)
        left, right = self._tensor(pad_image(left_bgr, pads)), self._tensor(pad_image(right_bgr, pads))
        # mixed precision as the demo, on CUDA only (CPU autocast would run bfloat16)
        autocast = (self.torch.cuda.amp.autocast(True) if self.device.type == "cuda"
                    else self.torch.autocast("cpu", enabled=False))
        with self.torch.no_grad(), autocast:
            if self.hierarchical:
                disparity = self.model.run_hierachical(left, right, iters=self.iterations, test_mode=True,
                                                       small_ratio=self.small_ratio)
            else:
                disparity = self.model.forward(left, right, iters=self.iterations, test_mode=True)
        disparity = disparity.float().cpu().numpy().reshape(left.shape[-2:])
        return np.ascontiguousarray(unpad(disparity, pads), dtype=np.float32)
