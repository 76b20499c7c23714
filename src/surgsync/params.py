"""Node parameters with their defaults in one place: the node's ``config/<node>.yaml``.

A node reads each of its ``~`` parameters with the default taken from that file, so that the YAML
is the only list of parameters and defaults (launch files load it too, then override by arg).
"""
from __future__ import annotations

import pathlib
from typing import Any, Callable, Dict, Iterable, List

import yaml


class ParamError(ValueError):
    """A defaults file that cannot be read, or a parameter of the wrong shape."""


def load_defaults(path) -> Dict[str, Any]:
    path = pathlib.Path(path)
    try:
        defaults = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as err:
        raise ParamError(f"cannot read parameter defaults {path}: {err}") from err
    if not isinstance(defaults, dict):
        raise ParamError(f"{path} must be a mapping of parameter names to defaults")
    return defaults


def read_params(defaults: Dict[str, Any], get_param: Callable[[str, Any], Any]) -> Dict[str, Any]:
    """Every parameter of ``defaults``, read through ``get_param('~name', default)`` (rospy.get_param)."""
    return {name: get_param(f"~{name}", default) for name, default in defaults.items()}


def unknown_params(param_names: Iterable[str], private_ns: str, known: Iterable[str]) -> List[str]:
    """Private parameters that are set but not known (typos in a launch file), as ``~name``."""
    prefix = private_ns.rstrip("/") + "/"
    known = set(known)
    found = set()
    for name in param_names:
        if name.startswith(prefix):
            top = name[len(prefix):].split("/", 1)[0]
            if top not in known:
                found.add(f"~{top}")
    return sorted(found)
