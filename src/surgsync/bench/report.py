"""The benchmark's table, paper comparison and target checks, from the result dicts (pure text).

A run in which the simulator could not keep up with its nominal rates is marked and its numbers are
shown in brackets; targets count only runs whose source kept up.
"""
from __future__ import annotations

from typing import Any, Dict, List, Mapping, Optional, Sequence

from ..sync_report import PAPER_FIGURES, topic_table
from .metrics import ratio
from .scenarios import camera_of

MB = 1e6
#: The paper's offline recording frequency without the side camera (SurgSync paper).
PAPER_OFFLINE_NO_SIDE_HZ = 15.0
#: The precursor's detached matching took 3-5x the recorded duration (SurgSync paper).
PAPER_DETACHED_PER_RECORDED = (3.0, 5.0)
# The targets of issues #12 (item 5) and #15, checked on the scenarios marked `targets: true`.
TARGET_ONLINE_LATENCY_MEAN_MS = 0.5
TARGET_ONLINE_PACKETS_HZ = 30.0
TARGET_ONLINE_MATCHED = 0.99
TARGET_PUBLICATION_MEDIAN_MS = 2.0
TARGET_PUBLICATION_P99_MS = 10.0
TARGET_DETACHED_PER_RECORDED = 0.5
TARGET_DETACHED_FPS = 10.0  # for a 10 Hz clip of the three cameras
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
    """L / R / S of an image topic under either transport."""
    name = camera_of(topic)
    if name is None:
        parts = topic.strip("/").split("/")
        name = parts[-2] if len(parts) >= 2 else topic
    return CAMERA_SHORT.get(name, name)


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


def _status(value: Optional[float], met: bool, result: Mapping[str, Any]) -> str:
    status = "no value" if value is None else ("met" if met else "MISSED")
    if value is not None and not counted(result):
        status += " (not counted: source behind)"
    return status


def _target_row(name: str, result: Optional[Mapping[str, Any]], goal: str, value: Optional[float],
                text: str, met) -> List[str]:
    if result is None or "error" in result:
        return [name, goal, "-", "not measured" + (f" ({result['error']})" if result and "error" in result else "")]
    return [name, goal, text, _status(value, value is not None and met(value), result)]


def _online_targets(name: str, scenario: Mapping[str, Any], online: Optional[Mapping[str, Any]]) -> List[List[str]]:
    packets = _get(online, "output_rate_hz", "packets") if online else None
    matched = _get(online, "online", "matched_fraction") if online else None
    latency = (latency_of(online) or {}).get("mean_ms") if online and "error" not in online else None
    rows = [
        _target_row(f"{name}: online packets written per second", online, f"≥ {TARGET_ONLINE_PACKETS_HZ:g}",
                    packets, _num(packets), lambda v: v >= TARGET_ONLINE_PACKETS_HZ),
        _target_row(f"{name}: online left images matched", online, f"≥ {100 * TARGET_ONLINE_MATCHED:g} %",
                    matched, _pct(matched), lambda v: v >= TARGET_ONLINE_MATCHED),
        _target_row(f"{name}: online kinematic nearest-sample latency mean (ms)", online,
                    f"≤ {TARGET_ONLINE_LATENCY_MEAN_MS}", latency, _num(latency, 3),
                    lambda v: v <= TARGET_ONLINE_LATENCY_MEAN_MS)]
    if scenario.get("synced_subscriber"):
        pub = (_get(online, "online", "synced", "latency_ms") or {}) if online else {}
        median, p99 = (pub.get("median_ms"), pub.get("p99_ms")) if pub.get("count") else (None, None)
        value = None if median is None or p99 is None else max(median / TARGET_PUBLICATION_MEDIAN_MS,
                                                                   p99 / TARGET_PUBLICATION_P99_MS)
        rows.append(_target_row(f"{name}: publication latency median / p99 (ms)", online,
                                f"≤ {TARGET_PUBLICATION_MEDIAN_MS:g} / ≤ {TARGET_PUBLICATION_P99_MS:g}", value,
                                f"{_num(median)} / {_num(p99)}", lambda v: v <= 1.0))
    return rows


