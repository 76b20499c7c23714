#!/usr/bin/env python3
"""Contact bridge: dVRK digital-input events (or the Arduino's serial lines) -> latched, stamped
contact state per PSM on /<PSM>/contact (sensor_msgs/Joy, buttons[0] 1 contact / 0 none).

Logic: surgsync.contact. Parameters and defaults: config/contact_bridge.yaml.
"""
import sys
import threading

import rospkg
import rospy
from sensor_msgs.msg import Joy

from surgsync import contact, params

NODE_NAME = "contact_bridge"


def joy(stamp, contact_state, axes=()):
    msg = Joy()
    msg.header.stamp = stamp
    msg.buttons = [int(contact_state)]
    msg.axes = list(axes)
    return msg


class ContactBridgeNode:
    def __init__(self, config):
        self.config = config
        self.lock = threading.Lock()
        self.exit_code = 0
        self.bridge = contact.ContactBridge(config, rospy.Time.now().to_nsec())
        self.state_pubs = {p: rospy.Publisher(t, Joy, queue_size=10, latch=True)
                           for p, t in config.output_topics.items()}
        for psm, state in self.bridge.latches.items():
            self.publish_state(psm, state.state)
        self.subs = {}
        if config.source is contact.Source.DVRK:
            for psm, topic in config.input_topics.items():
                self.subs[psm] = rospy.Subscriber(topic, Joy, self.on_event, callback_args=psm,
                                                  queue_size=100)
            rospy.Timer(rospy.Duration(config.no_publisher_warn_s), self.check_publishers, oneshot=True)
        rospy.Timer(rospy.Duration(1.0 / config.heartbeat_rate_hz), self.on_heartbeat)

    def publish_state(self, psm, state):
        self.state_pubs[psm].publish(joy(rospy.Time(0, state.since_ns), state.contact))

    def on_event(self, msg, psm):
        with self.lock:
            # Stamped on arrival, inside the lock: the event's own header stamp is not reliable.
            arrival_ns = rospy.Time.now().to_nsec()
            try:
                changed = self.bridge.on_event(psm, msg.buttons, arrival_ns)
            except contact.ContactError as err:
                rospy.logwarn_throttle(5.0, f"{self.config.input_topics[psm]}: {err}; event ignored")
                return
            if changed is not None:
                self.publish_state(psm, changed)

    def on_heartbeat(self, _event):
        with self.lock:
            stamp = rospy.Time.now()
            for psm, contact_state in self.bridge.heartbeat().items():
                self.state_pubs[psm].publish(joy(stamp, contact_state))

    def check_publishers(self, _event):
        silent = [t for p, t in self.config.input_topics.items() if self.subs[p].get_num_connections() == 0]
        if silent:
            rospy.logwarn(f"no publisher on {', '.join(silent)} after {self.config.no_publisher_warn_s} s: "
                          "start the dVRK with IO topics (dvrk_system -K / the console's IO bridge) or "
                          "fix ~input_topic_format; contact stays at its initial state")

    def read_serial(self):
        """Serial source: runs in its own thread until shutdown; exits the node on a port error."""
        import serial  # only the serial source needs pyserial

        try:
            port = serial.serial_for_url(self.config.serial_port, baudrate=self.config.serial_baud,
                                         timeout=0.2)
        except (serial.SerialException, ValueError) as err:
            self.fail(f"cannot open serial port {self.config.serial_port}: {err}")
            return
        raw_pubs = {p: rospy.Publisher(self.config.raw_topics[p], Joy, queue_size=100)
                    for p in self.config.serial_channels}
        last_line_ns = rospy.Time.now().to_nsec()
        silence_ns = int(self.config.serial_silence_warn_s * 1e9)
        with port:
            while not rospy.is_shutdown():
                try:
                    line = port.readline()
                except serial.SerialException as err:
                    self.fail(f"serial port {self.config.serial_port} failed: {err}")
                    return
                if not line.endswith(b"\n"):
                    if rospy.Time.now().to_nsec() - last_line_ns > silence_ns:
                        rospy.logwarn_throttle(10.0, f"no line from the Arduino on {self.config.serial_port} "
                                                     f"for {self.config.serial_silence_warn_s} s")
                    continue
                self.on_serial_line(line.decode("ascii", errors="replace"), raw_pubs)
                last_line_ns = rospy.Time.now().to_nsec()

    def on_serial_line(self, line, raw_pubs):
        with self.lock:
            arrival = rospy.Time.now()
            try:
                sample = contact.parse_serial_line(line)
                if sample is None:
                    return
                updates = list(self.bridge.on_serial_sample(sample, arrival.to_nsec()))
            except contact.ContactError as err:
                rospy.logwarn_throttle(5.0, f"{self.config.serial_port}: {err}; line ignored")
                return
            for psm, raw, firmware_contact, changed in updates:
                raw_pubs[psm].publish(joy(arrival, firmware_contact, axes=[float(raw)]))
                if changed is not None:
                    self.publish_state(psm, changed)

    def fail(self, message):
        rospy.logfatal(message)
        self.exit_code = 1
        rospy.signal_shutdown(message)


def main():
    rospy.init_node(NODE_NAME)
    try:
        defaults = params.load_defaults(
            f"{rospkg.RosPack().get_path('surgsync')}/config/{NODE_NAME}.yaml")
        for name in params.unknown_params(rospy.get_param_names(), rospy.get_name(), defaults):
            rospy.logwarn(f"unknown parameter {name} ignored (known: config/{NODE_NAME}.yaml)")
        config = contact.BridgeConfig.from_params(params.read_params(defaults, rospy.get_param))
    except (contact.ContactError, params.ParamError, rospkg.ResourceNotFound) as err:
        rospy.logfatal(f"{NODE_NAME}: {err}")
        return 1
    node = ContactBridgeNode(config)
    rospy.loginfo(f"{NODE_NAME}: source {config.source.value}, publishing "
                  f"{', '.join(config.output_topics.values())} at {config.heartbeat_rate_hz} Hz heartbeat")
    if config.source is contact.Source.SERIAL:
        threading.Thread(target=node.read_serial, name="serial", daemon=True).start()
    rospy.spin()
    return node.exit_code


if __name__ == "__main__":
    sys.exit(main())
