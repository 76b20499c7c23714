"""sync_report's figures: the two columns of the paper's Table III as latency series, their
histogram (the paper's Fig. 5) as numbers and as latency_histogram.png, and latency_over_time.png.

Inputs are sync_report.ClipStamps (stamp - left image stamp per topic, in ns); matplotlib is
imported only when a plot is drawn.
"""
from __future__ import annotations

import pathlib
from typing import Any, Dict, List, Mapping, Sequence, Tuple

import numpy as np

from ..units import ns_to_ms, ns_to_s

#: Bins of the Table III histogram (the paper's Fig. 5), equal width from 0 to the largest latency.
HISTOGRAM_BINS = 60


def topic_group(topic: str) -> str:
    """Plot group of a topic: the image stream, or the arm (all its kinematic topics pooled)."""
    return topic if topic.startswith("image_") else topic.split("/", 1)[0]


def table_iii_series(clips_by_variant: Mapping[str, Sequence[Any]]) -> Dict[str, np.ndarray]:
    """The two columns of the paper's Table III as |latency| in ms over every topic: per variant
    "<variant>, nearest" (the matched sample) and, for offline clips, "<variant>, <k> closest"."""
    series: Dict[str, np.ndarray] = {}
    for variant, clips in clips_by_variant.items():
        nearest = [v for clip in clips for pairs in clip.offsets_ns.values() for _, v in pairs]
        series[f"{variant}, nearest"] = np.abs(ns_to_ms(np.asarray(nearest, dtype=np.int64)))
        k_clips = [clip for clip in clips if clip.k_closest_offsets_ns is not None]
        if k_clips:
            values = [v for clip in k_clips for vs in clip.k_closest_offsets_ns.values() for v in vs]
            label = f"{variant}, {max(clip.k for clip in k_clips)} closest"
            series[label] = np.abs(ns_to_ms(np.asarray(values, dtype=np.int64)))
    return series


def latency_histogram(series: Mapping[str, np.ndarray], bins: int = HISTOGRAM_BINS) -> Dict[str, Any]:
    """The paper's Fig. 5 as numbers: shared bin edges (ms) and each series' counts per bin."""
    top = max((float(v.max()) for v in series.values() if v.size), default=0.0) or 1.0
    edges = np.linspace(0.0, top, bins + 1)
    return {"bin_edges_ms": [float(e) for e in edges],
            "counts": {label: [int(c) for c in np.histogram(values, bins=edges)[0]]
                       for label, values in series.items()}}


def plot_latencies(clips_by_variant: Mapping[str, Sequence[Any]], out_dir: pathlib.Path,
                   histogram: Mapping[str, Any]) -> List[pathlib.Path]:
    """latency_histogram.png (top: the Table III columns, the paper's Fig. 5; bottom: per variant and
    topic group) and latency_over_time.png."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    series: Dict[str, Tuple[List[float], List[float]]] = {}
    for variant, clips in clips_by_variant.items():
        for clip in clips:
            start_ns = int(clip.left_ns.min())
            for topic, pairs in clip.offsets_ns.items():
                times, values = series.setdefault(f"{variant} {topic_group(topic)}", ([], []))
                times.extend(ns_to_s(clip.left_ns[[p for p, _ in pairs]] - start_ns))
                values.extend(np.abs(ns_to_ms([v for _, v in pairs])))
    paths = [out_dir / "latency_histogram.png", out_dir / "latency_over_time.png"]
    figure, (fig5, groups) = plt.subplots(2, 1, figsize=(8, 8))
    edges = np.asarray(histogram["bin_edges_ms"])
    for label, counts in histogram["counts"].items():
        fig5.stairs(counts, edges, label=label)
    fig5.set(xlabel="latency to the left image stamp (ms)", ylabel="samples",
             title="time latency, online nearest vs offline k closest (paper Table III / Fig. 5)")
    fig5.legend(fontsize="small")
    for label, (_, values) in sorted(series.items()):
        groups.hist(values, bins=edges, histtype="step", label=label)
    groups.set(xlabel="latency to the left image stamp (ms)", ylabel="samples", title="nearest, per topic group")
    groups.legend(fontsize="small")
    figure.tight_layout()
    figure.savefig(paths[0], dpi=100)
    plt.close(figure)
    figure, axes = plt.subplots(figsize=(8, 4.5))
    for label, (times, values) in sorted(series.items()):
        axes.plot(times, values, ".", markersize=2, label=label)
    axes.set(xlabel="time since the clip's first frame (s)", ylabel="latency (ms)", title="latency over time")
    axes.legend(fontsize="small", markerscale=4)
    figure.tight_layout()
    figure.savefig(paths[1], dpi=100)
    plt.close(figure)
    return paths