def _offline_targets(name: str, scenario: Mapping[str, Any], offline: Optional[Mapping[str, Any]]) -> List[List[str]]:
    rows = []
    compressed = scenario.get("image_transport") == "compressed"
    for what in ("frames", "samples"):
        value = _get(offline, what, "fraction") if offline else None
        if compressed:
            rows.append(_target_row(f"{name}: offline {what} on disk", offline, "= 100 %", value, _pct(value),
                                    lambda v: v >= 1.0))
        else:
            row = _target_row(f"{name}: offline {what} on disk", offline, "best the CPU and disk allow", value,
                              _pct(value), lambda v: True)
            if row[3].startswith("met"):
                row[3] = row[3].replace("met", "best effort: see the budget", 1)
            rows.append(row)
    detached = _get(offline, "detached_match", "wall_per_recorded_s") if offline else None
    row = _target_row(f"{name}: detached_match time ÷ recorded time ({TARGET_DETACHED_FPS:g} Hz, "
                      f"{len(scenario.get('cameras') or ())} cameras)", offline,
                      f"≤ {TARGET_DETACHED_PER_RECORDED:g}", detached, _num(detached),
                      lambda v: v <= TARGET_DETACHED_PER_RECORDED)
    clip_hz = _get(offline, "detached_match", "output_rate_hz") if offline else None
    asked = scenario.get("detached_match_fps")
    if clip_hz is not None and asked and clip_hz < SOURCE_SHARE_FOR_SAME_WORK * asked:
        # fewer frames matched than asked for (the raw log lacked them): less work than the target means
        row[3] += f" (not comparable: a {clip_hz:.1f} Hz clip of the {asked:g} Hz asked for)"
    rows.append(row)
    return rows


def targets(results: Mapping[str, Mapping[str, Mapping[str, Any]]],
            scenarios: Sequence[Mapping[str, Any]]) -> List[List[str]]:
    """One row per target and scenario marked `targets`: online rate, matching, latency and
    publication latency; offline completeness (a hard target with compressed cameras, the best
    the machine allows with raw ones); detached_match speed on the 10 Hz three-camera clip."""
    rows = []
    for scenario in scenarios:
        if not scenario.get("targets"):
            continue
        name, by_recorder = scenario["name"], results.get(scenario["name"], {})
        recorders = scenario.get("recorders") or ("online", "offline")
        if "online" in recorders:
            rows += _online_targets(name, scenario, by_recorder.get("online"))
        if "offline" in recorders:
            rows += _offline_targets(name, scenario, by_recorder.get("offline"))
    return rows


def targets_table(results, scenarios) -> str:
    return markdown_table(("target", "goal", "ours", "status"), targets(results, scenarios))


def _cores(value: Optional[float]) -> str:
    return _num(value, 2)


def _beside(usage: Mapping[str, Any]) -> Mapping[str, Any]:
    return usage.get("beside") or {}


