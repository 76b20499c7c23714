"""The benchmark's table, paper comparison and target checks, from the result dicts (pure text).

A run in which the simulator could not keep up with its nominal rates is marked and its numbers are
shown in brackets; targets count only runs whose source kept up.
"""
from __future__ import annotations

from typing import Any, Dict, List, Mapping, Optional, Sequence

from ..sync_report import PAPER_FIGURES, topic_table
from .metrics import ratio

MB = 1e6
#: The paper's offline recording frequency without the side camera (paper-figures.md).
PAPER_OFFLINE_NO_SIDE_HZ = 15.0
#: The precursor's detached matching took 3-5x the recorded duration (paper-figures.md).
PAPER_DETACHED_PER_RECORDED = (3.0, 5.0)
TARGET_ONLINE_LATENCY_MEAN_MS = 0.5
TARGET_ONLINE_RATE_HZ = 3 * PAPER_FIGURES["online"]["frequency_mean_hz"]
TARGET_DETACHED_PER_RECORDED = 1.0
#: a detached_match clip below this share of the asked rate did less work than the target assumes
SOURCE_SHARE_FOR_SAME_WORK = 0.95
CAMERA_SHORT = {"left": "L", "right": "R", "side": "S"}

COLUMNS = ("scenario", "recorder", "source", "output rate (Hz)", "frames on disk", "samples on disk",
           "kin. latency mean ± std (ms)", "median", "p99", "max", "true sync error kin. / img. (ms)",
           "CPU s/s", "peak RSS (MB)", "disk (MB/s)", "detached_match ÷ recorded")


def _get(data: Any, *path: str) -> Any:
    for key in path:
        if not isinstance(data, Mapping) or key not in data:
            return None
        data = data[key]
    return data


def _num(value: Optional[float], digits: int = 2) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def _pct(value: Optional[float]) -> str:
    return "-" if value is None else f"{100 * value:.1f} %"


def camera_short(topic: str) -> str:
    parts = topic.strip("/").split("/")
    name = parts[-2] if len(parts) >= 2 else topic
    return CAMERA_SHORT.get(name, "S" if parts[0] == "side" else name)


def output_rate_text(result: Mapping[str, Any]) -> str:
    rates = result.get("output_rate_hz") or {}
    if "packets" in rates:
        return _num(rates["packets"], 2)
    return " / ".join(f"{camera_short(t)} {_num(v, 1)}" for t, v in sorted(rates.items(), key=lambda kv: kv[0]))


def counted(result: Mapping[str, Any]) -> bool:
    """True when the run's source kept up (its numbers count)."""
    return bool(_get(result, "source", "kept_up"))


def source_text(result: Mapping[str, Any]) -> str:
    source = result.get("source")
    if source is None:
        return "?"
    if source["kept_up"]:
        return "ok"
    worst = min(source["shortfalls"], key=lambda s: s["achieved_hz"] / s["nominal_hz"])
    return f"BEHIND ({worst['topic']} {worst['achieved_hz']:.1f}/{worst['nominal_hz']:g} Hz)"


def latency_of(result: Mapping[str, Any]) -> Optional[Mapping[str, Any]]:
    """Kinematic latency of the run's clip: the online clip, the detached_match clip, the bag."""
    sync = _get(result, "detached_match", "sync") if result["recorder"] == "offline" else result.get("sync")
    return _get(sync, "latency", "kinematic_topics")


def truth_of(result: Mapping[str, Any]) -> Optional[Mapping[str, Any]]:
    sync = _get(result, "detached_match", "sync") if result["recorder"] == "offline" else result.get("sync")
    return _get(sync, "ground_truth_error")


