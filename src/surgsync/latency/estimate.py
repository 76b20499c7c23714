"""Per-camera latency statistics, and the camera latency file the recorders read.

The file (``--out``, default ``$ROS_HOME/surgsync_camera_latency.json``, ROS_HOME defaulting to
``~/.ros``; ``--json`` writes the same) is one JSON object, one entry per camera name:

    {"left":  {"latency_ms": 36.012, "std_ms": 0.581, "p99_ms": 36.981, "n": 298},
     "right": {...}, "side": {...}}

- ``latency_ms``: mean capture latency = header.stamp - time the code showed - display latency
  (ms, float); what a recorder subtracts from the camera's stamps to get its capture time;
- ``std_ms``: standard deviation of the per-frame latencies (ms, >= 0; 0 when n == 1);
- ``p99_ms``: their 99th percentile (ms, linear interpolation);
- ``n``: how many decoded frames the figures come from (int >= 1).
Values are rounded to 1 us. Readers ignore other keys in an entry (room for later fields); every
one of the four above must be present and finite. The file is replaced atomically (temp file,
fsync, rename), so a reader never sees half of it.
"""
from __future__ import annotations

import json
import math
import os
import pathlib
from typing import Dict, Mapping, NamedTuple, Sequence

import numpy as np

from ..units import NS_PER_MS, ms_to_ns, ns_to_ms  # noqa: F401 (ms_to_ns, ns_to_ms: part of this module's API)

FILE_NAME = "surgsync_camera_latency.json"
FIELDS = ("latency_ms", "std_ms", "p99_ms", "n")


class LatencyFileError(ValueError):
    """A camera latency file that is missing or not in the format above."""


class CameraLatency(NamedTuple):
    """One camera's entry of the latency file."""
    latency_ms: float
    std_ms: float
    p99_ms: float
    n: int


class LatencyStats(NamedTuple):
    """A camera's measured latency: the file's entry plus the figures only the report shows."""
    latency_ms: float
    std_ms: float
    p99_ms: float
    n: int
    min_ms: float
    median_ms: float
    max_ms: float

    def record(self) -> CameraLatency:
        return CameraLatency(self.latency_ms, self.std_ms, self.p99_ms, self.n)


def summarize(delays_ns: Sequence[int], display_latency_ns: int = 0) -> LatencyStats:
    """Statistics of per-frame latencies: delay = header stamp - displayed time (ns), minus the
    display's latency (the time from the value shown to when the camera sees it on average)."""
    if len(delays_ns) == 0:
        raise ValueError("no latency samples")
    latencies_ms = (np.asarray(delays_ns, np.int64) - int(display_latency_ns)).astype(np.float64) / NS_PER_MS
    std = float(np.std(latencies_ms, ddof=1)) if latencies_ms.size > 1 else 0.0
    return LatencyStats(float(np.mean(latencies_ms)), std, float(np.percentile(latencies_ms, 99)),
                        int(latencies_ms.size), float(np.min(latencies_ms)),
                        float(np.median(latencies_ms)), float(np.max(latencies_ms)))


def default_latency_path() -> pathlib.Path:
    """$ROS_HOME/surgsync_camera_latency.json (ROS_HOME defaults to ~/.ros, as in ROS)."""
    ros_home = os.environ.get("ROS_HOME") or os.path.join(os.path.expanduser("~"), ".ros")
    return pathlib.Path(ros_home) / FILE_NAME


def latency_file_dict(records: Mapping[str, CameraLatency]) -> Dict[str, Dict[str, float]]:
    out = {}
    for camera, record in records.items():
        values = (record.latency_ms, record.std_ms, record.p99_ms)
        if not all(math.isfinite(v) for v in values) or record.std_ms < 0 or int(record.n) < 1:
            raise ValueError(f"camera {camera}: not a valid latency entry: {record}")
        out[str(camera)] = {"latency_ms": round(float(record.latency_ms), 3),
                            "std_ms": round(float(record.std_ms), 3),
                            "p99_ms": round(float(record.p99_ms), 3), "n": int(record.n)}
    return out


def write_latency_file(path, records: Mapping[str, CameraLatency]) -> pathlib.Path:
    """Write (atomically) the latency file; creates its folder. Returns the path written."""
    if not records:
        raise ValueError("no camera to write")
    path = pathlib.Path(path).expanduser()
    text = json.dumps(latency_file_dict(records), indent=2, allow_nan=False) + "\n"
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp")
    with open(tmp, "w") as handle:
        handle.write(text)
        handle.flush()
        os.fsync(handle.fileno())
    os.replace(tmp, path)
    return path


def _number(path, camera, entry, key, integer=False):
    if key not in entry:
        raise LatencyFileError(f"{path}: camera {camera!r} has no {key!r}; re-run latency_probe.py "
                               "to rewrite the file (docs/latency.md)")
    value = entry[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)) or (integer and not isinstance(value, int)):
        raise LatencyFileError(f"{path}: camera {camera!r}: {key} must be a{'n integer' if integer else ' number'}, "
                               f"not {value!r}")
    if not math.isfinite(value):
        raise LatencyFileError(f"{path}: camera {camera!r}: {key} must be finite, not {value!r}")
    return value


def read_latency_records(path) -> Dict[str, CameraLatency]:
    """Every camera's entry of a latency file; LatencyFileError with the fix when it is bad."""
    path = pathlib.Path(path).expanduser()
    try:
        text = path.read_text()
    except FileNotFoundError as err:
        raise LatencyFileError(f"{path}: no camera latency file; measure it with "
                               "`rosrun surgsync latency_probe.py` (docs/latency.md)") from err
    except OSError as err:
        raise LatencyFileError(f"{path}: cannot read the camera latency file: {err}") from err
    try:
        data = json.loads(text)
    except ValueError as err:
        raise LatencyFileError(f"{path}: not a JSON camera latency file ({err}); re-run "
                               "latency_probe.py to rewrite it") from err
    if not isinstance(data, dict) or not data:
        raise LatencyFileError(f"{path}: expected a JSON object of cameras "
                               '({"left": {"latency_ms": ..., "std_ms": ..., "p99_ms": ..., "n": ...}}), '
                               f"got {type(data).__name__ if data else 'nothing'}")
    records = {}
    for camera, entry in data.items():
        if not isinstance(entry, dict):
            raise LatencyFileError(f"{path}: camera {camera!r} must map to an object with "
                                   f"{', '.join(FIELDS)}, not {entry!r}")
        latency = _number(path, camera, entry, "latency_ms")
        std = _number(path, camera, entry, "std_ms")
        p99 = _number(path, camera, entry, "p99_ms")
        n = _number(path, camera, entry, "n", integer=True)
        if std < 0 or n < 1:
            raise LatencyFileError(f"{path}: camera {camera!r}: std_ms must be >= 0 and n >= 1 "
                                   f"(got std_ms {std}, n {n})")
        records[camera] = CameraLatency(float(latency), float(std), float(p99), int(n))
    return records


def read_latency_file(path) -> Dict[str, float]:
    """camera -> mean capture latency in ms (what a recorder subtracts from the camera's stamps)."""
    return {camera: record.latency_ms for camera, record in read_latency_records(path).items()}
