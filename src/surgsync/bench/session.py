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
from typing import Any, Callable, Dict, List, Mapping, Optional, Sequence

from ..clip.io import atomic_write_bytes, read_json
from ..rawlog.recording import RawRecording
from . import analysis, codec_bench, report, stages, targets
from .errors import BenchError
from .runner import (ROSBAG_RECORD, ScenarioRuns, load_average, read_bag_stamps, run_detached_match, run_scenario)
from .scenarios import RECORDERS, BenchConfig, Scenario
from .stages import CodecCosts

DETACHED_REPORT = "match_report.json"


@dataclasses.dataclass(frozen=True)
class Scripts:
    """The executables the benchmark runs besides roslaunch and rosbag."""

    detached_match: pathlib.Path  # nodes/detached_match.py
    bag_stamps: pathlib.Path  # bench/bag_stamps.py
    launch_dir: pathlib.Path  # launch/ of the package
    png_encode_bench: str = "png_encode_bench"  # devel/lib/surgsync/png_encode_bench


def machine_info() -> Dict[str, Any]:
    model, mhz, virtual = "unknown CPU", None, False
    family = {}
    mem_kib = 0
    try:
        for line in pathlib.Path("/proc/cpuinfo").read_text().splitlines():
            key, _, value = (part.strip() for part in line.partition(":"))
            if key == "model name" and model == "unknown CPU":
                model = value
            elif key == "cpu MHz" and mhz is None:
                mhz = float(value)
            elif key in ("cpu family", "model", "stepping") and key not in family:
                family[key] = value
            elif key == "flags":
                virtual = virtual or "hypervisor" in value.split()
        mem_kib = next(int(line.split()[1]) for line in pathlib.Path("/proc/meminfo").read_text().splitlines()
                       if line.startswith("MemTotal:"))
    except (OSError, StopIteration, ValueError):
        pass
    name = model
    if "cpu family" in family and "model" in family:
        name += f" (family {family['cpu family']} model {family['model']})"
    if mhz:
        name += f" at {mhz / 1000:.2f} GHz"
    if virtual:
        name += " (virtual machine)"
    return {"cpu_model": name, "cpu_model_name": model, "cpu_mhz": mhz, "virtual": virtual,
            "cores": os.cpu_count(), "memory_gb": mem_kib / 1024 ** 2,
            "kernel": f"{platform.system()} {platform.release()}", "load_before": load_average(), "load_after": None}


class Samples:
    """One simulator frame kept from the recordings (they are deleted after analysis) for the codec
    timings: a left PNG of an online clip, a left JPEG as camera_sim published it."""

    def __init__(self, folder: pathlib.Path):
        self.png = folder / "sample_left.png"
        self.jpeg = folder / "sample_left.jpg"

    def keep_png(self, clip_dir: pathlib.Path) -> None:
        if self.png.exists():
            return
        source = next(iter(sorted((clip_dir / "image_left").glob("*.png"))), None) \
            if (clip_dir / "image_left").is_dir() else None
        if source is None:
            source = next(iter(sorted(clip_dir.rglob("*.png"))), None)
        if source is not None:
            shutil.copyfile(source, self.png)

    def keep_jpeg(self, raw_dir: pathlib.Path) -> None:
        if self.jpeg.exists():
            return
        recording = RawRecording.open(raw_dir)
        left = recording.cameras.get("left")
        table = left.timetable if left is not None else None
        if left is None or left.codec != "mjpeg" or table is None or table.byte_offsets is None or not len(table):
            return
        with open(left.video_path, "rb") as handle:
            handle.seek(int(table.byte_offsets[0]))
            self.jpeg.write_bytes(handle.read(int(table.byte_sizes[0])))


def _cameras(scenario: Scenario) -> List[str]:
    return ["left", "right"] + (["side"] if scenario.side_camera else [])


