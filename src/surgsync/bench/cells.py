"""Cells of the benchmark's tables: safe lookups in the result dicts and number formats."""
from __future__ import annotations

from typing import Any, Mapping, Optional, Sequence

from .scenarios import camera_of

MB = 1e6
CAMERA_SHORT = {"left": "L", "right": "R", "side": "S"}

def get_path(data: Any, *path: str) -> Any:
    for key in path:
        if not isinstance(data, Mapping) or key not in data:
            return None
        data = data[key]
    return data


def num(value: Optional[float], digits: int = 2) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def pct(value: Optional[float]) -> str:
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
        return num(rates["packets"], 2)
    return " / ".join(f"{camera_short(t)} {num(v, 1)}" for t, v in sorted(rates.items(), key=lambda kv: kv[0]))


def counted(result: Mapping[str, Any]) -> bool:
    """True when the run's source kept up (its numbers count)."""
    return bool(get_path(result, "source", "kept_up"))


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
    sync = get_path(result, "detached_match", "sync") if result["recorder"] == "offline" else result.get("sync")
    return get_path(sync, "latency", "kinematic_topics")


def truth_of(result: Mapping[str, Any]) -> Optional[Mapping[str, Any]]:
    sync = get_path(result, "detached_match", "sync") if result["recorder"] == "offline" else result.get("sync")
    return get_path(sync, "ground_truth_error")


def markdown_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join(" --- " for _ in header) + "|"]
    lines += ["| " + " | ".join(c.replace("|", "/") for c in r) + " |" for r in rows]
    return "\n".join(lines)
