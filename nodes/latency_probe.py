#!/usr/bin/env python3
"""Per-camera capture latency: film a full-screen code of the host clock, decode it from each camera.

  rosrun surgsync latency_probe.py                      window on this host's screen; left, right, side
  rosrun surgsync latency_probe.py --cameras left right --duration-s 20
  rosrun surgsync latency_probe.py --no-display         decode only (the simulator, or a screen shown elsewhere)

Latency of a frame = header.stamp - time the code shows - display latency; the mean, std, p99 and
count per camera are printed and written to --out (the file the recorders read) and --json.
Logic: surgsync.latency; how to calibrate a rig: docs/latency.md.
"""
import argparse
import os
import signal
import sys
import time

import rosgraph
import rospy
from sensor_msgs.msg import CompressedImage, Image

from surgsync.latency import estimate, images
from surgsync.latency.probe import (KNOWN_CAMERAS, LatencyProbe, ProbeError, camera_topics, format_report,
                                   locked_rate_warnings)

NODE_NAME = "latency_probe"
TICK_S = 0.1
GRACE_S = 0.3  # after the window closes, for frames still being decoded


def parse_args(argv):
    parser = argparse.ArgumentParser(prog="latency_probe.py", description=__doc__.split("\n\n")[0])
    parser.add_argument("--cameras", nargs="+", default=list(KNOWN_CAMERAS), metavar="NAME[=TOPIC]",
                        help="cameras to measure: left, right (<camera-ns>/<name>/image_raw), side "
                             "(<side-ns>/image_raw) or NAME=TOPIC; default: left right side")
    parser.add_argument("--camera-ns", default="/endoscope", help="stereo namespace (recorder's camera_ns)")
    parser.add_argument("--side-ns", default="/side", help="side camera namespace (recorder's side_ns)")
    parser.add_argument("--image-transport", choices=("raw", "compressed"), default="raw",
                        help="compressed: the default topics get /compressed (JPEG sensor_msgs/CompressedImage); "
                             "a TOPIC ending in /compressed is always read as such")
    parser.add_argument("--duration-s", type=float, default=10.0, help="measuring time (default 10)")
    parser.add_argument("--settle-s", type=float, default=1.0,
                        help="frames of the first seconds after the display starts are ignored (default 1)")
    parser.add_argument("--no-display", action="store_true",
                        help="show no window, only decode (the simulator; or the code shown by another probe)")
    parser.add_argument("--display-latency-ms", type=float, default=None,
                        help="time from the code's paint to when the camera sees it, on average: half the "
                             "refresh period plus the monitor's input lag (default: half the measured "
                             "refresh period; with --no-display: 0)")
    parser.add_argument("--screen", type=int, default=None, help="screen index for the window (default: primary)")
    parser.add_argument("--windowed", action="store_true", help="a 1280x720 window instead of full screen")
    parser.add_argument("--no-opengl", action="store_true",
                        help="repaint by a timer instead of OpenGL vsync (when OpenGL misbehaves)")
    parser.add_argument("--out", default=str(estimate.default_latency_path()),
                        help="latency file the recorders read (default: %(default)s)")
    parser.add_argument("--update", action="store_true",
                        help="keep the entries of the cameras not measured now from the existing --out "
                             "file (one camera at a time); --json gets the same merged content")
    parser.add_argument("--json", default=None, metavar="FILE", help="also write the result here")
    args = parser.parse_args(argv)
    if args.duration_s <= 0 or args.settle_s < 0:
        parser.error("--duration-s must be > 0 and --settle-s >= 0")
    if args.display_latency_ms is not None and args.display_latency_ms < 0:
        parser.error("--display-latency-ms must be >= 0")
    try:
        args.topics = camera_topics(args.cameras, args.camera_ns, args.side_ns, args.image_transport)
    except ValueError as err:
        parser.error(str(err))
    return args


