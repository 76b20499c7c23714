"""The process configuration: config/process.yaml holds every key with its default; a user file
overrides any subset. Unknown keys are errors (a typo must not silently fall back to a default)."""
from __future__ import annotations

import copy
import os
import pathlib
from typing import Any, Dict, Mapping, Optional

import yaml

from ..clip.io import yaml_error_text
from .errors import ConfigError

CONFIG_NAME = "process.yaml"


def default_config_path() -> pathlib.Path:
    """config/process.yaml of the source tree, else of an installed package (share/surgsync/config)."""
    candidates = [pathlib.Path(__file__).resolve().parents[3] / "config" / CONFIG_NAME]
    for prefix in filter(None, os.environ.get("CMAKE_PREFIX_PATH", "").split(os.pathsep)):
        candidates.append(pathlib.Path(prefix) / "share" / "surgsync" / "config" / CONFIG_NAME)
    for path in candidates:
        if path.is_file():
            return path
    raise ConfigError(f"cannot find the default {CONFIG_NAME} (looked in {candidates[0].parent}); pass --config")


def _load_yaml(path: pathlib.Path) -> Dict[str, Any]:
    try:
        doc = yaml.safe_load(pathlib.Path(path).read_text())
    except OSError as err:
        raise ConfigError(f"cannot read config {path}: {err}") from err
    except yaml.YAMLError as err:  # its own message spans several lines
        raise ConfigError(f"config {path} is not valid YAML: {yaml_error_text(err)}") from err
    if doc is None:
        return {}
    if not isinstance(doc, dict):
        raise ConfigError(f"config {path} must be a mapping of keys to values")
    return doc


def merge_config(defaults: Mapping[str, Any], overrides: Mapping[str, Any], where: str = "") -> Dict[str, Any]:
    """Deep-merge ``overrides`` into a copy of ``defaults``; every override key must exist there."""
    merged = copy.deepcopy(dict(defaults))
    for key, value in overrides.items():
        name = f"{where}{key}"
        if key not in defaults:
            raise ConfigError(f"unknown config key {name!r} (known here: {', '.join(map(str, defaults))})")
        if isinstance(defaults[key], dict):
            if not isinstance(value, dict):
                raise ConfigError(f"config key {name!r} must be a mapping")
            merged[key] = merge_config(defaults[key], value, f"{name}.")
        else:
            merged[key] = value
    return merged


def load_config(path: Optional[pathlib.Path] = None, overrides: Optional[Mapping[str, Any]] = None) -> Dict[str, Any]:
    """Defaults from config/process.yaml, then the file at ``path``, then ``overrides`` (a dict)."""
    config = _load_yaml(default_config_path())
    if path is not None:
        config = merge_config(config, _load_yaml(path))
    if overrides:
        config = merge_config(config, overrides)
    return config
