"""Camera capture for surgsync's gscam-compatible node (nodes/gst_camera.py), without ROS.

``params``: gscam's parameters validated and turned into a GStreamer pipeline description;
``frames``: GStreamer buffers to image rows and stamps; ``camera_info``: camera_info URLs to
calibration; ``capture``: the running pipeline (python3-gst-1.0).
"""