def cpu_rows(results: Mapping[str, Mapping[str, Mapping[str, Any]]]) -> List[List[str]]:
    """Per run: the recorder's CPU (cores; its kernel share), what ran beside it, the machine's
    busy cores and load, and the per-frame CPU by stage."""
    rows = []
    for scenario, by_recorder in results.items():
        for recorder, result in by_recorder.items():
            if "error" in result:
                continue
            usage = result.get("usage") or {}
            beside = _beside(usage)
            wall = usage.get("wall_s") or 0.0
            stages = result.get("stages") or {}
            kernel = usage.get("system_cpu_s")
            camera_sim = _get(beside, "manager", "camera_sim_cpu_s_per_s")
            sim_by = _get(beside, "sim", "cpu_s_by_process") or {}
            monitored = _get(beside, "sim", "monitored_s") or 0.0
            if camera_sim is None and "camera_sim" in sim_by and monitored:
                camera_sim = sim_by["camera_sim"] / monitored
            dvrk = sim_by.get("dvrk_sim") / monitored if "dvrk_sim" in sim_by and monitored else None
            if recorder == "online":
                per = stages.get("stages_ms_per_packet") or {}
                split = (f"{_num(per.get('decode'), 1)} / {_num(per.get('encode'), 1)} / "
                         f"{_num(per.get('receive_match_write'), 1)} per packet")
            elif recorder == "offline":
                per = stages.get("stages_ms_per_frame") or {}
                split = f"- / {_num(per.get('encode'), 1)} / {_num(per.get('receive_log_write'), 1)} per frame"
            else:
                split = "-"
            rows.append([scenario, recorder, _cores(usage.get("cpu_s_per_recorded_s")),
                         _pct(kernel / usage["cpu_s"]) if kernel is not None and usage.get("cpu_s") else "-",
                         _num(stages.get("cpu_ms_per_frame_received"), 1), split,
                         _cores(camera_sim), _cores(dvrk), _cores(_get(beside, "subscriber", "cores")),
                         _cores(beside.get("other_processes_cores")), _cores(beside.get("machine_busy_cores")),
                         f"{beside.get('load_start', '?').split()[0]} → {(beside.get('load_end') or '?').split()[0]}",
                         _num((usage.get("bytes_per_recorded_s") or 0) / MB, 1)])
            detached = result.get("detached_match") or {}
            if detached.get("stages"):
                per = detached["stages"].get("stages_ms_per_frame") or {}
                rows.append([scenario, "detached_match", _cores(detached.get("cpu_per_recorded_s")),
                             _pct(detached["system_cpu_s"] / detached["cpu_s"]) if detached.get("system_cpu_s") is not None and detached.get("cpu_s") else "-",
                             _num(detached["stages"].get("cpu_ms_per_frame"), 1),
                             f"{_num(per.get('decode'), 1)} / {_num(per.get('encode'), 1)} / "
                             f"{_num(per.get('read_match_write'), 1)} per clip frame",
                             "-", "-", "-", _cores(_get(detached, "beside", "other_processes_cores")),
                             _cores(_get(detached, "beside", "machine_busy_cores")),
                             f"{(_get(detached, 'beside', 'load_start') or '?').split()[0]} → "
                             f"{(_get(detached, 'beside', 'load_end') or '?').split()[0]}",
                             _num((detached.get("bytes_on_disk") or 0) / MB / (detached.get("recorded_s") or 1), 1)])
    return rows


def cpu_table(results) -> str:
    return markdown_table(("scenario", "recorder", "CPU s per recorded s", "of it kernel", "CPU ms per frame received",
                           "decode / encode / rest (ms)", "camera_sim (cores)", "dvrk_sim (cores)",
                           "subscriber (cores)", "other processes (cores)", "machine busy (cores, /proc/stat)",
                           "load 1-min (start → end)", "disk (MB/s)"), cpu_rows(results))


def online_rows(results) -> List[List[str]]:
    rows = []
    for scenario, by_recorder in results.items():
        online = by_recorder.get("online")
        if not online or "error" in online or "error" in (online.get("online") or {"error": 1}):
            continue
        figures = online["online"]
        efforts = (figures.get("png") or {}).get("packets_at_effort") or {}
        synced = figures.get("synced") or {}
        latency = synced.get("latency_ms") or {}
        check = online.get("pixel_check") or {}
        rows.append([scenario, str(figures.get("packets_admitted")), str(figures.get("packets_written")),
                     _pct(figures.get("matched_fraction")), _pct(figures.get("matched_of_received")),
                     str(figures.get("match_drops")), str(figures.get("queue_overflow")),
                     " / ".join(str(efforts.get(k, 0)) for k in ("2", "1", "0")),
                     f"{synced.get('published')} / {synced.get('offered')}",
                     f"{_num(latency.get('median_ms'))} / {_num(latency.get('p99_ms'))} / {_num(latency.get('max_ms'))}"
                     if latency.get("count") else "- (no subscriber)",
                     " / ".join(_num((synced.get(part) or {}).get("p99_ms"))
                                for part in ("decision_ms", "handoff_ms", "publish_ms"))
                     if latency.get("count") else "-",
                     _num(figures.get("disk_mb_per_s"), 1),
                     f"{check.get('checked', 0)} ok, {check.get('mismatched', 0)} wrong" if "error" not in check
                     else f"error: {check['error']}"])
    return rows


def online_table(results) -> str:
    return markdown_table(("scenario", "packets matched", "written", "left matched (of published)",
                           "(of received)", "match drops", "writer queue drops", "packets at PNG effort 2 / 1 / 0",
                           "~synced published / offered", "publication latency median / p99 / max (ms)",
                           "p99 of its parts: decision / handoff / publish (ms)", "disk (MB/s, its report)", "pixels vs publish log"), online_rows(results))


