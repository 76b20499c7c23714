#!/usr/bin/env python3
"""Checks of reliability_resources.test: a full disk and a slow writer, both recorders.

Full disk: each recorder gets its own 8 MB tmpfs as data root (640x480 PNG stereo fills it in about
a second). What is on disk afterwards must be usable: the online clip (marked unfinished: it was cut
short) has no other finding and every frame in it reads back; detached_match recovers the raw log.
Slow writer: 12 s with PNG level 9 on one writer thread (online) and the ffv1 codec (offline); the
queues must drop (and count) instead of growing, and the peak resident memory stays below
MEMORY_BOUND_MB.
"""
import argparse
import json
import pathlib
import shutil
import subprocess
import sys
import time
import unittest

import cv2
import rospy
from sensor_msgs.msg import Image

from reliability_common import REPO, output_dirs, peak_rss_mb, rosrun_counting_skips, start_recorder
from surgsync.rawlog import reader as rawlog
from surgsync.clip import RawClip, errors, schema, validate_clip

ARGS = None
TMPFS_SIZE = "8m"
FULL_DISK_RECORD_S = 6.0
SLOW_RECORD_S = 12.0
# Peak resident memory bounds (MB). Online: 16 queued packets x 2 images x 0.9 MB + subscriber
# queues and 1 s of 1 kHz buffers, well under 100 MB above the libraries (measured 140 MB in all).
# Offline: 2 x 30 queued frames (55 MB) + the ffv1 encoders' state (measured 260 MB in all).
MEMORY_BOUND_MB = {"online": 300.0, "offline": 400.0}


def mount_tmpfs(path):
    path.mkdir(parents=True, exist_ok=True)
    result = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={TMPFS_SIZE}", "tmpfs", str(path)],
                            capture_output=True, text=True)
    return None if result.returncode == 0 else (result.stderr.strip() or f"mount exited {result.returncode}")


def unmount(path):
    subprocess.run(["umount", str(path)], capture_output=True)


def wait_polling_rss(processes, timeout_s):
    """Wait for every process; return {kind: (exit code, peak RSS in MB seen while it ran)}."""
    peaks = {kind: 0.0 for kind in processes}
    codes = {}
    deadline = time.monotonic() + timeout_s
    while len(codes) < len(processes):
        if time.monotonic() > deadline:
            raise AssertionError(f"recorders still running after {timeout_s} s: "
                                 f"{[k for k in processes if k not in codes]}")
        for kind, process in processes.items():
            if kind in codes:
                continue
            if process.poll() is not None:
                codes[kind] = process.returncode
                continue
            try:
                peaks[kind] = max(peaks[kind], peak_rss_mb(process.pid))
            except (OSError, AssertionError):
                pass  # exited between poll() and the read
        time.sleep(0.2)
    return {kind: (codes[kind], peaks[kind]) for kind in processes}


def detached_match(raw_dir, out):
    return subprocess.run([sys.executable, str(REPO / "nodes" / "detached_match.py"), str(raw_dir), "--out", str(out),
                           "--workers", "1", "--no-progress"], capture_output=True, text=True, timeout=120)


