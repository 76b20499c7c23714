#!/usr/bin/env python3
"""bag_stamps.py <bag> <out.npz>: every message's header stamp per topic, and for the first few
images of each image topic (PIXEL_CHECKS) the time code decoded from the simulator's pixels, as
(stamp, pixel time) pairs (-1 where unreadable) for a spot check against the publish log.

Images' true capture times come from camera_sim's publish log by header stamp (the analysis), so
no image is decoded beyond those few. A separate process because the rosbag Python API imports
rospy, which the surgsync library never does; bench/run.py reads the .npz with
surgsync.bench.runner.read_bag_stamps.
"""
import sys

import numpy as np
import rosbag

from surgsync.bench.rosmsg import MessageFormatError, header_stamp_ns, image_bgr8
from surgsync.sim import TimeCodeError, decode_capture_time_ns

PIXEL_CHECKS = 5


def main(argv):
    if len(argv) != 3:
        print(__doc__.splitlines()[0], file=sys.stderr)
        return 2
    stamps, pixels = {}, {}
    try:
        bag = rosbag.Bag(argv[1])
    except (OSError, rosbag.ROSBagException) as err:
        print(f"bag_stamps: error: cannot open {argv[1]}: {err}", file=sys.stderr)
        return 1
    with bag:
        for topic, message, _ in bag.read_messages(raw=True):
            datatype, data = message[0], message[1]
            try:
                if datatype == "sensor_msgs/Image" and len(pixels.get(topic, ())) < PIXEL_CHECKS:
                    stamp_ns, image = image_bgr8(data)
                    try:
                        pixels.setdefault(topic, []).append((stamp_ns, decode_capture_time_ns(image)))
                    except TimeCodeError:
                        pixels.setdefault(topic, []).append((stamp_ns, -1))
                else:
                    stamp_ns = header_stamp_ns(data)
            except MessageFormatError as err:
                print(f"bag_stamps: error: {topic}: {err}", file=sys.stderr)
                return 1
            stamps.setdefault(topic, []).append(stamp_ns)
    arrays = {f"stamps{topic}": np.asarray(v, dtype=np.int64) for topic, v in stamps.items()}
    arrays.update({f"pixel{topic}": np.asarray(v, dtype=np.int64).reshape(-1, 2) for topic, v in pixels.items()})
    np.savez(argv[2], **arrays)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
