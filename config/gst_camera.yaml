# gst_camera.py parameters: gscam's names, meanings and defaults, plus three of surgsync's own
# (last block). launch/camera/camera.launch loads this file; the node takes its defaults from it.

# GStreamer pipeline without a sink (the node appends an appsink). Empty: use env GSCAM_CONFIG.
gscam_config: ""
# Camera name, used for ${NAME} in camera_info_url.
camera_name: camera
# Calibration: "" (none), file:///abs/path.yaml or package://surgsync/config/calibration/left.yaml.
camera_info_url: ""
# header.frame_id of the images and camera_info.
frame_id: /camera_frame
# appsink sync: true paces frames by the pipeline clock; false hands them over as they come
# (dVRK launch files use false to avoid dropping frames).
sync_sink: true
# false: header.stamp = ROS time when the frame reaches the node; true: the buffer's GStreamer
# timestamp converted to ROS time (offset measured at start).
use_gst_timestamps: false
# rgb8 | bgr8 | mono8 | jpeg (jpeg publishes sensor_msgs/CompressedImage on camera/image_raw/compressed).
image_encoding: rgb8
# Bring the pipeline to PAUSED before PLAYING.
preroll: false
# Restart the pipeline when the source ends instead of exiting.
reopen_on_eof: false

# surgsync only: warn when no frame came for this long (s).
no_frame_warn_s: 5.0
# surgsync only: give up (exit 1) when the pipeline has not started after this long (s).
start_timeout_s: 10.0
# surgsync only: frames the appsink holds when the node falls behind; older ones are dropped.
max_queued_frames: 4
