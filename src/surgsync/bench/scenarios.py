"""The benchmark scenario table (bench/scenarios.yaml): parsing and checks, no I/O beyond the file."""
from __future__ import annotations

import dataclasses
import math
import pathlib
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple

import yaml

from .errors import BenchConfigError

RECORDERS = ("online", "offline", "rosbag")
#: The recorders a scenario runs when it does not list them: rosbag only where it can record what
#: the others do (a node of its own, raw cameras: `rosbag record` cannot join a nodelet manager).
DEFAULT_RECORDERS = ("online", "offline")
#: sim.launch arguments a scenario may set (every other simulator parameter keeps config/sim.yaml).
SIM_ARGS = ("arms", "width", "height", "stereo_rate_hz", "side_rate_hz", "enable_side", "rate_hz",
            "jitter_ms", "burst_period_s", "burst_samples", "image_transport", "compressed_replay_frames")
#: record_online.launch / record_offline.launch arguments a scenario may set. `nodelet` true: the
#: recorder is loaded into the nodelet manager that holds camera_sim (the runner starts both).
RECORDER_ARGS = ("arms", "side_camera", "nodelet", "image_transport")
IMAGE_TRANSPORTS = ("raw", "compressed")
#: The image topic of a camera under each transport (sim.launch and the recorders agree on it).
IMAGE_TOPIC_SUFFIX = {"raw": "/image_raw", "compressed": "/image_raw/compressed"}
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
    recorders: Tuple[str, ...] = DEFAULT_RECORDERS
    #: an online run starts `synced_echo.py` on /online_recorder/synced: the recorder publishes
    #: (and measures the publication latency of) its live packets only while somebody subscribes
    synced_subscriber: bool = False
    #: the issues' targets (offline completeness, online rate and matching, publication latency,
    #: detached_match speed) are checked on this scenario (the paper's streams)
    targets: bool = False

    @property
    def arms(self) -> Tuple[str, ...]:
        return tuple(str(self.recorder.get("arms", self.sim.get("arms", ""))).replace(",", " ").split())

    @property
    def side_camera(self) -> bool:
        return bool(self.recorder.get("side_camera", False))

    @property
    def nodelet(self) -> bool:
        """True: camera_sim and the recorder in one nodelet manager (the launch files' default is
        true, the table's false: a scenario that leaves it out is the node path it always was)."""
        return bool(self.recorder.get("nodelet", False))

    @property
    def image_transport(self) -> str:
        return str(self.recorder.get("image_transport", self.sim.get("image_transport", "raw")))

    def nominal_rate_hz(self, topic: str) -> Optional[float]:
        """The rate the simulator should publish topic at; None for event topics (contact, info)."""
        if is_image_topic(topic):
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
        """`name:=value` arguments for record_*.launch; `nodelet` is always given (the launch files
        default to true), the manager arguments are the runner's."""
        args = {"nodelet": self.nodelet, **self.recorder}
        return [f"{key}:={_launch_value(value)}" for key, value in args.items()]


def is_image_topic(topic: str) -> bool:
    """A camera's image topic under either transport (`.../image_raw`, `.../image_raw/compressed`)."""
    return topic.endswith(tuple(IMAGE_TOPIC_SUFFIX.values()))


def camera_of(topic: str) -> Optional[str]:
    """left / right / side (or the namespace's last part) of an image topic; None for other topics."""
    if not is_image_topic(topic):
        return None
    base = topic[:-len("/compressed")] if topic.endswith("/compressed") else topic
    parts = base.strip("/").split("/")[:-1]  # without image_raw
    if not parts:
        return None
    return "side" if parts[0] == "side" else parts[-1]


@dataclasses.dataclass(frozen=True)
class BenchConfig:
    duration_s: float
    warmup_s: float
    source_rate_tolerance: float
    rosbag: RosbagSettings
    scenarios: Tuple[Scenario, ...]
    #: what `make bench` runs without --scenario (the table's default_scenarios; all when absent)
    default_scenarios: Tuple[str, ...] = ()

    def select(self, names: Sequence[str]) -> "BenchConfig":
        """Only the named scenarios, in the table's order (BenchConfigError on an unknown name);
        "all" selects every scenario, "default" the default set."""
        known = [s.name for s in self.scenarios]
        if "all" in names:
            names = known
        elif "default" in names:
            names = [n for n in names if n != "default"] + list(self.default_scenarios or known)
        unknown = [n for n in names if n not in known]
        if unknown:
            raise BenchConfigError(f"unknown scenario(s) {', '.join(unknown)}: choose from {', '.join(known)}")
        return dataclasses.replace(self, scenarios=tuple(s for s in self.scenarios if s.name in names))

    def default(self) -> "BenchConfig":
        """The scenarios `make bench` runs: default_scenarios, or every scenario without that list."""
        return self.select(self.default_scenarios) if self.default_scenarios else self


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
        scenarios.append(_scenario(entry))
    names = [s.name for s in scenarios]
    if len(set(names)) != len(names):
        raise BenchConfigError(f"scenario names must be unique: {', '.join(names)}")
    if {"all", "default"} & set(names):
        raise BenchConfigError("'all' and 'default' are --scenario words, not scenario names")
    default = data.get("default_scenarios") or []
    if not isinstance(default, list) or any(str(n) not in names for n in default):
        raise BenchConfigError(f"default_scenarios must list scenarios of the table ({', '.join(names)}), "
                               f"got {default!r}")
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
                       rosbag=settings, scenarios=tuple(scenarios), default_scenarios=tuple(str(n) for n in default))


