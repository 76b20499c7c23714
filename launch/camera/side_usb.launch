<!-- Side-view USB camera (UVC), published as /<ns>/image_raw and /<ns>/camera_info.
     For an Intel RealSense side view use side_realsense.launch instead. -->
<launch>
  <arg name="ns" default="side"/>
  <arg name="driver" default="surgsync" doc="surgsync or gscam"/>
  <arg name="device" default="/dev/video4"/>
  <arg name="format" default="mjpg" doc="mjpg or raw"/>
  <arg name="width" default="1280"/>
  <arg name="height" default="720"/>
  <arg name="framerate" default="30"/>
  <arg name="crop_top" default="0"/>
  <arg name="crop_bottom" default="0"/>
  <arg name="crop_left" default="0"/>
  <arg name="crop_right" default="0"/>
  <arg name="sync_sink" default="false"/>
  <arg name="use_gst_timestamps" default="false"/>
  <arg name="camera_info_url" default="file://${ROS_HOME}/camera_info/${NAME}.yaml"/>
  <arg name="gscam_config" default="" doc="whole pipeline; empty: built from the args"/>

  <include file="$(find surgsync)/launch/camera/v4l2_camera.launch" pass_all_args="true">
    <arg name="camera_name" value="$(arg ns)"/>
    <arg name="frame_id" value="$(arg ns)"/>
  </include>
</launch>
