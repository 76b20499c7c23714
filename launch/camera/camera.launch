<!-- One camera: a GStreamer pipeline published as /<ns>/image_raw and /<ns>/camera_info by gscam
     or by surgsync's gscam-compatible node (same parameters). Parameters: config/gst_camera.yaml. -->
<launch>
  <arg name="ns" doc="namespace of the topics, e.g. endoscope/left or side"/>
  <arg name="gscam_config" doc="GStreamer pipeline without a sink"/>
  <arg name="driver" default="surgsync" doc="surgsync (nodes/gst_camera.py) or gscam"/>
  <arg name="camera_name" default="camera" doc="replaces ${NAME} in camera_info_url"/>
  <arg name="camera_info_url" default="" doc="file:// or package:// URL of the camera_info YAML"/>
  <arg name="frame_id" default="/camera_frame"/>
  <arg name="sync_sink" default="false" doc="false: hand frames over as they come (no clock pacing)"/>
  <arg name="use_gst_timestamps" default="false" doc="false: stamp = ROS time of arrival"/>
  <!-- gscam has no bgr8: with gscam the images are rgb8 (cv_bridge converts downstream). -->
  <arg name="image_encoding" default="$(eval 'rgb8' if driver == 'gscam' else 'bgr8')"/>
  <arg name="required" default="true" doc="end the launch when the camera fails"/>

  <arg name="_pkg" value="$(eval {'surgsync': 'surgsync', 'gscam': 'gscam'}[driver])"/>
  <arg name="_type" value="$(eval {'surgsync': 'gst_camera.py', 'gscam': 'gscam'}[driver])"/>

  <group ns="$(arg ns)">
    <!-- Parameters go to ~ of the node named "camera", whichever driver it is. -->
    <rosparam command="load" ns="camera" file="$(find surgsync)/config/gst_camera.yaml"/>
    <param name="camera/gscam_config" value="$(arg gscam_config)"/>
    <param name="camera/camera_name" value="$(arg camera_name)"/>
    <param name="camera/camera_info_url" value="$(arg camera_info_url)"/>
    <param name="camera/frame_id" value="$(arg frame_id)"/>
    <param name="camera/sync_sink" value="$(arg sync_sink)"/>
    <param name="camera/use_gst_timestamps" value="$(arg use_gst_timestamps)"/>
    <param name="camera/image_encoding" value="$(arg image_encoding)"/>
    <node pkg="$(arg _pkg)" type="$(arg _type)" name="camera" output="screen" required="$(arg required)">
      <remap from="camera/image_raw" to="image_raw"/>
      <remap from="camera/image_raw/compressed" to="image_raw/compressed"/>
      <remap from="camera/camera_info" to="camera_info"/>
    </node>
  </group>
</launch>
