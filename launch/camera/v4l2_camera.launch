<!-- One V4L2 capture device (an HDMI-to-USB grabber or a USB camera) through camera.launch.
     format mjpg: the device sends JPEG (most HDMI grabbers at 1080p30); raw: uncompressed frames
     (e.g. 1080p60 where the device offers it). The crop removes black borders of the CCU output. -->
<launch>
  <arg name="ns"/>
  <arg name="device" default="/dev/video0"/>
  <arg name="format" default="mjpg" doc="mjpg or raw"/>
  <arg name="width" default="1920"/>
  <arg name="height" default="1080"/>
  <arg name="framerate" default="30"/>
  <arg name="crop_top" default="0"/>
  <arg name="crop_bottom" default="0"/>
  <arg name="crop_left" default="0"/>
  <arg name="crop_right" default="0"/>
  <arg name="driver" default="surgsync"/>
  <arg name="camera_name" default="camera"/>
  <arg name="camera_info_url" default=""/>
  <arg name="frame_id" default="/camera_frame"/>
  <arg name="sync_sink" default="false"/>
  <arg name="use_gst_timestamps" default="false"/>

  <arg name="_mjpg" value="image/jpeg,width=$(arg width),height=$(arg height),framerate=$(arg framerate)/1 ! jpegdec"/>
  <arg name="_raw" value="video/x-raw,width=$(arg width),height=$(arg height),framerate=$(arg framerate)/1"/>
  <arg name="_caps" value="$(eval {'mjpg': _mjpg, 'raw': _raw}[format])"/>
  <arg name="_crop" value="videocrop top=$(arg crop_top) bottom=$(arg crop_bottom) left=$(arg crop_left) right=$(arg crop_right)"/>
  <arg name="_v4l2" value="v4l2src device=$(arg device) do-timestamp=true ! $(arg _caps) ! $(arg _crop) ! videoconvert"/>
  <arg name="gscam_config" default="" doc="the whole pipeline, replacing the one built from the args above (tests use videotestsrc)"/>
  <arg name="_pipeline" value="$(eval gscam_config if gscam_config else _v4l2)"/>

  <include file="$(find surgsync)/launch/camera/camera.launch">
    <arg name="ns" value="$(arg ns)"/>
    <arg name="gscam_config" value="$(arg _pipeline)"/>
    <arg name="driver" value="$(arg driver)"/>
    <arg name="camera_name" value="$(arg camera_name)"/>
    <arg name="camera_info_url" value="$(arg camera_info_url)"/>
    <arg name="frame_id" value="$(arg frame_id)"/>
    <arg name="sync_sink" value="$(arg sync_sink)"/>
    <arg name="use_gst_timestamps" value="$(arg use_gst_timestamps)"/>
  </include>
</launch>