def row(scenario: str, result: Mapping[str, Any]) -> List[str]:
    if "error" in result:
        return [scenario, result["recorder"], "FAILED: " + result["error"]] + [""] * (len(COLUMNS) - 3)
    latency = latency_of(result) or {}
    truth = truth_of(result) or {}
    usage = result.get("usage") or {}
    frames = result.get("frames") or {}
    samples = result.get("samples")
    kin_truth, img_truth = truth.get("kinematic_topics") or {}, truth.get("image_topics") or {}
    detached = _get(result, "detached_match", "wall_per_recorded_s")
    detached_hz = _get(result, "detached_match", "output_rate_hz")
    cells = [scenario, result["recorder"], source_text(result), output_rate_text(result),
             _pct(frames.get("fraction")),
             "n/a (one per packet)" if samples is None else _pct(samples.get("fraction")),
             f"{_num(latency.get('mean_ms'), 3)} ± {_num(latency.get('std_ms'), 3)}" if latency.get("count") else "-",
             _num(latency.get("median_ms"), 3), _num(latency.get("p99_ms"), 3), _num(latency.get("max_ms"), 3),
             f"{_num(kin_truth.get('mean_ms'))} / {_num(img_truth.get('mean_ms'), 3)}" if kin_truth.get("count") else "-",
             _num(usage.get("cpu_s_per_recorded_s")), _num((usage.get("peak_rss_bytes") or 0) / MB, 0),
             _num((usage.get("bytes_per_recorded_s") or 0) / MB, 1),
             f"{_num(detached)} x ({_num(detached_hz, 1)} Hz clip)" if detached else "-"]
    if not counted(result):
        cells[3:] = [f"({c})" if c not in ("-", "") else c for c in cells[3:]]
    return cells


def markdown_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join(" --- " for _ in header) + "|"]
    lines += ["| " + " | ".join(c.replace("|", "/") for c in r) + " |" for r in rows]
    return "\n".join(lines)


def main_table(results: Mapping[str, Mapping[str, Mapping[str, Any]]]) -> str:
    """One row per scenario and recorder."""
    return markdown_table(COLUMNS, [row(scenario, r) for scenario, by_recorder in results.items()
                                    for r in by_recorder.values()])


def paper_comparison(scenario: str, by_recorder: Mapping[str, Mapping[str, Any]], side_camera: bool) -> str:
    """The paper's recorder figures beside this scenario's, with ours ÷ paper."""
    online = by_recorder.get("online") or {}
    offline = by_recorder.get("offline") or {}
    online_all = _get(online, "sync", "latency", "all_topics") or {}
    online_kin = _get(online, "sync", "latency", "kinematic_topics") or {}
    offline_kin = _get(offline, "detached_match", "sync", "latency", "kinematic_topics") or {}
    offline_all = _get(offline, "detached_match", "sync", "latency", "all_topics") or {}
    left_rate = next((v for t, v in (offline.get("output_rate_hz") or {}).items() if "/left/" in t), None)
    paper_offline_hz = PAPER_FIGURES["offline"]["frequency_mean_hz"] if side_camera else PAPER_OFFLINE_NO_SIDE_HZ
    detached = _get(offline, "detached_match", "wall_per_recorded_s")
    lines = [
        ("online: latency mean, kinematic topics (ms)", PAPER_FIGURES["online"]["latency_mean_ms"], online_kin.get("mean_ms")),
        ("online: latency mean, all topics incl. images (ms)", PAPER_FIGURES["online"]["latency_mean_ms"], online_all.get("mean_ms")),
        ("online: latency median, kinematic topics (ms)", PAPER_FIGURES["online"]["latency_median_ms"], online_kin.get("median_ms")),
        ("online: recording frequency, frames per second (Hz)", PAPER_FIGURES["online"]["frequency_mean_hz"],
         _get(online, "sync", "frequency", "mean_hz") or _get(online, "output_rate_hz", "packets")),
        ("offline: latency mean, kinematic topics (ms)", PAPER_FIGURES["offline"]["latency_mean_ms"], offline_kin.get("mean_ms")),
        ("offline: latency mean, all topics incl. images (ms)", PAPER_FIGURES["offline"]["latency_mean_ms"], offline_all.get("mean_ms")),
        ("offline: latency median, kinematic topics (ms)", PAPER_FIGURES["offline"]["latency_median_ms"], offline_kin.get("median_ms")),
        ("offline: left frames on disk per s (Hz)", paper_offline_hz, left_rate),
        ("offline: detached matching time ÷ recorded time", PAPER_DETACHED_PER_RECORDED[0], detached),
    ]
    rows = []
    for label, paper, ours in lines:
        if "detached" in label:  # the paper gives a range: ours over each end
            low, high = PAPER_DETACHED_PER_RECORDED
            ratios = [ratio(ours, low), ratio(ours, high)]
            ratio_text = "-" if ratios[0] is None else f"{ratios[1]:.3f}-{ratios[0]:.3f}"
            rows.append([label, f"{low:g}-{high:g}", _num(ours, 3), ratio_text])
            continue
        r = ratio(ours, paper)
        rows.append([label, f"{paper:g}", _num(ours, 3), "-" if r is None else f"{r:.3f}"])
    marked = [] if all(counted(r) for r in by_recorder.values() if "error" not in r) else \
        ["", "(the simulator fell behind in at least one run of this scenario: see the source column)"]
    return "\n".join([markdown_table(("metric", "paper", f"ours ({scenario})", "ours ÷ paper"), rows)] + marked)


