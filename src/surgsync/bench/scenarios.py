"""The benchmark scenario table (bench/scenarios.yaml): parsing and checks, no I/O beyond the file."""
from __future__ import annotations

import dataclasses
import math
import pathlib
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple

import yaml

from .errors import BenchConfigError

RECORDERS = ("online", "offline", "rosbag")
#: sim.launch arguments a scenario may set (every other simulator parameter keeps config/sim.yaml).
SIM_ARGS = ("arms", "width", "height", "stereo_rate_hz", "side_rate_hz", "enable_side", "rate_hz",
            "jitter_ms", "burst_period_s", "burst_samples")
RECORDER_ARGS = ("arms", "side_camera")
#: config/sim.yaml defaults the nominal rates fall back on when a scenario leaves them out.
SIM_DEFAULT_RATES_HZ = {"rate_hz": 1000.0, "stereo_rate_hz": 60.0, "side_rate_hz": 30.0}


@dataclasses.dataclass(frozen=True)
class RosbagSettings:
    buffsize_mb: int = 256
    chunksize_kb: int = 768
    tcpnodelay: bool = False

    def record_options(self) -> List[str]:
        """The `rosbag record` options these settings stand for."""
        options = [f"--buffsize={self.buffsize_mb}", f"--chunksize={self.chunksize_kb}"]
        return options + (["--tcpnodelay"] if self.tcpnodelay else [])


@dataclasses.dataclass(frozen=True)
class Scenario:
    name: str
    description: str
    sim: Mapping[str, Any]
    recorder: Mapping[str, Any]
    detached_match_fps: Optional[float]

    @property
    def arms(self) -> Tuple[str, ...]:
        return tuple(str(self.recorder.get("arms", self.sim.get("arms", ""))).replace(",", " ").split())

    @property
    def side_camera(self) -> bool:
        return bool(self.recorder.get("side_camera", False))

    def nominal_rate_hz(self, topic: str) -> Optional[float]:
        """The rate the simulator should publish topic at; None for event topics (contact, info)."""
        if topic.endswith("/image_raw"):
            key = "side_rate_hz" if topic.startswith("/side/") else "stereo_rate_hz"
        elif topic.startswith("/IO/") or topic.endswith("/contact") or topic.endswith("/camera_info"):
            return None
        else:
            key = "rate_hz"
        return float(self.sim.get(key, SIM_DEFAULT_RATES_HZ[key]))

    def sim_launch_args(self) -> List[str]:
        """`name:=value` arguments for sim.launch (booleans as true/false), one argv element each."""
        return [f"{key}:={_launch_value(value)}" for key, value in self.sim.items()]

    def recorder_launch_args(self) -> List[str]:
        return [f"{key}:={_launch_value(value)}" for key, value in self.recorder.items()]


@dataclasses.dataclass(frozen=True)
class BenchConfig:
    duration_s: float
    warmup_s: float
    source_rate_tolerance: float
    rosbag: RosbagSettings
    scenarios: Tuple[Scenario, ...]

    def select(self, names: Sequence[str]) -> "BenchConfig":
        """Only the named scenarios, in the table's order (BenchConfigError on an unknown name)."""
        known = [s.name for s in self.scenarios]
        unknown = [n for n in names if n not in known]
        if unknown:
            raise BenchConfigError(f"unknown scenario(s) {', '.join(unknown)}: choose from {', '.join(known)}")
        return dataclasses.replace(self, scenarios=tuple(s for s in self.scenarios if s.name in names))


def _launch_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    return str(value)  # one argv element each: no shell quoting


def _positive(value: Any, what: str) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError) as err:
        raise BenchConfigError(f"{what} must be a number, got {value!r}") from err
    if not (number > 0 and math.isfinite(number)):
        raise BenchConfigError(f"{what} must be > 0, got {value!r}")
    return number


def _mapping(value: Any, what: str, allowed: Sequence[str]) -> Dict[str, Any]:
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise BenchConfigError(f"{what} must be a mapping, got {value!r}")
    unknown = sorted(set(value) - set(allowed))
    if unknown:
        raise BenchConfigError(f"{what}: unknown key(s) {', '.join(unknown)}; allowed: {', '.join(allowed)}")
    return dict(value)


def parse_config(data: Any, quick: bool = False, duration_s: Optional[float] = None) -> BenchConfig:
    """The table from parsed YAML; duration_s overrides the file's full/quick duration."""
    if not isinstance(data, dict) or not isinstance(data.get("scenarios"), list) or not data["scenarios"]:
        raise BenchConfigError("the scenario file needs a non-empty 'scenarios' list")
    durations = data.get("durations_s") or {}
    mode = "quick" if quick else "full"
    if duration_s is None:
        if mode not in durations:
            raise BenchConfigError(f"durations_s.{mode} is missing")
        duration_s = durations[mode]
    scenarios = []
    for position, entry in enumerate(data["scenarios"]):
        if not isinstance(entry, dict) or not entry.get("name"):
            raise BenchConfigError(f"scenario #{position + 1} needs a name")
        name = str(entry["name"])
        fps = entry.get("detached_match_fps")
        scenarios.append(Scenario(
            name=name, description=str(entry.get("description", "")),
            sim=_mapping(entry.get("sim"), f"scenario {name}: sim", SIM_ARGS),
            recorder=_mapping(entry.get("recorder"), f"scenario {name}: recorder", RECORDER_ARGS),
            detached_match_fps=None if fps is None else _positive(fps, f"scenario {name}: detached_match_fps")))
        if not scenarios[-1].arms:
            raise BenchConfigError(f"scenario {name}: no arms (set recorder.arms or sim.arms)")
    names = [s.name for s in scenarios]
    if len(set(names)) != len(names):
        raise BenchConfigError(f"scenario names must be unique: {', '.join(names)}")
    rosbag = _mapping(data.get("rosbag"), "rosbag", ("buffsize_mb", "chunksize_kb", "tcpnodelay"))
    settings = RosbagSettings(
        buffsize_mb=int(_positive(rosbag.get("buffsize_mb", 256), "rosbag.buffsize_mb")),
        chunksize_kb=int(_positive(rosbag.get("chunksize_kb", 768), "rosbag.chunksize_kb")),
        tcpnodelay=bool(rosbag.get("tcpnodelay", False)))
    tolerance = float(data.get("source_rate_tolerance", 0.95))
    if not 0 < tolerance <= 1:
        raise BenchConfigError(f"source_rate_tolerance must be in (0, 1], got {tolerance}")
    return BenchConfig(duration_s=_positive(duration_s, f"durations_s.{mode}"),
                       warmup_s=float(data.get("warmup_s", 3.0)), source_rate_tolerance=tolerance,
                       rosbag=settings, scenarios=tuple(scenarios))


def load_config(path, quick: bool = False, duration_s: Optional[float] = None) -> BenchConfig:
    path = pathlib.Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except OSError as err:
        raise BenchConfigError(f"cannot read {path}: {err.strerror}") from err
    except yaml.YAMLError as err:
        raise BenchConfigError(f"{path} is not valid YAML: {err}") from err
    return parse_config(data, quick=quick, duration_s=duration_s)
