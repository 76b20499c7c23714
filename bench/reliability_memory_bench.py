#!/usr/bin/env python3
"""Memory of online_recorder with a deliberately slow writer, over a long run (not a test).

Starts its own master (loopback only, port --port), the simulator at the paper's rates (1080p
stereo 60 Hz + side 30 Hz, PSM1 PSM2 ECM at 1 kHz; --width/--height to lower) and online_recorder
with PNG level 9 on one writer thread, records --duration seconds, and prints every --every seconds
and at the end: resident memory now and peak (VmRSS, VmHWM), packets written and dropped by the
full queue (from the recorder's status lines and, at the end, its report). The short version with
an asserted bound is the rostest reliability_resources.test.

    python3 bench/reliability_memory_bench.py --duration 600
"""
import argparse
import json
import os
import pathlib
import shutil
import subprocess
import sys
import tempfile
import time

from catkin.find_in_workspaces import find_in_workspaces

REPO = pathlib.Path(__file__).resolve().parents[1]


def proc_status_mb(pid, key):
    for line in pathlib.Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith(key + ":"):
            return int(line.split()[1]) / 1024.0
    return float("nan")


def executable(name):
    found = find_in_workspaces(project="surgsync", path=name, search_dirs=["libexec"])
    if not found:
        sys.exit(f"reliability_memory_bench: {name} is not built (make build, then source the workspace)")
    return found[0]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=600.0, help="recorded seconds")
    parser.add_argument("--every", type=float, default=30.0, help="seconds between printed lines")
    parser.add_argument("--width", type=int, default=1920)
    parser.add_argument("--height", type=int, default=1080)
    parser.add_argument("--port", type=int, default=12051)
    parser.add_argument("--png-compression", type=int, default=9)
    args = parser.parse_args()
    work = pathlib.Path(tempfile.mkdtemp(prefix="surgsync_memory_bench_"))
    env = dict(os.environ, ROS_IP="127.0.0.1", ROS_MASTER_URI=f"http://127.0.0.1:{args.port}",
               ROS_LOG_DIR=str(work / "log"))
    processes = []

    def start(command, log_name):
        log = open(work / log_name, "w")
        process = subprocess.Popen(command, env=env, stdout=log, stderr=subprocess.STDOUT)
        processes.append(process)
        return process

    try:
        start(["roscore", "-p", str(args.port)], "roscore.log")
        time.sleep(3.0)
        start(["roslaunch", str(REPO / "launch" / "sim.launch"), f"width:={args.width}", f"height:={args.height}",
               "output:=log"], "sim.log")
        time.sleep(5.0)
        recorder = start([executable("online_recorder"), "__name:=online_recorder", f"_data_root:={work / 'clips'}",
                          f"_duration:={args.duration}", "_side_camera:=true", "_contact:=false",
                          "_png_encoder:=opencv", f"_png_compression:={args.png_compression}", "_writer_threads:=1"], "recorder.log")
        started = time.monotonic()
        next_print = started + args.every
        print(f"reliability_memory_bench: {args.width}x{args.height}, PNG level {args.png_compression}, 1 writer, "
              f"{args.duration:.0f} s; work {work}")
        print("elapsed_s  rss_mb  peak_mb")
        peak = 0.0
        while recorder.poll() is None:
            time.sleep(1.0)
            try:
                rss, hwm = proc_status_mb(recorder.pid, "VmRSS"), proc_status_mb(recorder.pid, "VmHWM")
            except OSError:
                break
            peak = max(peak, hwm) if hwm == hwm else peak  # NaN once the process has exited
            if time.monotonic() >= next_print:
                print(f"{time.monotonic() - started:9.0f}  {rss:6.0f}  {peak:7.0f}", flush=True)
                next_print += args.every
        report_path = next((work / "clips" / "online").glob("*/recording_report.json"), None)
        if report_path is None:
            sys.exit(f"reliability_memory_bench: no report; see {work / 'recorder.log'}")
        report = json.loads(report_path.read_text())
        drops = report["drops"]
        print(f"reliability_memory_bench: exit {recorder.returncode}; peak RSS {peak:.0f} MB; references "
              f"{report['references_received']}, admitted {report['packets_admitted']}, written "
              f"{report['packets_written']}, queue drops {drops['queue_overflow']}, match drops {drops['match_total']}")
    finally:
        shutil.rmtree(work / "clips", ignore_errors=True)  # 1080p PNGs: gigabytes after 10 minutes
        for process in reversed(processes):
            if process.poll() is None:
                process.terminate()
                try:
                    process.wait(timeout=30)
                except subprocess.TimeoutExpired:
                    process.kill()


if __name__ == "__main__":
    main()
