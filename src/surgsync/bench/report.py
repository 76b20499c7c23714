"""The benchmark's table, paper comparison and target checks, from the result dicts (pure text).

A run in which the simulator could not keep up with its nominal rates is marked and its numbers are
shown in brackets; targets count only runs whose source kept up (targets.py).
"""
from __future__ import annotations

from typing import Any, List, Mapping, Optional, Sequence

from ..sync_report import topic_table
from .cells import (MB, camera_short, counted, get_path, latency_of, markdown_table, num, output_rate_text, pct,
                    source_text, truth_of)
from .targets import paper_comparison, targets_table

COLUMNS = ("scenario", "recorder", "source", "output rate (Hz)", "frames on disk", "samples on disk",
           "kin. latency mean ± std (ms)", "median", "p99", "max", "true sync error kin. / img. (ms)",
           "CPU s/s", "peak RSS (MB)", "disk (MB/s)", "detached_match ÷ recorded")


def row(scenario: str, result: Mapping[str, Any]) -> List[str]:
    if "error" in result:
        return [scenario, result["recorder"], "FAILED: " + result["error"]] + [""] * (len(COLUMNS) - 3)
    latency = latency_of(result) or {}
    truth = truth_of(result) or {}
    usage = result.get("usage") or {}
    frames = result.get("frames") or {}
    samples = result.get("samples")
    kin_truth, img_truth = truth.get("kinematic_topics") or {}, truth.get("image_topics") or {}
    detached = get_path(result, "detached_match", "wall_per_recorded_s")
    detached_hz = get_path(result, "detached_match", "output_rate_hz")
    cells = [scenario, result["recorder"], source_text(result), output_rate_text(result),
             pct(frames.get("fraction")),
             "n/a (one per packet)" if samples is None else pct(samples.get("fraction")),
             f"{num(latency.get('mean_ms'), 3)} ± {num(latency.get('std_ms'), 3)}" if latency.get("count") else "-",
             num(latency.get("median_ms"), 3), num(latency.get("p99_ms"), 3), num(latency.get("max_ms"), 3),
             f"{num(kin_truth.get('mean_ms'))} / {num(img_truth.get('mean_ms'), 3)}" if kin_truth.get("count") else "-",
             num(usage.get("cpu_s_per_recorded_s")), num((usage.get("peak_rss_bytes") or 0) / MB, 0),
             num((usage.get("bytes_per_recorded_s") or 0) / MB, 1),
             f"{num(detached)} x ({num(detached_hz, 1)} Hz clip)" if detached else "-"]
    if not counted(result):
        cells[3:] = [f"({c})" if c not in ("-", "") else c for c in cells[3:]]
    return cells


def main_table(results: Mapping[str, Mapping[str, Mapping[str, Any]]]) -> str:
    """One row per scenario and recorder."""
    return markdown_table(COLUMNS, [row(scenario, r) for scenario, by_recorder in results.items()
                                    for r in by_recorder.values()])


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
            source = get_path(result, "source", "image_hz") or {}
            written = intake.get("written_hz") or {}
            dropped = ", ".join(f"{k} {v}" for k, v in (intake.get("dropped_in_recorder") or {}).items() if v is not None)
            for topic, received in sorted((intake.get("received_hz") or {}).items()):
                rows.append([scenario, recorder, camera_short(topic), num(source.get(topic), 1), num(received, 1),
                             num(written.get(topic), 1), dropped or "-"])
    return rows


def intake_table(results) -> str:
    return markdown_table(("scenario", "recorder", "camera", "published (Hz)", "received by the recorder (Hz)",
                           "written (Hz; online: packets)", "dropped inside the recorder (count)"),
                          intake_rows(results))


