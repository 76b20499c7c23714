<!-- Contact bridge: dVRK digital-input events (or the Arduino's serial lines) to the latched,
     stamped /<PSM>/contact states the recorders hold. Every parameter: config/contact_bridge.yaml. -->
<launch>
  <arg name="source" default="dvrk" doc="dvrk (digital-input events) or serial (Arduino USB lines)"/>
  <arg name="pressed_means_contact" default="true" doc="false for an input configured active low"/>
  <arg name="heartbeat_rate_hz" default="10.0" doc="re-publication rate of the held state"/>
  <arg name="serial_port" default="/dev/ttyACM0" doc="Arduino port (serial source)"/>
  <arg name="threshold" default="205" doc="serial source: contact at raw >= threshold"/>
  <arg name="hysteresis" default="20" doc="serial source: released at raw below threshold - hysteresis"/>

  <node pkg="surgsync" type="contact_bridge.py" name="contact_bridge" output="screen" required="true">
    <rosparam command="load" file="$(find surgsync)/config/contact_bridge.yaml"/>
    <param name="source" value="$(arg source)"/>
    <param name="pressed_means_contact" value="$(arg pressed_means_contact)"/>
    <param name="heartbeat_rate_hz" value="$(arg heartbeat_rate_hz)"/>
    <param name="serial_port" value="$(arg serial_port)"/>
    <param name="threshold" value="$(arg threshold)"/>
    <param name="hysteresis" value="$(arg hysteresis)"/>
  </node>
</launch>
