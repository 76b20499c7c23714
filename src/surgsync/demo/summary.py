"""python3 -m surgsync.demo.summary {sim-config,rates,online,offline,match} ...: the figures `make
demo` prints after each stage (scripts/demo.sh). Each reads files the stage wrote; nothing here
records or changes anything but the demo's own simulator config."""
from __future__ import annotations

import argparse
import json
import pathlib
import sys
from typing import Optional, Sequence

import yaml


def sim_config(args) -> None:
    """config/sim.yaml with the demo's size and publish logs: sim:=true launches read it."""
    config = yaml.safe_load(pathlib.Path(args.base).read_text())
    if args.size:
        width, height = (int(v) for v in args.size.lower().split("x"))
        config["camera_sim"].update(stereo_width=width, stereo_height=height, side_width=width, side_height=height)
    config["camera_sim"]["publish_log"] = args.camera_log
    config["camera_sim"]["rate_log_period_s"] = 1.0
    pathlib.Path(args.out).write_text(yaml.safe_dump(config, sort_keys=False))


def rates(args) -> None:
    """Topics at their nominal rate, from topic_rates' JSON (cameras through their camera_info:
    the probe never pulls 1080p images over TCP itself)."""
    measured = json.loads(pathlib.Path(args.rates_json).read_text())
    arm_hz, stereo_hz, side_hz = args.arm_hz, args.stereo_hz, args.side_hz

    def expected_hz(topic: str) -> float:
        if topic.startswith("/endoscope/"):
            return stereo_hz
        return side_hz if topic.startswith("/side/") else arm_hz
    streams = {t: r for t, r in measured.items() if not t.startswith("/IO/")}
    at_rate = [t for t, r in streams.items() if (r["arrival_hz"] or 0) >= 0.9 * expected_hz(t)]
    events = sum(r["messages"] for t, r in measured.items() if t.startswith("/IO/"))
    print(f"simulator running, {len(at_rate)} topics at their rates (of {len(streams)} streams, cameras "
          f"counted by camera_info; {len(measured) - len(streams)} contact inputs with {events} events)")
    for topic in sorted(set(streams) - set(at_rate)):
        print(f"  below its rate: {topic}: {streams[topic]['arrival_hz'] or 0:.1f} Hz received, "
              f"{expected_hz(topic):.1f} Hz nominal")


def latency(args) -> None:
    values = json.loads(pathlib.Path(args.latency_file).read_text())
    print("camera latency measured by latency_probe.py: " + ", ".join(
        f"{camera} {v['latency_ms']:.2f} ± {v['std_ms']:.2f} ms (n {v['n']})" for camera, v in sorted(values.items())))


def online(args) -> None:
    clip = pathlib.Path(args.clip)
    report = json.loads((clip / "recording_report.json").read_text())
    rate, lat = report["rate_hz"], report["latency_ms"]["all_topics"]
    received = report["references_received"]
    matched = 100.0 * report["packets_written"] / received if received else 0.0
    print(f"online clip {clip}: {report['packets_written']} packets written, {rate['mean']:.1f} ± {rate['std']:.1f} "
          f"packets/s; {matched:.1f} % of the {received} left images received matched and written")
    print(f"  disk {report['disk_mb_per_s']:.0f} MB/s; PNG {report['png']['encoder']}, packets at effort "
          f"{report['png'].get('packets_at_effort', {})}; drops: {report['drops']['match_total']} unmatched, "
          f"{report['drops']['queue_overflow']} queue overflows")
    print(f"  stamp-to-stamp latency to the left image: mean {lat['mean_ms']:.3f} ms, p99 {lat['p99_ms']:.3f}; "
          f"camera latency removed: " + ", ".join(f"{c} {v['latency_ms']:.1f} ms ({v['source'].split(' ')[0]})"
                                                  for c, v in report["camera_latency_ms"].items()))
    if report.get("synced"):
        synced = report["synced"]
        print(f"  live ~synced: {synced['published']} published, {synced['without_subscriber']} with nobody "
              f"subscribed, {synced['dropped_queue_full']} dropped")


def offline(args) -> None:
    raw = pathlib.Path(args.raw_dir)
    report = json.loads((raw / "meta" / "recording_report.json").read_text())
    for name, camera in report["cameras"].items():
        print(f"{name}: {camera['frames_written']} frames written of {camera['frames_received']} received "
              f"({camera['frames_dropped']} dropped by the logger, {camera['frames_missing_upstream']} lost upstream)")
    samples = sum(topic["samples"] for topic in report["topics"].values())
    print(f"{len(report['topics'])} kinematic/contact logs, {samples} samples; logger CPU "
          f"{report.get('cpu_cores_used', 0):.2f} cores")


def match(args) -> None:
    report = json.loads((pathlib.Path(args.clip) / "match_report.json").read_text())
    recorded_s = report["window"]["duration_s"]
    print(f"detached_match: {report['frames']} frames at {report['fps']:g} Hz in {args.wall_s:.1f} s for "
          f"{recorded_s:.1f} s recorded ({args.wall_s / recorded_s:.2f}x the recorded time)")


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog="surgsync.demo.summary")
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("sim-config")
    p.add_argument("base"), p.add_argument("out"), p.add_argument("camera_log"), p.add_argument("--size", default="")
    p = sub.add_parser("rates")
    p.add_argument("rates_json")
    for name in ("arm_hz", "stereo_hz", "side_hz"):
        p.add_argument(name, type=float)
    sub.add_parser("latency").add_argument("latency_file")
    sub.add_parser("online").add_argument("clip")
    sub.add_parser("offline").add_argument("raw_dir")
    p = sub.add_parser("match")
    p.add_argument("clip"), p.add_argument("wall_s", type=float)
    args = parser.parse_args(argv)
    {"sim-config": sim_config, "rates": rates, "latency": latency, "online": online, "offline": offline,
     "match": match}[args.command](args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