class Resources:
    @classmethod
    def run(cls):
        rospy.init_node("reliability_resources_checks")
        rospy.wait_for_message("/endoscope/left/image_raw", Image, timeout=60)
        cls.work = pathlib.Path(ARGS.work)
        shutil.rmtree(cls.work, ignore_errors=True)
        cls.work.mkdir(parents=True)
        cls.full_disk()
        cls.slow_writers()

    @classmethod
    def full_disk(cls):
        cls.full_roots = {kind: cls.work / f"full_{kind}" for kind in ("online", "offline")}
        refusals = [mount_tmpfs(root) for root in cls.full_roots.values()]
        cls.mount_refused = next((r for r in refusals if r), None)
        if cls.mount_refused:
            for root in cls.full_roots.values():
                unmount(root)
            return
        try:
            processes = {kind: start_recorder(kind, f"{kind}_full_disk", root, "_contact:=false",
                                              f"_duration:={FULL_DISK_RECORD_S}", log_dir=cls.work)
                         for kind, root in cls.full_roots.items()}
            cls.full_outcome = wait_polling_rss(processes, FULL_DISK_RECORD_S + 60)
            cls.full_logs = {kind: p.log_path.read_text() for kind, p in processes.items()}
            cls.full_online_clip = output_dirs("online", cls.full_roots["online"])[-1]
            # Copy what the full disk holds, then free it: matching writes elsewhere anyway.
            raw_copy = cls.work / "full_offline_copy" / "offline_raw" / "0"
            shutil.copytree(output_dirs("offline", cls.full_roots["offline"])[-1], raw_copy)
            online_copy = cls.work / "full_online_copy" / "online" / "0"
            shutil.copytree(cls.full_online_clip, online_copy)
            cls.full_online_clip = online_copy
            cls.full_match = detached_match(raw_copy, cls.work / "full_matched")
        finally:
            for root in cls.full_roots.values():
                unmount(root)

    @classmethod
    def slow_writers(cls):
        cls.slow_roots = {kind: cls.work / f"slow_{kind}" for kind in ("online", "offline")}
        own = {"online": ["_png_encoder:=opencv", "_png_compression:=9", "_writer_threads:=1", "_queue_size:=16"],
               "offline": ["_codec:=ffv1", "_queue_size:=30"]}
        processes = {kind: start_recorder(kind, f"{kind}_slow", root, "_contact:=false", f"_duration:={SLOW_RECORD_S}",
                                          *own[kind], log_dir=cls.work)
                     for kind, root in cls.slow_roots.items()}
        cls.slow_outcome = wait_polling_rss(processes, SLOW_RECORD_S + 90)
        cls.slow_logs = {kind: p.log_path.read_text() for kind, p in processes.items()}
        print("reliability_resources: slow writers: " + ", ".join(
            f"{kind} exit {rc}, peak RSS {peak:.0f} MB" for kind, (rc, peak) in cls.slow_outcome.items()))