def budget_rows(results, scenarios) -> List[List[str]]:
    """The CPU (and disk) each target needs on this machine, from the measured stage costs."""
    rows = []
    for scenario in scenarios:
        by_recorder = results.get(scenario["name"], {})
        online = by_recorder.get("online") or {}
        budget = online.get("budget")
        if budget:
            effort = budget.get("by_effort") or {}
            def cores(v):
                low, high = v["cores"], v.get("cores_scaled")
                return _num(low) if high is None or abs(high - low) < 0.005 else f"{_num(low)}-{_num(high)}"
            text = "; ".join(f"effort {e}: {cores(v)} cores, {_num(v['disk_mb_per_s'], 0)} MB/s"
                             for e, v in sorted(effort.items(), key=lambda kv: -int(kv[0])))
            rest = _num(budget.get("rest_cores"))
            if budget.get("rest_cores_scaled") is not None and _num(budget["rest_cores_scaled"]) != rest:
                rest += f"-{_num(budget['rest_cores_scaled'])}"
            rows.append([scenario["name"], f"online: {_num(budget['packets_hz'], 0)} packets/s",
                         f"receive/match/write {rest} + JPEG decode {_num(budget.get('decode_cores'))} + PNG: {text}",
                         _num(budget.get("available_cores"))])
        offline = by_recorder.get("offline") or {}
        budget = offline.get("budget")
        if budget:
            rows.append([scenario["name"], f"offline: every frame ({_num(budget['frames_per_s'], 0)} frames/s)",
                         f"{_num(budget.get('cores'))} cores (receive/log/write {_num(budget.get('rest_cores'))} + "
                         f"JPEG encode {_num(budget.get('encode_cores'))}); disk {_num(budget.get('disk_mb_per_s'), 0)} MB/s",
                         _num(budget.get("available_cores"))])
        detached = (offline.get("detached_match") or {}).get("budget")
        if detached:
            rows.append([scenario["name"], f"detached_match ≤ {detached['target']:g}x recorded",
                         f"{_num(detached['cpu_per_recorded_s'])} CPU-s per recorded s: at best "
                         f"{_num(detached['best_wall_ratio'])}x on {detached['cores']} cores; "
                         f"{_num(detached['cores_for_target'], 1)} cores for {detached['target']:g}x",
                         _num(detached.get("available_cores")) if detached.get("available_cores") is not None
                         else str(detached["cores"])])
    return rows


def budget_table(results, scenarios) -> str:
    return markdown_table(("scenario", "to reach", "needs (measured costs)", "cores left to the recorder"),
                          budget_rows(results, scenarios))


def pixel_check_text(results) -> str:
    """One line: the frames whose time code was checked against camera_sim's publish log, in every
    online clip, detached_match clip and bag."""
    checked = wrong = unreadable = 0
    problems: List[str] = []
    for by_recorder in results.values():
        for result in by_recorder.values():
            for check in (result.get("pixel_check"), _get(result, "detached_match", "pixel_check")):
                if isinstance(check, Mapping) and "error" not in check:
                    checked += int(check.get("checked") or 0)
                    wrong += int(check.get("mismatched") or 0)
                    unreadable += int(check.get("unreadable") or 0)
                    problems += list(check.get("problems") or ())
    text = (f"Pixels against stamps: the time code of {checked} frames (first, last and between, per camera, "
            f"of every clip and bag) checked against what camera_sim published under each frame's header stamp: "
            f"{wrong} wrong, {unreadable} unreadable.")
    return text + ("" if not problems else " First: " + "; ".join(problems[:3]))


def codec_text(costs: Optional[Mapping[str, Any]], sample: Optional[Mapping[str, Any]]) -> str:
    if not costs:
        return "Codec timings failed (see the run's log)."
    png = costs.get("png_ms_by_effort") or {}
    ratio = costs.get("png_ratio_by_effort") or {}
    frame = "a simulator frame (left camera)" if (sample or {}).get("png") else "a synthetic frame"
    jpeg = "as camera_sim published it" if (sample or {}).get("jpeg_as_published") else "encoded from that frame at q90"
    rows = [[f"PNG encode, fast encoder, effort {e}", _num(png[e]), f"ratio {_num(ratio.get(e))}"]
            for e in sorted(png, key=lambda k: -int(k))]
    rows += [["JPEG decode, online writer (libjpeg-turbo to RGB, accurate)", _num(costs.get("writer_jpeg_decode_ms")),
              "q90 JPEG of that frame (`png_encode_bench`)"],
             ["JPEG decode (cv2.imdecode, detached_match)", _num(costs.get("jpeg_decode_ms")), f"JPEG {jpeg}"],
             ["JPEG encode q90 (cv2.imencode)", _num(costs.get("jpeg_encode_ms")), "the raw logger's cost per raw frame"]]
    return (f"Single-thread CPU per 1920x1080 frame on {frame} (`png_encode_bench`, OpenCV), median of 7-15:\n\n"
            + markdown_table(("codec", "ms per frame", "note"), rows))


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