def _target(name: str, result: Optional[Mapping[str, Any]], value: Optional[float], goal: str, met) -> List[str]:
    if result is None or "error" in result:
        return [name, goal, "-", "not measured"]
    status = ("met" if met(value) else "MISSED") if value is not None else "no value"
    if not counted(result):
        status += " (not counted: source behind)"
    return [name, goal, _num(value, 3), status]


def intake_rows(results: Mapping[str, Mapping[str, Mapping[str, Any]]]) -> List[List[str]]:
    """Per run and camera: published by the simulator (in the recording window), received and written
    by the recorder (per second of its run, from its own report; start-up included, so a little low),
    and what the recorder itself dropped: loss before the recorder is transport."""
    rows = []
    for scenario, by_recorder in results.items():
        for recorder, result in by_recorder.items():
            intake = result.get("intake")
            if "error" in result or not intake:
                continue
            source = _get(result, "source", "image_hz") or {}
            written = intake.get("written_hz") or {}
            dropped = ", ".join(f"{k} {v}" for k, v in (intake.get("dropped_in_recorder") or {}).items() if v is not None)
            for topic, received in sorted((intake.get("received_hz") or {}).items()):
                rows.append([scenario, recorder, camera_short(topic), _num(source.get(topic), 1), _num(received, 1),
                             _num(written.get(topic), 1), dropped or "-"])
    return rows


def intake_table(results) -> str:
    return markdown_table(("scenario", "recorder", "camera", "published (Hz)", "received by the recorder (Hz)",
                           "written (Hz; online: packets)", "dropped inside the recorder (count)"),
                          intake_rows(results))


def targets(results: Mapping[str, Mapping[str, Mapping[str, Any]]], scenarios_1080p: Sequence[str],
            detached_fps: Optional[float] = None) -> List[List[str]]:
    """One row per target; detached_fps is the clip rate the paper scenario asked detached_match for."""
    rows = []
    for scenario in scenarios_1080p:
        online = results.get(scenario, {}).get("online")
        rows.append(_target(f"{scenario}: online kinematic nearest-sample latency mean (ms)", online,
                            (latency_of(online) or {}).get("mean_ms") if online else None,
                            f"≤ {TARGET_ONLINE_LATENCY_MEAN_MS}", lambda v: v <= TARGET_ONLINE_LATENCY_MEAN_MS))
        rows.append(_target(f"{scenario}: online output rate (packets/s)", online,
                            _get(online, "output_rate_hz", "packets") if online else None,
                            f"≥ {TARGET_ONLINE_RATE_HZ:.2f}", lambda v: v >= TARGET_ONLINE_RATE_HZ))
    paper = results.get("paper", {})
    offline = paper.get("offline")
    for what in ("frames", "samples"):
        rows.append(_target(f"paper: offline {what} on disk (fraction)", offline,
                            _get(offline, what, "fraction") if offline else None, "= 1.000", lambda v: v >= 1.0))
    detached = _target("paper: detached_match time ÷ recorded time", offline,
                       _get(offline, "detached_match", "wall_per_recorded_s") if offline else None,
                       f"≤ {TARGET_DETACHED_PER_RECORDED:g}", lambda v: v <= TARGET_DETACHED_PER_RECORDED)
    clip_hz = _get(offline, "detached_match", "output_rate_hz") if offline else None
    if clip_hz is not None and detached_fps and clip_hz < SOURCE_SHARE_FOR_SAME_WORK * detached_fps:
        # fewer frames matched than asked for (the raw log lacked them): less work than the target means
        detached[3] += f" (not comparable: a {clip_hz:.1f} Hz clip of the {detached_fps:g} Hz asked for)"
    rows.append(detached)
    return rows


