"""One benchmark session: every scenario recorded and analysed, the results written."""
from __future__ import annotations

import dataclasses
import datetime
import json
import os
import pathlib
import platform
import shutil
import time
from typing import Any, Callable, Dict, List, Optional, Sequence

from ..clip.io import atomic_write_bytes, read_json
from . import analysis, report
from .errors import BenchError
from .runner import (ROSBAG_RECORD, ScenarioRuns, read_bag_stamps, run_detached_match, run_scenario)
from .scenarios import RECORDERS, BenchConfig, Scenario

DETACHED_REPORT = "match_report.json"


@dataclasses.dataclass(frozen=True)
class Scripts:
    """The executables the benchmark runs besides roslaunch and rosbag."""

    detached_match: pathlib.Path  # nodes/detached_match.py
    bag_stamps: pathlib.Path  # bench/bag_stamps.py
    launch_dir: pathlib.Path  # launch/ of the package


def machine_info() -> Dict[str, Any]:
    model, mhz, virtual = "unknown CPU", None, False
    try:
        for line in pathlib.Path("/proc/cpuinfo").read_text().splitlines():
            key, _, value = (part.strip() for part in line.partition(":"))
            if key == "model name" and model == "unknown CPU":
                model = value
            elif key == "cpu MHz" and mhz is None:
                mhz = float(value)
            elif key == "flags":
                virtual = virtual or "hypervisor" in value.split()
        mem_kib = next(int(line.split()[1]) for line in pathlib.Path("/proc/meminfo").read_text().splitlines()
                       if line.startswith("MemTotal:"))
    except (OSError, StopIteration, ValueError):
        mem_kib = 0
    if mhz:
        model += f" at {mhz / 1000:.1f} GHz"
    if virtual:
        model += " (virtual machine)"
    return {"cpu_model": model, "cores": os.cpu_count(), "memory_gb": mem_kib / 1024 ** 2,
            "kernel": f"{platform.system()} {platform.release()}", "load_before": _load(), "load_after": None}


def _load() -> str:
    return " ".join(f"{v:.2f}" for v in os.getloadavg())


def analyse_scenario(config: BenchConfig, runs: ScenarioRuns, scripts: "Scripts",
                     log: Callable[[str], None]) -> Dict[str, Dict[str, Any]]:
    published = analysis.read_published(runs)
    tolerance, duration = config.source_rate_tolerance, config.duration_s
    results: Dict[str, Dict[str, Any]] = {}
    for recorder, error in runs.errors.items():
        results[recorder] = {"recorder": recorder, "error": error}
    for recorder, run in runs.runs.items():
        log(f"bench: {runs.scenario.name}: analysing {recorder}")
        try:
            if recorder == "online":
                results[recorder] = analysis.analyse_online(runs, run, published, tolerance, duration)
            elif recorder == "offline":
                recorded = analysis.offline_recorded_stamps(run.output)
                result = analysis.analyse_recorded_streams(runs, recorder, run, published, recorded, tolerance, duration)
                result["intake"] = analysis.offline_intake_of(run.output)
                match = run_detached_match(scripts.detached_match, run.output, runs.work_dir / recorder, runs.scenario.detached_match_fps,
                                           runs.work_dir / "logs", timeout_s=max(600.0, 20 * duration))
                match_window = (read_json(match.output / DETACHED_REPORT).get("window") or {}).get("duration_s")
                result["detached_match"] = analysis.analyse_detached(match, match_window)
                results[recorder] = result
            elif recorder == ROSBAG_RECORD:
                bag = read_bag_stamps(run.output, runs.work_dir / "bag_stamps.npz", runs.work_dir / "logs", scripts.bag_stamps)
                result = analysis.analyse_recorded_streams(runs, recorder, run, published, bag["stamps"],
                                                           tolerance, duration)
                stamps = analysis.bag_sync_stamps(bag)
                if stamps is not None:
                    result["sync"] = analysis.sync_statistics(stamps)
                results[recorder] = result
        except (BenchError, OSError, ValueError, KeyError) as err:
            results[recorder] = {"recorder": recorder, "error": f"analysis failed: {err}"}
            log(f"bench: {runs.scenario.name}: analysing {recorder} failed: {err}")
    return {r: results[r] for r in RECORDERS if r in results}


def _scenario_json(scenario: Scenario) -> Dict[str, Any]:
    return {"name": scenario.name, "description": scenario.description, "sim": dict(scenario.sim),
            "recorder": dict(scenario.recorder), "detached_match_fps": scenario.detached_match_fps,
            "side_camera": scenario.side_camera}


def run_bench(config: BenchConfig, recorders: Sequence[str], work_root: pathlib.Path, port: int,
              results_dir: pathlib.Path, stem: str, command: str, commit: str, scripts: "Scripts",
              keep_data: bool = False, notes: Sequence[str] = (),
              log: Callable[[str], None] = print) -> Dict[str, Any]:
    machine = machine_info()
    started = time.monotonic()
    results: Dict[str, Dict[str, Dict[str, Any]]] = {}
    sim_usage: Dict[str, Any] = {}
    load_at_start: Dict[str, str] = {}
    for offset, scenario in enumerate(config.scenarios):
        work_dir = work_root / scenario.name
        if work_dir.exists():
            shutil.rmtree(work_dir)
        load_at_start[scenario.name] = _load()
        runs = run_scenario(config, scenario, recorders, work_dir, port + offset, scripts.launch_dir, log=log)
        results[scenario.name] = analyse_scenario(config, runs, scripts, log)
        if runs.sim is not None:
            sim_usage[scenario.name] = {"cpu_s": runs.sim.cpu_s, "peak_rss_bytes": runs.sim.peak_rss_bytes}
        if not keep_data:
            for recorder in recorders:
                shutil.rmtree(work_dir / recorder, ignore_errors=True)  # bags reach gigabytes
        log(report.main_table({scenario.name: results[scenario.name]}))
    machine["load_after"] = _load()
    scenarios = [_scenario_json(s) for s in config.scenarios]
    meta = {"date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
            "machine": machine, "command": command, "commit": commit, "duration_s": config.duration_s,
            "rosbag_options": config.rosbag.record_options(), "recorders": list(recorders),
            "scenarios_1080p": [s["name"] for s in scenarios if s["sim"].get("height", 1080) == 1080],
            "simulator_usage": sim_usage, "load_at_scenario_start": load_at_start, "bench_wall_s": time.monotonic() - started}
    document = {"meta": meta, "scenarios": scenarios, "results": results, "notes": list(notes)}
    write_results(document, results_dir, stem)
    return document


def write_results(document: Dict[str, Any], results_dir: pathlib.Path, stem: str) -> None:
    """<stem>.md (the report) and <stem>.json (every number) in results_dir."""
    results_dir.mkdir(parents=True, exist_ok=True)
    text = report.results_markdown(document["meta"], document["results"], document["scenarios"],
                                   document.get("notes") or ())
    atomic_write_bytes(results_dir / f"{stem}.md", (text + "\n").encode(), fsync=False)
    atomic_write_bytes(results_dir / f"{stem}.json", json.dumps(document, indent=1, default=_json_default).encode(),
                       fsync=False)


def _json_default(value):
    if hasattr(value, "item"):
        return value.item()  # numpy scalars
    raise TypeError(f"{type(value).__name__} is not JSON serializable")
