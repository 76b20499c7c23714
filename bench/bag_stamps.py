#!/usr/bin/env python3
"""bag_stamps.py <bag> <out.npz>: every message's header stamp per topic, and for images the true
capture time decoded from the simulator's time code (-1 where unreadable).

A separate process because the rosbag Python API imports rospy, which the surgsync library never
does; bench/run.py reads the .npz with surgsync.bench.runner.read_bag_stamps.
"""
import sys

import numpy as np
import rosbag

from surgsync.bench.rosmsg import MessageFormatError, header_stamp_ns, image_bgr8
from surgsync.sim import TimeCodeError, decode_capture_time_ns


def main(argv):
    if len(argv) != 3:
        print(__doc__.splitlines()[0], file=sys.stderr)
        return 2
    stamps, true = {}, {}
    try:
        bag = rosbag.Bag(argv[1])
    except (OSError, rosbag.ROSBagException) as err:
        print(f"bag_stamps: error: cannot open {argv[1]}: {err}", file=sys.stderr)
        return 1
    with bag:
        for topic, message, _ in bag.read_messages(raw=True):
            datatype, data = message[0], message[1]
            try:
                if datatype == "sensor_msgs/Image":
                    stamp_ns, pixels = image_bgr8(data)
                    try:
                        true.setdefault(topic, []).append(decode_capture_time_ns(pixels))
                    except TimeCodeError:
                        true.setdefault(topic, []).append(-1)
                else:
                    stamp_ns = header_stamp_ns(data)
            except MessageFormatError as err:
                print(f"bag_stamps: error: {topic}: {err}", file=sys.stderr)
                return 1
            stamps.setdefault(topic, []).append(stamp_ns)
    arrays = {f"stamps{topic}": np.asarray(v, dtype=np.int64) for topic, v in stamps.items()}
    arrays.update({f"true{topic}": np.asarray(v, dtype=np.int64) for topic, v in true.items()})
    np.savez(argv[2], **arrays)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
