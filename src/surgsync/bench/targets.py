"""The benchmark's targets (issues #12 and #15) and its comparison with the SurgSync paper's figures."""
from __future__ import annotations

from typing import Any, List, Mapping, Optional, Sequence

from ..sync_report import PAPER_FIGURES
from .cells import counted, get_path, latency_of, markdown_table, num, pct
from .metrics import ratio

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
def paper_comparison(scenario: str, by_recorder: Mapping[str, Mapping[str, Any]], side_camera: bool) -> str:
    """The paper's recorder figures beside this scenario's, with ours ÷ paper."""
    online = by_recorder.get("online") or {}
    offline = by_recorder.get("offline") or {}
    online_all = get_path(online, "sync", "latency", "all_topics") or {}
    online_kin = get_path(online, "sync", "latency", "kinematic_topics") or {}
    offline_kin = get_path(offline, "detached_match", "sync", "latency", "kinematic_topics") or {}
    offline_all = get_path(offline, "detached_match", "sync", "latency", "all_topics") or {}
    left_rate = next((v for t, v in (offline.get("output_rate_hz") or {}).items() if "/left/" in t), None)
    paper_offline_hz = PAPER_FIGURES["offline"]["frequency_mean_hz"] if side_camera else PAPER_OFFLINE_NO_SIDE_HZ
    detached = get_path(offline, "detached_match", "wall_per_recorded_s")
    lines = [
        ("online: latency mean, kinematic topics (ms)", PAPER_FIGURES["online"]["latency_mean_ms"], online_kin.get("mean_ms")),
        ("online: latency mean, all topics incl. images (ms)", PAPER_FIGURES["online"]["latency_mean_ms"], online_all.get("mean_ms")),
        ("online: latency median, kinematic topics (ms)", PAPER_FIGURES["online"]["latency_median_ms"], online_kin.get("median_ms")),
        ("online: recording frequency, frames per second (Hz)", PAPER_FIGURES["online"]["frequency_mean_hz"],
         get_path(online, "sync", "frequency", "mean_hz") or get_path(online, "output_rate_hz", "packets")),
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
            rows.append([label, f"{low:g}-{high:g}", num(ours, 3), ratio_text])
            continue
        r = ratio(ours, paper)
        rows.append([label, f"{paper:g}", num(ours, 3), "-" if r is None else f"{r:.3f}"])
    marked = [] if all(counted(r) for r in by_recorder.values() if "error" not in r) else \
        ["", "(the simulator fell behind in at least one run of this scenario: see the source column)"]
    return "\n".join([markdown_table(("metric", "paper", f"ours ({scenario})", "ours ÷ paper"), rows)] + marked)


def _target(name: str, result: Optional[Mapping[str, Any]], value: Optional[float], goal: str, met) -> List[str]:
    if result is None or "error" in result:
        return [name, goal, "-", "not measured"]
    status = ("met" if met(value) else "MISSED") if value is not None else "no value"
    if not counted(result):
        status += " (not counted: source behind)"
    return [name, goal, num(value, 3), status]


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
    packets = get_path(online, "output_rate_hz", "packets") if online else None
    matched = get_path(online, "online", "matched_fraction") if online else None
    latency = (latency_of(online) or {}).get("mean_ms") if online and "error" not in online else None
    rows = [
        _target_row(f"{name}: online packets written per second", online, f"≥ {TARGET_ONLINE_PACKETS_HZ:g}",
                    packets, num(packets), lambda v: v >= TARGET_ONLINE_PACKETS_HZ),
        _target_row(f"{name}: online left images matched", online, f"≥ {100 * TARGET_ONLINE_MATCHED:g} %",
                    matched, pct(matched), lambda v: v >= TARGET_ONLINE_MATCHED),
        _target_row(f"{name}: online kinematic nearest-sample latency mean (ms)", online,
                    f"≤ {TARGET_ONLINE_LATENCY_MEAN_MS}", latency, num(latency, 3),
                    lambda v: v <= TARGET_ONLINE_LATENCY_MEAN_MS)]
    if scenario.get("synced_subscriber"):
        pub = (get_path(online, "online", "synced", "latency_ms") or {}) if online else {}
        median, p99 = (pub.get("median_ms"), pub.get("p99_ms")) if pub.get("count") else (None, None)
        value = None if median is None or p99 is None else max(median / TARGET_PUBLICATION_MEDIAN_MS,
                                                                   p99 / TARGET_PUBLICATION_P99_MS)
        rows.append(_target_row(f"{name}: publication latency median / p99 (ms)", online,
                                f"≤ {TARGET_PUBLICATION_MEDIAN_MS:g} / ≤ {TARGET_PUBLICATION_P99_MS:g}", value,
                                f"{num(median)} / {num(p99)}", lambda v: v <= 1.0))
    return rows


def _offline_targets(name: str, scenario: Mapping[str, Any], offline: Optional[Mapping[str, Any]]) -> List[List[str]]:
    rows = []
    compressed = scenario.get("image_transport") == "compressed"
    for what in ("frames", "samples"):
        value = get_path(offline, what, "fraction") if offline else None
        if compressed:
            rows.append(_target_row(f"{name}: offline {what} on disk", offline, "= 100 %", value, pct(value),
                                    lambda v: v >= 1.0))
        else:
            row = _target_row(f"{name}: offline {what} on disk", offline, "best the CPU and disk allow", value,
                              pct(value), lambda v: True)
            if row[3].startswith("met"):
                row[3] = row[3].replace("met", "best effort: see the budget", 1)
            rows.append(row)
    detached = get_path(offline, "detached_match", "wall_per_recorded_s") if offline else None
    row = _target_row(f"{name}: detached_match time ÷ recorded time ({TARGET_DETACHED_FPS:g} Hz, "
                      f"{len(scenario.get('cameras') or ())} cameras)", offline,
                      f"≤ {TARGET_DETACHED_PER_RECORDED:g}", detached, num(detached),
                      lambda v: v <= TARGET_DETACHED_PER_RECORDED)
    clip_hz = get_path(offline, "detached_match", "output_rate_hz") if offline else None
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
