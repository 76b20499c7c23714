#!/usr/bin/env python3
"""rosrun surgsync synced_echo.py [_topic:=/online_recorder/synced] [_period_s:=1.0] [_queue_size:=1]

A small consumer of the online recorder's live synchronized packets (surgsync/SyncedFrame): prints
every period_s the packet rate, packets missed (gaps in frame_index) and the streams farthest from
the reference stamp. A policy node subscribes the same way (docs/online_recording.md, "Live
synchronized packets").
Logic: surgsync.live.
"""
import sys

import rospy

from surgsync.live import EchoStats
from surgsync.msg import SyncedFrame


def main() -> int:
    rospy.init_node("synced_echo")
    topic = rospy.get_param("~topic", "/online_recorder/synced")
    period_s = float(rospy.get_param("~period_s", 1.0))
    queue_size = int(rospy.get_param("~queue_size", 1))
    if period_s <= 0 or queue_size < 1:
        rospy.logfatal("synced_echo: ~period_s must be > 0 and ~queue_size >= 1")
        return 2
    stats = EchoStats()

    def on_frame(frame: SyncedFrame) -> None:
        stats.add(frame.frame_index, frame.stream_ids, frame.offsets_ms, rospy.get_time())

    # buff_size: a frame holds every camera's image (raw 1080p: ~18 MB); the default 64 KB buffer
    # would make rospy read it in thousands of pieces.
    rospy.Subscriber(topic, SyncedFrame, on_frame, queue_size=queue_size, buff_size=64 * 1024 * 1024)
    rospy.loginfo("synced_echo: listening on %s", topic)
    rate = rospy.Rate(1.0 / period_s)
    warned = False
    while not rospy.is_shutdown():
        try:
            rate.sleep()
        except rospy.ROSInterruptException:
            break
        if stats.received == 0:
            if not warned and rospy.get_time() > 5 * period_s:
                rospy.logwarn("synced_echo: nothing received on %s yet (is online_recorder running with "
                              "publish_synced:=true?)", topic)
                warned = True
            continue
        print(stats.period_summary(rospy.get_time()), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