def _cores(value: Optional[float]) -> str:
    return num(value, 2)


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
            camera_sim = get_path(beside, "manager", "camera_sim_cpu_s_per_s")
            sim_by = get_path(beside, "sim", "cpu_s_by_process") or {}
            monitored = get_path(beside, "sim", "monitored_s") or 0.0
            if camera_sim is None and "camera_sim" in sim_by and monitored:
                camera_sim = sim_by["camera_sim"] / monitored
            dvrk = sim_by.get("dvrk_sim") / monitored if "dvrk_sim" in sim_by and monitored else None
            if recorder == "online":
                per = stages.get("stages_ms_per_packet") or {}
                split = (f"{num(per.get('decode'), 1)} / {num(per.get('encode'), 1)} / "
                         f"{num(per.get('receive_match_write'), 1)} per packet")
            elif recorder == "offline":
                per = stages.get("stages_ms_per_frame") or {}
                split = f"- / {num(per.get('encode'), 1)} / {num(per.get('receive_log_write'), 1)} per frame"
            else:
                split = "-"
            rows.append([scenario, recorder, _cores(usage.get("cpu_s_per_recorded_s")),
                         pct(kernel / usage["cpu_s"]) if kernel is not None and usage.get("cpu_s") else "-",
                         num(stages.get("cpu_ms_per_frame_received"), 1), split,
                         _cores(camera_sim), _cores(dvrk), _cores(get_path(beside, "subscriber", "cores")),
                         _cores(beside.get("other_processes_cores")), _cores(beside.get("machine_busy_cores")),
                         f"{beside.get('load_start', '?').split()[0]} → {(beside.get('load_end') or '?').split()[0]}",
                         num((usage.get("bytes_per_recorded_s") or 0) / MB, 1)])
            detached = result.get("detached_match") or {}
            if detached.get("stages"):
                per = detached["stages"].get("stages_ms_per_frame") or {}
                rows.append([scenario, "detached_match", _cores(detached.get("cpu_per_recorded_s")),
                             pct(detached["system_cpu_s"] / detached["cpu_s"]) if detached.get("system_cpu_s") is not None and detached.get("cpu_s") else "-",
                             num(detached["stages"].get("cpu_ms_per_frame"), 1),
                             f"{num(per.get('decode'), 1)} / {num(per.get('encode'), 1)} / "
                             f"{num(per.get('read_match_write'), 1)} per clip frame",
                             "-", "-", "-", _cores(get_path(detached, "beside", "other_processes_cores")),
                             _cores(get_path(detached, "beside", "machine_busy_cores")),
                             f"{(get_path(detached, 'beside', 'load_start') or '?').split()[0]} → "
                             f"{(get_path(detached, 'beside', 'load_end') or '?').split()[0]}",
                             num((detached.get("bytes_on_disk") or 0) / MB / (detached.get("recorded_s") or 1), 1)])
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
                     pct(figures.get("matched_fraction")), pct(figures.get("matched_of_received")),
                     str(figures.get("match_drops")), str(figures.get("queue_overflow")),
                     " / ".join(str(efforts.get(k, 0)) for k in ("2", "1", "0")),
                     f"{synced.get('published')} / {synced.get('offered')}",
                     f"{num(latency.get('median_ms'))} / {num(latency.get('p99_ms'))} / {num(latency.get('max_ms'))}"
                     if latency.get("count") else "- (no subscriber)",
                     " / ".join(num((synced.get(part) or {}).get("p99_ms"))
                                for part in ("decision_ms", "handoff_ms", "publish_ms"))
                     if latency.get("count") else "-",
                     num(figures.get("disk_mb_per_s"), 1),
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
                return num(low) if high is None or abs(high - low) < 0.005 else f"{num(low)}-{num(high)}"
            text = "; ".join(f"effort {e}: {cores(v)} cores, {num(v['disk_mb_per_s'], 0)} MB/s"
                             for e, v in sorted(effort.items(), key=lambda kv: -int(kv[0])))
            rest = num(budget.get("rest_cores"))
            if budget.get("rest_cores_scaled") is not None and num(budget["rest_cores_scaled"]) != rest:
                rest += f"-{num(budget['rest_cores_scaled'])}"
            rows.append([scenario["name"], f"online: {num(budget['packets_hz'], 0)} packets/s",
                         f"receive/match/write {rest} + JPEG decode {num(budget.get('decode_cores'))} + PNG: {text}",
                         num(budget.get("available_cores"))])
        offline = by_recorder.get("offline") or {}
        budget = offline.get("budget")
        if budget:
            rows.append([scenario["name"], f"offline: every frame ({num(budget['frames_per_s'], 0)} frames/s)",
                         f"{num(budget.get('cores'))} cores (receive/log/write {num(budget.get('rest_cores'))} + "
                         f"JPEG encode {num(budget.get('encode_cores'))}); disk {num(budget.get('disk_mb_per_s'), 0)} MB/s",
                         num(budget.get("available_cores"))])
        detached = (offline.get("detached_match") or {}).get("budget")
        if detached:
            rows.append([scenario["name"], f"detached_match ≤ {detached['target']:g}x recorded",
                         f"{num(detached['cpu_per_recorded_s'])} CPU-s per recorded s: at best "
                         f"{num(detached['best_wall_ratio'])}x on {detached['cores']} cores; "
                         f"{num(detached['cores_for_target'], 1)} cores for {detached['target']:g}x",
                         num(detached.get("available_cores")) if detached.get("available_cores") is not None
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
            for check in (result.get("pixel_check"), get_path(result, "detached_match", "pixel_check")):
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
    rows = [[f"PNG encode, fast encoder, effort {e}", num(png[e]), f"ratio {num(ratio.get(e))}"]
            for e in sorted(png, key=lambda k: -int(k))]
    rows += [["JPEG decode, online writer (libjpeg-turbo to RGB, accurate)", num(costs.get("writer_jpeg_decode_ms")),
              "q90 JPEG of that frame (`png_encode_bench`)"],
             ["JPEG decode (cv2.imdecode, detached_match)", num(costs.get("jpeg_decode_ms")), f"JPEG {jpeg}"],
             ["JPEG encode q90 (cv2.imencode)", num(costs.get("jpeg_encode_ms")), "the raw logger's cost per raw frame"]]
    return (f"Single-thread CPU per 1920x1080 frame on {frame} (`png_encode_bench`, OpenCV), median of 7-15:\n\n"
            + markdown_table(("codec", "ms per frame", "note"), rows))


def topic_tables(scenario: str, recorder: str, result: Mapping[str, Any]) -> str:
    """sync_report's per-topic latency and ground-truth tables of one run."""
    sync = get_path(result, "detached_match", "sync") if recorder == "offline" else result.get("sync")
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
