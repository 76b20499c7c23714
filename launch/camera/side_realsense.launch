<!-- Side view from an Intel RealSense colour stream through realsense2_camera (not packaged in
     Debian: build it from source in the same workspace). Its /<ns>/color/image_raw and
     /<ns>/color/camera_info are remapped to the surgsync names /<ns>/image_raw, /<ns>/camera_info.
     The driver stamps each frame itself (its own clock sync), not on arrival like gst_camera.py.
     Not exercised by the tests here (no RealSense driver on the test machines). -->
<launch>
  <arg name="ns" default="side"/>
  <arg name="width" default="1920"/>
  <arg name="height" default="1080"/>
  <arg name="framerate" default="30"/>
  <arg name="serial_no" default="" doc="RealSense serial number; empty: the first device"/>

  <remap from="color/image_raw" to="image_raw"/>
  <remap from="color/camera_info" to="camera_info"/>
  <include file="$(find realsense2_camera)/launch/rs_camera.launch">
    <arg name="camera" value="$(arg ns)"/>
    <arg name="serial_no" value="$(arg serial_no)"/>
    <arg name="enable_color" value="true"/>
    <arg name="color_width" value="$(arg width)"/>
    <arg name="color_height" value="$(arg height)"/>
    <arg name="color_fps" value="$(arg framerate)"/>
    <arg name="enable_depth" value="false"/>
    <arg name="enable_infra1" value="false"/>
    <arg name="enable_infra2" value="false"/>
  </include>
</launch>