def analyse_scenario(config: BenchConfig, runs: ScenarioRuns, scripts: "Scripts", samples: Samples,
                     log: Callable[[str], None]) -> Dict[str, Dict[str, Any]]:
    tolerance, duration = config.source_rate_tolerance, config.duration_s
    results: Dict[str, Dict[str, Any]] = {}
    for recorder, error in runs.errors.items():
        results[recorder] = {"recorder": recorder, "error": error}
    for recorder, run in runs.runs.items():
        log(f"bench: {runs.scenario.name}: analysing {recorder}")
        try:
            published = analysis.read_published(run)
            if recorder == "online":
                results[recorder] = analysis.analyse_online(runs, run, published, tolerance, duration)
                samples.keep_png(run.output)
            elif recorder == "offline":
                recorded = analysis.offline_recorded_stamps(run.output)
                result = analysis.analyse_recorded_streams(runs, recorder, run, published, recorded, tolerance, duration)
                result["intake"] = analysis.offline_intake_of(run.output)
                result["report"] = analysis.offline_report_figures(run.output)
                if runs.scenario.image_transport == "compressed":
                    samples.keep_jpeg(run.output)
                match = run_detached_match(scripts.detached_match, run.output, runs.work_dir / recorder, runs.scenario.detached_match_fps,
                                           runs.work_dir / "logs", timeout_s=max(600.0, 20 * duration))
                match_window = (read_json(match.output / DETACHED_REPORT).get("window") or {}).get("duration_s")
                result["detached_match"] = analysis.analyse_detached(match, match_window, run.camera_publish_log,
                                                                     _cameras(runs.scenario))
                results[recorder] = result
            elif recorder == ROSBAG_RECORD:
                bag = read_bag_stamps(run.output, runs.work_dir / "bag_stamps.npz", runs.work_dir / "logs", scripts.bag_stamps)
                result = analysis.analyse_recorded_streams(runs, recorder, run, published, bag["stamps"],
                                                           tolerance, duration)
                stamps = analysis.bag_sync_stamps(bag, published)
                if stamps is not None:
                    result["sync"] = analysis.sync_statistics(stamps)
                result["pixel_check"] = analysis.bag_pixel_check(bag["pixel"], published)
                results[recorder] = result
        except (BenchError, OSError, ValueError, KeyError) as err:
            results[recorder] = {"recorder": recorder, "error": f"analysis failed: {err}"}
            log(f"bench: {runs.scenario.name}: analysing {recorder} failed: {err}")
    return {r: results[r] for r in RECORDERS if r in results}


def _scenario_json(scenario: Scenario) -> Dict[str, Any]:
    return {"name": scenario.name, "description": scenario.description, "sim": dict(scenario.sim),
            "recorder": dict(scenario.recorder), "detached_match_fps": scenario.detached_match_fps,
            "side_camera": scenario.side_camera, "nodelet": scenario.nodelet,
            "image_transport": scenario.image_transport, "recorders": list(scenario.recorders),
            "synced_subscriber": scenario.synced_subscriber, "targets": scenario.targets,
            "cameras": _cameras(scenario)}


def add_stage_costs(results: Dict[str, Dict[str, Dict[str, Any]]], scenarios: Sequence[Mapping[str, Any]],
                    costs: Optional[CodecCosts], cores: int, recorded_s: float) -> None:
    """Per run: where the recorder's CPU went (stages) and the CPU/disk budget of its target, from
    the results and the scenarios as the results file holds them (so --render can redo it). Rates
    are per recorded second (as the CPU s/s column): the start-up before and the writers' drain
    after the recording are charged to it."""
    if costs is None:
        return
    for scenario in scenarios:
        cameras = len(scenario["cameras"])
        compressed = scenario["image_transport"] == "compressed"
        for recorder, result in results.get(scenario["name"], {}).items():
            if "error" in result:
                continue
            usage = result.get("usage") or {}
            wall = recorded_s
            available = _available_cores(usage, cores)
            if recorder == "online" and "error" not in (result.get("online") or {"error": 1}):
                figures = result["online"]
                received = sum(int(v * (figures.get("wall_time_s") or 0)) for v in
                               ((result.get("intake") or {}).get("received_hz") or {}).values())
                result["stages"] = stages.online_stages(usage["cpu_s"], usage.get("system_cpu_s"), wall, figures,
                                                        received, cameras, compressed, costs)
                result["budget"] = stages.online_budget(result["stages"]["rest_cores"], targets.TARGET_ONLINE_PACKETS_HZ,
                                                        cameras, compressed, costs, available,
                                                        achieved_hz=(result.get("output_rate_hz") or {}).get("packets"))
            elif recorder == "offline":
                cams = ((result.get("report") or {}).get("cameras")) or {}
                if cams:
                    result["stages"] = stages.offline_stages(usage["cpu_s"], usage.get("system_cpu_s"), wall, cams,
                                                             compressed, costs)
                    received_fps = sum((result.get("intake") or {}).get("received_hz", {}).values())
                    published_fps = sum(((result.get("source") or {}).get("image_hz") or {}).values())
                    written_fps = sum((result.get("output_rate_hz") or {}).values())
                    result["budget"] = stages.offline_budget(result["stages"]["rest_cores"], received_fps,
                                                             published_fps, compressed, costs, available,
                                                             (usage.get("bytes_per_recorded_s") or 0) / 1e6, written_fps)
                detached = result.get("detached_match") or {}
                if detached.get("frames"):
                    detached["stages"] = stages.detached_stages(detached["cpu_s"], detached["frames"], cameras, costs)
                    detached["budget"] = stages.detached_budget(detached.get("cpu_per_recorded_s"), cores,
                                                                targets.TARGET_DETACHED_PER_RECORDED)
                    other = (detached.get("beside") or {}).get("other_processes_cores")
                    detached["budget"]["available_cores"] = cores - other if other is not None else None


