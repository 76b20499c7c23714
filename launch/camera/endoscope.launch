<!-- Stereo endoscope: the camera control unit's two HDMI outputs through two HDMI-to-USB capture
     devices, published as /<rig>/left/image_raw, /<rig>/right/image_raw (+ camera_info).
     e.g. roslaunch surgsync endoscope.launch left_device:=/dev/video0 right_device:=/dev/video2
     The shared args are passed through to v4l2_camera.launch (pass_all_args); see it for each. -->
<launch>
  <arg name="rig" default="endoscope"/>
  <arg name="driver" default="surgsync" doc="surgsync or gscam"/>
  <arg name="format" default="mjpg" doc="mjpg or raw (both sides)"/>
  <arg name="width" default="1920"/>
  <arg name="height" default="1080"/>
  <arg name="framerate" default="30"/>
  <arg name="crop_top" default="0"/>
  <arg name="crop_bottom" default="0"/>
  <arg name="crop_left" default="0"/>
  <arg name="crop_right" default="0"/>
  <arg name="sync_sink" default="false"/>
  <arg name="use_gst_timestamps" default="false"/>
  <arg name="left_device" default="/dev/video0"/>
  <arg name="right_device" default="/dev/video2"/>
  <arg name="left_camera_info_url" default="file://${ROS_HOME}/camera_info/${NAME}.yaml"/>
  <arg name="right_camera_info_url" default="file://${ROS_HOME}/camera_info/${NAME}.yaml"/>
  <arg name="left_gscam_config" default="" doc="whole left pipeline; empty: built from the args"/>
  <arg name="right_gscam_config" default="" doc="whole right pipeline; empty: built from the args"/>

  <include file="$(find surgsync)/launch/camera/v4l2_camera.launch" pass_all_args="true">
    <arg name="ns" value="$(arg rig)/left"/>
    <arg name="device" value="$(arg left_device)"/>
    <arg name="camera_name" value="$(arg rig)_left"/>
    <arg name="frame_id" value="$(arg rig)_left"/>
    <arg name="camera_info_url" value="$(arg left_camera_info_url)"/>
    <arg name="gscam_config" value="$(arg left_gscam_config)"/>
  </include>
  <include file="$(find surgsync)/launch/camera/v4l2_camera.launch" pass_all_args="true">
    <arg name="ns" value="$(arg rig)/right"/>
    <arg name="device" value="$(arg right_device)"/>
    <arg name="camera_name" value="$(arg rig)_right"/>
    <arg name="frame_id" value="$(arg rig)_right"/>
    <arg name="camera_info_url" value="$(arg right_camera_info_url)"/>
    <arg name="gscam_config" value="$(arg right_gscam_config)"/>
  </include>
</launch>
