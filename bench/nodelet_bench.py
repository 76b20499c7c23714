#!/usr/bin/env python3
"""Node vs nodelet at the simulator defaults (1080p stereo 60 Hz + side 30 Hz, PSM1 PSM2 ECM at
1 kHz): each recorder runs DURATION s per mode with record_*.launch sim:=true side_camera:=true,
once as nodes (images over loopback TCP) and once with nodelet:=true (camera_sim and the recorder
in one manager: shared pointers). Prints, per run, the online packets/s and, per camera, frames
published (camera_sim's publish log, in the recorded span) / received / written. Figures only, no
pass/fail. Needs a master: ROS_MASTER_URI (e.g. roscore -p 12111) and a sourced workspace.

    bench/nodelet_bench.py [--duration 10] [--recorder online offline] [--mode node nodelet]
"""
import argparse
import json
import pathlib
import subprocess
import sys
import tempfile

import numpy as np
import yaml

REPO = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "src"))
from surgsync.rawlog.reader import read_timetable  # noqa: E402
from surgsync.sim.publish_log import read_publish_log  # noqa: E402

LAUNCH = {"online": "record_online.launch", "offline": "record_offline.launch"}
CAMERA_TOPICS = {"left": "/endoscope/left/image_raw", "right": "/endoscope/right/image_raw",
                 "side": "/side/image_raw"}


def published_in_span(log, topic, first_ns, last_ns):
    stamps = log.topic_records(topic)["stamp_ns"]
    return int(np.count_nonzero((stamps >= first_ns) & (stamps <= last_ns)))


def run(recorder, mode, duration_s, work):
    out = work / f"{recorder}_{mode}"
    out.mkdir()
    camera_log = out / "camera.publog"
    config = yaml.safe_load((REPO / "config" / "sim.yaml").read_text())
    config["camera_sim"]["publish_log"] = str(camera_log)  # defaults otherwise: 1080p
    (out / "sim.yaml").write_text(yaml.safe_dump(config))
    command = ["roslaunch", str(REPO / "launch" / LAUNCH[recorder]), "sim:=true", "side_camera:=true",
               f"nodelet:={'true' if mode == 'nodelet' else 'false'}", f"sim_config:={out / 'sim.yaml'}",
               f"duration:={duration_s:g}", f"data_root:={out}", "output:=screen"]
    with open(out / "launch.log", "w") as log:
        subprocess.run(command, stdout=log, stderr=subprocess.STDOUT, timeout=duration_s + 180, check=False)
    published = read_publish_log(camera_log)
    if recorder == "online":
        clip = sorted((out / "online").iterdir(), key=lambda p: int(p.name))[-1]
        report = json.loads((clip / "recording_report.json").read_text())
        left_published = round(duration_s * float(config["camera_sim"]["stereo_rate_hz"]))
        return (f"{report['packets_written']} packets in {duration_s:g} s = "
                f"{report['packets_written'] / duration_s:.1f} packets/s "
                f"(per stamp second {report['rate_hz']['mean']:.1f} ± {report['rate_hz']['std']:.1f}); "
                f"left images received {report['references_received']} of ~{left_published} published, "
                f"queue drops {report['drops']['queue_overflow']}")
    raw = sorted((out / "offline_raw").iterdir(), key=lambda p: int(p.name))[-1]
    report = json.loads((raw / "meta" / "recording_report.json").read_text())
    parts = []
    for name, stem in (("left", "left"), ("right", "right"), ("side", "side1")):
        camera = report["cameras"][stem]
        stamps = read_timetable(raw / "meta" / f"{stem}_timetable.json").stamps_ns
        in_span = published_in_span(published, CAMERA_TOPICS[name], stamps[0], stamps[-1]) if len(stamps) else 0
        parts.append(f"{stem} {camera['frames_written']} written / {camera['frames_received']} received / "
                     f"{in_span} published in the logged span")
    return "; ".join(parts) + f"; CPU {report['cpu_cores_used']:.2f} cores"


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=10.0)
    parser.add_argument("--recorder", nargs="+", default=["online", "offline"], choices=sorted(LAUNCH))
    parser.add_argument("--mode", nargs="+", default=["node", "nodelet"], choices=("node", "nodelet"))
    args = parser.parse_args()
    work = pathlib.Path(tempfile.mkdtemp(prefix="surgsync_nodelet_bench_"))
    for recorder in args.recorder:
        for mode in args.mode:
            print(f"{recorder:8s} {mode:8s} {run(recorder, mode, args.duration, work)}", flush=True)
    print(f"logs and recordings: {work}")


if __name__ == "__main__":
    main()