def targets_table(results, scenarios_1080p, detached_fps=None) -> str:
    return markdown_table(("target", "goal", "ours", "status"), targets(results, scenarios_1080p, detached_fps))


def topic_tables(scenario: str, recorder: str, result: Mapping[str, Any]) -> str:
    """sync_report's per-topic latency and ground-truth tables of one run."""
    sync = _get(result, "detached_match", "sync") if recorder == "offline" else result.get("sync")
    if not sync:
        return ""
    parts = [f"#### {scenario} / {recorder}: latency to the left image stamp", "```", topic_table(sync), "```"]
    if sync.get("ground_truth_error"):
        parts += [f"#### {scenario} / {recorder}: true synchronization error (time code)", "```",
                  topic_table(sync, "ground_truth_error"), "```"]
    return "\n".join(parts)


def machine_text(machine: Mapping[str, Any]) -> str:
    return (f"{machine['cpu_model']}, {machine['cores']} cores, {machine['memory_gb']:.0f} GB RAM, "
            f"{machine['kernel']}; load average {machine['load_before']} before, {machine['load_after']} after")


def results_markdown(meta: Mapping[str, Any], results: Mapping[str, Mapping[str, Mapping[str, Any]]],
                     scenarios: Sequence[Mapping[str, Any]], notes: Sequence[str] = ()) -> str:
    lines = [f"# Benchmark {meta['date']}", "",
             f"Machine: {machine_text(meta['machine'])}.",
             f"Run: `{meta['command']}`, {meta['duration_s']:g} s recorded per scenario and recorder, "
             f"commit {meta['commit']}; `rosbag record {' '.join(meta['rosbag_options'])}`"
             + (f"; the whole run took {meta['bench_wall_s'] / 60:.1f} min." if meta.get("bench_wall_s") else "."), "",
             "## Scenarios", ""]
    loads = meta.get("load_at_scenario_start") or {}
    paper_fps = next((s.get("detached_match_fps") for s in scenarios if s["name"] == "paper"), None)
    lines += [f"- **{s['name']}**: {s['description']}"
              + (f" (load average at its start: {loads[s['name']]})" if s["name"] in loads else "") for s in scenarios]
    lines += ["", "## Results", "", main_table(results), "",
              "Columns: see the README, section *Benchmarks*. Values in brackets: the simulator fell behind "
              "its nominal rates in that run, so they are not counted.", "",
              "## Targets", "", targets_table(results, meta["scenarios_1080p"], paper_fps), "",
              "## Where frames were lost", "",
              "Frames the recorder process never received were lost in the ROS transport (the publisher "
              "drops when a subscriber's socket is not drained); the recorder's own drops are counted in its report.",
              "", intake_table(results), ""]
    for s in scenarios:
        if s["name"] in results:
            lines += [f"## Paper figures beside ours: {s['name']}", "",
                      paper_comparison(s["name"], results[s["name"]], s["side_camera"]), ""]
    if notes:
        lines += ["## Analysis", ""] + list(notes) + [""]
    lines += ["## Per-topic statistics", ""]
    for scenario, by_recorder in results.items():
        for recorder, result in by_recorder.items():
            text = topic_tables(scenario, recorder, result)
            if text:
                lines += [text, ""]
    return "\n".join(lines)
