# contact_bridge.py parameters (docs/contact_and_cameras.md has the table). Loaded by
# launch/contact_bridge.launch; the node takes its defaults from this file too.

# Arms that carry a contact sensor; one latched state topic each.
psms: [PSM1, PSM2, PSM3]
# dvrk: dVRK digital-input events (Arduino output wired into a controller input);
# serial: the Arduino's USB serial lines, thresholded by this node (tuning without reflashing).
source: dvrk
# dVRK event topic per PSM ({psm} is replaced); IO1 is the IO name in the console/system JSON.
input_topic_format: /IO/IO1/{psm}_contact
# Per-PSM override of input_topic_format, e.g. {PSM3: /IO/IO2/PSM3_contact}.
input_topics: {}
# True when the input reports "pressed" while the Arduino output is HIGH (config/dvrk files:
# pressed_value false). Set false for an input configured active low.
pressed_means_contact: true
# State assumed before the first event (the dVRK publishes on change only).
initial_contact: false
# Latched state, sensor_msgs/Joy: stamp = event arrival (or publication for heartbeats), buttons[0] 1/0.
output_topic_format: /{psm}/contact
# Re-publication rate of the held state (Hz).
heartbeat_rate_hz: 10.0
# Warn when a dVRK input topic still has no publisher after this long (s): IO topics not enabled?
no_publisher_warn_s: 5.0
# Serial source: port (device or pyserial URL), baud rate, and which PSM each channel is.
serial_port: /dev/ttyACM0
serial_baud: 115200
serial_channels: [PSM1, PSM2]
# Warn when the Arduino has sent no line for this long (s).
serial_silence_warn_s: 2.0
# Serial source: contact at raw >= threshold, released at raw < threshold - hysteresis.
threshold: 205
hysteresis: 20
# Serial source: raw capacitance per PSM, sensor_msgs/Joy axes[0] = raw, buttons[0] = firmware state.
raw_topic_format: /{psm}/contact_raw
