#!/usr/bin/env python3
"""Checks of compressed_record.test: JPEG cameras recorded by both recorders.

camera_sim replays a loop of JPEG frames per camera with fresh stamps. This script subscribes to
the compressed topics (every published frame's bytes by stamp), then runs raw_logger (codec mjpeg)
and online_recorder with ~image_transport compressed for record_s seconds. Asserted:
- raw log: every frame published in the recorded span is in the timetable, none dropped; the JPEG
  stored for each stamp is byte for byte the one published with that stamp (and the one of its
  loop frame); the Python reader (surgsync.rawlog.recording) reads it;
- online clip: valid; every PNG decodes to exactly the pixels of the published JPEG of its stamp;
- ground truth: the time code of every stored frame is the pixel time camera_sim logged for that
  stamp, and the publish log's true capture time is consistent with the stamp (capture + latency
  + jitter); the replay loop really wrapped (pixel time older than capture time).
"""
import hashlib
import json
import pathlib
import subprocess
import tempfile
import threading
import time
import unittest

import cv2
import numpy as np
import rospy
import rostest
from catkin.find_in_workspaces import find_in_workspaces
from sensor_msgs.msg import CompressedImage

from surgsync.clip import errors, validate_clip
from surgsync.clip.reader import RawClip
from surgsync.rawlog.recording import RawRecording, read_mjpeg_frame
from surgsync.sim import decode_capture_time_ns
from surgsync.sim.publish_log import read_publish_log

CAMERAS = {  # clip stream -> (topic, raw-log video stem, nominal latency ns)
    "left": ("/endoscope/left/image_raw/compressed", "left", 20_000_000),
    "right": ("/endoscope/right/image_raw/compressed", "right", 20_000_000),
    "side": ("/side/image_raw/compressed", "side1", 30_000_000),
}
JITTER_NS = 1_000_000  # camera_sim default: stamp = capture + latency + [0, 1 ms]
REPLAY_FRAMES = 20


def sha(data) -> str:
    return hashlib.sha256(bytes(data)).hexdigest()


class PublishedFrames:
    """Every frame received on one compressed topic: header stamp (ns) -> JPEG bytes."""

    def __init__(self, topic):
        self.by_stamp = {}
        self.formats = set()
        self.lock = threading.Lock()
        self.sub = rospy.Subscriber(topic, CompressedImage, self.on_msg, queue_size=500)

    def on_msg(self, msg):
        with self.lock:
            self.by_stamp[msg.header.stamp.to_nsec()] = bytes(msg.data)
            self.formats.add(msg.format)


def binary(name):
    found = find_in_workspaces(["libexec"], "surgsync", name, first_matching_workspace_only=True)
    if not found:
        raise AssertionError(f"{name} executable not found in the workspace (build it first)")
    return found[0]


def start(name, data_root, *extra):
    log = open(pathlib.Path(data_root) / f"{name}.log", "w")
    args = [binary(name), f"__name:={name}_compressed", f"_data_root:={data_root}", "_side_camera:=true",
            "_image_transport:=compressed", *extra]
    return subprocess.Popen(args, stdout=log, stderr=subprocess.STDOUT)


def only_dir(parent: pathlib.Path) -> pathlib.Path:
    dirs = [p for p in parent.iterdir() if p.name.isdigit()]
    assert len(dirs) == 1, dirs
    return dirs[0]


class CompressedRecordTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("compressed_record_checks")
        record_s = rospy.get_param("~record_s")
        cls.published = {name: PublishedFrames(topic) for name, (topic, _, _) in CAMERAS.items()}
        for topic, _, _ in CAMERAS.values():  # the simulator is up before the recorders start
            rospy.wait_for_message(topic, CompressedImage, timeout=60)
        cls.work = pathlib.Path(tempfile.mkdtemp(prefix="surgsync_compressed_rostest_"))
        duration = f"_duration:={record_s}"
        raw = start("raw_logger", cls.work, duration, "_status_period:=0", "_queue_size:=60")
        online = start("online_recorder", cls.work, duration, "_writer_threads:=2",
                       "_arrival_wait_ms:=1500", "_buffer_span:=3.0")
        cls.raw_rc = raw.wait(timeout=record_s + 60)
        cls.online_rc = online.wait(timeout=record_s + 60)
        time.sleep(1.5)  # the simulator flushes its publish log every 0.5 s
        for frames in cls.published.values():
            frames.sub.unregister()
        cls.log = read_publish_log(rospy.get_param("~camera_publish_log"))
        cls.records = {name: cls.log.topic_records(topic) for name, (topic, _, _) in CAMERAS.items()}
        cls.raw_dir = only_dir(cls.work / "offline_raw")
        cls.clip_dir = only_dir(cls.work / "online")
        cls.raw_report = json.loads((cls.raw_dir / "meta" / "recording_report.json").read_text())
        cls.recording = RawRecording.open(cls.raw_dir)

    def record_of(self, name, stamp_ns):
        rec = self.records[name]
        hits = np.nonzero(rec["stamp_ns"] == stamp_ns)[0]
        self.assertEqual(hits.size, 1, f"{name}: stamp {stamp_ns} published {hits.size} times")
        return rec[hits[0]]

    def stored_jpegs(self, name):
        """stamp -> stored JPEG bytes of one camera of the raw log."""
        camera = self.recording.cameras[name]
        table = camera.timetable
        out = {}
        with open(camera.video_path, "rb") as video:
            for stamp, offset, size in zip(table.stamps_ns, table.byte_offsets, table.byte_sizes):
                video.seek(int(offset))
                out[int(stamp)] = video.read(int(size))
        return out

    def test_recorders_exit_cleanly_and_reject_nothing(self):
        self.assertEqual(self.raw_rc, 0, (self.work / "raw_logger.log").read_text())
        self.assertEqual(self.online_rc, 0, (self.work / "online_recorder.log").read_text())
        for frames in self.published.values():
            self.assertEqual(frames.formats, {"bgr8; jpeg compressed bgr8"})
        streams = json.loads((self.raw_dir / "meta" / "streams.json").read_text())["streams"]
        cameras = [s for s in streams if s["kind"] == "image"]
        self.assertEqual(sorted(s["topic"] for s in cameras), sorted(t for t, _, _ in CAMERAS.values()))
        self.assertTrue(all(s["image_transport"] == "compressed" for s in cameras), cameras)
        for stem_report in self.raw_report["cameras"].values():
            self.assertEqual(stem_report["messages_rejected"], 0, stem_report)
            self.assertEqual((stem_report["width"], stem_report["height"]), (320, 240))

    def test_raw_log_holds_every_published_frame_byte_for_byte(self):
        # nothing cut from or missing in the videos (other notes, e.g. on latency calibration, are not about them)
        self.assertEqual([n for n in self.recording.notes if ".mjpeg" in n or "cut" in n], [])
        for name, (_, stem, _) in CAMERAS.items():
            camera = self.raw_report["cameras"][stem]
            self.assertEqual(camera["frames_dropped"], 0, camera)
            stamps = self.recording.cameras[name].stamps_ns
            self.assertGreater(len(stamps), 60, f"{name}: the logger recorded almost nothing")
            published = self.records[name]["stamp_ns"]
            in_span = np.sort(published[(published >= stamps[0]) & (published <= stamps[-1])])
            np.testing.assert_array_equal(in_span, stamps, err_msg=name)
            stored = self.stored_jpegs(name)
            seen = self.published[name].by_stamp
            compared = 0
            by_loop_frame = {}
            for stamp, jpeg in stored.items():
                if stamp in seen:
                    self.assertEqual(sha(jpeg), sha(seen[stamp]), f"{name} frame stamped {stamp}")
                    compared += 1
                loop = int(self.record_of(name, stamp)["loop_index"])
                self.assertEqual(by_loop_frame.setdefault(loop, sha(jpeg)), sha(jpeg),
                                 f"{name}: loop frame {loop} stored with other bytes")
            self.assertGreater(compared, 0.9 * len(stored), f"{name}: subscriber saw too few frames")
            self.assertEqual(len(by_loop_frame), REPLAY_FRAMES, name)
            # The Python reader decodes the stored frames too.
            table = self.recording.cameras[name].timetable
            image = read_mjpeg_frame(self.recording.cameras[name].video_path, int(table.byte_offsets[0]),
                                     int(table.byte_sizes[0]))
            self.assertEqual(image.shape, (240, 320, 3))
            print(f"compressed_record: {name}: {len(stored)} frames, {compared} compared with the "
                  f"subscriber's bytes, {len(by_loop_frame)} loop frames")

    def test_time_codes_give_the_logged_true_capture_times(self):
        wrapped = 0
        for name, (topic, _, latency_ns) in CAMERAS.items():
            stored = self.stored_jpegs(name)
            for stamp, jpeg in stored.items():
                image = cv2.imdecode(np.frombuffer(jpeg, np.uint8), cv2.IMREAD_COLOR)
                pixel_ns = decode_capture_time_ns(image)
                true_ns = self.log.true_capture_ns(topic, stamp, pixel_ns)  # raises on a mismatch
                self.assertGreaterEqual(stamp - true_ns, latency_ns, f"{name} {stamp}")
                self.assertLessEqual(stamp - true_ns, latency_ns + JITTER_NS, f"{name} {stamp}")
                # The pixels are of an earlier pass of the loop: whole loop periods (1/30 s frames).
                loops = (true_ns - pixel_ns) / (REPLAY_FRAMES * 1e9 / 30.0)
                self.assertAlmostEqual(loops, round(loops), delta=1e-6, msg=f"{name} {stamp}")
                wrapped += pixel_ns < true_ns
        self.assertGreater(wrapped, 100, "the replay loop never wrapped: the test does not test replay")

    def test_online_clip_pngs_are_the_published_jpegs_decoded(self):
        self.assertEqual(errors(validate_clip(self.clip_dir)), [])
        clip = RawClip(self.clip_dir)
        self.assertGreater(len(clip.indices), 60)
        stored = {name: self.stored_jpegs(name) for name in CAMERAS}
        for index in clip.indices:
            images = clip.time_syn(index)["images"]
            for name, (topic, _, _) in CAMERAS.items():
                stamp = images[name]
                jpeg = self.published[name].by_stamp.get(stamp) or stored[name].get(stamp)
                self.assertIsNotNone(jpeg, f"{name} {stamp}: neither the subscriber nor the raw log has it")
                png = clip.read_image(name, index)
                expected = cv2.imdecode(np.frombuffer(jpeg, np.uint8), cv2.IMREAD_COLOR)
                self.assertEqual(png.shape, expected.shape)
                self.assertEqual(int(np.abs(png.astype(int) - expected.astype(int)).max()), 0,
                                 f"frame {index} {name}")
                self.log.true_capture_ns(topic, stamp, decode_capture_time_ns(png))
        print(f"compressed_record: online clip of {len(clip.indices)} frames, PNGs = decoded JPEGs")


if __name__ == "__main__":
    rostest.rosrun("surgsync", "compressed_record", CompressedRecordTest)