SCENARIO_KEYS = ("name", "description", "sim", "recorder", "detached_match_fps", "recorders", "synced_subscriber",
                 "targets")


def _bool(value: Any, what: str) -> bool:
    if not isinstance(value, bool):
        raise BenchConfigError(f"{what} must be true or false, got {value!r}")
    return value


def _scenario(entry: Mapping[str, Any]) -> Scenario:
    """One entry of the table, checked: the recorders it runs can run it, its cameras and its
    recorder use one transport."""
    name = str(entry["name"])
    unknown = sorted(set(entry) - set(SCENARIO_KEYS))
    if unknown:
        raise BenchConfigError(f"scenario {name}: unknown key(s) {', '.join(unknown)}; allowed: {', '.join(SCENARIO_KEYS)}")
    fps = entry.get("detached_match_fps")
    sim = _mapping(entry.get("sim"), f"scenario {name}: sim", SIM_ARGS)
    recorder = _mapping(entry.get("recorder"), f"scenario {name}: recorder", RECORDER_ARGS)
    if "nodelet" in recorder:
        _bool(recorder["nodelet"], f"scenario {name}: recorder.nodelet")
    for where, args in (("sim", sim), ("recorder", recorder)):
        if "image_transport" in args and args["image_transport"] not in IMAGE_TRANSPORTS:
            raise BenchConfigError(f"scenario {name}: {where}.image_transport must be one of "
                                   f"{', '.join(IMAGE_TRANSPORTS)}, got {args['image_transport']!r}")
    if sim.get("image_transport", "raw") != recorder.get("image_transport", "raw"):
        raise BenchConfigError(f"scenario {name}: sim.image_transport ({sim.get('image_transport', 'raw')}) and "
                               f"recorder.image_transport ({recorder.get('image_transport', 'raw')}) differ: the "
                               "recorder would subscribe to topics nobody publishes; set both")
    if "compressed_replay_frames" in sim:
        frames = sim["compressed_replay_frames"]
        if isinstance(frames, bool) or not isinstance(frames, int) or frames < 0:
            raise BenchConfigError(f"scenario {name}: sim.compressed_replay_frames must be an integer >= 0, "
                                   f"got {frames!r}")
        if sim.get("image_transport", "raw") != "compressed":
            raise BenchConfigError(f"scenario {name}: sim.compressed_replay_frames needs sim.image_transport compressed")
    recorders = entry.get("recorders", list(DEFAULT_RECORDERS))
    if not isinstance(recorders, list) or not recorders or any(r not in RECORDERS for r in recorders) \
            or len(set(recorders)) != len(recorders):
        raise BenchConfigError(f"scenario {name}: recorders must be a non-empty list of distinct "
                               f"{', '.join(RECORDERS)}, got {recorders!r}")
    scenario = Scenario(
        name=name, description=str(entry.get("description", "")), sim=sim, recorder=recorder,
        detached_match_fps=None if fps is None else _positive(fps, f"scenario {name}: detached_match_fps"),
        recorders=tuple(r for r in RECORDERS if r in recorders),
        synced_subscriber=_bool(entry.get("synced_subscriber", False), f"scenario {name}: synced_subscriber"),
        targets=_bool(entry.get("targets", False), f"scenario {name}: targets"))
    if not scenario.arms:
        raise BenchConfigError(f"scenario {name}: no arms (set recorder.arms or sim.arms)")
    if "rosbag" in scenario.recorders and (scenario.nodelet or scenario.image_transport != "raw"):
        raise BenchConfigError(f"scenario {name}: rosbag records only node scenarios with raw cameras "
                               "(`rosbag record` cannot join a nodelet manager, and the bench reads raw images "
                               "of a bag): drop it from recorders")
    return scenario


def load_config(path, quick: bool = False, duration_s: Optional[float] = None) -> BenchConfig:
    path = pathlib.Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except OSError as err:
        raise BenchConfigError(f"cannot read {path}: {err.strerror}") from err
    except yaml.YAMLError as err:
        raise BenchConfigError(f"{path} is not valid YAML: {err}") from err
    return parse_config(data, quick=quick, duration_s=duration_s)