def scenario_line(s: Mapping[str, Any], loads: Mapping[str, str], results) -> str:
    mode = ("nodelet" if s.get("nodelet") else "node") + f", {s.get('image_transport', 'raw')} cameras"
    runs = []
    for recorder, result in (results.get(s["name"]) or {}).items():
        beside = _beside(result.get("usage") or {})
        if beside.get("load_start"):
            runs.append(f"{recorder} {beside['load_start'].split()[0]} → {(beside.get('load_end') or '?').split()[0]}")
    text = f"- **{s['name']}** ({mode}; recorders: {', '.join(s.get('recorders') or ())}"
    text += "; live subscriber on ~synced" if s.get("synced_subscriber") else ""
    text += f"): {s['description']}"
    if s["name"] in loads:
        text += f" (load average at its start: {loads[s['name']]}"
        text += f"; 1-min load per run: {', '.join(runs)})" if runs else ")"
    return text


def results_markdown(meta: Mapping[str, Any], results: Mapping[str, Mapping[str, Mapping[str, Any]]],
                     scenarios: Sequence[Mapping[str, Any]], notes: Sequence[str] = ()) -> str:
    machine = meta["machine"]
    lines = [f"# Benchmark {meta['date']}", "",
             f"Machine: {machine_text(machine)}.",
             f"Run: `{meta['command']}`, {meta['duration_s']:g} s recorded per scenario and recorder (each with a "
             f"simulator of its own, {meta.get('warmup_s', 3):g} s warm-up), commit {meta['commit']}; "
             f"`rosbag record {' '.join(meta['rosbag_options'])}`"
             + (f"; the whole run took {meta['bench_wall_s'] / 60:.1f} min." if meta.get("bench_wall_s") else "."), "",
             "## Scenarios", ""]
    loads = meta.get("load_at_scenario_start") or {}
    lines += [scenario_line(s, loads, results) for s in scenarios]
    lines += ["", "## Results", "", main_table(results), "",
              "Columns: see docs/performance.md. Values in brackets: the simulator fell "
              "behind its nominal rates in that run, so they are not counted.", "",
              "## Targets", "", targets_table(results, scenarios), "", pixel_check_text(results), "",
              "## Where the CPU goes", "",
              "Recorder CPU from /proc (nodelet: the manager's CPU during the recording less camera_sim's rate "
              "measured in the warm-up, when the manager held camera_sim alone). decode / encode: frames times "
              "the codec costs below (JPEG decode: the online writer decodes every image of a packet it writes, "
              "nothing else; encode: PNG at the effort each packet was written with, JPEG q90 for each raw frame "
              "the raw logger wrote); rest: receiving (deserialization and socket copies; a pointer in a nodelet), "
              "matching, writing. other processes: CPU of every process outside the benchmark's tree (other users, "
              "kernel threads such as writeback) during the run, a lower bound (one that started and ended "
              "within the run is missed). machine busy: /proc/stat, tick-sampled: it undercounts light, bursty "
              "loads (1 kHz wake-ups), so it can read below the per-process figures, which are exact.",
              "", cpu_table(results), "",
              codec_text(meta.get("codec_costs"), meta.get("codec_sample")), "",
              "## Budget", "",
              "What each target needs at the measured per-frame costs, against the cores left to the recorder "
              "(the machine's cores less the simulator, the live subscriber and other processes during its run)"
              + (f"; the disk wrote {meta['disk_write_mb_per_s']:.0f} MB/s sequentially (1 GB, fdatasync)."
                 if meta.get("disk_write_mb_per_s") else "."),
              "", budget_table(results, scenarios), "",
              "## Online recorder", "", online_table(results), "",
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
