"""Camera capture-latency calibration (``rosrun surgsync latency_probe.py``; docs/latency.md).

- ``probe_code``: the on-screen code of the host clock (render, and decode it from a camera image
  or from a simulator frame's time-code stripe);
- ``images``: a camera message's pixels (raw encodings, JPEG) as a numpy image;
- ``estimate``: per-camera statistics and the latency file the recorders read;
- ``probe``: one measurement session (frames in, per-camera results or one-line errors out);
- ``display``: the full-screen PyQt5 window (imported on its own: it needs PyQt5).
- ``summary``: the one latency summary every report writes (count, mean_ms, ... max_ms), and
  ``plots``: sync_report's Table III series, Fig. 5 histogram and PNGs (both imported on their own).
No ROS import here: the node nodes/latency_probe.py feeds these from its subscribers.
"""
from .estimate import (CameraLatency, LatencyFileError, default_latency_path, read_latency_file,
                       read_latency_records, summarize, write_latency_file)
from .probe import CameraTally, LatencyProbe, ProbeError, camera_topics, format_report
from .probe_code import ProbeCodeError, decode_display_time_ns, render_screen_code

__all__ = [name for name in dir() if not name.startswith("_")]
