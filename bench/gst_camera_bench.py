#!/usr/bin/env python3
"""Benchmark: can nodes/gst_camera.py carry 1080p30 per camera on this machine?

Starts its own roscore on --port, one gst_camera.py per camera on a live videotestsrc pipeline of the
given size and rate, and a subscriber here; prints per camera the received rate, the arrival->
delivery latency (receive time - header stamp) and the node's CPU use. A benchmark, not a test:
the numbers depend on the machine and its load.

  python3 bench/gst_camera_bench.py [--cameras 2] [--seconds 10] [--width 1920 --height 1080 --fps 30]
"""
import argparse
import json
import os
import pathlib
import statistics
import struct
import subprocess
import sys
import time

REPO = pathlib.Path(__file__).resolve().parents[1]
CLOCK_TICKS = os.sysconf("SC_CLK_TCK")


def cpu_seconds(pid):
    fields = pathlib.Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / CLOCK_TICKS  # utime + stime


def wait_for_master(timeout_s=20):
    import rosgraph
    deadline = time.monotonic() + timeout_s
    while not rosgraph.is_master_online():
        if time.monotonic() > deadline:
            raise SystemExit("gst_camera_bench: roscore did not start")
        time.sleep(0.2)


def listen(name, seconds):
    """--listen: count /<name>/camera/image_raw for ``seconds`` after the first image; print JSON."""
    import rospy
    rospy.init_node(f"bench_listener_{name}", disable_signals=True)
    latencies = []

    def on_image(msg):
        # AnyMsg: no deserialization of 6 MB here; the stamp is read from the serialized Header.
        secs, nsecs = struct.unpack_from("<II", msg._buff, 4)
        latencies.append(time.time() - (secs + nsecs * 1e-9))

    rospy.Subscriber(f"/{name}/camera/image_raw", rospy.AnyMsg, on_image, queue_size=2, buff_size=2 ** 26)
    deadline = time.monotonic() + 30
    while not latencies:
        if time.monotonic() > deadline:
            raise SystemExit(f"gst_camera_bench: no image on /{name} within 30 s")
        time.sleep(0.05)
    latencies.clear()
    start = time.monotonic()
    time.sleep(seconds)
    print(json.dumps({"latencies_s": list(latencies), "elapsed_s": time.monotonic() - start}))
    return 0


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--cameras", type=int, default=1)
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--width", type=int, default=1920)
    parser.add_argument("--height", type=int, default=1080)
    parser.add_argument("--fps", type=int, default=30)
    parser.add_argument("--encoding", default="bgr8", choices=["bgr8", "rgb8", "mono8"])
    parser.add_argument("--port", type=int, default=11712)
    parser.add_argument("--listen", help=argparse.SUPPRESS)  # internal: the per-camera listener
    args = parser.parse_args()
    if args.listen:
        return listen(args.listen, args.seconds)

    os.environ["ROS_MASTER_URI"] = f"http://localhost:{args.port}"
    os.environ.update(ROS_IP="127.0.0.1")  # the master and nodes listen on loopback only
    procs = [subprocess.Popen(["roscore", "-p", str(args.port)], stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL)]
    try:
        wait_for_master()
        import rospy

        pipeline = (f"videotestsrc is-live=true pattern=solid-color ! video/x-raw,width={args.width},"
                    f"height={args.height},framerate={args.fps}/1 ! videoconvert")
        names = [f"cam{i}" for i in range(args.cameras)]
        nodes = {}
        for name in names:
            nodes[name] = subprocess.Popen(
                [sys.executable, str(REPO / "nodes/gst_camera.py"), "__name:=camera", f"__ns:=/{name}",
                 f"_gscam_config:={pipeline}", f"_image_encoding:={args.encoding}", "_sync_sink:=false"],
                stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        procs.extend(nodes.values())
        # One listener process per camera: a single Python subscriber for several 1080p streams
        # would measure its own GIL, not the nodes.
        listeners = {n: subprocess.Popen([sys.executable, __file__, "--listen", n, "--seconds", str(args.seconds),
                                          "--port", str(args.port)], stdout=subprocess.PIPE, text=True)
                     for n in names}
        procs.extend(listeners.values())
        cpu_start = {n: cpu_seconds(p.pid) for n, p in nodes.items()}
        wall_start = time.monotonic()
        results = {n: json.loads(listeners[n].communicate(timeout=args.seconds + 60)[0]) for n in names}
        wall_s = time.monotonic() - wall_start  # includes the listeners' start: CPU is an average
        cpu = {n: (cpu_seconds(p.pid) - cpu_start[n]) / wall_s for n, p in nodes.items()}
        print(f"gst_camera {args.width}x{args.height} {args.encoding} at {args.fps} Hz requested, "
              f"{args.cameras} camera(s), {args.seconds:.0f} s, {os.cpu_count()} CPU cores")
        print(f"{'camera':<8}{'rate Hz':>10}{'latency mean ms':>18}{'median ms':>12}{'max ms':>10}{'node CPU %':>12}")
        for n in names:
            lat = results[n]["latencies_s"] or [float("nan")]
            print(f"{n:<8}{len(results[n]['latencies_s']) / results[n]['elapsed_s']:>10.1f}{1e3 * statistics.fmean(lat):>18.1f}"
                  f"{1e3 * statistics.median(lat):>12.1f}{1e3 * max(lat):>10.1f}{100 * cpu[n]:>12.0f}")
        return 0
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                p.kill()


if __name__ == "__main__":
    sys.exit(main())