class ResourceChecks(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        Resources.run()
        cls.r = Resources

    def skip_without_tmpfs(self):
        if self.r.mount_refused:
            self.skipTest(f"full-disk case skipped: mounting a tmpfs was refused ({self.r.mount_refused})")

    def test_full_disk_online_clip_holds_only_complete_frames(self):
        self.skip_without_tmpfs()
        clip = RawClip(self.r.full_online_clip)
        report = json.loads((clip.path / "recording_report.json").read_text())
        self.assertGreater(report["drops"]["write_failed"], 0, "the disk never filled: no fault injected")
        self.assertEqual({issue.code for issue in errors(validate_clip(clip.path))}, {"E_IN_PROGRESS"})
        self.assertEqual(report["packets_written"], len(clip))
        for index in clip.indices:
            for camera in ("left", "right"):
                self.assertIsNotNone(cv2.imread(str(clip.image_path(camera, index))), f"frame {index} {camera}")
        self.assertIn("No space left on device", self.r.full_logs["online"])

    def test_full_disk_stops_the_online_recorder_and_says_so(self):
        """The first write failing with ENOSPC stops the recording by itself (well before its
        duration), with 'disk full: <file>: No space left on device' as the stop reason in the log
        and the report, exit 1, and the clip left marked unfinished (cut short)."""
        self.skip_without_tmpfs()
        rc, _ = self.r.full_outcome["online"]
        log = self.r.full_logs["online"]
        report = json.loads((self.r.full_online_clip / "recording_report.json").read_text())
        self.assertEqual(rc, 1, log[-2000:])
        self.assertTrue(report["stop_reason"].startswith("disk full: "), report["stop_reason"])
        self.assertIn("No space left on device", report["stop_reason"])
        self.assertIn(str(self.r.full_roots["online"]), report["stop_reason"])
        self.assertTrue(report["cut_short"])
        self.assertIn("disk full: ", log)
        self.assertLess(report["wall_time_s"], FULL_DISK_RECORD_S, "it recorded on until its duration")
        marker = self.r.full_online_clip / schema.IN_PROGRESS_MARKER
        self.assertTrue(marker.exists(), "a clip cut short by a full disk looks finished")

    def test_full_disk_raw_log_is_recovered_up_to_the_last_flush(self):
        self.skip_without_tmpfs()
        match = self.r.full_match
        self.assertEqual(match.returncode, 0, match.stdout + match.stderr)
        clip = RawClip(self.r.work / "full_matched" / "offline_data" / "0")
        self.assertEqual(errors(validate_clip(clip.path)), [])
        self.assertGreater(len(clip), 0)
        for index in clip.indices:
            self.assertIsNotNone(cv2.imread(str(clip.image_path("left", index))), f"frame {index}")

    def test_full_disk_stops_the_raw_logger_with_a_clear_error(self):
        """A write error (kinematic log or video) is latched, not thrown out of a thread: the logger
        stops by itself with stop reason 'disk full: <path>: No space left on device', finalizes what
        fits and exits 1; detached_match says the log was cut short."""
        self.skip_without_tmpfs()
        rc, _ = self.r.full_outcome["offline"]
        log = self.r.full_logs["offline"]
        self.assertNotIn("terminate called", log)
        self.assertEqual(rc, 1, log[-2000:])
        self.assertRegex(log, r"disk full: cannot (write|create) \S+: No space left on device: stopping the recording")

    def test_slow_online_writer_drops_and_counts_with_bounded_memory(self):
        rc, peak_mb = self.r.slow_outcome["online"]
        self.assertEqual(rc, 0, self.r.slow_logs["online"][-2000:])
        clip = output_dirs("online", self.r.slow_roots["online"])[-1]
        report = json.loads((clip / "recording_report.json").read_text())
        self.assertGreater(report["drops"]["queue_overflow"], 0, "the writer kept up: no slow-writer fault")
        self.assertEqual(report["packets_admitted"], report["packets_written"] + report["drops"]["queue_overflow"])
        self.assertEqual(errors(validate_clip(clip)), [])
        self.assertLess(peak_mb, MEMORY_BOUND_MB["online"])
        print(f"reliability_resources: online PNG level 9: {report['packets_written']} written, "
              f"{report['drops']['queue_overflow']} dropped, peak RSS {peak_mb:.0f} MB")

    def test_slow_raw_logger_accounts_every_frame_with_bounded_memory(self):
        rc, peak_mb = self.r.slow_outcome["offline"]
        self.assertEqual(rc, 0, self.r.slow_logs["offline"][-2000:])
        raw = output_dirs("offline", self.r.slow_roots["offline"])[-1]
        report = json.loads((raw / "meta" / "recording_report.json").read_text())
        for stem in ("left", "right"):
            camera = report["cameras"][stem]
            table = rawlog.read_timetable(raw / "meta" / f"{stem}_timetable.json")
            self.assertEqual(len(table), camera["frames_written"])
            self.assertEqual(camera["frames_received"], camera["frames_written"] + camera["frames_dropped"], camera)
            dropped = json.loads((raw / "meta" / f"{stem}_dropped.json").read_text())
            self.assertEqual(len(dropped), camera["frames_dropped"])
        self.assertLess(peak_mb, MEMORY_BOUND_MB["offline"])
        left = report["cameras"]["left"]
        print(f"reliability_resources: raw_logger ffv1: left {left['frames_written']} written, "
              f"{left['frames_dropped']} dropped, peak RSS {peak_mb:.0f} MB")


def main():
    global ARGS
    parser = argparse.ArgumentParser()
    parser.add_argument("--work", required=True)
    ARGS, _ = parser.parse_known_args(rospy.myargv(sys.argv)[1:])
    rosrun_counting_skips("surgsync", "reliability_resources", ResourceChecks, sys.argv)


if __name__ == "__main__":
    main()