class LatencyProbeNode:
    def __init__(self, args):
        self.args = args
        self.probe = LatencyProbe(args.topics, time.time_ns())
        self.errors = []
        self.finished_early = False
        self.interrupted = False
        self.window_ns = None  # [from, until) arrival times measured
        self.subscribers = []
        for camera, topic in args.topics.items():
            compressed = topic.endswith("/compressed")
            self.subscribers.append(rospy.Subscriber(
                topic, CompressedImage if compressed else Image, self.on_image,
                callback_args=(camera, topic, compressed), queue_size=2, buff_size=2**26))

    def on_image(self, msg, camera_topic):
        camera, topic, compressed = camera_topic
        arrival_ns = time.time_ns()
        try:
            if compressed:
                image = images.jpeg_image(msg.data)
            else:
                image = images.raw_image(msg.encoding, msg.height, msg.width, msg.step, msg.data,
                                         msg.is_bigendian)
        except images.ImageError as err:
            rospy.logwarn_throttle(5.0, f"{NODE_NAME}: {topic}: {err}; frame not counted")
            self.probe.on_unreadable(camera, arrival_ns)
            return
        self.probe.on_frame(camera, arrival_ns, msg.header.stamp.to_nsec(), image)

    def on_signal(self, _signum, _frame):
        self.interrupted = True

    def open_window_at(self, start_ns):
        settle_ns = int(self.args.settle_s * 1e9)
        self.window_ns = (start_ns + settle_ns, start_ns + settle_ns + int(self.args.duration_s * 1e9))
        self.probe.open_window(*self.window_ns)

    def tick(self):
        """True while measuring should go on."""
        now_ns = time.time_ns()
        if self.interrupted or rospy.is_shutdown():
            self.errors = ["interrupted before the end of the measurement; nothing written"]
            return False
        self.errors = self.probe.silence_errors(now_ns)
        if self.errors:
            return False
        if self.finished_early:
            self.probe.close_window(now_ns)
            return False
        return self.window_ns is None or now_ns < self.window_ns[1] + GRACE_S * 1e9

    def status_text(self):
        window = self.window_ns
        now_ns = time.time_ns()
        if window is None or now_ns < window[0]:
            head = "settling"
        else:
            head = f"measuring: {max(0.0, (window[1] - now_ns) / 1e9):.0f} s left"
        lines = [f"{camera}: {t.decoded}/{t.received} decoded" for camera, t in self.probe.tallies().items()]
        return f"{head}\n" + "\n".join(lines) + "\nEsc: stop now"

    def run_without_display(self):
        self.open_window_at(time.time_ns())
        while self.tick():
            time.sleep(TICK_S)
        if self.args.display_latency_ms is not None:
            return estimate.ms_to_ns(self.args.display_latency_ms), "set by --display-latency-ms", None
        return 0, ("--no-display without --display-latency-ms: 0, right for the simulator's frames; "
                   "for a screen shown elsewhere give its display latency"), None

    def run_with_display(self):
        from PyQt5 import QtCore, QtWidgets  # only the window needs Qt

        from surgsync.latency import display
        app = QtWidgets.QApplication.instance() or QtWidgets.QApplication([NODE_NAME])

        def finish_early():
            self.finished_early = True

        window = display.create_code_window(use_opengl=False if self.args.no_opengl else None,
                                            on_close=finish_early)
        display.show_on_screen(window, self.args.screen, not self.args.windowed,
                               [1280, 720] if self.args.windowed else None)
        rospy.loginfo(f"{NODE_NAME}: showing the code ({window.mode} repaint); point every camera at it")

        def on_tick():
            if self.window_ns is None and window.paint_log.first_paint_ns is not None:
                self.open_window_at(window.paint_log.first_paint_ns)
            window.set_status(self.status_text())
            if not self.tick():
                app.quit()

        timer = QtCore.QTimer()
        timer.timeout.connect(on_tick)
        timer.start(int(TICK_S * 1000))
        app.exec_()
        timer.stop()
        period_ns = window.refresh_period_ns()
        window.close()
        if self.args.display_latency_ms is not None:
            note = "set by --display-latency-ms"
            if period_ns:
                note += f"; measured refresh period {period_ns / 1e6:.3f} ms"
            return estimate.ms_to_ns(self.args.display_latency_ms), note, period_ns
        if not period_ns:
            if not self.errors:
                self.errors = ["the display's refresh period could not be measured: give "
                               "--display-latency-ms (half the refresh period plus the monitor's input lag)"]
            return 0, "", None
        how = "measured" if window.mode == "vsync" else "the screen's nominal"
        return period_ns // 2, (f"half the display's refresh period, {how} {period_ns / 1e6:.3f} ms "
                                f"({1e9 / period_ns:.1f} Hz); add the monitor's input lag with "
                                "--display-latency-ms, docs/latency.md"), period_ns

    def run(self):
        """Measure, report, write the files; returns the exit code."""
        # Ctrl-C ends the measurement at the next tick (an exception inside the Qt loop would abort)
        for signum in (signal.SIGINT, signal.SIGTERM):
            signal.signal(signum, self.on_signal)
        if self.args.no_display:
            display_latency_ns, note, period_ns = self.run_without_display()
        else:
            display_latency_ns, note, period_ns = self.run_with_display()
        if self.errors:
            for line in self.errors:
                rospy.logfatal(f"{NODE_NAME}: {line}")
            return 1
        try:
            results = self.probe.results(display_latency_ns)
        except ProbeError as err:
            for line in err.lines:
                rospy.logfatal(f"{NODE_NAME}: {line}")
            return 1
        warnings = locked_rate_warnings(results, period_ns)
        print(format_report(results, self.probe.tallies(), display_latency_ns / 1e6, note, warnings),
              flush=True)
        records = {camera: stats.record() for camera, stats in results.items()}
        if self.args.update:
            try:
                kept = estimate.read_latency_records(self.args.out)
            except estimate.LatencyFileError as err:
                if not os.path.exists(os.path.expanduser(self.args.out)):
                    kept = {}
                else:
                    rospy.logfatal(f"{NODE_NAME}: --update: {err}")
                    return 1
            records = {**{c: r for c, r in kept.items() if c not in records}, **records}
        for path in [self.args.out] + ([self.args.json] if self.args.json else []):
            try:
                written = estimate.write_latency_file(path, records)
            except OSError as err:
                rospy.logfatal(f"{NODE_NAME}: cannot write {path}: {err}")
                return 1
            print(f"wrote {written}", flush=True)
        return 0


def main():
    args = parse_args(rospy.myargv(sys.argv)[1:])
    if not args.no_display and sys.platform.startswith("linux") and not any(
            os.environ.get(v) for v in ("DISPLAY", "WAYLAND_DISPLAY", "QT_QPA_PLATFORM")):
        print(f"{NODE_NAME}: error: no display (DISPLAY is not set): run the probe in the desktop "
              "session of the screen the cameras film, or with --no-display", file=sys.stderr)
        return 1
    if not rosgraph.is_master_online():
        print(f"{NODE_NAME}: error: no ROS master at {rosgraph.get_master_uri()}: start roscore or the "
              "cameras' launch file first", file=sys.stderr)
        return 1
    rospy.init_node(NODE_NAME)
    if rospy.get_param("/use_sim_time", False):
        rospy.logfatal(f"{NODE_NAME}: /use_sim_time is true: the probe compares image stamps with "
                       "this host's clock; run it on live cameras, not a bag")
        return 1
    try:
        return LatencyProbeNode(args).run()
    except ValueError as err:  # e.g. a window too small, a screen that does not exist
        rospy.logfatal(f"{NODE_NAME}: {err}")
        return 1


if __name__ == "__main__":
    sys.exit(main())