def _available_cores(usage: Mapping[str, Any], cores: int) -> Optional[float]:
    """Cores left to the recorder: all, less what ran beside it (simulator, camera_sim in the
    manager, the live subscriber) and other processes (runner.foreign_cpu_s)."""
    beside = usage.get("beside") or {}
    if not usage.get("wall_s"):
        return None
    used = ((beside.get("sim") or {}).get("cores") or 0.0) + ((beside.get("subscriber") or {}).get("cores") or 0.0)
    used += ((beside.get("manager") or {}).get("camera_sim_cpu_s_per_s") or 0.0)
    return cores - used - (beside.get("other_processes_cores") or 0.0)


def run_bench(config: BenchConfig, recorders: Sequence[str], work_root: pathlib.Path, port: int,
              results_dir: pathlib.Path, stem: str, command: str, commit: str, scripts: "Scripts",
              keep_data: bool = False, notes: Sequence[str] = (),
              log: Callable[[str], None] = print) -> Dict[str, Any]:
    machine = machine_info()
    started = time.monotonic()
    results: Dict[str, Dict[str, Dict[str, Any]]] = {}
    load_at_start: Dict[str, str] = {}
    work_root.mkdir(parents=True, exist_ok=True)
    samples = Samples(work_root)
    for offset, scenario in enumerate(config.scenarios):
        work_dir = work_root / scenario.name
        if work_dir.exists():
            shutil.rmtree(work_dir)
        load_at_start[scenario.name] = load_average()
        chosen = [r for r in scenario.recorders if r in recorders]
        runs = run_scenario(config, scenario, chosen, work_dir, port + offset, scripts.launch_dir, log=log)
        results[scenario.name] = analyse_scenario(config, runs, scripts, samples, log)
        if not keep_data:
            for recorder in chosen:
                shutil.rmtree(work_dir / recorder, ignore_errors=True)  # bags reach gigabytes
        log(report.main_table({scenario.name: results[scenario.name]}))
    log("bench: timing the codecs on a simulator frame (png_encode_bench, OpenCV JPEG)")
    costs = None
    try:
        costs = codec_bench.measure(scripts.png_encode_bench, samples.png if samples.png.exists() else None,
                                    samples.jpeg if samples.jpeg.exists() else None, work_root / "png_encode_bench.log")
    except BenchError as err:
        log(f"bench: codec timings failed: {err}")
    try:
        disk_mb_per_s = codec_bench.disk_write_mb_per_s(work_root)
    except OSError as err:
        log(f"bench: disk write test failed: {err}")
        disk_mb_per_s = None
    machine["load_after"] = load_average()
    scenarios = [_scenario_json(s) for s in config.scenarios]
    add_stage_costs(results, scenarios, costs, machine["cores"] or 1, config.duration_s)
    meta = {"date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
            "machine": machine, "command": command, "commit": commit, "duration_s": config.duration_s,
            "warmup_s": config.warmup_s,
            "rosbag_options": config.rosbag.record_options(), "recorders": list(recorders),
            "scenarios_1080p": [s["name"] for s in scenarios if s["sim"].get("height", 1080) == 1080],
            "codec_costs": costs.to_json() if costs else None,
            "codec_sample": {"png": samples.png.exists(), "jpeg_as_published": samples.jpeg.exists()},
            "disk_write_mb_per_s": disk_mb_per_s, "work_dir": str(work_root),
            "load_at_scenario_start": load_at_start, "bench_wall_s": time.monotonic() - started}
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
