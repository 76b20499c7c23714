"""Crash-safe file writes: temp file in the same folder, fsync, rename. A reader never sees half a file."""
from __future__ import annotations

import json
import os
import pathlib
from typing import Any

from .errors import ClipError, ClipFormatError


def atomic_write_bytes(path, data: bytes, fsync: bool = True) -> None:
    path = pathlib.Path(path)
    tmp = path.with_name(f".{path.name}.tmp")
    with open(tmp, "wb") as handle:
        handle.write(data)
        if fsync:
            handle.flush()
            os.fsync(handle.fileno())
    os.replace(tmp, path)


def atomic_write_json(path, obj: Any, fsync: bool = False) -> None:
    # allow_nan=False: the format forbids NaN/Infinity; builders already reject them.
    atomic_write_bytes(path, json.dumps(obj, allow_nan=False).encode(), fsync=fsync)


def atomic_write_text(path, text: str, fsync: bool = False) -> None:
    atomic_write_bytes(path, text.encode(), fsync=fsync)


def yaml_error_text(err: Exception) -> str:
    """A YAML parser error on one line: '<problem> at line <n>, column <c>' (its own spans several)."""
    mark = getattr(err, "problem_mark", None)
    problem = getattr(err, "problem", None) or str(err).splitlines()[0]
    return f"{problem} at line {mark.line + 1}, column {mark.column + 1}" if mark else problem


def read_json(path) -> Any:
    with open(path, "rb") as handle:
        return json.load(handle)


def read_clip_json(path) -> Any:
    """read_json for readers: a missing or unreadable file raises ClipError, bad JSON ClipFormatError,
    each naming the file."""
    try:
        return read_json(path)
    except FileNotFoundError as err:
        raise ClipError(f"{path} is missing") from err
    except ValueError as err:  # UnicodeDecodeError included
        raise ClipFormatError(f"{path} is not valid JSON: {err}") from err
    except OSError as err:
        raise ClipError(f"cannot read {path}: {err}") from err
